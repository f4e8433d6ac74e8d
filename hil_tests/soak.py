#!/usr/bin/env python3
"""The sim-to-HIL gap: the same start/target pairs flown in the simulator and
in the loop (firmware SITL + simulated lake + the real companion, real time).

    python hil_tests/soak.py --policy models/default.onnx --maps data/maps/test --missions 20 --json OUT

Each mission k uses test map k (mod the maps) and the simulator's own episode
sampler with seed k, so both sides fly identical episodes. Takes about a
minute per mission (real time); not part of `make test`.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from mission import pick_episode, run  # noqa: E402

from companion.policy import OnnxPolicy  # noqa: E402
from training.mapset import MapSet  # noqa: E402
from training.world import SUCCESS, BoatWorld  # noqa: E402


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


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="models/default.onnx")
    p.add_argument("--maps", default="data/maps/test")
    p.add_argument("--missions", type=int, default=20)
    p.add_argument("--json")
    a = p.parse_args(argv)
    policy = OnnxPolicy(a.policy)
    maps = MapSet.from_dir(a.maps)
    rows = []
    for k in range(a.missions):
        mi = k % maps.n_maps
        one = MapSet([maps.maps[mi]], maps.task)
        sim_ok = simulate(policy, one, seed=k)
        with tempfile.TemporaryDirectory() as d:
            hil = run(a.maps, mi, k, Path(a.policy), Path(d), mission_s=100.0)
        rows.append({"mission": k, "lake": hil["lake"], "sim_success": sim_ok, "hil_outcome": hil["outcome"], "hil_reason": hil["reason"],
                     "latency_ms": hil["summary"]["sample_to_command_latency_ms"]})
        print(f"{k:3d} {hil['lake']}: sim {'success' if sim_ok else 'fail'} | HIL {hil['outcome']} ({hil['reason']})", flush=True)
    sim = sum(r["sim_success"] for r in rows) / len(rows)
    hil = sum(r["hil_outcome"] == "success" for r in rows) / len(rows)
    res = {"missions": len(rows), "policy": a.policy, "sim_success_rate": sim, "hil_success_rate": hil, "gap_points": round(100 * (sim - hil), 1), "rows": rows}
    print(json.dumps({k: v for k, v in res.items() if k != "rows"}, indent=2))
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
