#!/usr/bin/env python3
"""The sim-to-HIL gap: the same start/target pairs flown in the training
simulator and in the loop (firmware SITL + simulated lake + the real
companion process over the pty).

    python hil_tests/soak.py --policy models/default.onnx --maps data/maps/test --missions 20 --json OUT

Mission k flies test map k (mod the maps) with the simulator's own episode
sampler and seed k, so both sides fly identical start/target pairs. The loop
injects the deployment effects the policy's world config names (link latency
and jitter, echosounder noise and dropouts, current, thruster asymmetry), drawn
per mission. On simulated time (default) a mission takes a few seconds; with
--clock real about a minute.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from lockstep import Faults  # noqa: E402
from mission import pick_episode, run  # noqa: E402

from companion.policy import OnnxPolicy  # noqa: E402
from training.mapset import MapSet  # noqa: E402
from training.world import SUCCESS, BoatWorld  # noqa: E402

MISSION_S = 80.0  # the simulator's timeout: 400 steps of 0.2 s


def simulate(policy: OnnxPolicy, one: MapSet, seed: int) -> bool:
    """The simulator's outcome for the episode `pick_episode(one, 0, seed)` draws."""
    cfg = dict(policy.world_config or {})
    cfg.update({"maps_dir": "unused", "max_maps": None})
    _, start, target, heading, _ = pick_episode(one, 0, seed)
    w = BoatWorld(1, cfg, seed=seed, maps=one)
    w.reset()
    # Same sampler and seed as pick_episode, so this is the same episode.
    assert abs(w.start_xy[0] - start).max() < 1e-9 and abs(w.target_xy[0] - target).max() < 1e-9
    for _ in range(w.cfg.max_steps):
        r = w.step(policy(w.obs), auto_reset=False)
        if r.terminated[0] or r.truncated[0]:
            return bool(r.outcome[0] == SUCCESS)
    return False


def soak(policy_path: Path, maps: MapSet, missions: int, clock: str = "sim", log=print) -> dict:
    policy = OnnxPolicy(policy_path)
    randomization = (policy.world_config or {}).get("randomization")
    rows = []
    t0 = time.monotonic()
    for k in range(missions):
        mi = k % maps.n_maps
        one = MapSet([maps.maps[mi]], maps.task)
        sim_ok = simulate(policy, one, seed=k)
        faults = Faults.like_training(randomization, seed=10_000 + k)
        with tempfile.TemporaryDirectory() as d:
            hil = run("unused", 0, k, Path(policy_path), Path(d), mission_s=MISSION_S, clock=clock, faults=faults, maps=one)
        # Success in the loop: the companion reached the target and the world saw no unsafe water first.
        hil_ok = hil["outcome"] == "success" and hil.get("world_outcome", "success") == "success"
        rows.append(
            {
                "mission": k,
                "lake": hil["lake"],
                "geodesic_m": hil["geodesic_m"],
                "sim_success": sim_ok,
                "hil_success": hil_ok,
                "hil_outcome": hil["outcome"],
                "hil_reason": hil["reason"],
                "world_outcome": hil.get("world_outcome"),
                "mission_time_s": hil["summary"].get("mission_time_s"),
                "wall_s": hil["wall_s"],
                "latency_ms": hil["summary"]["sample_to_command_latency_ms"],
                "compute_ms": hil["summary"]["compute_ms"],
            }
        )
        log(f"{k:3d} {hil['lake']}: sim {'success' if sim_ok else 'fail':7s} | loop {hil['outcome']} ({hil['reason']}; world: {hil.get('world_outcome')}) {hil['wall_s']:.1f} s")
    sim = sum(r["sim_success"] for r in rows) / len(rows)
    hil = sum(r["hil_success"] for r in rows) / len(rows)
    agree = sum(r["sim_success"] == r["hil_success"] for r in rows) / len(rows)
    return {
        "missions": len(rows),
        "policy": str(policy_path),
        "clock": clock,
        "randomization": randomization,
        "sim_success_rate": sim,
        "hil_success_rate": hil,
        "gap_points": round(100 * (sim - hil), 1),
        "same_outcome_rate": agree,
        "wall_s": round(time.monotonic() - t0, 1),
        "rows": rows,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="models/default.onnx")
    p.add_argument("--maps", default="data/maps/test")
    p.add_argument("--missions", type=int, default=20)
    p.add_argument("--clock", choices=("sim", "real"), default="sim")
    p.add_argument("--json")
    a = p.parse_args(argv)
    res = soak(Path(a.policy), MapSet.from_dir(a.maps), a.missions, a.clock)
    print(json.dumps({k: v for k, v in res.items() if k != "rows"}, indent=2))
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
