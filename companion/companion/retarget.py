"""Stall re-targeting: a rule on top of the policy for ways around an obstacle.

The policy steers well where the way to the target is nearly straight; where
it must go around a shore or a deep hole it tends to wander until the
episode times out (README, "detour" table). This rule watches the straight-
line distance to the target; when it has not shrunk by ``min_gain_m`` over
the last ``window_steps`` steps, the policy is shown a sub-goal instead of
the target: ``detour_m`` away from the boat, ``angle_deg`` to the side of
the target's direction, on the side the boat is already deflected to. After
``hold_steps`` steps, or once within ``reach_m`` of the sub-goal, the policy
sees the real target again. The policy still does all of the steering and
the depth keeping; the rule only moves the point it steers to.

It rewrites the range and bearing columns of every stacked frame (the
observation of ``companion.observation``), from the positions and headings
the frames were built at, so it works for any variant. Batched over N boats
(training's evaluation) and used with N = 1 on the boat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .observation import ObservationConfig, target_range_bearing


@dataclass(frozen=True)
class RetargetConfig:
    window_steps: int = 40
    """Steps over which the distance to the target must shrink."""
    min_gain_m: float = 2.0
    """How much it must shrink over the window, metres."""
    detour_m: float = 12.0
    """Distance of the sub-goal from the boat."""
    angle_deg: float = 70.0
    """Angle between the target's direction and the sub-goal's."""
    hold_steps: int = 50
    """Longest time the policy is shown the sub-goal."""
    reach_m: float = 2.5
    """Closer than this to the sub-goal, the real target comes back."""
    margin_m: float = 3.0
    """The sub-goal stays this far inside the area (map or geofence)."""
    flip: bool = False
    """Each further stall of an episode goes to the other side."""

    def __post_init__(self) -> None:
        if self.window_steps < 2 or not self.min_gain_m > 0 or not self.detour_m > 0 or self.hold_steps < 1 or not self.reach_m > 0:
            raise ValueError("RetargetConfig: window_steps >= 2, hold_steps >= 1, and min_gain_m, detour_m, reach_m > 0")


class Retargeter:
    """Per-boat stall detector and sub-goal, plus the frame history it needs."""

    def __init__(self, obs_cfg: ObservationConfig, n: int, area_m: tuple[float, float], cfg: RetargetConfig = RetargetConfig()):
        self.obs_cfg = obs_cfg
        self.cfg = cfg
        self.n = n
        self.area_m = area_m
        k = obs_cfg.n_frames
        self.xy_hist = np.zeros((n, k, 2))  # where each stacked frame was built, oldest first
        self.psi_hist = np.zeros((n, k))
        self.dist_hist = np.full((n, cfg.window_steps + 1), np.nan)  # straight-line distance, newest last
        self.subgoal = np.full((n, 2), np.nan)
        self.left = np.zeros(n, dtype=np.int64)  # sub-goal steps left; 0 = the real target
        self.side = np.zeros(n)  # +1 left, -1 right, 0 none yet this episode
        self.detours = np.zeros(n, dtype=np.int64)  # sub-goals given this episode

    def reset(self, mask: np.ndarray, xy: np.ndarray, heading_rad: np.ndarray) -> None:
        """New episodes for the selected boats: every frame at the first pose."""
        m = np.asarray(mask, dtype=bool)
        self.xy_hist[m] = np.asarray(xy, dtype=np.float64)[m][:, None, :]
        self.psi_hist[m] = np.asarray(heading_rad, dtype=np.float64)[m][:, None]
        self.dist_hist[m] = np.nan
        self.subgoal[m] = np.nan
        self.left[m] = 0
        self.side[m] = 0.0
        self.detours[m] = 0

    def push(self, xy: np.ndarray, heading_rad: np.ndarray) -> None:
        """The pose the newest frame was built at (after each step)."""
        self.xy_hist[:, :-1] = self.xy_hist[:, 1:]
        self.xy_hist[:, -1] = xy
        self.psi_hist[:, :-1] = self.psi_hist[:, 1:]
        self.psi_hist[:, -1] = heading_rad

    def update(self, target_xy: np.ndarray) -> None:
        """Watch the distance; start or end sub-goals."""
        c = self.cfg
        xy, psi = self.xy_hist[:, -1], self.psi_hist[:, -1]
        rel = np.asarray(target_xy, dtype=np.float64) - xy
        dist = np.hypot(rel[:, 0], rel[:, 1])
        self.dist_hist[:, :-1] = self.dist_hist[:, 1:]
        self.dist_hist[:, -1] = dist
        # End sub-goals that were reached or held long enough.
        active = self.left > 0
        if active.any():
            near = np.hypot(*(self.subgoal - xy).T) < c.reach_m
            self.left[active] -= 1
            done = active & ((self.left == 0) | near)
            self.left[done] = 0
            self.subgoal[done] = np.nan
            self.dist_hist[done, :-1] = np.nan  # a fresh window from here
        # Start new ones where the window shows no gain.
        stalled = (self.left == 0) & np.isfinite(self.dist_hist[:, 0]) & (dist > self.dist_hist[:, 0] - c.min_gain_m)
        for i in np.flatnonzero(stalled):
            bearing = math.atan2(rel[i, 1], rel[i, 0])
            if self.side[i] == 0:
                off = (bearing - psi[i] + math.pi) % (2 * math.pi) - math.pi  # target bearing from the bow
                self.side[i] = -1.0 if off > 0 else 1.0  # target to the left: the boat was pushed right
            elif c.flip:
                self.side[i] = -self.side[i]
            a = bearing + self.side[i] * math.radians(c.angle_deg)
            sub = xy[i] + c.detour_m * np.array([math.cos(a), math.sin(a)])
            w, h = self.area_m
            self.subgoal[i] = np.clip(sub, [c.margin_m, c.margin_m], [w - c.margin_m, h - c.margin_m])
            self.left[i] = c.hold_steps
            self.detours[i] += 1
            self.dist_hist[i, :-1] = np.nan

    def rewrite(self, obs: np.ndarray) -> np.ndarray:
        """The observation with the sub-goal in place of the target where one is active."""
        out = np.array(obs, dtype=np.float32, copy=True)
        sel = np.flatnonzero(self.left > 0)
        if sel.size == 0:
            return out
        cfg = self.obs_cfg
        k, f = cfg.n_frames, cfg.frame_size
        frames = out[sel, : k * f].reshape(sel.size, k, f)  # any columns after the frames stay as they are
        for j in range(k):
            rng, brg = target_range_bearing(self.xy_hist[sel, j], self.psi_hist[sel, j], self.subgoal[sel])
            frames[:, j, 0] = rng / cfg.range_scale_m
            frames[:, j, 1] = brg / math.pi
        out[sel, : k * f] = frames.reshape(sel.size, k * f)
        return out
