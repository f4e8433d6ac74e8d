"""What each deployment effect costs a policy trained without them.

Evaluates one ONNX policy on the same paired episodes (``evaluate --paired``)
in its training world, with each effect of the ``deployment`` randomization
(and the firmware's thruster slew) switched on alone, and with all of them,
then compares every world against the training world (paired differences,
95 % intervals, McNemar). Writes ``OUT/<world>.json`` + ``.episodes.csv`` per
world and ``OUT/compare.md`` (every world measured in OUT so far). A few worlds
patch the simulator for the one evaluation (``patched_world``) to tell apart
where the compass's noise costs: in the heading the frame shows or in the yaw
rate differenced from it; ``all_gyro`` reads the yaw rate as a gyro would.

    PYTHONPATH=training:companion .venv/bin/python training/experiments/deployment_effects.py \\
        --policy training/results/retrain/runs/gp__paper__2__20261223-180831/policy.onnx \\
        --out training/results/retrain/deployment/effects_gp_seed2
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from training.analysis.compare import compare, markdown
from training.analysis.evaluate import evaluate, write_episodes_csv
from training.sim.config import DEPLOYMENT_RANDOMIZATION

COMPASS = {"compass": True, "compass_noise_deg": 2.0, "compass_bias_deg": 5.0, "compass_age_max_s": 0.1}
SLEW = {"mixer": {"slew_per_s": 4.0}}


def all_but(**changes) -> dict:
    """Every deployment effect and the slew, with these randomization fields set back."""
    return {"randomization": {**dataclasses.asdict(DEPLOYMENT_RANDOMIZATION), **changes}, **SLEW}


# name -> world-config overrides on top of the policy's training world; the values are
# DEPLOYMENT_RANDOMIZATION's (training/training/sim/config.py) and the shipped file's slew.
WORLDS: dict[str, dict] = {
    "none": {},
    "current": {"randomization": {"current_max_mps": 0.1}},
    "latency": {"randomization": {"latency_mean_s": 0.05, "latency_jitter_s": 0.03}},
    "sbes_noise": {"randomization": {"sbes_noise_m": [0.01, 0.08]}},
    "sbes_dropout": {"randomization": {"sbes_dropout": 0.05}},
    "sbes_age": {"randomization": {"sbes_age_max_s": 0.1}},
    "asymmetry": {"randomization": {"thruster_asymmetry": 0.1}},
    "compass": {"randomization": COMPASS},
    "compass_no_bias": {"randomization": {**COMPASS, "compass_bias_deg": 0.0}},
    # the compass's parts: the heading exact (only the accelerations now from the GNSS and
    # the compass, as companion.pilot computes them), then its noise or its age alone
    "compass_exact": {"randomization": {**COMPASS, "compass_noise_deg": 0.0, "compass_bias_deg": 0.0, "compass_age_max_s": 0.0}},
    "compass_noise_only": {"randomization": {**COMPASS, "compass_bias_deg": 0.0, "compass_age_max_s": 0.0}},
    "compass_age_only": {"randomization": {**COMPASS, "compass_noise_deg": 0.0, "compass_bias_deg": 0.0}},
    # where the compass's noise hurts (through a patch of the world, below): in the heading
    # the frame shows (the target's bearing, the belief's probe directions), or in the yaw
    # rate differenced from it (the frame's yaw acceleration)
    "compass_noise_frame_only": {"randomization": {**COMPASS, "compass_noise_deg": 0.0, "compass_bias_deg": 0.0, "compass_age_max_s": 0.0}},  # noise added by the patch
    "compass_noise_rate_only": {"randomization": {**COMPASS, "compass_bias_deg": 0.0, "compass_age_max_s": 0.0}},  # as compass_noise_only
    "slew": SLEW,
    "all": all_but(),
    # every effect but one (the training world's value for it)
    "all_but_compass_bias": all_but(compass_bias_deg=0.0),
    "all_but_current": all_but(current_max_mps=0.0),
    "all_but_sbes_noise": all_but(sbes_noise_m=(0.02, 0.02)),
    "all_but_compass_noise": all_but(compass_noise_deg=0.0),
    # every effect, the yaw rate read from a gyro (the true rate) instead of differenced
    # from the compass heading (the patch)
    "all_gyro": all_but(),
}



@contextmanager
def patched_world(name: str, seed: int = 123):
    """The one-off changes to the world some entries of WORLDS need (none for the rest)."""
    from training.sim import world as W

    frame, motion = W.BoatWorld._frame, W.BoatWorld._gnss_motion
    rng = np.random.default_rng(seed)

    def frame_noisy(self, xy, surge_accel, yaw_accel, mask=None):
        kept = self.gnss_heading
        if name == "compass_noise_frame_only":  # 2 degrees on the heading shown, none in the rate
            self.gnss_heading = kept + np.radians(rng.normal(0.0, COMPASS["compass_noise_deg"], kept.shape))
        else:  # the heading shown exact, the rate from the noisy heading
            self.gnss_heading = self.state.psi.copy()
        try:
            return frame(self, xy, surge_accel, yaw_accel, mask)
        finally:
            self.gnss_heading = kept

    def motion_gyro(self, xy_before, xy, dts, compass=None):
        if compass is None:
            return motion(self, xy_before, xy, dts, compass)
        dt = self.cfg.dt_s
        vel = (xy - xy_before) / dts
        speed = np.hypot(vel[:, 0], vel[:, 1])
        yaw_rate = self.state.r.copy()
        surge_accel, yaw_accel = (speed - self.gnss_speed) / dt, (yaw_rate - self.gnss_yaw_rate) / dt
        self.gnss_heading, self.gnss_speed, self.gnss_yaw_rate = compass, speed, yaw_rate
        return surge_accel, yaw_accel

    if name in ("compass_noise_frame_only", "compass_noise_rate_only"):
        W.BoatWorld._frame = frame_noisy
    elif name == "all_gyro":
        W.BoatWorld._gnss_motion = motion_gyro
    try:
        yield
    finally:
        W.BoatWorld._frame, W.BoatWorld._gnss_motion = frame, motion


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", required=True)
    ap.add_argument("--maps", default="data/maps/test")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--worlds", default=",".join(WORLDS), help="comma-separated subset of: " + ", ".join(WORLDS))
    a = ap.parse_args()
    names = [w.strip() for w in a.worlds.split(",") if w.strip()]
    unknown = [w for w in names if w not in WORLDS]
    if unknown:
        ap.error(f"unknown worlds {unknown}; known: {list(WORLDS)}")
    if "none" not in names:
        names.insert(0, "none")  # the reference every other world is compared with
    a.out.mkdir(parents=True, exist_ok=True)
    for name in names:
        with patched_world(name):
            res, ep = evaluate(a.policy, a.maps, episodes=a.episodes, seed=0, config_overrides=WORLDS[name], paired=True)
        res["world"] = name
        (a.out / f"{name}.json").write_text(json.dumps(res, indent=2) + "\n")
        csv = a.out / f"{name}.episodes.csv"
        write_episodes_csv(csv, ep)
        print(f"{name:22s} success {res['success_rate']:.1%}  depth breaks {res['depth_break_rate']:.1%}", flush=True)
    # every world measured in OUT so far (earlier calls' too), in WORLDS' order, against "none"
    csvs = [str(a.out / f"{w}.episodes.csv") for w in WORLDS if (a.out / f"{w}.episodes.csv").exists()]
    text = markdown(compare(csvs))
    (a.out / "compare.md").write_text(f"policy: `{a.policy}`, {a.episodes} paired episodes on `{a.maps}`\n\n" + text)
    print(text, end="")


if __name__ == "__main__":
    main()
