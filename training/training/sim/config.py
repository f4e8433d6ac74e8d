"""The simulator's configuration: one typed object, built from YAML or a mapping.

``WorldConfig.from_any(None)`` gives the paper-reproduction defaults;
``from_any({"variant": "privileged", "randomization": "deployment"})`` any
overrides (nested mappings merge field by field; unknown keys are errors).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from companion.belief import BeliefConfig
from companion.escape import EscapeConfig
from companion.route import RouteConfig
from companion.observation import VARIANTS
from companion.plane import PlaneConfig

from .dynamics import BoatParams
from .mapset import TaskConfig
from .mixer import MixerConfig


@dataclass(frozen=True)
class RandomizationConfig:
    """Deployment effects; all off by default (the paper's simulator)."""

    current_max_mps: float = 0.0
    """Water current: per episode a uniform direction and a speed up to this (m/s)."""
    latency_mean_s: float = 0.0
    """Delay from a sample to its command reaching the thrusters (s)."""
    latency_jitter_s: float = 0.0
    """Per-step delay drawn uniformly in mean +/- jitter (clipped to [0, dt])."""
    sbes_noise_m: tuple[float, float] = (0.02, 0.02)
    """Per episode the echosounder's sigma is drawn uniformly in this range (m).
    2 cm is a Ping1D's 0.5 % of range at 2-4 m."""
    sbes_dropout: float = 0.0
    """Probability that a step has no new depth reading."""
    sbes_age_max_s: float = 0.0
    """A reading is taken up to this long before its sample (ping timing jitter)."""
    thruster_asymmetry: float = 0.0
    """Each thruster's thrust gain is drawn in [1 - a, 1 + a] per episode."""
    gnss_heading: bool = False
    """A boat without a compass: observe what it knows instead of the true
    state -- heading from the course over ground while moving faster than
    0.15 m/s, else dead-reckoned from the last yaw command (unknown, 0, at the
    start), accelerations from the speed over ground and that heading --
    exactly what companion.pilot computes on the boat."""
    compass: bool = False
    """A boat with a compass (firmware/lib/Compass): the heading observed is the
    true one as read up to compass_age_max_s before the sample, plus a
    per-episode bias and per-sample noise; accelerations from the speed over
    ground and that heading, as companion.pilot computes them."""
    compass_noise_deg: float = 0.0
    """Per sample, Gaussian (degrees)."""
    compass_bias_deg: float = 0.0
    """Per episode a constant error uniform in +/- this (calibration residue,
    magnetic declination or mounting set imprecisely; degrees)."""
    compass_age_max_s: float = 0.0
    """The firmware reads the compass at 10 Hz: a sample's heading is up to this old."""
    gnss_noise_m: float = 0.0
    """Per GNSS fix, a Gaussian error of each coordinate of the position the boat
    knows (m): the observation's position (range, bearing, the belief's probe
    points) and where its readings go into the belief carry it; the true
    position still decides the outcome. The gradient-based extrapolation takes
    its slope over one step's travel (~0.2 m), so a few centimetres of error
    already move its pseudo-observation (hil_tests/soak.py measured it)."""

    def __post_init__(self) -> None:
        if self.gnss_heading and self.compass:
            raise ValueError("randomization: gnss_heading (no compass) and compass exclude each other")
        if not self.gnss_noise_m >= 0:
            raise ValueError(f"randomization: gnss_noise_m must be >= 0, got {self.gnss_noise_m}")


DEPLOYMENT_RANDOMIZATION = RandomizationConfig(
    current_max_mps=0.1,
    latency_mean_s=0.05,
    latency_jitter_s=0.03,
    sbes_noise_m=(0.01, 0.08),
    sbes_dropout=0.05,
    sbes_age_max_s=0.1,
    thruster_asymmetry=0.1,
    compass=True,
    compass_noise_deg=2.0,
    compass_bias_deg=5.0,
    compass_age_max_s=0.1,
)
"""The reference boat on the water (docs/hardware.md: with the BNO055 compass).
2 degrees of noise and up to 5 degrees of bias are worse than the sensor's
datasheet (+/- 2.5 degrees calibrated): thrusters and batteries sit near it."""

DEPLOYMENT_NO_COMPASS_RANDOMIZATION = dataclasses.replace(
    DEPLOYMENT_RANDOMIZATION, compass=False, compass_noise_deg=0.0, compass_bias_deg=0.0, compass_age_max_s=0.0, gnss_heading=True
)
"""The same boat without a compass: heading from the GNSS course (companion.pilot.estimate_heading)."""

NAMED_RANDOMIZATIONS = {"none": None, "off": None, "deployment": DEPLOYMENT_RANDOMIZATION, "deployment_no_compass": DEPLOYMENT_NO_COMPASS_RANDOMIZATION}


@dataclass(frozen=True)
class RewardConfig:
    """Paper Eq. (reward): r_suc, r_fail, else -a1 Delta_d - a2 r_back - a3 r_depth."""

    success: float = 200.0
    failure: float = -100.0
    progress_weight: float = 5.0
    """alpha_1, per metre of geodesic distance gained."""
    backward_weight: float = 1.0
    """alpha_2, times |min(u, 0)|."""
    depth_weight: float = 1.0
    """alpha_3, times r_depth in [0, 1]."""
    timeout_is_failure: bool = True
    """The paper gives r_fail on timeout too."""
    timeout_ends_episode: bool = False
    """How the learner sees a timeout. False: a time-limit truncation, so SAC
    bootstraps through it (SB3's ``TimeLimit.truncated``) while it still gets
    r_fail -- a -100 at a time the observation does not show. True: a
    terminal failure like a depth break (the paper: "terminates as a
    failure"), nothing bootstrapped. Either way its outcome is a timeout."""
    depth_break_failure: float | None = None
    """The terminal reward for a depth break or leaving the map, if not
    ``failure`` (None: ``failure``, the paper's one r_fail). A timeout keeps
    ``failure``: a larger penalty here makes breaking the depth cost more
    than running out of time."""
    step_cost: float = 0.0
    """Subtracted at every step that does not end the episode (not in the
    paper: 0). Discounting makes the timeout's r_fail 400 steps ahead nearly
    free (0.018 of it at gamma 0.99), so a policy may learn to hold still;
    a step cost makes waiting cost now."""


@dataclass(frozen=True)
class WorldConfig:
    variant: str = "gp"
    """Observation variant: gp, privileged, no_gp, gp_plain, gp_extrap, gp_extrap_variance."""
    maps_dir: str = "data/maps/train"
    """Directory of .npz maps to draw episodes from."""
    max_maps: int | None = None
    """Use only the first maps of the directory (None: all)."""
    dt_s: float = 0.2
    """Control period: one firmware sample, one policy step (5 Hz)."""
    substeps: int = 4
    """Integration substeps per control period."""
    max_steps: int = 400
    """Timeout in steps (80 s)."""
    goal_radius_m: float = 1.0
    n_frames: int = 4
    frame_stride: int = 1
    """Steps between stacked frames (companion.observation); 1 is the paper's stack."""
    frame_lags: tuple[int, ...] = ()
    """Steps back of each stacked frame, e.g. [0, 1, 2, 3, 10, 20]; given, it
    replaces n_frames and frame_stride (companion.observation)."""
    probe_distance_m: float = 2.0
    gradient_scale: float = 1.0
    """Depth slope (m/m) that maps to 1.0 in the observation's gradient inputs
    (companion.observation; the companion reads it from the policy's metadata)."""
    gradient_reference: str = "mean"
    """The belief gradients' reference: ``mean``, the belief's mean at the boat
    (chosen by the feature study: docs/training.md "The belief's features"),
    or ``reading``, the raw reading of the paper's formula; companion.observation."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    belief: BeliefConfig = field(default_factory=BeliefConfig)
    plane: PlaneConfig = field(default_factory=PlaneConfig)
    """The readings' plane of the ``gp_plane`` variant (exported with the policy; the pilot uses it)."""
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)
    boat: BoatParams = field(default_factory=BoatParams)
    mixer: MixerConfig = field(default_factory=MixerConfig)
    gradient_model: str = "models/gradient_lstm.npz"
    """The frozen LSTM gradient estimator, for the ``lstm`` variant only."""
    fast_belief: bool = True
    """Use the numba kernels (tested equal to companion.belief) when available."""
    escape: EscapeConfig = field(default_factory=EscapeConfig)
    """A detour target for a boat that has stopped moving (companion.escape): off
    (stuck_s 0) unless set, as in training; the companion's missions turn it on."""
    chart_seeds_belief: bool = True
    """A boat on a map with a chart starts its belief's mean from it, as the
    companion starts from a mission's prior map."""
    route: RouteConfig = field(default_factory=RouteConfig)
    """Waypoints along a route planned on a prior chart (companion.route): off
    unless enabled; a boat plans only on a map the world was given a chart of
    (``BoatWorld.set_charts``, ``evaluate --prior``)."""

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"variant: unknown {self.variant!r}; expected one of {sorted(VARIANTS)}")
        if self.dt_s <= 0 or self.substeps < 1 or self.max_steps < 1:
            raise ValueError("dt_s must be > 0, substeps >= 1, max_steps >= 1")
        if not self.gradient_scale > 0:
            raise ValueError(f"gradient_scale must be > 0, got {self.gradient_scale}")
        if self.gradient_reference not in ("reading", "mean"):
            raise ValueError(f"gradient_reference must be 'reading' or 'mean', got {self.gradient_reference!r}")
        if not 0 < self.goal_radius_m:
            raise ValueError("goal_radius_m must be > 0")
        if not self.mixer.slew_per_s >= 0:
            raise ValueError("mixer.slew_per_s must be >= 0 (0: no slew limit)")

    @classmethod
    def from_any(cls, config: "WorldConfig | Mapping[str, Any] | str | Path | None") -> "WorldConfig":
        if config is None:
            return cls()
        if isinstance(config, cls):
            return config
        if isinstance(config, (str, Path)):
            with open(config) as f:
                config = yaml.safe_load(f) or {}
        if not isinstance(config, Mapping):
            raise TypeError(f"config must be None, a WorldConfig, a mapping or a YAML path, got {type(config).__name__}")
        return _merge(cls(), dict(config), "config")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def observation_config(self, range_scale_m: float = 50.0):
        """The observation this world builds (companion.observation), for maps ``range_scale_m`` across."""
        from companion.observation import ObservationConfig

        return ObservationConfig(
            variant=self.variant,
            n_frames=self.n_frames,
            frame_stride=self.frame_stride,
            frame_lags=self.frame_lags,
            probe_distance_m=self.probe_distance_m,
            gradient_scale=self.gradient_scale,
            gradient_reference=self.gradient_reference,
            depth_limit_m=self.task.depth_limit_m,
            range_scale_m=range_scale_m,
        )


def _merge(base, overrides: dict, where: str):
    names = {f.name: f for f in dataclasses.fields(base)}
    changes = {}
    for key, value in overrides.items():
        if key not in names:
            raise ValueError(f"{where}: unknown key {key!r}; expected one of {sorted(names)}")
        current = getattr(base, key)
        if key == "randomization" and isinstance(value, str):
            if value not in NAMED_RANDOMIZATIONS:
                raise ValueError(f"{where}.randomization: unknown {value!r}; expected a mapping or one of {sorted(NAMED_RANDOMIZATIONS)}")
            value = NAMED_RANDOMIZATIONS[value] or RandomizationConfig()
        if dataclasses.is_dataclass(current) and isinstance(value, Mapping):
            value = _merge(current, dict(value), f"{where}.{key}")
        elif isinstance(current, tuple) and isinstance(value, list):
            value = tuple(value)
        else:
            value = _typed(current, value, f"{where}.{key}")
        changes[key] = value
    return dataclasses.replace(base, **changes)


def _typed(current, value, where: str):
    """``value`` as the type of the default it replaces (bool, int, float; others as
    given), or ValueError naming the key: a YAML string such as ``abc`` -- or
    ``nan`` and ``1e9``, which YAML 1.1 reads as strings -- never reaches a comparison."""
    import math

    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(current, int) and not isinstance(current, bool):
        if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
            raise ValueError(f"{where}: expected a whole number, got {value!r}")
        return int(value)
    if isinstance(current, float):
        number = value
        if isinstance(value, str):
            try:
                number = float(value)  # "1e9" (YAML 1.1 wants 1.0e9)
            except ValueError:
                raise ValueError(f"{where}: expected a number, got {value!r}") from None
        if isinstance(number, bool) or not isinstance(number, (int, float)) or not math.isfinite(number):
            raise ValueError(f"{where}: expected a finite number, got {value!r}")
        return float(number)
    return value


BEST_BY = {
    "success": lambda r: float(r["success_rate"]),
    "success_minus_depth_breaks": lambda r: float(r["success_rate"]) - float(r["depth_break_rate"]),
}
"""How a training run ranks its held-out evaluations for ``best_model.zip``
(its config's ``best_by``), on an evaluation's row (numbers or eval.csv strings)."""


def snapshot_score(best_by: str, min_success: float, row) -> float:
    """The score ``best_model.zip`` is kept by: ``BEST_BY[best_by]`` of the
    evaluation, and every evaluation below ``min_success`` (a success rate)
    ranked below every one at or above it (by its own score among those), so
    that an early, timid snapshot cannot win a ``success_minus_depth_breaks``
    ranking by hardly moving."""
    score = BEST_BY[best_by](row)
    return score if float(row["success_rate"]) >= min_success else score - 10.0
