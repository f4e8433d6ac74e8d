#!/usr/bin/env python3
"""Fly a mission file in simulation before taking it to the lake: the firmware
SITL (the real firmware logic, lockstep clock), the simulated boat on a depth
map (the training dynamics), and the real `companion run --mission FILE` on
the serial link the mission names -- the whole stack, on simulated time.

    python hil_tests/fly.py --mission missions/demo.yaml --lake data/maps/test/lake_900016.npz \\
        --start 21.74 35.17 --heading 144.7

The mission's `link` must be a serial path (the simulator creates it there);
its origin and target are used as written. Optional deployment effects:
--latency/--jitter (s), --sbes-noise (m), --sbes-dropout, --current VX VY (m/s).
Prints the companion's output as it flies, then the outcome, the world's
ground truth and where the run directory is. Exit code: 0 when the target was
reached, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from companion.cliargs import existing_file, number  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from lockstep import Faults, LockstepWorld  # noqa: E402
from sitl import SITL_BINARY, Sitl  # noqa: E402

from companion.mission import MissionError, load_mission  # noqa: E402
from training.sim.mapset import MapSet  # noqa: E402
from training.sim.maps import load_map  # noqa: E402


def fail(msg: str) -> int:
    print(f"fly: {msg}", file=sys.stderr)
    return 2


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mission", required=True, type=existing_file)
    p.add_argument("--lake", required=True, type=existing_file, help="a depth map (.npz) in the mission's local frame")
    p.add_argument("--start", nargs=2, type=number(), required=True, metavar=("X", "Y"), help="where the boat starts (m east, north of the origin)")
    p.add_argument("--heading", type=number(-360, 360), default=0.0, help="its initial heading (degrees, 0 = north, clockwise)")
    p.add_argument("--latency", type=number(0, 1), default=0.0, help="link latency (s)")
    p.add_argument("--jitter", type=number(0, 1), default=0.0, help="link jitter (s)")
    p.add_argument("--sbes-noise", type=number(0, 1), default=0.02, help="echosounder noise (m)")
    p.add_argument("--sbes-dropout", type=number(0, 1, hi_open=True), default=0.0, help="probability a ping gives no reading")
    p.add_argument("--current", nargs=2, type=number(-2, 2), default=(0.0, 0.0), metavar=("VX", "VY"))
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)

    try:
        mission = load_mission(a.mission)
    except MissionError as e:
        return fail(str(e))
    if mission.link.kind != "serial":
        return fail(f"{a.mission}: link must be a serial path for the simulator to create, got {mission.link.url}")
    if not Path(a.lake).is_file():
        return fail(f"{a.lake}: no such depth map (make maps writes data/maps/test/)")
    try:
        lake = MapSet([load_map(a.lake)])
    except ValueError as e:  # not a map, or no water a mission could be flown on
        return fail(f"--lake {a.lake}: {e}")
    if not SITL_BINARY.exists():
        return fail(f"{SITL_BINARY} not built: run `make firmware`")
    w_m, h_m = lake.extent_m
    x, y = a.start
    if not (0 <= x < w_m and 0 <= y < h_m):
        return fail(f"--start {x:g} {y:g} is outside the lake ({w_m:g} x {h_m:g} m)")
    depth = float(lake.depth_at(np.array([0]), np.array([[x, y]]))[0])
    if not lake.task.shore_depth_m < depth <= mission.depth_limit_m:
        return fail(f"--start {x:g} {y:g} is in unsafe water ({depth:.2f} m; safe is {lake.task.shore_depth_m:g} to {mission.depth_limit_m:g} m)")

    device = Path(mission.link.device)
    device.parent.mkdir(parents=True, exist_ok=True)
    heading_rad = math.radians(90.0 - a.heading)  # compass degrees -> map angle (x east, y north)
    faults = Faults(latency_s=a.latency, jitter_s=a.jitter, sbes_noise_m=a.sbes_noise, sbes_dropout=a.sbes_dropout, current_xy=tuple(a.current))
    t0 = time.monotonic()
    before = set(Path(mission.log_dir).glob("*/summary.json"))  # earlier runs: never this flight's result
    with tempfile.TemporaryDirectory(prefix="asv-fly-") as work:
        with Sitl(Path(work), lockstep=True) as fw:
            world = LockstepWorld(fw, lake, 0, mission.frame, (x, y), heading_rad, device, target_xy=mission.target_xy, goal_radius_m=mission.goal_radius_m, faults=faults, seed=a.seed)
            print(f"fly: firmware SITL and simulated lake {Path(a.lake).name} up; the companion's link is {device}", flush=True)
            try:
                proc = subprocess.Popen([sys.executable, "-m", "companion", "run", "--mission", str(a.mission)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                for line in proc.stdout:
                    print(f"  companion | {line.rstrip()}", flush=True)
                proc.wait()
            finally:
                world.close()
    runs = sorted(set(Path(mission.log_dir).glob("*/summary.json")) - before, key=lambda f: f.stat().st_mtime)
    if not runs:
        # nothing flown: a mission the companion refused (2) is bad input, anything else a failed flight
        print(f"fly: the companion exited {proc.returncode} and wrote no run for this flight (see its output above)", file=sys.stderr)
        return 2 if proc.returncode == 2 else 1
    run_dir = runs[-1].parent
    summary = json.loads(runs[-1].read_text())
    end = world.track[-1] if world.track else (0.0, x, y)
    tx, ty = mission.target_xy
    print()
    print(f"outcome:        {summary['outcome']} ({summary['reason']})")
    print(f"mission:        {summary.get('mission_time_s', 0):.1f} s of boat time in {time.monotonic() - t0:.1f} s, {summary['samples']} samples, {summary['path_length_m']:.1f} m")
    print(f"world (truth):  {world.outcome}; ended {math.hypot(end[1] - tx, end[2] - ty):.2f} m from the target; depth under the boat {world.min_depth:.2f} to {world.max_depth:.2f} m")
    lat = summary["sample_to_command_latency_ms"]
    print(f"latency:        sample -> command at the firmware p50 {lat['p50']} ms, p99 {lat['p99']} ms; policy compute p99 {summary['compute_ms']['p99']} ms")
    run_dir = Path(os.path.relpath(run_dir.resolve()))
    print(f"run directory:  {run_dir}")
    for name in ("summary.json", "report.png", "mission.tlog", "samples.csv", "events.log"):
        if (run_dir / name).exists():
            print(f"                {run_dir / name}")
    return 0 if summary["outcome"] == "success" and proc.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
