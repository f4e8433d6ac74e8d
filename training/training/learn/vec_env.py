"""The SB3 ``VecEnv`` over a ``BoatWorld``: all boats stepped at once in numpy.

Follows SB3's VecEnv rules: ``seed(s)`` takes effect at the next reset
(env i gets ``s + i``); on done the env auto-resets, puts the last real
observation in ``infos[i]["terminal_observation"]`` and sets
``infos[i]["TimeLimit.truncated"] = truncated and not terminated``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from ..sim.spaces import ACTION_SPACE, episode_info, observation_space
from ..sim.mapset import MapSet
from ..sim.world import BoatWorld


class BoatVecEnv(VecEnv):
    def __init__(self, n_envs: int, config=None, seed: int | None = 0, maps: MapSet | None = None, emit_cost: bool = False, critic_features: bool = False):
        self.world = BoatWorld(n_envs, config, seed=seed, maps=maps, critic_features=critic_features)
        self.emit_cost = emit_cost  # every info gets "cost" (r_depth), for SAC-Lagrangian
        self.render_mode = None
        self._actions: np.ndarray | None = None
        super().__init__(n_envs, observation_space(self.world.obs_size), ACTION_SPACE)

    @property
    def config(self):
        return self.world.cfg

    def reset(self) -> np.ndarray:
        for i, s in enumerate(self._seeds):
            if s is not None:
                self.world.seed_boat(i, s)
        self._reset_seeds()
        self._reset_options()
        return self.world.reset().copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        r = self.world.step(self._actions, auto_reset=True)
        self._actions = None
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        done = r.terminated | r.truncated
        for i in np.flatnonzero(done):
            info = episode_info(r.outcome[i])
            info["terminal_observation"] = r.terminal_obs[i]
            info["TimeLimit.truncated"] = bool(r.truncated[i] and not r.terminated[i])
            infos[i] = info
        if self.emit_cost:
            for i, c in enumerate(r.cost.tolist()):
                infos[i]["cost"] = c
        return r.obs.copy(), r.reward, done, infos

    def close(self) -> None:
        pass

    # Every boat shares one world, so attributes are the world's (or this env's).
    def _target(self, name: str):
        if hasattr(self.world, name):
            return self.world
        if name in self.__dict__ or hasattr(type(self), name):
            return self
        raise AttributeError(f"BoatVecEnv has no attribute {name!r}")

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode":
            return [None for _ in self._get_indices(indices)]
        value = getattr(self._target(attr_name), attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        if indices is not None and len(list(self._get_indices(indices))) != self.num_envs:
            raise ValueError("BoatVecEnv attributes are shared by all boats; set them for all indices")
        setattr(self._target(attr_name), attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        method = getattr(self._target(method_name), method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
