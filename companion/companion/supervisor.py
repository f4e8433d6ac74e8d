"""Reasons to stop the boat, checked on every sample (and while waiting for one)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mission import Mission, point_in_polygon

FAILSAFE_NAMES = {2: "companion heartbeat lost", 4: "commands stale", 8: "GNSS fix lost", 16: "echosounder silent", 32: "control loop stalled", 64: "battery low"}
FAILSAFE_LATCH_SHIFT = 8
"""The firmware's failsafe field: the conditions live now in the low byte, those latched while armed
(held until the companion arms again) shifted into the high byte (firmware/lib/Failsafe/src/Failsafe.h)."""


@dataclass(frozen=True)
class Stop:
    outcome: str  # "success", "stopped" (a safety stop), "aborted" (link or operator)
    reason: str


class Supervisor:
    def __init__(self, mission: Mission):
        self.m = mission
        self.last_fresh_depth_us: int | None = None
        self.last_fix_us: int | None = None
        self.first_us: int | None = None
        self.last_compass_us: int | None = None

    def check_sample(self, s, xy: tuple[float, float], obs: np.ndarray | None, compass_deg: float | None = None) -> Stop | None:
        """`compass_deg`: the usable compass heading of this sample (None: none)."""
        m = self.m
        t = int(s.time_us)
        if self.first_us is None:
            self.first_us = t  # silence is measured from the first sample this run saw
        if s.fix_type >= 2:
            self.last_fix_us = t
        if s.depth_fresh:
            self.last_fresh_depth_us = t
            if s.depth_m > m.depth_limit_m:
                return Stop("stopped", f"depth {s.depth_m:.2f} m beyond the limit L_d = {m.depth_limit_m:g} m")
            if s.depth_m < m.shallow_limit_m:
                return Stop("stopped", f"depth {s.depth_m:.2f} m too shallow (limit {m.shallow_limit_m:g} m)")
        if (t - (self.last_fix_us or self.first_us)) * 1e-6 > m.timeouts.gnss_s:
            return Stop("stopped", "GNSS fix lost")
        # The firmware's time of its last reading where it has one: a link drop hides
        # samples from the companion, not readings from the firmware.
        last_reading_us = int(s.depth_time_us) or self.last_fresh_depth_us or self.first_us
        if (t - last_reading_us) * 1e-6 > m.timeouts.sbes_s:
            return Stop("stopped", "echosounder silent")
        if compass_deg is not None:
            self.last_compass_us = t
        if m.heading_source == "compass" and (t - (self.last_compass_us or self.first_us)) * 1e-6 > m.timeouts.compass_s:
            return Stop("stopped", "compass lost (heading_source: compass)")
        if s.fix_type >= 2:
            if m.geofence_xy is not None and not point_in_polygon(xy, m.geofence_xy):
                return Stop("stopped", f"left the geofence at ({xy[0]:.1f}, {xy[1]:.1f}) m")
            if math.hypot(xy[0] - m.target_xy[0], xy[1] - m.target_xy[1]) <= m.goal_radius_m:
                return Stop("success", "target reached")
        if obs is not None and not np.isfinite(obs).all():
            return Stop("stopped", "non-finite observation")
        bad = [name for bit, name in FAILSAFE_NAMES.items() if s.failsafe & bit and bit != 4]
        if bad:
            return Stop("stopped", "firmware failsafe: " + ", ".join(bad))
        return None
