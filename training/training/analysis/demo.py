"""Simulator demo: a few boats on an unseen lake, two controllers, one PNG.

The same start/target pairs are driven by the depth-blind goal-seeking
controller and by the GP band follower; the picture shows their tracks over
the true depth map (shoreline black, L_d red dashed) and the bathymetry one
boat's GP belief built on the way.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..sim.baselines import BandFollower
from .difficulty import goal_seeking_action
from ..sim.mapset import MapSet
from ..sim.world import OUTCOME_NAMES, RUNNING, BoatWorld


def drive(world: BoatWorld, controller, max_steps: int) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Run every boat's current episode to its end (no auto-reset).

    Returns the tracks (one (T_i, 2) array per boat), outcomes and lengths."""
    n = world.n
    tracks = [[world.state.xy()[i].copy()] for i in range(n)]
    outcome = np.full(n, RUNNING)
    length = np.zeros(n, dtype=int)
    for t in range(max_steps):
        active = outcome == RUNNING
        if not active.any():
            break
        action = controller(world)
        action[~active] = 0.0
        r = world.step(action, auto_reset=False)
        xy = world.state.xy()
        for i in np.flatnonzero(active):
            tracks[i].append(xy[i].copy())
            if r.outcome[i] != RUNNING:
                outcome[i] = r.outcome[i]
                length[i] = t + 1
    return [np.array(tr) for tr in tracks], outcome, length


def run_demo(maps_dir: str, out_dir: str = "runs/demo", boats: int = 6, seed: int = 0, map_index: int = 0) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..sim.maps import plot_map

    t0 = time.time()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    maps = MapSet.from_dir(maps_dir, limit=map_index + 1)
    one = MapSet([maps.maps[map_index]], maps.task)
    results = {}
    tracks_by = {}
    belief_img = None
    for name, variant in (("goal_seeking (ignores depth)", "no_gp"), ("GP band follower", "gp")):
        world = BoatWorld(boats, {"variant": variant}, seed=seed, maps=one)
        world.reset()
        if variant == "gp":
            follower = BandFollower(world.obs_cfg)
            controller = lambda w: follower(w.obs)  # noqa: E731
        else:
            controller = goal_seeking_action
        starts, targets = world.start_xy.copy(), world.target_xy.copy()
        tracks, outcome, length = drive(world, controller, world.cfg.max_steps)
        if world.belief is not None:
            belief_img = world.belief.mean[0].copy()
        tracks_by[name] = (tracks, outcome, starts, targets)
        results[name] = {
            "outcomes": [OUTCOME_NAMES[int(o)] for o in outcome],
            "success_rate": float(np.mean(outcome == 1)),
            "mean_length_steps": float(length.mean()),
        }
    dmap = one.maps[0]
    L = one.task.depth_limit_m
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.6), dpi=100)
    colors = plt.cm.tab10(np.arange(boats) % 10)
    for ax, (name, (tracks, outcome, starts, targets)) in zip(axes[:2], tracks_by.items()):
        plot_map(dmap, None, L, title=f"{name}: {int(np.sum(outcome == 1))}/{boats} reached", ax=ax)
        for i, tr in enumerate(tracks):
            ax.plot(tr[:, 0], tr[:, 1], color=colors[i], lw=1.6)
            ax.plot(*starts[i], "o", color=colors[i], ms=6, mec="k")
            ax.plot(*targets[i], "*", color=colors[i], ms=13, mec="k")
            ax.plot(*tr[-1], "x" if outcome[i] != 1 else "s", color="k", ms=7)
    w, h = dmap.extent_m
    im = axes[2].imshow(belief_img, origin="lower", extent=(0, w, 0, h), cmap="Blues", vmin=0, vmax=2 * L)
    tr = tracks_by["GP band follower"][0][0]
    axes[2].plot(tr[:, 0], tr[:, 1], color=colors[0], lw=1.2)
    axes[2].set_title("GP belief (mean) of boat 1 at its episode's end")
    axes[2].set_xlabel("x (m)")
    fig.colorbar(im, ax=axes[2], label="depth (m)", shrink=0.8)
    fig.suptitle(f"Unseen lake {dmap.name}: o start, * target, x failed end, square reached")
    fig.tight_layout()
    png = out / "trajectories.png"
    fig.savefig(png)
    plt.close(fig)
    summary = {"lake": dmap.name, "boats": boats, "controllers": results, "png": str(png), "seconds": round(time.time() - t0, 1)}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"demo: {png}")
    return summary
