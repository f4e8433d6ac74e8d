"""Entry points: one boat as a ``gymnasium.Env``, N boats as an SB3 ``VecEnv``.

    from training.envs import make_env, make_vec_env
    env = make_env({"variant": "privileged"}, seed=0)      # gymnasium.Env
    venv = make_vec_env(256, {"variant": "gp"}, seed=0)    # SB3 VecEnv

``config`` is None (defaults), a mapping of overrides, a YAML path or a
``WorldConfig``. Boat i of ``make_vec_env(n, cfg, seed=s)`` runs the same
episodes as ``make_env(cfg, seed=s + i)`` under the same actions.

This module does not import torch; ``make_vec_env`` imports SB3 (and so
torch) only when called.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from .sim.config import WorldConfig
from .sim.mapset import MapSet
from .sim.spaces import ACTION_SPACE, episode_info, observation_space  # noqa: F401 (this module's names since the start)
from .sim.world import BoatWorld


class BoatEnv(gym.Env):
    """One boat. ``reset(seed=s)`` restarts its episode sequence from ``s``."""

    metadata = {"render_modes": []}

    def __init__(self, config=None, seed: int | None = 0, maps: MapSet | None = None):
        self.world = BoatWorld(1, config, seed=seed, maps=maps)
        self.observation_space = observation_space(self.world.obs_size)
        self.action_space = ACTION_SPACE
        self.render_mode = None

    @property
    def config(self) -> WorldConfig:
        return self.world.cfg

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.world.seed_boat(0, seed)
        obs = self.world.reset()
        return obs[0].copy(), {}

    def step(self, action):
        r = self.world.step(np.asarray(action, dtype=np.float64).reshape(1, 2), auto_reset=False)
        info = episode_info(r.outcome[0]) if (r.terminated[0] or r.truncated[0]) else {}
        return r.obs[0].copy(), float(r.reward[0]), bool(r.terminated[0]), bool(r.truncated[0]), info


def make_env(config=None, seed: int | None = 0, maps: MapSet | None = None) -> BoatEnv:
    return BoatEnv(config, seed=seed, maps=maps)


def make_vec_env(n_envs: int, config=None, seed: int | None = 0, maps: MapSet | None = None, emit_cost: bool = False, critic_features: bool = False):
    from .learn.vec_env import BoatVecEnv

    return BoatVecEnv(n_envs, config, seed=seed, maps=maps, emit_cost=emit_cost, critic_features=critic_features)
