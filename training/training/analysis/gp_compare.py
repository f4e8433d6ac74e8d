"""The localized GP belief against an exact GP on the same readings.

Readings come from real trajectories (the GP band follower on unseen test
lakes, SBES noise on). Both estimators predict the depth at the belief's
cell centres; RMSE against the true map is reported over water cells within
``radii_m`` of the track, and the time per reading: one localized update vs
refitting scikit-learn's ``GaussianProcessRegressor`` (same RBF kernel,
length-scale, prior variance and noise, hyperparameters fixed) on all
readings so far.
"""

from __future__ import annotations

import time

import numpy as np

from companion.belief import BeliefConfig, GPBelief

from ..sim.baselines import BandFollower
from .demo import drive
from ..sim.mapset import MapSet
from ..sim.world import BoatWorld


def collect_readings(maps: MapSet, trajectories: int, seed: int) -> list[dict]:
    world = BoatWorld(trajectories, {"variant": "gp"}, seed=seed, maps=maps)
    world.reset()
    follower = BandFollower(world.obs_cfg)
    readings = [{"xy": [], "z": []} for _ in range(trajectories)]
    map_index = world.map_index.copy()

    def controller(w):
        # Record each boat's reading as the belief receives it.
        xy = w.state.xy()
        for i in range(w.n):
            readings[i]["xy"].append(xy[i].copy())
            readings[i]["z"].append(float(w.depth_reading[i]))
        return follower(w.obs)

    tracks, outcome, length = drive(world, controller, world.cfg.max_steps)
    out = []
    for i in range(trajectories):
        k = max(int(length[i]), 2)
        out.append({"map_index": int(map_index[i]), "xy": np.array(readings[i]["xy"][:k]), "z": np.array(readings[i]["z"][:k])})
    return out


def compare_with_exact_gp(maps_dir: str, trajectories: int = 10, seed: int = 0, radii_m=(1.0, 3.0), plot: str | None = None) -> dict:
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    maps = MapSet.from_dir(maps_dir)
    cfg = BeliefConfig(extrapolation=False)  # the exact GP has no pseudo-observations either
    runs = collect_readings(maps, trajectories, seed)
    w_m, h_m = maps.extent_m
    shape = (int(round(h_m / cfg.cell_size_m)), int(round(w_m / cfg.cell_size_m)))
    cy, cx = np.meshgrid((np.arange(shape[0]) + 0.5) * cfg.cell_size_m, (np.arange(shape[1]) + 0.5) * cfg.cell_size_m, indexing="ij")
    centres = np.stack([cx.ravel(), cy.ravel()], axis=1)
    kernel = ConstantKernel(cfg.prior_var, "fixed") * RBF(cfg.lengthscale_m, "fixed") + WhiteKernel(cfg.sigma_sbes_m**2, "fixed")
    per_run = []
    local_times, exact_times, exact_n = [], [], []
    sq = {name: {r: [] for r in radii_m} for name in ("localized", "exact", "prior")}
    first = None
    for run in runs:
        xy, z = run["xy"], run["z"]
        belief = GPBelief(cfg, shape, n=1)
        t0 = time.perf_counter()
        for k in range(len(z)):
            belief.update(xy[k : k + 1], z[k : k + 1])
        local_times.append((time.perf_counter() - t0) / len(z))
        gp = GaussianProcessRegressor(kernel=kernel, optimizer=None, normalize_y=False)
        t0 = time.perf_counter()
        gp.fit(xy, z - cfg.prior_mean_m)
        exact = gp.predict(centres).reshape(shape) + cfg.prior_mean_m
        exact_times.append(time.perf_counter() - t0)
        exact_n.append(len(z))
        truth = maps.depth_at(np.full(len(centres), run["map_index"]), centres).reshape(shape)
        dist = np.min(np.hypot(centres[:, None, 0] - xy[None, :, 0], centres[:, None, 1] - xy[None, :, 1]), axis=1).reshape(shape)
        water = truth > 0
        row = {"readings": len(z)}
        for r in radii_m:
            sel = water & (dist <= r)
            for name, est in (("localized", belief.mean[0]), ("exact", exact), ("prior", np.full(shape, cfg.prior_mean_m))):
                err = (est[sel] - truth[sel]) ** 2
                sq[name][r].append(err)
                row[f"rmse_{name}_within_{r:g}m"] = round(float(np.sqrt(err.mean())), 4) if err.size else None
        per_run.append(row)
        if first is None or len(z) > len(first[0]["z"]):  # plot the longest track
            first = (run, belief.mean[0].copy(), exact, truth)
    res = {
        "trajectories": len(runs),
        "readings_mean": float(np.mean(exact_n)),
        "belief": {"cell_size_m": cfg.cell_size_m, "lengthscale_m": cfg.lengthscale_m, "sigma_sbes_m": cfg.sigma_sbes_m, "delta": cfg.delta},
        "time_per_update_localized_ms": round(1e3 * float(np.mean(local_times)), 4),
        "time_refit_exact_ms_at_mean_readings": round(1e3 * float(np.mean(exact_times)), 2),
        "per_run": per_run,
    }
    for r in radii_m:
        for name in ("localized", "exact", "prior"):
            res[f"rmse_{name}_within_{r:g}m"] = round(float(np.sqrt(np.concatenate(sq[name][r]).mean())), 4)
    # Exact GP refit cost grows as n^3: time it at a few history sizes on the
    # pooled readings of all runs (as if one long survey).
    pool_xy = np.concatenate([r["xy"] for r in runs])
    pool_z = np.concatenate([r["z"] for r in runs])
    reps = int(np.ceil(3200 / len(pool_z)))
    jitter = np.random.default_rng(1)
    big_xy = np.concatenate([pool_xy + jitter.normal(0, 0.3, pool_xy.shape) for _ in range(reps)])
    big_z = np.tile(pool_z, reps)
    scaling = {}
    for n in (100, 400, 1600, 3200):
        gp = GaussianProcessRegressor(kernel=kernel, optimizer=None)
        t0 = time.perf_counter()
        gp.fit(big_xy[:n], big_z[:n])
        gp.predict(centres)
        scaling[str(n)] = round(1e3 * (time.perf_counter() - t0), 2)
    res["exact_refit_ms_by_readings"] = scaling
    if plot and first is not None:
        _plot(first, plot, maps.task.depth_limit_m, cfg.cell_size_m)
        res["plot"] = plot
    return res


def _plot(first, path, L, cs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run, local, exact, truth = first
    h, w = truth.shape
    ext = (0, w * cs, 0, h * cs)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), dpi=100)
    fig.suptitle(f"{len(run['z'])} readings along the red track (band follower, unseen lake)")
    for ax, img, title in zip(axes, (truth, local, exact), ("true depth (belief cells)", "localized GP (ours)", "exact GP (scikit-learn)")):
        im = ax.imshow(np.where(truth > 0, img, np.nan), origin="lower", extent=ext, cmap="Blues", vmin=0, vmax=2 * L)
        ax.plot(run["xy"][:, 0], run["xy"][:, 1], "r-", lw=1)
        ax.set_title(title)
    fig.colorbar(im, ax=axes, label="depth (m)", shrink=0.8)
    fig.savefig(path)
    plt.close(fig)
