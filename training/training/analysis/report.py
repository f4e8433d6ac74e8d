"""Turn training runs into the paper's tables and learning curves.

    python -m training finalize runs/train/<run>     # the kept snapshots re-scored on fresh held-out episodes, the best -> policy.onnx, 1000 test episodes -> eval_test.json
    python -m training report --runs runs/train --out training/results

``report`` reads every run directory (``config.yaml``, ``eval.csv`` and, when
finalized, ``eval_test.json``) and writes ``tables.md`` (mean ± std over
seeds, unseen maps and ablation) and ``learning_curves.png`` (held-out
success rate over training steps, mean and range over seeds, one panel for
the Table I rows, one for the ablation rows, one for every other experiment).
"""

from __future__ import annotations

import csv
import json
import re
import shutil
from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml

from ..sim.config import snapshot_score

TABLE_ROWS = [("privileged", "Privileged"), ("no_gp", "w/o GP"), ("saclag", "Safe-RL (SAC-Lag)"), ("lstm", "LSTM-based"), ("gp", "Ours (gp)")]
ABLATION_ROWS = [
    ("no_gp", "no GP"),
    ("gp_plain", "GP"),
    ("gp_extrap", "GP + extrapolation"),
    ("gp_extrap_variance", "GP + extrapolation + variance"),
    ("gp", "GP + extrapolation + proxy (ours)"),
]
EXTRA_ROWS = [
    ("gp_plane", "gp + the slopes of a plane fitted to the last readings (`gp_plane_net128`)"),
    ("gp_ring", "gp + belief rings (`gp_ring`)"),
    ("gp_ring-ring-from-gp", "gp + belief rings, trained on from the gp network (`gp_ring_from_gp`)"),
    ("gp-gamma995", "gp, discount 0.995 instead of 0.99 (`gp_net128_gamma995`)"),
    ("gp-asym", "gp, critics also see the true state (asymmetric actor-critic, `gp_asym_net128`)"),
    ("gp_ring-ring-asym", "gp + belief rings, asymmetric critic, from scratch (`gp_ring_asym_net128`)"),
    ("gp-memory", "gp, 8 frames 12 steps apart (17 s of past) instead of the last 4 steps (`gp_memory_net128`)"),
    ("gp-lags", "gp, the last 4 steps and frames 12, 24, 48 and 84 steps back (`gp_lags_net128`)"),
    ("gp-utd8", "gp, one gradient step per 8 transitions and 4 M transitions (`gp_net128_utd8`)"),
    ("gp-deployment-asym", "gp in the deployment world, asymmetric critic, from scratch (`deployment_asym_net128`)"),
    ("ppo-gp", "gp observation, PPO instead of SAC (`ppo_gp`)"),
    ("ppo-gp-explore", "gp observation, PPO, std 0.37 at first and discount 0.995 (`ppo_gp_explore`)"),
    ("gp", "Ours (gp), for reference"),
]
CONTROLLERS = [("goal_seeking", "goal-seeking controller (ignores depth)"), ("band_follower", "band follower on the GP belief")]
"""Non-learning controllers: ``<out>/controllers/<name>_test.json``, written by
``evaluate --policy baseline:<name> --maps data/maps/test --episodes 1000 --json ...``."""
DEFAULT_NET_ARCH = [256, 256]
"""The paper's network (``sac.net_arch``); runs with another get their own rows."""
METRICS = [("success_rate", "SR (%) ↑", 100.0), ("efficiency_score", "ES ↑", 1.0), ("depth_break_rate", "DB (%) ↓", 100.0), ("velocity_smoothness", "VS ↓", 1.0), ("heading_smoothness", "HS ↓", 1.0)]


def rescore(run_dir: str | Path, episodes: int, seed: int | None = None) -> dict | None:
    """Run the run's candidate networks for ``episodes`` fresh episodes on its
    held-out lakes and copy the best (by the run's ``best_by``) to
    ``selected_model.zip``; the table goes to ``rescore.csv``.

    Candidates: the kept snapshots (``snapshots/step_<n>.zip``; for a run
    made before they were kept, ``best_model.zip``) and ``final_model.zip``.
    Returns the winner's row, or None where there is no candidate.
    """
    from tqdm import tqdm

    from ..sim.config import WorldConfig
    from ..learn.export import load_model
    from ..sim.mapset import MapSet
    from ..learn.runconfig import RESCORE_SEED, TrainConfig, evaluate_sb3
    from ..sim.world import BoatWorld

    run = Path(run_dir)
    snaps = sorted((run / "snapshots").glob("step_*.zip"))
    cands = snaps or [p for p in (run / "best_model.zip",) if p.exists()]
    cands += [p for p in (run / "final_model.zip",) if p.exists()]
    if episodes <= 0 or not cands:
        return None
    cfg = TrainConfig.load(run / "config.yaml")
    from ..learn.export import load_world_config

    wc = WorldConfig.from_any(load_world_config(run / "config.yaml"))
    maps = MapSet.from_dir(cfg.eval_maps_dir, wc.task)
    world = BoatWorld(min(100, episodes), wc, seed=0, maps=maps, critic_features=cfg.critic_features)
    heldout = {}
    if (run / "eval.csv").exists():
        with open(run / "eval.csv") as f:
            heldout = {int(r["timesteps"]): r for r in csv.DictReader(f)}
    rows = []
    for path in tqdm(cands, desc=f"re-scoring {run.name} ({episodes} episodes each)", unit="model"):
        step = int(path.stem.split("_")[1]) if path.stem.startswith("step_") else None
        if path.name == "final_model.zip":
            step = cfg.total_timesteps
        elif path.name == "best_model.zip" and heldout:  # the first evaluation of the best score
            step = max(heldout, key=lambda n: (cfg.score(heldout[n]), -n))
        res = evaluate_sb3(load_model(path), world, episodes, seed=RESCORE_SEED if seed is None else seed)
        h = heldout.get(step, {}) if step is not None else {}
        rows.append({
            "model": str(path.relative_to(run)),
            "timesteps": step if step is not None else "",
            "heldout_success_rate": float(h["success_rate"]) if h else "",
            "heldout_depth_break_rate": float(h["depth_break_rate"]) if h else "",
            **{k: round(v, 4) for k, v in res.items()},
            "score": round(cfg.score(res), 4),
        })
    best = max(rows, key=lambda r: r["score"])  # the first of equals: the earlier snapshot
    for r in rows:
        r["selected"] = int(r is best)
    with open(run / "rescore.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    shutil.copyfile(run / best["model"], run / "selected_model.zip")
    return best


def finalize(run_dir: str | Path, maps_dir: str = "data/maps/test", episodes: int = 1000, seed: int = 0, rescore_episodes: int | None = None) -> dict:
    """Export the run's chosen model and evaluate it on unseen maps.

    The chosen model: the best of the candidates re-scored on fresh held-out
    episodes (``rescore``; ``rescore_episodes`` None takes the run's config,
    1,000 by default), else ``best_model.zip``, else ``final_model.zip``."""
    from .evaluate import evaluate, write_episodes_csv
    from ..learn.export import export_onnx, max_abs_difference
    from ..learn.runconfig import TrainConfig

    run = Path(run_dir)
    if rescore_episodes is None:
        rescore_episodes = TrainConfig.load(run / "config.yaml").rescore_episodes if (run / "config.yaml").exists() else 0
    chosen = rescore(run, rescore_episodes)
    model = run / "selected_model.zip" if chosen else run / "best_model.zip"
    if not model.exists():
        model = run / "final_model.zip"
    if not model.exists():
        raise FileNotFoundError(f"{run}: no best_model.zip or final_model.zip")
    onnx = export_onnx(model, run / "policy.onnx")
    diff = max_abs_difference(model, onnx)
    res, ep = evaluate(str(onnx), maps_dir, episodes=episodes, seed=seed)
    res["onnx_max_abs_difference"] = diff
    res["model"] = chosen["model"] if chosen else model.name
    if chosen:
        res["rescore"] = {k: chosen[k] for k in ("timesteps", "success_rate", "depth_break_rate", "heldout_success_rate")} | {"episodes": rescore_episodes}
    (run / "eval_test.json").write_text(json.dumps(res, indent=2) + "\n")
    write_episodes_csv(run / "eval_test.episodes.csv", ep)
    return res


def plot_trajectories(policy_onnx: str | Path, maps_dir: str, out_png: str | Path, map_index: int = 0, boats: int = 6, seed: int = 0) -> Path:
    """A policy's tracks on one unseen map over the true depth, and the belief one boat built."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from companion.policy import OnnxPolicy

    from .demo import drive
    from ..sim.maps import plot_map
    from ..sim.mapset import MapSet
    from ..sim.world import BoatWorld

    pol = OnnxPolicy(policy_onnx)
    cfg = dict(pol.world_config or {})
    cfg.update({"maps_dir": maps_dir, "max_maps": None})
    all_maps = MapSet.from_dir(maps_dir, limit=map_index + 1)
    one = MapSet([all_maps.maps[map_index]], all_maps.task)
    world = BoatWorld(boats, cfg, seed=seed, maps=one)
    world.reset()
    starts, targets = world.start_xy.copy(), world.target_xy.copy()
    tracks, outcome, _ = drive(world, lambda w: pol(w.obs), world.cfg.max_steps)
    L = one.task.depth_limit_m
    panels = 2 if world.belief is not None else 1  # no empty panel for variants without a belief
    fig, axes = plt.subplots(1, panels, figsize=(6 * panels, 5.6), dpi=100, squeeze=False)
    axes = axes[0]
    plot_map(one.maps[0], None, L, title=f"{Path(policy_onnx).parent.name}: {int((outcome == 1).sum())}/{boats} reached", ax=axes[0])
    colors = plt.cm.tab10(np.arange(boats) % 10)
    for i, tr in enumerate(tracks):
        axes[0].plot(tr[:, 0], tr[:, 1], color=colors[i], lw=1.6)
        axes[0].plot(*starts[i], "o", color=colors[i], mec="k")
        axes[0].plot(*targets[i], "*", color=colors[i], ms=13, mec="k")
        axes[0].plot(*tr[-1], "s" if outcome[i] == 1 else "x", color="k")
    if world.belief is not None:
        longest = int(np.argmax([len(t) for t in tracks]))
        w_m, h_m = one.extent_m
        conf = world.belief.confidence[longest]
        img = np.where(conf > 0.05, world.belief.mean[longest], np.nan)
        im = axes[1].imshow(img, origin="lower", extent=(0, w_m, 0, h_m), cmap="Blues", vmin=0, vmax=2 * L)
        axes[1].plot(tracks[longest][:, 0], tracks[longest][:, 1], color=colors[longest])
        axes[1].set_title("belief (mean where confidence > 0.05) of the longest track")
        fig.colorbar(im, ax=axes[1], label="depth (m)", shrink=0.8)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return Path(out_png)


def _run_dirs(runs_dir: str | Path | list[str | Path]) -> list[Path]:
    return [Path(runs_dir)] if isinstance(runs_dir, (str, Path)) else [Path(d) for d in runs_dir]


def load_runs(runs_dir: str | Path | list[str | Path]) -> list[dict]:
    """Every run (a directory with a ``config.yaml``) under one or several
    directories; a run found under two (by its directory name: a copy of
    ``runs/train/<run>`` in ``training/results/runs/``) is read once, from the
    first."""
    runs = []
    seen: set[str] = set()
    for cfg_path in [c for d in _run_dirs(runs_dir) for c in sorted(d.glob("*/config.yaml"))]:
        run = cfg_path.parent
        if run.name in seen:
            continue
        seen.add(run.name)
        cfg = yaml.safe_load(cfg_path.read_text())
        row = {"dir": run, "variant": (cfg.get("world") or {}).get("variant", "gp"), "algo": cfg.get("algo", "sac"), "seed": cfg.get("seed", 0), "name": cfg.get("name", "")}
        row["key"] = {"saclag": "saclag", "ppo": "ppo-" + row["variant"]}.get(row["algo"], row["variant"])
        bf16 = cfg.get("matmul_dtype") == "bfloat16"
        name = str(row["name"]).removesuffix(BF16_SUFFIX) if bf16 else str(row["name"])  # "paper-bf16": the paper's settings
        if (cfg.get("world") or {}).get("randomization") not in (None, "none", "off"):
            # Not a row of the paper's tables (they are without randomization); one key per experiment.
            row["key"] += "-" + (name if name.startswith("deployment") else "deployment")
        elif cfg.get("init_model"):
            # Trained on from another run's network: its own experiment, not a seed of the variant's row.
            row["key"] += "-" + name
        elif not _is_paper_name(name):
            # Another setting of the same variant (a discount, a reward): its own experiment too.
            row["key"] += "-" + name
        arch = [int(n) for n in ((cfg.get("ppo" if row["algo"] == "ppo" else "sac") or {}).get("net_arch") or DEFAULT_NET_ARCH)]
        if arch != DEFAULT_NET_ARCH:
            # Another network size is another experiment: never averaged with the 2x256 seeds.
            row["key"] += net_suffix(arch)
        if bf16:
            # Nor are seeds whose hidden layers multiplied in bfloat16: a row of their own beside
            # the float32 seeds (or in place of an empty one), labelled so.
            row["key"] += BF16_SUFFIX
        curve = run / "eval.csv"
        if curve.exists():
            with open(curve) as f:
                rows = list(csv.DictReader(f))
            row["curve"] = [(int(r["timesteps"]), float(r["success_rate"]), float(r.get("wall_s", "nan"))) for r in rows]
            # What the run's best_model.zip was kept by (training.sim.config.snapshot_score), evaluation by evaluation.
            row["best_scores"] = [snapshot_score(cfg.get("best_by", "success"), float(cfg.get("best_min_success", 0.0)), r) for r in rows]
        test = run / "eval_test.json"
        if test.exists():
            row["test"] = json.loads(test.read_text())
        runs.append(row)
    return runs


def _is_paper_name(name: str) -> bool:
    """``paper`` (the paper's settings) or ``net128`` and the like (the paper's
    settings at another network size, which ``net_suffix`` keys apart)."""
    return name == "paper" or re.fullmatch(_NET, name) is not None


_NET = r"net\d+(?:x\d+)*"
"""A network size in a key or a run name: ``net128``, ``net256x128``."""

BF16_SUFFIX = "-bf16"
"""Ends the key of a run trained with ``matmul_dtype: bfloat16`` (and may end its name)."""


def net_suffix(arch: list[int]) -> str:
    """``[128, 128]`` -> ``-net128``, ``[256, 128]`` -> ``-net256x128``."""
    return "-net" + (str(arch[0]) if len(set(arch)) == 1 else "x".join(map(str, arch)))


def _with_net_rows(rows: list[tuple[str, str]], keys) -> list[tuple[str, str]]:
    """Each table row, followed by one row per other network size found for it;
    an empty 2x256 row is dropped when another size fills it."""
    out = []
    for key, label in rows:
        others = sorted(k for k in keys if k != key and _base_key(k) == key)
        if key in keys or not others:
            out.append((key, label))
        for k in others:
            out.append((k, f"{label}, {_suffix_label(k[len(key):])}"))
    return out


def _suffix_label(suffix: str) -> str:
    """``-net128-bf16`` -> ``2×128 networks, bfloat16 hidden layers``."""
    parts = ["bfloat16 hidden layers"] if suffix.endswith(BF16_SUFFIX) else []
    suffix = suffix.removesuffix(BF16_SUFFIX)
    if suffix:
        sizes = suffix[len("-net") :].split("x")
        parts.insert(0, ("×".join(sizes) if len(sizes) > 1 else f"2×{sizes[0]}") + " networks")
    return ", ".join(parts)


def one_per_seed(runs: list[dict]) -> list[dict]:
    """Several runs of one experiment with the same seed (a restart, a second
    try) are not several seeds: keep the newest of each (run directories end
    in their start time)."""
    newest: dict[tuple, dict] = {}
    for r in sorted(runs, key=lambda r: Path(r["dir"]).name.rsplit("__", 1)[-1]):
        newest[(r["key"], r["seed"])] = r
    return [r for r in runs if newest[(r["key"], r["seed"])] is r]


def _cell(values: list[float], scale: float) -> str:
    if not values:
        return "—"
    v = np.asarray(values) * scale
    if len(v) == 1:
        return f"{v[0]:.2f} (1 seed)" if scale == 100 else f"{v[0]:.3f} (1 seed)"
    fmt = "{:.2f} ± {:.2f}" if scale == 100 else "{:.3f} ± {:.3f}"
    return fmt.format(v.mean(), v.std(ddof=1))


def tables_markdown(runs: list[dict], controllers: dict[str, dict] | None = None) -> str:
    by = defaultdict(list)
    for r in one_per_seed(runs):
        if "test" in r:
            by[r["key"]].append(r["test"])
    out = []
    for title, rows in (("Unseen maps (paper Table I)", TABLE_ROWS), ("Ablation (paper Table II)", ABLATION_ROWS)):
        out.append(f"### {title}\n")
        out.append("| Method | seeds | " + " | ".join(m[1] for m in METRICS) + " |")
        out.append("|---|---|" + "---|" * len(METRICS))
        for key, label in _with_net_rows(rows, by):
            tests = by.get(key, [])
            cells = [_cell([t[m] for t in tests], scale) for m, _, scale in METRICS]
            out.append(f"| {label} | {len(tests)} | " + " | ".join(cells) + " |")
        if by:
            ep = sorted({t["episodes"] for ts in by.values() for t in ts})
            out.append(f"\nEpisodes per seed: {', '.join(map(str, ep))}; mean ± sample std over seeds.\n")
    if any(key in by for key, _ in _with_net_rows(EXTRA_ROWS[:-1], by)) or controllers:
        out.append("### Beyond the paper's tables (the same unseen maps)\n")
        out.append("| Method | seeds | " + " | ".join(m[1] for m in METRICS) + " |")
        out.append("|---|---|" + "---|" * len(METRICS))
        for key, label in _with_net_rows(EXTRA_ROWS, by):
            tests = by.get(key, [])
            if tests:
                out.append(f"| {label} | {len(tests)} | " + " | ".join(_cell([t[m] for t in tests], scale) for m, _, scale in METRICS) + " |")
        for key, label in CONTROLLERS:
            res = (controllers or {}).get(key)
            if res is not None:
                cells = [f"{res[m] * scale:.2f}" if scale == 100 else f"{res[m]:.3f}" for m, _, scale in METRICS]
                out.append(f"| {label} | — | " + " | ".join(cells) + " |")
        out.append("\nControllers learn nothing: one evaluation each (world seed 0), no training seeds.\n")
    out.append(detour_markdown(by, controllers))
    return "\n".join(out) + "\n"


def _bin_label(row: dict) -> str:
    lo, hi = row["detour_from"], row["detour_to"]
    return f"< {hi:g}" if lo <= 1.0 else (f"≥ {lo:g}" if hi is None else f"{lo:g}–{hi:g}")


def detour_markdown(by: dict[str, list[dict]], controllers: dict[str, dict] | None = None) -> str:
    """Success by how far the safe way bends (``by_detour`` of each test
    evaluation: geodesic over straight-line distance at the start), one row
    per experiment whose tests have it; empty when none has."""
    rows = []
    seen = set()
    for key, label in _with_net_rows(TABLE_ROWS + ABLATION_ROWS + EXTRA_ROWS[:-1], by):
        if key in seen:
            continue
        seen.add(key)
        tests = [t for t in by.get(key, []) if t.get("by_detour")]
        if tests:
            rows.append((label, str(len(tests)), tests))
    for key, label in CONTROLLERS:
        res = (controllers or {}).get(key)
        if res is not None and res.get("by_detour"):
            rows.append((label, "—", [res]))
    if not rows:
        return ""
    bins = [_bin_label(b) for b in rows[0][2][0]["by_detour"]]
    out = ["### Success by detour (geodesic ÷ straight line at the start)\n", "| Method | seeds | " + " | ".join(bins) + " | all |", "|---|---|" + "---|" * (len(bins) + 1)]
    counts = defaultdict(list)
    for label, seeds, tests in rows:
        cells = []
        for k in range(len(bins)):
            vals = [t["by_detour"][k]["success_rate"] for t in tests if t["by_detour"][k]["success_rate"] is not None]
            counts[k] += [t["by_detour"][k]["episodes"] for t in tests]
            cells.append(_cell(vals, 100.0).replace(" (1 seed)", ""))
        cells.append(_cell([t["success_rate"] for t in tests], 100.0).replace(" (1 seed)", ""))
        out.append(f"| {label} | {seeds} | " + " | ".join(cells) + " |")
    per_bin = ", ".join(f"{b}: {np.mean(counts[k]):.0f}" for k, b in enumerate(bins))
    out.append(f"\nSuccess rate (%) in each bin; episodes per bin and seed on average: {per_bin}. Only test evaluations that recorded the detours count (a row's seeds may be fewer than above).\n")
    return "\n".join(out)


def load_controllers(out_dir: str | Path) -> dict[str, dict]:
    found = {}
    for key, _ in CONTROLLERS:
        path = Path(out_dir) / "controllers" / f"{key}_test.json"
        if path.exists():
            found[key] = json.loads(path.read_text())
    return found


def _base_key(key: str) -> str:
    """``gp-net128`` or ``gp-net128-bf16`` -> ``gp``: the table row a network-size
    or bfloat16 key belongs to."""
    key = key.removesuffix(BF16_SUFFIX)
    m = re.fullmatch(r"(.+)-" + _NET, key)
    return m.group(1) if m else key


def curve_groups(keys) -> list[tuple[str, list[str]]]:
    """The learning curves' panels: the paper's Table I rows, its ablation
    rows (with the Table I rows they are measured against, gp and no_gp),
    then every other experiment; empty panels are left out."""
    table = {k for k, _ in TABLE_ROWS}
    ablation = {k for k, _ in ABLATION_ROWS}
    groups = {"Table I rows": [], "Ablation rows": [], "Other experiments": []}
    for key in sorted(keys):
        base = _base_key(key)
        if base in table:
            groups["Table I rows"].append(key)
        if base in ablation:
            groups["Ablation rows"].append(key)
        if base not in table | ablation:
            groups["Other experiments"].append(key)
    if all(_base_key(k) in table for k in groups["Ablation rows"]):
        groups["Ablation rows"] = []  # the references alone are already in the first panel
    return [(title, ks) for title, ks in groups.items() if ks]


def plot_curves(runs: list[dict], path: str | Path) -> None:
    """Held-out success over training steps, one panel per group of
    ``curve_groups``: at each evaluation, the mean over the seeds that reached
    it, shaded from the lowest to the highest."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = defaultdict(list)
    unfinished = defaultdict(int)  # no test evaluation yet: still training, or stopped early
    for r in one_per_seed(runs):
        if r.get("curve"):
            by[r["key"]].append(np.array(r["curve"]))
            unfinished[r["key"]] += "test" not in r
    groups = curve_groups(by) or [("", [])]
    fig, axes = plt.subplots(len(groups), 1, figsize=(8, 3.6 * len(groups)), dpi=110, squeeze=False)
    cmap = plt.get_cmap("tab20")
    for ax, (title, keys) in zip(axes[:, 0], groups):
        for i, key in enumerate(keys):
            curves = by[key]
            at = defaultdict(list)  # a run still going (or stopped early) leaves the others' later points in
            for c in curves:
                for step, sr in c[:, :2]:
                    at[int(step)].append(sr * 100)
            steps = np.array(sorted(at))
            color = cmap(2 * (i % 10) + i // 10 % 2)  # the ten dark tones first, then the light ones
            label = f"{key} ({len(curves)} seed{'s' if len(curves) > 1 else ''}" + (f", {unfinished[key]} without a test" if unfinished[key] else "") + ")"
            ax.plot(steps, [np.mean(at[s]) for s in steps], color=color, label=label)
            if len(curves) > 1:
                ax.fill_between(steps, [min(at[s]) for s in steps], [max(at[s]) for s in steps], color=color, alpha=0.2)
        ax.set_title(title, fontsize=10, loc="left")
        ax.set_ylabel("held-out success (%)")
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
        if keys:
            ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    axes[-1, 0].set_xlabel("environment steps")
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def held_out_summary(curve: list[tuple[int, float, float]], scores: list[float] | None = None) -> dict | None:
    """The held-out curve in three numbers: the last evaluation, the best (and
    when: the snapshot ``best_model.zip`` holds, the one tested; by ``scores``,
    the run's ``best_by``, where given, else by success) and the mean of the
    evaluations in the second half of the run (after half its last step), a
    level less flattered by picking the best of many noisy evaluations."""
    if not curve:
        return None
    scores = scores if scores is not None else [c[1] for c in curve]
    best = curve[int(np.argmax(scores))]  # the first of equal bests, as the callback keeps it
    half = [c[1] for c in curve if c[0] > curve[-1][0] / 2]
    return {"last": curve[-1][1], "steps": curve[-1][0], "wall_s": curve[-1][2], "best": best[1], "best_at": best[0], "second_half": float(np.mean(half))}


def runs_markdown(runs: list[dict]) -> str:
    """Every run, its held-out curve summed up beside its test; then how far
    the best held-out evaluation and the second half's mean lie from the test,
    over the runs that have both."""
    lines = ["### Runs\n", "Held-out: 200 validation episodes per evaluation (the run's config says how many); \"best\" is the snapshot tested (where `finalize` re-scored the kept snapshots and chose another, that one and the best); \"2nd half\" the mean of the evaluations after half the run's last step.\n",
             "| run | variant | steps | wall (min) | held-out: last | best (at) | 2nd half | test success |", "|---|---|---|---|---|---|---|---|"]
    over, under = [], []
    for r in runs:
        h = held_out_summary(r.get("curve") or [], r.get("best_scores"))
        test = r.get("test", {}).get("success_rate")
        test_cell = f"{test * 100:.1f} %" if test is not None else "—"
        if h is None:
            lines.append(f"| `{r['dir'].name}` | {r['key']} | — | — | — | — | — | {test_cell} |")
            continue
        best_cell = f"{h['best'] * 100:.1f} % ({h['best_at'] / 1e6:.3g} M)"
        chosen = (r.get("test", {}).get("rescore") or {}).get("timesteps")
        if isinstance(chosen, int) and chosen != h["best_at"]:  # finalize's re-scoring tested another snapshot
            at = {c[0]: c[1] for c in r["curve"]}.get(chosen)
            best_cell = (f"{at * 100:.1f} %" if at is not None else "—") + f" ({chosen / 1e6:.3g} M, re-scored; best {h['best'] * 100:.1f} % at {h['best_at'] / 1e6:.3g} M)"
        lines.append(f"| `{r['dir'].name}` | {r['key']} | {h['steps']:,} | {h['wall_s'] / 60:.0f} | {h['last'] * 100:.1f} % | {best_cell} | {h['second_half'] * 100:.1f} % | {test_cell} |")
        tested_best = r["test"].get("model", "best_model.zip") == "best_model.zip" if test is not None else False
        if isinstance(chosen, int) and r["test"].get("model", "").startswith("snapshots/"):
            tested_best = chosen == h["best_at"]  # re-scoring kept the best held-out snapshot after all
        if test is not None and h["best"] > 0 and tested_best:
            # (a run that never succeeded says nothing about selection, nor one whose test was of another snapshot)
            over.append((h["best"] - test) * 100)
            under.append((test - h["second_half"]) * 100)
    if len(over) >= 2:
        def gap(d: list[float]) -> str:
            return f"{abs(np.mean(d)):.1f} ± {np.std(d, ddof=1):.1f} points {'above' if np.mean(d) >= 0 else 'below'}"

        lines.append(f"\nOver the {len(over)} runs with some success whose test was of their best held-out snapshot: the best held-out evaluation is {gap(over)} the test of that snapshot, "
                     f"and the test {gap(under)} the mean of the second half's evaluations.")
    return "\n".join(lines)


def write_report(runs_dir: str | Path | list[str | Path], out_dir: str | Path) -> Path:
    dirs = _run_dirs(runs_dir)
    runs = load_runs(dirs)
    if not runs:
        raise FileNotFoundError(f"no training runs (*/config.yaml) under {' '.join(map(str, dirs))}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    md = ["# Results\n", f"From `python -m training report --runs {' '.join(map(str, dirs))} --out {out_dir}`.\n", tables_markdown(runs, load_controllers(out))]
    md.append(runs_markdown(runs))
    plot_curves(runs, out / "learning_curves.png")
    md.append("\n![learning curves](learning_curves.png)\n")
    for r in one_per_seed(runs):  # the run the tables count: retries of a seed would overwrite one plot
        onnx = r["dir"] / "policy.onnx"
        png = out / f"trajectories_{r['key']}_seed{r['seed']}.png"
        if onnx.exists() and "test" in r:
            plot_trajectories(onnx, r["test"]["maps_dir"], png)
        elif not png.exists():
            continue  # no policy here (results copied without it) and no earlier plot
        md.append(f"![trajectories {r['key']} seed {r['seed']}]({png.name})\n")
    path = out / "tables.md"
    path.write_text("\n".join(md) + "\n")
    return path
