"""Evaluate the deployable artifact: an ONNX policy (or a built-in baseline) in the simulator.

    python -m training evaluate --policy models/default.onnx --maps data/maps/test --episodes 1000 --json OUT
    python -m training evaluate --policy baseline:band_follower --maps data/maps/test --episodes 1000 --json OUT

The world is configured from the settings stored in the ONNX file (variant,
randomization, dynamics), with the maps taken from ``--maps``. Writes the
metrics of ``training.sim.rollout`` plus how hard the episodes were, and a CSV of
every episode (map, start, target, outcome, length) beside the JSON.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .difficulty import goal_seeking_action, straight_line_unsafe
from ..sim.mapset import MapSet
from ..sim.rollout import metrics, run_episodes
from ..sim.world import DEPTH_BREAK, OUTCOME_NAMES, SUCCESS, BoatWorld, spaced_seed

BASELINES = ("baseline:goal_seeking", "baseline:band_follower")


def _policy_and_config(policy: str, config_overrides: dict | None):
    if policy in BASELINES:
        from ..sim.baselines import BandFollower

        if policy == "baseline:goal_seeking":
            return (lambda w: goal_seeking_action(w)), {"variant": "no_gp"}
        holder = {}

        def band(w):
            if "f" not in holder:
                holder["f"] = BandFollower(w.obs_cfg)
            return holder["f"](w.obs)

        return band, {"variant": "gp"}
    from companion.policy import OnnxPolicy

    onnx = OnnxPolicy(policy)
    cfg = dict(onnx.world_config or {})
    return (lambda w: onnx(w.obs)), cfg


def merge_config(base: dict, overrides: dict) -> dict:
    """``overrides`` on top of a world config, mapping into mapping: a
    ``randomization`` given by name in either is expanded to its fields first,
    so ``{"randomization": {"gnss_noise_m": 0.05}}`` changes that one field of
    whatever the base has (named or not) and leaves the rest."""
    from dataclasses import asdict

    from ..sim.config import NAMED_RANDOMIZATIONS, RandomizationConfig

    def fields_of(value):
        if isinstance(value, str) and value in NAMED_RANDOMIZATIONS:
            return asdict(NAMED_RANDOMIZATIONS[value] or RandomizationConfig())
        return value

    out = dict(base)
    for key, value in overrides.items():
        old = out.get(key)
        if key == "randomization" and isinstance(value, dict):
            old = fields_of(old)
        if isinstance(value, dict) and isinstance(old, dict):
            out[key] = merge_config(old, value)
        else:
            out[key] = value
    return out


def evaluate(
    policy: str, maps_dir: str, episodes: int = 1000, seed: int = 0, config_overrides: dict | None = None, progress: bool = True, paired: bool = False, prior: str = "none"
) -> tuple[dict, dict]:
    """``paired``: episode j comes from ``(seed, j)`` alone (``rollout.episode_seed``),
    so policies evaluated with the same maps, seed, episodes and world meet the
    same episodes, row for row (``python -m training compare``); the default
    keeps the boats' own episode sequences, as every committed result used."""
    fn, cfg = _policy_and_config(policy, config_overrides)
    cfg.update({"maps_dir": str(maps_dir), "max_maps": None})
    cfg = merge_config(cfg, config_overrides or {})
    from ..sim.prior import parse_prior, survey_charts, true_chart

    kind, k = parse_prior(prior)
    maps = MapSet.from_dir(maps_dir, progress=progress)
    n = min(100, episodes)
    charts = None
    asked = "enabled" in ((config_overrides or {}).get("route") or {})
    routed_cfg = cfg if asked else merge_config(cfg, {"route": {"enabled": True}})  # a prior means a route, unless asked otherwise
    if kind == "surveys":
        charts = survey_charts(fn, cfg, maps, k, progress=progress)  # flown without a route, as a first visit is
    elif kind == "campaign":
        charts = survey_charts(fn, cfg, maps, k, progress=progress, routed_cfg=routed_cfg)  # each mission on the ones before
    if kind != "none":
        cfg = routed_cfg
    world = BoatWorld(n, cfg, seed=spaced_seed(seed, n), maps=maps)
    if kind == "true":
        charts = {m: true_chart(maps, m, world.belief_shape, world.cfg.belief.cell_size_m) for m in range(maps.n_maps)}
    if charts is not None:
        world.set_charts(charts)
    ep = run_episodes(world, fn, episodes, progress=progress, paired_seed=seed if paired else None)
    res = metrics(ep)
    dist = np.hypot(*(ep["target_xy"] - ep["start_xy"]).T)
    res.update(
        {
            "policy": str(policy),
            "variant": world.cfg.variant,
            "maps_dir": str(maps_dir),
            "maps": maps.n_maps,
            "seed": seed,
            "paired": bool(paired),
            "prior": prior,
            "mean_start_target_distance_m": float(dist.mean()),
            "straight_line_unsafe_fraction": float(straight_line_unsafe(maps, ep["map_index"], ep["start_xy"], ep["target_xy"]).mean()),
            "randomization": _plain(world.cfg.randomization),
            "thruster_slew_per_s": world.cfg.mixer.slew_per_s,
            "max_steps": world.cfg.max_steps,
        }
    )
    if world.escape is not None:
        esc = ep["escapes"] > 0
        res["escape"] = _plain(world.cfg.escape) | {
            "episodes_with_escapes": int(esc.sum()),
            "success_rate_of_those": float((ep["outcome"][esc] == SUCCESS).mean()) if esc.any() else None,
            "depth_break_rate_of_those": float((ep["outcome"][esc] == DEPTH_BREAK).mean()) if esc.any() else None,
        }
    return res, ep


def write_episodes_csv(path: Path, ep: dict, maps: list[str] | None = None) -> None:
    from companion.atomic import atomic_path

    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["map_index", "start_x", "start_y", "target_x", "target_y", "outcome", "length", "start_geodesic_m", "end_geodesic_m", "receding_steps", "episode", "escapes"])
        for i in range(len(ep["outcome"])):
            w.writerow(
                [
                    int(ep["map_index"][i]),
                    *np.round(ep["start_xy"][i], 3),
                    *np.round(ep["target_xy"][i], 3),
                    OUTCOME_NAMES[int(ep["outcome"][i])],
                    int(ep["length"][i]),
                    round(float(ep["start_geodesic_m"][i]), 3),
                    round(float(ep["end_geodesic_m"][i]), 3),
                    int(ep["receding_steps"][i]),
                    int(ep["episode"][i]),
                    int(ep["escapes"][i]),
                ]
            )


def _plain(dc) -> dict:
    import dataclasses

    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(dc).items()}
