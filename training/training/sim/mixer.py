"""Differential-thrust mixer: the same math as the firmware's (lib/Thrust).

``[u, w]`` in [-1, 1]^2 (surge and yaw-rate command, positive w turns left,
i.e. counter-clockwise) -> left/right thrust fractions in [-1, 1] -> ESC
pulse width in microseconds. ``protocol/vectors/mixer_cases.json`` holds
input -> output cases that both this module's tests and the firmware's tests
check, so the simulator and the boat cannot drift apart.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

CASES_PATH = Path(__file__).resolve().parents[3] / "protocol" / "vectors" / "mixer_cases.json"


@dataclass(frozen=True)
class MixerConfig:
    steering_gain: float = 1.0
    """Yaw command to differential thrust: left = u - g w, right = u + g w."""
    pwm_neutral_us: float = 1500.0
    pwm_min_us: float = 1100.0
    pwm_max_us: float = 1900.0
    pwm_deadband_us: float = 25.0
    """ESCs ignore pulses within this of neutral; non-zero thrust starts past it."""
    slew_per_s: float = 0.0
    """Largest change of a thrust fraction per second, as the firmware's `SLEW`
    parameter applies it (4 by default on the boat); 0: none. The simulator steps
    it per substep; the firmware per 20 ms output frame."""


def sanitize(a: np.ndarray) -> np.ndarray:
    """Non-finite commands become 0 (neutral); finite ones are clipped to [-1, 1]."""
    a = np.asarray(a, dtype=np.float64)
    return np.where(np.isfinite(a), np.clip(a, -1.0, 1.0), 0.0)


def mix(u, w, cfg: MixerConfig = MixerConfig()) -> tuple[np.ndarray, np.ndarray]:
    """Thrust fractions (left, right) in [-1, 1].

    When |left| or |right| would exceed 1, both are divided by the larger
    magnitude, which keeps the ratio (the turn's curvature) of the command.
    A non-finite u or w makes both thrusters neutral."""
    u = np.asarray(u, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    bad = ~(np.isfinite(u) & np.isfinite(w))
    u = sanitize(u)
    s = cfg.steering_gain * sanitize(w)
    left = u - s
    right = u + s
    scale = np.maximum(1.0, np.maximum(np.abs(left), np.abs(right)))
    left = np.where(bad, 0.0, left / scale)
    right = np.where(bad, 0.0, right / scale)
    return left, right


def thrust_to_pwm(f, cfg: MixerConfig = MixerConfig()) -> np.ndarray:
    """Thrust fraction in [-1, 1] -> pulse width (us), always inside [min, max]."""
    f = sanitize(f)
    up = cfg.pwm_max_us - cfg.pwm_neutral_us - cfg.pwm_deadband_us
    down = cfg.pwm_neutral_us - cfg.pwm_deadband_us - cfg.pwm_min_us
    pwm = np.where(
        f > 0,
        cfg.pwm_neutral_us + cfg.pwm_deadband_us + f * up,
        np.where(f < 0, cfg.pwm_neutral_us - cfg.pwm_deadband_us + f * down, cfg.pwm_neutral_us),
    )
    return np.clip(pwm, cfg.pwm_min_us, cfg.pwm_max_us)


def pwm_to_thrust(pwm_us, cfg: MixerConfig = MixerConfig()) -> np.ndarray:
    """What an ESC makes of a pulse: the thrust fraction in [-1, 1] (inverse of thrust_to_pwm;
    pulses inside the dead band are 0)."""
    pwm = np.asarray(pwm_us, dtype=np.float64)
    up = cfg.pwm_max_us - cfg.pwm_neutral_us - cfg.pwm_deadband_us
    down = cfg.pwm_neutral_us - cfg.pwm_deadband_us - cfg.pwm_min_us
    hi = cfg.pwm_neutral_us + cfg.pwm_deadband_us
    lo = cfg.pwm_neutral_us - cfg.pwm_deadband_us
    f = np.where(pwm > hi, (pwm - hi) / up, np.where(pwm < lo, (pwm - lo) / down, 0.0))
    return np.clip(f, -1.0, 1.0)


def _as_json_number(v: float):
    if np.isnan(v):
        return "nan"
    if np.isinf(v):
        return "inf" if v > 0 else "-inf"
    return round(float(v), 9)


def make_cases(cfg: MixerConfig = MixerConfig()) -> dict:
    """The shared table: a grid of commands plus edge and non-finite inputs.

    Non-finite inputs are written as the strings "nan", "inf", "-inf"."""
    grid = np.linspace(-1.0, 1.0, 9)
    inputs = [(float(u), float(w)) for u in grid for w in grid]
    inputs += [(1.5, 0.0), (-3.0, 0.2), (0.3, 7.0), (0.01, 0.0), (-0.01, 0.0)]
    inputs += [(float("nan"), 0.0), (0.5, float("nan")), (float("inf"), 0.0), (0.0, float("-inf"))]
    cases = []
    for u, w in inputs:
        left, right = mix(u, w, cfg)
        cases.append(
            {
                "u": _as_json_number(u),
                "w": _as_json_number(w),
                "left": _as_json_number(float(left)),
                "right": _as_json_number(float(right)),
                "pwm_left_us": _as_json_number(float(thrust_to_pwm(left, cfg))),
                "pwm_right_us": _as_json_number(float(thrust_to_pwm(right, cfg))),
            }
        )
    return {
        "description": "Differential-thrust mixer cases shared by training/training/sim/mixer.py and firmware lib/Thrust. "
        "Regenerate with `python -m training mixer-cases`; both test suites read this file.",
        "config": {k: v for k, v in asdict(cfg).items() if k != "slew_per_s"},  # the slew acts over time: not a case of this table
        "tolerance": {"fraction": 1e-6, "pwm_us": 0.5},
        "cases": cases,
    }


def parse_number(v) -> float:
    """A table number: JSON numbers, or the strings "nan", "inf", "-inf"."""
    return float(v)


def load_cases(path: Path = CASES_PATH) -> dict:
    with open(path) as f:
        return json.load(f)


def write_cases(path: Path = CASES_PATH, cfg: MixerConfig = MixerConfig()) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        json.dump(make_cases(cfg), f, indent=1)
        f.write("\n")
    return path
