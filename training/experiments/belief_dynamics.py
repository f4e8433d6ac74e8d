"""The belief's probe features over time, for several belief settings fed the same readings.

Beside `probe-error`'s correlations with the true 2 m gradients: how much each
feature moves from one step to the next against the true gradient's step
change (noise a policy sees as jitter), its spread, and how well the belief's
mean at each probe matches the true depth there, over all samples and where
the probe's water is known (confidence proxy > 0.3: memory of water the boat
has measured). The boats are driven by the given policy on the given lakes.

    PYTHONPATH=training:companion .venv/bin/python training/experiments/belief_dynamics.py \
        --policy models/gp_seed0.onnx --maps data/maps/val --out training/results/plateau/belief_dynamics_gp_seed0.json
"""
import argparse, json
from pathlib import Path
import numpy as np
from companion.policy import OnnxPolicy
from companion.observation import belief_features, probe_points
from training.analysis.evaluate import merge_config
from training.analysis.probe_error import _shadow_setting
from training.sim.mapset import MapSet
from training.sim.world import BoatWorld, spaced_seed

ap = argparse.ArgumentParser(description='the belief features over time')
ap.add_argument('--policy', required=True); ap.add_argument('--maps', required=True); ap.add_argument('--out', required=True)
args = ap.parse_args()
policy, maps_dir = args.policy, args.maps
settings = {"l3_reading": {"lengthscale_m": 3.0, "reference": "reading"}, "l3_mean": {"lengthscale_m": 3.0, "reference": "mean"},
            "l1_mean": {"lengthscale_m": 1.0, "reference": "mean"}, "l1.5_mean": {"lengthscale_m": 1.5, "reference": "mean"},
            "l2_mean": {"lengthscale_m": 2.0, "reference": "mean"}}
onnx = OnnxPolicy(policy); B = 100
cfg = merge_config(dict(onnx.world_config or {}, maps_dir=maps_dir, max_maps=None), {})
world = BoatWorld(B, cfg, seed=spaced_seed(0, B), maps=MapSet.from_dir(maps_dir))
sh = {n: _shadow_setting(world, n, o) for n, o in settings.items()}
up, rs = world.belief.update, world.belief.reset
def u(xy, z):
    up(xy, z); [b.update(xy, z) for b, _, _ in sh.values()]
def r(mask=None):
    rs(mask); [b.reset(mask) for b, _, _ in sh.values()]
world.belief.update, world.belief.reset = u, r
world.reset()
rows = np.arange(B); d = 2.0
series = {n: [] for n in sh}; truth = []; valid = []; conf = {n: [] for n in sh}; dep = {n: [] for n in sh}; tdep = []
for step in range(400):
    world.step(onnx(world.obs), auto_reset=True)
    xy = world.state.xy() + world.noise_gnss[rows, world.steps]
    true = world.true_gradients(world.state.xy()); truth.append(true)
    pts = probe_points(world.state.xy(), world.state.psi, d)
    tdep.append(world.maps.depth_at(world.map_index, pts))
    valid.append(np.isfinite(true).all(1) & (np.hypot(world.state.u, world.state.v) > 0.3) & (world.steps > 1))
    for n, (b, p, ref) in sh.items():
        g, c = belief_features(b, xy, world.state.psi, world.depth_reading, p, "proxy", ref)
        series[n].append(g); conf[n].append(c)
        dep[n].append(b.sample_fields(probe_points(xy, world.state.psi, p), ("mean",))[0])
T = np.stack(truth); V = np.stack(valid); TD = np.stack(tdep)
V2 = V[1:] & V[:-1]
out = {}
for n in sh:
    S = np.stack(series[n]); C = np.stack(conf[n]); D = np.stack(dep[n])
    row = {}
    for k, name in enumerate(("fwd", "back", "left", "right")):
        e, t = S[..., k][V], T[..., k][V]
        de, dt = (S[1:, :, k] - S[:-1, :, k])[V2], (T[1:, :, k] - T[:-1, :, k])[V2]
        known = C[..., k][V] > 0.3
        row[name] = dict(corr=round(float(np.corrcoef(e, t)[0, 1]), 3), std=round(float(e.std()), 3), true_std=round(float(t.std()), 3),
                         step_change=round(float(np.abs(de).mean()), 3), true_step_change=round(float(np.abs(dt).mean()), 3),
                         conf_mean=round(float(C[..., k][V].mean()), 3), known_frac=round(float(known.mean()), 3),
                         depth_corr_known=round(float(np.corrcoef(D[..., k][V][known], TD[..., k][V][known])[0, 1]), 3) if known.sum() > 10 else None,
                         depth_corr_all=round(float(np.corrcoef(D[..., k][V], TD[..., k][V])[0, 1]), 3))
    out[n] = row
Path(args.out).write_text(json.dumps({'policy': policy, 'maps': maps_dir, 'boats': B, 'steps': 400, 'by_setting': out}, indent=1) + '\n')
for n, r in out.items():
    print(n, {k: (v['corr'], v['step_change'], v['true_step_change'], v['depth_corr_all']) for k, v in r.items()})
