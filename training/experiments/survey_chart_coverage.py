"""How much of a lake the ``surveys:K`` chart marks as known, for one or more policies:
the share of the lake's safe-band water (true depth between the route's band edges) whose
merged survey confidence reaches the planner's ``known_confidence``, per lake, and the
chart's depth error in those cells, on the same surveys' seeds (the policy flies them, so its belief's settings and its tracks both count).

    PYTHONPATH=training:companion .venv/bin/python training/experiments/survey_chart_coverage.py \\
        --maps data/maps/test --k 3 --json training/results/route/survey_coverage.json \\
        models/default.onnx E.onnx
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from training.analysis.evaluate import _policy_and_config, merge_config
from training.sim.mapset import MapSet
from training.sim.prior import survey_charts, true_chart
from training.sim.world import BoatWorld, spaced_seed


def coverage(policy: str, maps: MapSet, maps_dir: str, k: int) -> dict:
    fn, cfg = _policy_and_config(policy, {})
    cfg.update({"maps_dir": maps_dir, "max_maps": None})
    cfg = merge_config(cfg, {"randomization": "deployment", "mixer": {"slew_per_s": 4}})
    charts = survey_charts(fn, cfg, maps, k)
    world = BoatWorld(1, cfg, seed=spaced_seed(0, 1), maps=maps)
    rc, ld = world.cfg.route, world.cfg.task.depth_limit_m
    known, known_band, errors = [], [], []
    for m, (depth, conf) in charts.items():
        true = true_chart(maps, m, world.belief_shape, world.cfg.belief.cell_size_m)[0]
        water = np.isfinite(true) & (true > 0)
        band = water & (true >= rc.band_low * ld) & (true <= rc.band_high * ld)
        k_cells = np.nan_to_num(conf) >= rc.known_confidence
        known.append(float((k_cells & water).sum() / max(water.sum(), 1)))
        known_band.append(float((k_cells & band).sum() / max(band.sum(), 1)))
        sel = k_cells & water & np.isfinite(depth)
        errors.append(np.abs(depth[sel] - true[sel]))
    return {
        "policy": policy, "lengthscale_m": world.cfg.belief.lengthscale_m,
        "known_share_of_water": float(np.mean(known)), "known_share_of_band_water": float(np.mean(known_band)),
        "known_abs_error_m": {q: float(np.percentile(np.concatenate(errors), p)) for q, p in (("p50", 50), ("p90", 90), ("p99", 99))},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--maps", default="data/maps/test")
    ap.add_argument("--k", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    maps = MapSet.from_dir(a.maps)
    rows = [coverage(p, maps, a.maps, a.k) for p in a.policies]
    for r in rows:
        print(f"{r['policy']}: l = {r['lengthscale_m']} m, known {100 * r['known_share_of_water']:.1f} % of the water, "
              f"{100 * r['known_share_of_band_water']:.1f} % of the band's water; |depth error| there p50 / p90 / p99 "
              f"{r['known_abs_error_m']['p50']:.2f} / {r['known_abs_error_m']['p90']:.2f} / {r['known_abs_error_m']['p99']:.2f} m")
    if a.json:
        Path(a.json).write_text(json.dumps({"maps": a.maps, "k": a.k, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
