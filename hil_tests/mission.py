"""One full mission in the loop: the firmware SITL, the simulated boat on an
unseen lake, and the real `companion run` process over the pty, on simulated
time (the lockstep world, default) or on the wall clock (--clock real).

    python hil_tests/mission.py --maps data/maps/test --map 0 --seed 3 --policy models/gp_seed0.onnx

Prints the companion's outcome, the world's ground truth and the run directory.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from companion.cliargs import existing_dir, int_at_least, number, onnx_policy  # noqa: E402
from companion.geo import LocalFrame  # noqa: E402
from sitl import Sitl  # noqa: E402
from training.sim.mapset import MapSet  # noqa: E402
from training.sim.world import BoatWorld  # noqa: E402
from lockstep import Faults, LockstepWorld  # noqa: E402
from world import HilWorld  # noqa: E402

ORIGIN = (46.0, 11.0)


def pick_episode(maps: MapSet, map_index: int, seed: int, max_geodesic_m: float | None = None):
    """A start/target pair drawn as the simulator draws them (same sampler, same seed)."""
    one = MapSet([maps.maps[map_index]], maps.task)
    w = BoatWorld(1, {"variant": "no_gp"}, seed=seed, maps=one)
    for k in range(200):
        w.seed_boat(0, seed + 1000 * k)
        w.reset()
        if max_geodesic_m is None or w.geodesic[0] <= max_geodesic_m:
            return one, w.start_xy[0].copy(), w.target_xy[0].copy(), float(w.state.psi[0]), float(w.geodesic[0])
    raise ValueError("no episode short enough")


def mission_yaml(link_path: Path, target, one: MapSet, policy: Path, mission_s: float, extra: str = "", sample_s: float = 1.0) -> str:
    w_m, h_m = one.extent_m
    return textwrap.dedent(
        f"""
        link: serial://{link_path}:921600
        origin: {{lat: {ORIGIN[0]}, lon: {ORIGIN[1]}}}
        target: {{x: {target[0]:.3f}, y: {target[1]:.3f}}}
        depth_limit_m: {one.task.depth_limit_m}
        shallow_limit_m: {one.task.shore_depth_m}
        goal_radius_m: 1.0
        area: {{width_m: {w_m}, height_m: {h_m}}}
        policy: {Path(policy).resolve()}
        log_dir: runs
        timeouts: {{connect_s: 15, mission_s: {mission_s}, sample_s: {sample_s}}}
        """
    ) + extra


def run(
    maps_dir: str,
    map_index: int,
    seed: int,
    policy: Path,
    workdir: Path,
    max_geodesic_m: float | None = None,
    mission_s: float = 120.0,
    clock: str = "sim",
    faults: Faults | None = None,
    maps: MapSet | None = None,
    start_delay_s: float = 0.0,
    fw_params: dict[str, float] | None = None,
) -> dict:
    """One mission; clock "sim" (lockstep world, simulated time) or "real" (wall clock).
    `start_delay_s`: wall time between the firmware's start and the companion's
    (a slow machine's start-up, which the lockstep world keeps out of the mission).
    `fw_params`: firmware parameters stored before it boots (e.g. {"SLEW": 0})."""
    if maps is None:
        maps = MapSet.from_dir(maps_dir, limit=map_index + 1)
    one, start, target, heading, geodesic = pick_episode(maps, map_index, seed, max_geodesic_m)
    frame = LocalFrame(*ORIGIN)
    workdir.mkdir(parents=True, exist_ok=True)
    if fw_params:
        (workdir / "params.txt").write_text("".join(f"{k} {float(v)!r}\n" for k, v in fw_params.items()))
    t0 = time.monotonic()
    with Sitl(workdir, lockstep=clock == "sim") as fw:
        if clock == "sim":
            world = LockstepWorld(fw, one, 0, frame, start, heading, workdir / "link.pty", target_xy=target, faults=faults, seed=seed)
            link = world.link_path
            wall_limit = 120.0 + 2.0 * mission_s  # the companion stops at 2 x mission_s of wall time at the latest
        else:
            world = HilWorld(fw, one, 0, frame, start, heading, seed=seed)
            link = fw.link_path
            wall_limit = mission_s + 60
        try:
            mission = workdir / "lake.yaml"
            # On simulated time a pause between samples on the wall clock is the machine's (a loaded
            # CI runner), not the link's: the companion's link-loss check (sample_s, wall clock) waits longer.
            mission.write_text(mission_yaml(link, target, one, policy, mission_s, sample_s=10.0 if clock == "sim" else 1.0))
            time.sleep(start_delay_s)
            proc = subprocess.run([sys.executable, "-m", "companion", "run", "--mission", str(mission)], capture_output=True, text=True, timeout=wall_limit)
        finally:
            world.close()
    run_dir = sorted((workdir / "runs").iterdir())[-1]
    summary = json.loads((run_dir / "summary.json").read_text())
    end = world.track[-1] if world.track else (0, *start)
    res = {
        "outcome": summary["outcome"],
        "reason": summary["reason"],
        "run_dir": str(run_dir),
        "lake": one.names[0],
        "clock": clock,
        "wall_s": round(time.monotonic() - t0, 2),
        "start_xy": [round(float(v), 2) for v in start],
        "target_xy": [round(float(v), 2) for v in target],
        "geodesic_m": round(geodesic, 1),
        "world_end_distance_to_target_m": round(math.hypot(end[1] - target[0], end[2] - target[1]), 2),
        "world_depth_range_m": [round(world.min_depth, 2), round(world.max_depth, 2)],
        "world_track_length_m": round(float(np.sum(np.hypot(*np.diff(np.array([t[1:] for t in world.track]), axis=0).T))) if len(world.track) > 1 else 0.0, 2),
        "summary": summary,
        "companion_exit": proc.returncode,
        "companion_stderr": proc.stderr[-2000:],
    }
    if clock == "sim":
        res["world_outcome"] = world.outcome
        res["world_time_s"] = round(world.time_s, 2)
        res["held_wall_s"] = round(world.held_wall_s, 2)
        res["armed_at_s"] = world.armed_at
        # The track from the first armed sample on, on the mission's own clock: equal for equal missions.
        res["track_since_armed"] = [(round(t - world.armed_at, 3), x, y) for t, x, y in world.track if t >= world.armed_at] if world.armed_at is not None else []
    return res


class Flight:
    """SITL + lockstep world + the companion process on episode `k` of `maps`
    (map k mod the maps, the simulator's sampler with seed k), started; the
    caller steers faults through `world.faults` and ends it with close()."""

    def __init__(
        self, tmp_path: Path, maps: MapSet, k: int, faults: Faults | None = None, policy: Path = Path("models/default.onnx"), mission_s: float = 80.0, extra: str = ""
    ):
        one = MapSet([maps.maps[k % maps.n_maps]], maps.task)
        _, start, target, heading, _ = pick_episode(one, 0, k)
        self.fw = Sitl(tmp_path, lockstep=True)
        self.world = LockstepWorld(self.fw, one, 0, LocalFrame(*ORIGIN), start, heading, tmp_path / "link.pty", target_xy=target, faults=faults, seed=k)
        self.mission = tmp_path / "lake.yaml"
        self.mission.write_text(mission_yaml(self.world.link_path, target, one, policy, mission_s, extra))
        self.tmp_path = tmp_path
        self.proc = subprocess.Popen([sys.executable, "-m", "companion", "run", "--mission", str(self.mission)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def summary(self) -> dict:
        (run_dir,) = (self.tmp_path / "runs").iterdir()
        path = run_dir / "summary.json"
        if not path.exists() and self.proc.poll() is not None:  # say what the companion said, not only that a file is missing
            raise AssertionError(f"{path} missing; the companion exited {self.proc.returncode}:\n{self.proc.stdout.read()[-4000:]}")
        return json.loads(path.read_text())

    def close(self, wait_s: float = 20.0) -> str:
        try:
            out = self.proc.communicate(timeout=wait_s)[0]
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out = self.proc.communicate(timeout=10)[0]
        try:
            self.world.close()
        finally:
            self.fw.close()
        return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--maps", type=existing_dir, default="data/maps/test")
    p.add_argument("--map", type=int_at_least(0), default=0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy", type=onnx_policy, default="models/gp_seed0.onnx")
    p.add_argument("--max-geodesic", type=number(0, 1e4, lo_open=True))
    p.add_argument("--workdir")
    p.add_argument("--clock", choices=("sim", "real"), default="sim", help="simulated time (lockstep, fast) or the wall clock")
    p.add_argument("--latency", type=number(0, 1), default=0.0, help="link latency (s), simulated clock only")
    p.add_argument("--jitter", type=number(0, 1), default=0.0, help="link jitter (s), simulated clock only")
    p.add_argument("--mission-s", type=number(0, 36000, lo_open=True), default=80.0, help="mission timeout (s of firmware time)")
    a = p.parse_args(argv)
    workdir = Path(a.workdir or tempfile.mkdtemp(prefix="asv-hil-"))
    workdir.mkdir(parents=True, exist_ok=True)
    res = run(a.maps, a.map, a.seed, Path(a.policy), workdir, a.max_geodesic, a.mission_s, a.clock, Faults(latency_s=a.latency, jitter_s=a.jitter))
    print(json.dumps({k: v for k, v in res.items() if k != "summary"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
