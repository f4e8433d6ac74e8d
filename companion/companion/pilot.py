"""Per-sample compute on the boat: belief update, observation, policy.

One implementation used by ``companion run`` (live samples), ``companion
replay`` (a run's log) and ``companion bench`` (timing), so what is replayed
or measured is what flew.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .belief import BeliefConfig, GPBelief
from .escape import EscapeConfig, StuckEscape
from .route import RouteConfig, RoutePlanner, chart_on_grid
from .plane import PlaneConfig, ReadingPlane
from .observation import FrameStack, build_frame, observation_config_of
from .policy import OnnxPolicy

MOVING_MPS = 0.15  # below this the GNSS course is noise: dead-reckon the heading instead
TURN_RATE_RAD_S = 0.94
"""Steady yaw rate of the reference boat at full yaw command while slow (turning
in place); at a fraction c of full command about TURN_RATE_RAD_S * |c| ** 0.7
(training/tests check it against the simulator's dynamics)."""


def dead_reckoned_yaw_rate(yaw_command):
    """The yaw rate (rad/s) a yaw command in [-1, 1] gives a slow boat: what the
    boat assumes it turned between GNSS courses when it has no compass."""
    c = np.clip(np.asarray(yaw_command, dtype=np.float64), -1.0, 1.0)
    return TURN_RATE_RAD_S * np.sign(c) * np.abs(c) ** 0.7


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def estimate_heading(heading, known, speed_mps, course_rad, last_action, dt_s):
    """The heading a boat without a compass knows (vectorized over boats).

    Between samples it turns by what the last command turns (dead reckoning).
    When it moves faster than MOVING_MPS, the GNSS course fixes it -- or the
    course plus 180 degrees, for a boat going astern: whichever is nearer the
    dead-reckoned heading once the heading is known, else the one the last
    surge command's sign says. Returns (heading, known)."""
    last_action = np.asarray(last_action, dtype=np.float64).reshape(-1, 2)
    predicted = _wrap(np.asarray(heading, dtype=np.float64) + dead_reckoned_yaw_rate(last_action[:, 1]) * dt_s)
    course = np.asarray(course_rad, dtype=np.float64)
    astern = _wrap(course + np.pi)
    nearer_astern = np.abs(_wrap(astern - predicted)) < np.abs(_wrap(course - predicted))
    use_astern = np.where(known, nearer_astern, last_action[:, 0] < 0)
    moving = np.asarray(speed_mps) > MOVING_MPS
    return np.where(moving, np.where(use_astern, astern, course), predicted), np.asarray(known) | moving


MIN_COMPASS_CALIBRATION = 1  # a BNO055 reporting 0 for its magnetometer has not been calibrated
COMPASS_MAX_AGE_S = 0.5


def usable_compass(sample, source: str = "auto") -> float | None:
    """The compass heading of an ASV_SAMPLE (degrees, 0 = north, clockwise) if
    the mission may use it and it is usable: read within COMPASS_MAX_AGE_S of
    the sample, finite, and from a calibrated magnetometer. A firmware without
    the compass fields reads as heading_time_us 0: no compass."""
    if source == "gnss":
        return None
    t = int(getattr(sample, "heading_time_us", 0) or 0)
    h = float(getattr(sample, "heading_deg", float("nan")))
    if t <= 0 or not math.isfinite(h) or int(getattr(sample, "heading_calibration", 0)) < MIN_COMPASS_CALIBRATION:
        return None
    if not 0 <= int(sample.time_us) - t <= COMPASS_MAX_AGE_S * 1e6:
        return None
    return h


@dataclass(frozen=True)
class PilotInputs:
    """What one sample gives the pilot, built in one place for the boat
    (``from_sample``, in ``companion run``) and for a logged run
    (``from_row``, in ``companion replay``), so a replay feeds the pilot what
    the boat fed it -- the compass included."""

    time_us: int
    xy: tuple[float, float]
    speed_mps: float
    course_deg: float
    reading: tuple[float, float, float] | None
    """(x, y, depth) of a fresh echosounder reading, or None."""
    compass_deg: float | None
    """The usable compass heading (``usable_compass``), or None."""

    @classmethod
    def from_sample(cls, sample, xy: tuple[float, float], reading, heading_source: str) -> "PilotInputs":
        return cls(int(sample.time_us), (float(xy[0]), float(xy[1])), float(sample.speed_mps), float(sample.course_deg), reading, usable_compass(sample, heading_source))

    @classmethod
    def from_row(cls, r: dict) -> "PilotInputs":
        """From a ``samples.csv`` row. Runs logged before the course and the compass
        had columns: the course from the pilot's logged heading, no compass."""
        course = r.get("course_deg") or ""
        course_deg = float(course) if course else 90.0 - math.degrees(float(r["heading_rad"]))
        compass = float(r.get("compass_deg") or "nan")
        reading = None
        if r["depth_fresh"] == "1":
            reading = (float(r["reading_x_m"]), float(r["reading_y_m"]), float(r["depth_m"]))
        return cls(int(r["time_us"]), (float(r["x_m"]), float(r["y_m"])), float(r["speed_mps"]), course_deg, reading, compass if math.isfinite(compass) else None)

    def row(self) -> dict:
        """The ``samples.csv`` columns ``from_row`` reads back (with the sample's own)."""
        return {"course_deg": repr(self.course_deg), "compass_deg": repr(float("nan") if self.compass_deg is None else self.compass_deg)}


@dataclass
class PilotStep:
    obs: np.ndarray  # (obs_size,) float32
    action: np.ndarray  # (2,) in [-1, 1]
    heading_rad: float
    heading_source: str  # "compass", "gnss" (course over ground) or "dead-reckoned"
    escaping: bool = False  # the policy is shown a turned target (companion.escape)
    escape_started: bool = False  # ... since this sample
    routing: bool = False  # the policy is shown a waypoint of the route (companion.route)
    waypoint_xy: tuple[float, float] | None = None  # the route's waypoint, while there is a route


class Pilot:
    def __init__(
        self,
        policy: OnnxPolicy,
        belief_cfg: BeliefConfig,
        area_m: tuple[float, float],
        depth_limit_m: float,
        target_xy: tuple[float, float],
        prior_depth: tuple[np.ndarray, float] | None = None,
        escape: EscapeConfig | None = None,
        route: RouteConfig | None = None,
        prior_confidence: np.ndarray | None = None,
    ):
        """``escape``: a detour target when the boat has stopped moving
        (companion.escape; None or stuck_s 0: never). ``route``: plan on the
        prior map (``prior_depth``, with ``prior_confidence`` per map cell if
        it has one) and show the policy waypoints (companion.route; None or
        not enabled: never)."""
        wc = policy.world_config or {}
        self.policy = policy
        self.dt_s = float(wc.get("dt_s", 0.2))
        self.obs_cfg = observation_config_of(wc, depth_limit_m)
        cs = belief_cfg.cell_size_m
        shape = (int(math.ceil(area_m[1] / cs)), int(math.ceil(area_m[0] / cs)))
        self.belief = GPBelief(belief_cfg, shape, n=1) if self.obs_cfg.spec.gradients == "belief" else None
        if self.belief is not None and prior_depth is not None:
            self.seed_belief(*prior_depth)
        self.plane = ReadingPlane(1, PlaneConfig(**(wc.get("plane") or {}))) if self.obs_cfg.spec.plane else None  # the trained settings
        self.frames = FrameStack(self.obs_cfg, 1)
        self.target = np.array([target_xy], dtype=np.float64)
        self.escape = StuckEscape(escape, 1) if escape is not None and escape.enabled else None
        self.route = None
        if route is not None and route.enabled and prior_depth is not None:
            self.route = RoutePlanner(route, 1, shape, cs, depth_limit_m, background=True)
            self.route.set_chart(slice(None), *chart_on_grid(prior_depth[0], prior_depth[1], prior_confidence, shape, cs))
        self.first_us: int | None = None  # the first sample's time (the escape's clock)
        self.heading = 0.0  # unknown until the boat first moves
        self.heading_known = False
        self.depth = depth_limit_m / 2  # until the first reading
        self.prev: tuple[int, float, float, float] | None = None  # time_us, speed, heading, yaw rate
        self.prev_action = np.zeros((1, 2))
        self.route_ms = 0.0  # the last sample's time in the route planner (its walk down the plan, handing a plan to the worker)

    def seed_belief(self, depth: np.ndarray, resolution_m: float) -> None:
        """Start the belief's mean from a prior map (same frame and origin): the
        average of the map's water cells inside each belief cell; cells the map
        does not know keep the prior mean. Variance and confidence stay at the
        prior: the map may be old, the echosounder has the last word."""
        b = self.belief
        cells, _ = chart_on_grid(depth, resolution_m, None, b.shape, b.cfg.cell_size_m)  # the route's chart: the same per-cell mean
        b.mean[0] = np.where(np.isfinite(cells), cells, b.cfg.prior_mean_m).astype(np.float32)

    def step_on(self, inputs: PilotInputs) -> PilotStep:
        """``step`` on one sample's ``PilotInputs``."""
        return self.step(inputs.time_us, inputs.xy, inputs.speed_mps, inputs.course_deg, inputs.reading, inputs.compass_deg)

    def step(
        self, time_us: int, xy: tuple[float, float], speed_mps: float, course_deg: float, reading: tuple[float, float, float] | None, compass_deg: float | None = None
    ) -> PilotStep:
        """One sample: `reading` is (x, y, depth) of a fresh echosounder reading, or None;
        `compass_deg` the usable compass heading (see usable_compass), or None."""
        if compass_deg is not None:
            self.heading, self.heading_known = float(_wrap(math.radians(90.0 - compass_deg))), True
            source = "compass"
        else:
            # No compass: the GNSS course while moving, dead reckoning in between (from
            # the last compass heading, if there was one).
            dt = max((time_us - self.prev[0]) * 1e-6, 0.0) if self.prev is not None else 0.0
            h, known = estimate_heading(np.array([self.heading]), np.array([self.heading_known]), np.array([speed_mps]), np.array([math.radians(90.0 - course_deg)]), self.prev_action, dt)
            self.heading, self.heading_known = float(h[0]), bool(known[0])
            source = "gnss" if speed_mps > MOVING_MPS else "dead-reckoned"
        surge_accel = yaw_accel = yaw_rate = 0.0
        if self.prev is not None:
            t0, v0, h0, r0 = self.prev
            dt = max((time_us - t0) * 1e-6, 1e-3)
            yaw_rate = ((self.heading - h0 + math.pi) % (2 * math.pi) - math.pi) / dt
            surge_accel = (speed_mps - v0) / dt
            yaw_accel = (yaw_rate - r0) / dt
        if reading is not None and math.isfinite(reading[2]):
            self.depth = float(reading[2])
            if self.belief is not None and math.isfinite(reading[0]):
                self.belief.update(np.array([reading[:2]]), np.array([self.depth]))
            if self.plane is not None and math.isfinite(reading[0]):
                self.plane.update(np.array([reading[:2]]), np.array([self.depth]))
        here = np.array([xy], dtype=np.float64)
        target, escaping, started = self.target, False, False
        routing, waypoint = False, None
        t_route = time.perf_counter()
        if self.route is not None and np.isfinite(here).all():
            if reading is not None and math.isfinite(reading[0]) and math.isfinite(reading[2]):
                self.route.note_readings(np.array([reading[:2]]), np.array([reading[2]]))
            mean, conf = (self.belief.mean, self.belief.confidence) if self.belief is not None else (self.route.chart_depth, np.zeros_like(self.route.chart_conf))
            target = self.route.target(here, self.target, mean, conf)
            routing = bool((target != self.target).any())
            if np.isfinite(self.route.waypoint[0]).all():
                waypoint = (float(self.route.waypoint[0, 0]), float(self.route.waypoint[0, 1]))
        self.route_ms = (time.perf_counter() - t_route) * 1e3
        if self.escape is not None and np.isfinite(here).all():  # without a position it waits
            if self.first_us is None:  # its clock starts at the first known position
                self.first_us = int(time_us)
                self.escape.reset(0.0, here)
            before = int(self.escape.escapes[0])
            target = self.escape.target((time_us - self.first_us) * 1e-6, here, target)
            escaping, started = bool(self.escape.escaping[0]), int(self.escape.escapes[0]) > before
        frame = build_frame(
            self.obs_cfg,
            xy=here,
            heading_rad=np.array([self.heading]),
            target_xy=target,
            surge_accel=np.array([surge_accel]),
            yaw_accel=np.array([yaw_accel]),
            prev_action=self.prev_action,
            depth_m=np.array([self.depth]),
            belief=self.belief,
            plane=self.plane,
        )
        obs = (self.frames.reset(frame) if self.prev is None else self.frames.push(frame))[0]
        self.prev = (time_us, speed_mps, self.heading, yaw_rate)
        action = np.clip(self.policy(obs[None])[0], -1.0, 1.0) if np.isfinite(obs).all() else np.zeros(2)
        if self.route is not None:
            t_start = time.perf_counter()
            self.route.start_plans()  # a plan this sample made runs in the background until it is used
            self.route_ms += (time.perf_counter() - t_start) * 1e3
        return PilotStep(obs, action, self.heading, source, escaping, started, routing, waypoint)

    def commit(self, action: np.ndarray) -> None:
        """The action actually sent (it is the next observation's previous action)."""
        self.prev_action = np.asarray(action, dtype=np.float64).reshape(1, 2)
