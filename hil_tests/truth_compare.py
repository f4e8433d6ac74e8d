#!/usr/bin/env python3
"""What the companion knew against what was true, sample by sample: one
soak mission (episode k of the unseen lakes, its deployment effects as the
soak injects them) in the loop, then the companion's logged position, speed
over ground and reading positions against the world's true track.

    python hil_tests/truth_compare.py --episode 0 [--gnss-noise 0.05] [--json OUT]

The simulator hands its belief and observation the exact position; the loop's
companion has the GNSS fix (the NMEA's resolution, any `--gnss-noise`) and
places each echosounder reading between fixes by firmware time. A gap
between the two sides that comes from there shows here first: this is how
the four-decimal NMEA grid (up to 10 cm off) was found.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from mission import run  # noqa: E402
from soak import MISSION_S, firmware_params, simulate  # noqa: E402

from companion.cliargs import existing_dir, int_at_least, number, onnx_policy, writable_output  # noqa: E402
from companion.policy import OnnxPolicy  # noqa: E402
from companion.runlog import read_samples  # noqa: E402
from training.sim.mapset import MapSet  # noqa: E402


def compare(res: dict, moving_mps: float = 0.3) -> dict:
    """Errors of the companion's logged samples against the world's true track
    (`mission.run`'s result), over the samples taken while the boat moved."""
    track = np.array(res["track_since_armed"])  # (t since the first armed sample, x, y), every 10 ms
    rows = read_samples(Path(res["run_dir"]))
    t = np.array([int(r["time_us"]) / 1e6 - res["armed_at_s"] for r in rows])
    keep = (t >= track[0, 0]) & (t <= track[-1, 0])
    rows, t = [r for r, k in zip(rows, keep) if k], t[keep]
    true_xy = np.stack([np.interp(t, track[:, 0], track[:, 1]), np.interp(t, track[:, 0], track[:, 2])], axis=1)
    vel = np.stack([np.gradient(track[:, 1], track[:, 0]), np.gradient(track[:, 2], track[:, 0])], axis=1)
    true_v = np.stack([np.interp(t, track[:, 0], vel[:, 0]), np.interp(t, track[:, 0], vel[:, 1])], axis=1)
    speed = np.hypot(true_v[:, 0], true_v[:, 1])
    moving = speed > moving_mps
    known = np.array([[float(r["x_m"]), float(r["y_m"])] for r in rows])
    fresh = np.array([r["depth_fresh"] == "1" for r in rows])
    reading = np.array([[float(r["reading_x_m"]), float(r["reading_y_m"])] for r in rows])
    gnss_speed = np.array([float(r["speed_mps"]) for r in rows])

    def behind_s(p):  # how far behind the true position, along the track, in seconds of travel
        return ((true_xy - p) * true_v).sum(axis=1) / np.maximum(speed**2, 1e-9)

    def pct(v):
        v = np.asarray(v)
        return {q: round(float(np.percentile(v, int(q[1:]))), 4) for q in ("p50", "p95", "p100")} if v.size else None

    err = np.hypot(*(known - true_xy).T)
    sel = moving & fresh
    return {
        "samples": len(rows),
        "moving_samples": int(moving.sum()),
        "position_error_m": pct(err[moving]),
        "position_behind_s": pct(behind_s(known)[moving]),
        "speed_error_mps": pct(np.abs(gnss_speed - speed)[moving]),
        "reading_behind_sample_s": pct(behind_s(reading)[sel]),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", type=onnx_policy, default="models/default.onnx")
    p.add_argument("--maps", type=existing_dir, default="data/maps/test")
    p.add_argument("--episode", type=int_at_least(0), default=0, help="soak mission k: test lake k (mod the lakes), the simulator's episode with seed k")
    p.add_argument("--gnss-noise", type=number(0, 10), help="a GNSS position error (m per coordinate and fix), as soak.py --gnss-noise")
    p.add_argument("--json", type=writable_output)
    a = p.parse_args(argv)
    k = a.episode
    maps = MapSet.from_dir(a.maps, limit=k + 1)
    one = MapSet([maps.maps[k % maps.n_maps]], maps.task)
    sim_ok, faults = simulate(OnnxPolicy(a.policy), one, seed=k, randomization="deployment", slew_per_s=firmware_params()["SLEW"], gnss_noise_m=a.gnss_noise)
    with tempfile.TemporaryDirectory() as d:
        res = run("unused", 0, k, Path(a.policy), Path(d), mission_s=MISSION_S, faults=faults, maps=one)
        out = {"episode": k, "lake": res["lake"], "simulator": "success" if sim_ok else "fail", "loop": f"{res['outcome']} ({res['reason']})", **compare(res)}
    print(json.dumps(out, indent=2))
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
