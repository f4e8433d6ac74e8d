"""Getting a parked boat going again: a detour target when it has not moved for a while.

The trained policies sometimes stop where the way to the target looks
blocked (a shore or deep water between the boat and the target, as the belief
sees it) and hold their station there: a deterministic policy at a fixed
point of its own observation stays until the mission's time runs out (in
the simulator, 7 % of 600 s missions with the five-network ensemble shipped
before the eight, the boat inside a box of a metre or two for the last 200 s;
docs/training.md, "A parked boat: the escape"). When the boat has moved less than
``move_m`` for ``stuck_s``, the policy is shown, for ``escape_s``, a target
turned ``angle_deg`` (45 by default) about the boat (same distance, the bearing rotated), so
it travels along the obstacle instead of into it; the depth stays the
policy's own business throughout, so the detour respects the safe band as
any leg does. Then the real target comes back. An escape that did not move
the boat is followed at once by one to the other side; sides alternate.

One class for N boats, run the same way by the simulator (``training.sim.world``,
``escape`` in its config, off unless set) and by the companion's pilot (the
mission's ``escape`` section), on the position the boat knows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EscapeConfig:
    stuck_s: float = 0.0
    """Time without moving ``move_m`` before an escape starts (s); 0 turns it off."""
    move_m: float = 2.0
    """A move farther than this from where the boat was restarts the clock (m)."""
    escape_s: float = 20.0
    """How long the turned target is shown (s)."""
    angle_deg: float = 45.0
    """How far the target's bearing is turned (degrees; first to the right, then alternating)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.stuck_s) and self.stuck_s >= 0):
            raise ValueError(f"escape.stuck_s must be >= 0 (0: off), got {self.stuck_s}")
        if not (math.isfinite(self.move_m) and self.move_m > 0):
            raise ValueError(f"escape.move_m must be > 0, got {self.move_m}")
        if not (math.isfinite(self.escape_s) and self.escape_s > 0):
            raise ValueError(f"escape.escape_s must be > 0, got {self.escape_s}")
        if not (math.isfinite(self.angle_deg) and 0 < self.angle_deg <= 180):
            raise ValueError(f"escape.angle_deg must be in (0, 180], got {self.angle_deg}")

    @property
    def enabled(self) -> bool:
        return self.stuck_s > 0


MISSION_DEFAULT = EscapeConfig(stuck_s=30.0)
"""The companion's setting unless a mission says otherwise, chosen on the validation
lakes (docs/training.md, "A parked boat: the escape"): 30 s, 2 m, 20 s, 45 degrees."""


class StuckEscape:
    def __init__(self, cfg: EscapeConfig, n: int):
        if not cfg.enabled:
            raise ValueError("StuckEscape: escape.stuck_s is 0 (off)")
        self.cfg = cfg
        self.n = int(n)
        self.anchor = np.zeros((n, 2))  # where the clock last restarted
        self.anchor_t = np.zeros(n)
        self.escaping = np.zeros(n, dtype=bool)
        self.until = np.zeros(n)
        self.side = np.ones(n)  # the last escape's side (+1 left, -1 right); the first goes right
        self.escapes = np.zeros(n, dtype=np.int64)  # escapes started this episode

    def reset(self, t_s: float | np.ndarray, xy: np.ndarray, mask: np.ndarray | None = None) -> None:
        """A new episode (mission) for the boats in ``mask`` (all if None), at ``xy``."""
        m = np.ones(self.n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self.anchor[m] = np.asarray(xy, dtype=np.float64)[m]
        self.anchor_t[m] = np.broadcast_to(np.asarray(t_s, dtype=np.float64), (self.n,))[m]
        self.escaping[m] = False
        self.until[m] = 0.0
        self.side[m] = 1.0
        self.escapes[m] = 0

    def target(self, t_s: float | np.ndarray, xy: np.ndarray, target_xy: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """The target to show the policy now, (N, 2). Advances the boats in
        ``mask`` (all if None) to time ``t_s`` at known position ``xy``; call
        it once per decision step."""
        cfg = self.cfg
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        target_xy = np.asarray(target_xy, dtype=np.float64).reshape(self.n, 2)
        t = np.broadcast_to(np.asarray(t_s, dtype=np.float64), (self.n,))
        m = np.ones(self.n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        finished = m & self.escaping & (t >= self.until)
        self.escaping &= ~finished
        moved = np.hypot(*(xy - self.anchor).T) > cfg.move_m
        rebase = m & ~self.escaping & moved
        self.anchor[rebase] = xy[rebase]
        self.anchor_t[rebase] = t[rebase]
        start = m & ~self.escaping & ~moved & (t - self.anchor_t >= cfg.stuck_s)
        self.side[start] *= -1.0
        self.escaping[start] = True
        self.until[start] = t[start] + cfg.escape_s
        self.escapes[start] += 1
        out = target_xy.copy()
        e = self.escaping
        if e.any():
            a = math.radians(cfg.angle_deg) * self.side[e]
            rel = target_xy[e] - xy[e]
            c, s = np.cos(a), np.sin(a)
            out[e] = xy[e] + np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], axis=1)
        return out
