"""How hard the episodes are: straight-line crossings and a depth-blind controller.

For the default episode sampling (start and target in safe water, at least
``min_start_target_m`` apart) this reports the fraction of episodes whose
straight segment from start to target crosses unsafe water, and the success
of ``goal_seeking_action`` (drive at the target, ignore depth).
"""

from __future__ import annotations

import numpy as np

from companion.observation import wrap_angle

from ..sim.baselines import goal_seeking
from ..sim.mapset import MapSet
from ..sim.rollout import run_episodes
from ..sim.world import DEPTH_BREAK, SUCCESS, BoatWorld, spaced_seed


def straight_line_unsafe(maps: MapSet, map_index: np.ndarray, start_xy: np.ndarray, target_xy: np.ndarray, step_m: float = 0.1) -> np.ndarray:
    """(N,) bool: the segment start -> target passes unsafe water (shore or > L_d)."""
    t = maps.task
    length = np.hypot(*(target_xy - start_xy).T)
    k = int(np.ceil(length.max() / step_m)) + 1
    s = np.linspace(0.0, 1.0, k)
    pts = start_xy[:, None, :] + s[None, :, None] * (target_xy - start_xy)[:, None, :]
    d = maps.depth_at(map_index, pts)
    return ((d > t.depth_limit_m) | (d < t.shore_depth_m)).any(axis=1)


def goal_seeking_action(world: BoatWorld) -> np.ndarray:
    """``baselines.goal_seeking`` on the boats' true bearing to their targets."""
    rel = world.target_xy - world.state.xy()
    bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - world.state.psi)
    return goal_seeking(bearing)


def geodesic_oracle_action(world: BoatWorld, look_m: float = 2.0, directions: int = 16, margin_m: float = 0.25) -> np.ndarray:
    """A controller that knows the true map: of ``directions`` points ``look_m``
    around the boat, head for the one nearest the target through safe water
    (the geodesic field), never one whose straight way there (checked at 4
    points) is within ``margin_m`` of unsafe depth. Not deployable: an upper
    reference for what the time limit allows."""
    ms, t = world.maps, world.maps.task
    xy = world.state.xy()
    ang = world.state.psi[:, None] + 2 * np.pi * np.arange(directions)[None, :] / directions
    unit = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    cand = xy[:, None, :] + look_m * unit
    geo = ms.geodesic_at(world.map_index, world.goal_index, cand)
    bad = np.zeros(cand.shape[:2], dtype=bool)
    for f in (0.25, 0.5, 0.75, 1.0):
        d = ms.depth_at(world.map_index, xy[:, None, :] + f * look_m * unit)
        bad |= (d > t.depth_limit_m - margin_m) | (d < t.shore_depth_m + margin_m)
    score = np.where(bad, np.inf, geo)
    best = np.argmin(score, axis=1)
    rows = np.arange(world.n)
    rel = world.target_xy - xy
    near = np.hypot(*rel.T) < look_m  # the target itself is closer than the ring
    heading = np.where(near, np.arctan2(rel[:, 1], rel[:, 0]), ang[rows, best])
    bearing = wrap_angle(heading - world.state.psi)
    return goal_seeking(bearing)


def difficulty_report(maps: MapSet, episodes: int = 1000, n_boats: int = 100, seed: int = 0, config=None, progress: bool = False) -> dict:
    cfg = dict(config or {})
    cfg.setdefault("variant", "no_gp")  # the controller needs no belief
    world_seed = spaced_seed(seed, n_boats)
    world = BoatWorld(n_boats, cfg, seed=world_seed, maps=maps)
    ep = run_episodes(world, goal_seeking_action, episodes, progress=progress)
    crosses = straight_line_unsafe(maps, ep["map_index"], ep["start_xy"], ep["target_xy"])
    success = ep["outcome"] == SUCCESS
    world = BoatWorld(n_boats, cfg, seed=world_seed, maps=maps)
    oracle = run_episodes(world, geodesic_oracle_action, episodes, progress=progress)
    dist = np.hypot(*(ep["target_xy"] - ep["start_xy"]).T)
    return {
        "episodes": int(len(success)),
        "maps": maps.n_maps,
        "mean_start_target_distance_m": round(float(dist.mean()), 2),
        "straight_line_unsafe_fraction": round(float(crosses.mean()), 4),
        "goal_seeking_success_rate": round(float(success.mean()), 4),
        "goal_seeking_success_rate_when_line_unsafe": round(float(success[crosses].mean()), 4) if crosses.any() else None,
        "goal_seeking_success_rate_when_line_safe": round(float(success[~crosses].mean()), 4) if (~crosses).any() else None,
        "goal_seeking_depth_break_rate": round(float((ep["outcome"] == DEPTH_BREAK).mean()), 4),
        "oracle_success_rate": round(float((oracle["outcome"] == SUCCESS).mean()), 4),
        "oracle_depth_break_rate": round(float((oracle["outcome"] == DEPTH_BREAK).mean()), 4),
        "oracle_mean_length_steps": round(float(oracle["length"].mean()), 1),
        "max_steps": int(world.cfg.max_steps),
    }
