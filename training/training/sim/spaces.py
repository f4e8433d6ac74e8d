"""The spaces and the end-of-episode info every entry point shares (``envs``'
gymnasium env and ``vec_env``'s SB3 VecEnv), in a module of their own so that
neither entry point imports the other's module for them."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .world import DEPTH_BREAK, OUTCOME_NAMES, SUCCESS


def observation_space(size: int) -> gym.spaces.Box:
    return gym.spaces.Box(low=-np.inf, high=np.inf, shape=(size,), dtype=np.float32)


ACTION_SPACE = gym.spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)


def episode_info(outcome: int) -> dict[str, Any]:
    return {"is_success": outcome == SUCCESS, "depth_break": outcome == DEPTH_BREAK, "outcome": OUTCOME_NAMES[int(outcome)]}
