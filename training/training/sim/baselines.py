"""Non-learning controllers, so users can see what RL buys.

Both act on what the boat knows: ``goal_seeking`` on the target's bearing
only; ``BandFollower`` on the policy's own observation (depth reading, the
GP belief's gradients), so it could run on the boat unchanged.
"""

from __future__ import annotations

import numpy as np

from companion.observation import ObservationConfig


def goal_seeking(bearing_rad: np.ndarray) -> np.ndarray:
    """Turn toward the target and drive at it; knows nothing of depth."""
    u = np.clip(1.0 - np.abs(bearing_rad) / (np.pi / 2), 0.0, 1.0)
    w = np.clip(2.0 * bearing_rad, -1.0, 1.0)
    return np.stack([u, w], axis=1)


class BandFollower:
    """Steer to the target while keeping the predicted depth ahead inside the
    safe band [L/3, 2L/3], using the GP belief's forward/left/right gradients.

    When the depth predicted ``probe_distance_m`` ahead (reading + slope x
    distance) leaves the band (with ``margin`` of it), it slows down and turns
    toward whichever side the belief predicts nearer the band's middle."""

    def __init__(self, obs_cfg: ObservationConfig, margin: float = 0.1, caution_speed: float = 0.35):
        if obs_cfg.spec.gradients is None:
            raise ValueError(f"BandFollower needs gradients in the observation; variant {obs_cfg.variant!r} has none")
        self.cfg = obs_cfg
        names = obs_cfg.feature_names
        self.i_bearing = names.index("bearing")
        self.i_depth = names.index("depth")
        self.i_grad = [names.index(f"grad_{d}") for d in ("forward", "backward", "left", "right")]
        self.margin = margin
        self.caution_speed = caution_speed

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        frame = obs.reshape(obs.shape[0], self.cfg.n_frames, -1)[:, -1]
        L = self.cfg.depth_limit_m
        bearing = frame[:, self.i_bearing] * np.pi
        z = frame[:, self.i_depth] * L
        grads = frame[:, self.i_grad] * self.cfg.gradient_scale
        ahead = z + grads[:, 0] * self.cfg.probe_distance_m
        left = z + grads[:, 2] * self.cfg.probe_distance_m
        right = z + grads[:, 3] * self.cfg.probe_distance_m
        lo, hi = (1 / 3 - self.margin) * L, (2 / 3 + self.margin) * L
        danger = (ahead < lo) | (ahead > hi) | (z < lo) | (z > hi)
        mid = L / 2
        turn_left = np.abs(left - mid) < np.abs(right - mid)
        action = goal_seeking(bearing)
        avoid = np.stack([np.full_like(z, self.caution_speed), np.where(turn_left, 1.0, -1.0)], axis=1)
        return np.where(danger[:, None], avoid, action)
