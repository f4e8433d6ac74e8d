"""How often the route planner shows the policy a waypoint, per episode, with a chart of
three earlier missions' surveys or the true map: the fraction of samples routed and the
switches between waypoint and true target, by outcome (validation lakes, the shipped
policy, deployment world, slew 4/s, 100 boats, 1,200 steps).

    PYTHONPATH=training:companion .venv/bin/python training/experiments/route_coverage.py surveys
    PYTHONPATH=training:companion .venv/bin/python training/experiments/route_coverage.py true
"""
import json
from pathlib import Path
import numpy as np, sys
from companion.policy import OnnxPolicy
from training.analysis.evaluate import merge_config, _policy_and_config
from training.sim.mapset import MapSet
from training.sim.world import BoatWorld, spaced_seed
from training.sim.prior import survey_charts, true_chart
kind = sys.argv[1]
fn, cfg = _policy_and_config("models/default.onnx", {})
cfg.update({"maps_dir": "data/maps/val", "max_maps": None})
cfg = merge_config(cfg, {"randomization": "deployment", "mixer": {"slew_per_s": 4}, "route": {"enabled": True}})
maps = MapSet.from_dir("data/maps/val")
charts = survey_charts(fn, cfg, maps, 3) if kind == "surveys" else None
world = BoatWorld(100, cfg, seed=spaced_seed(0, 100), maps=maps)
if kind == "true":
    charts = {m: true_chart(maps, m, world.belief_shape, world.cfg.belief.cell_size_m) for m in range(maps.n_maps)}
world.set_charts(charts)
orig = world.route.target
shown = {}
def wrapped(xy, target_xy, mean, conf, mask=None):
    out = orig(xy, target_xy, mean, conf, mask)
    shown["routing"] = np.any(out != np.asarray(target_xy).reshape(-1, 2), axis=1)
    return out
world.route.target = wrapped
world.reset()
prev = None; switches = np.zeros(100); steps_routing = np.zeros(100); steps = np.zeros(100)
res_sw, res_out, res_rt = [], [], []
for t in range(1200):
    r = world.step(fn(world), auto_reset=True)
    rt = shown["routing"].copy()
    done = r.terminated | r.truncated
    if prev is not None:
        switches += (rt != prev) & ~done
    steps_routing += rt; steps += 1
    for b in np.flatnonzero(done):
        res_sw.append(switches[b]); res_rt.append(steps_routing[b] / max(steps[b], 1)); res_out.append(int(r.outcome[b]))
        switches[b] = steps_routing[b] = steps[b] = 0
    prev = rt
sw = np.array(res_sw); rtf = np.array(res_rt)
print(kind, "episodes", len(sw), "switches/episode median", np.median(sw), "mean", sw.mean().round(1), "p90", np.percentile(sw, 90), "routing fraction mean", rtf.mean().round(2))
out = np.array(res_out)
by = {}
for o in np.unique(out):
    s = out == o
    print(" outcome", o, "n", s.sum(), "switches median", np.median(sw[s]), "mean", sw[s].mean().round(1), "routing frac", rtf[s].mean().round(2))
    by[int(o)] = {"episodes": int(s.sum()), "switches_median": float(np.median(sw[s])), "routed_fraction": round(float(rtf[s].mean()), 3)}
names = {1: "success", 2: "depth_break", 3: "left_map", 4: "timeout"}
res = {"prior": kind, "episodes": int(len(sw)), "routed_fraction": round(float(rtf.mean()), 3), "switches_median": float(np.median(sw)),
       "by_outcome": {names.get(o, str(o)): v for o, v in by.items()}}
out_dir = Path("training/results/route/val"); out_dir.mkdir(parents=True, exist_ok=True)
(out_dir / f"coverage_{kind}.json").write_text(json.dumps(res, indent=1) + "\n")
