"""Run a fixed number of episodes in a BoatWorld and compute the paper's metrics.

Metrics (paper Sec. IV; Karwowski & Szynkiewicz 2023 for smoothness):

- success rate: episodes that reach the target;
- depth-break rate: episodes ended by depth > L_d or the shore;
- efficiency score: success rate in percent / mean episode length in steps
  (the paper's 76.26 % over ~102 steps gives 0.745);
- velocity smoothness: mean over steps of |Delta u| / Delta t (surge speed, m/s^2);
- heading smoothness: mean over steps of |Delta omega| / Delta t (yaw rate, rad/s^2).
"""

from __future__ import annotations

import math

import numpy as np

from .world import DEPTH_BREAK, SUCCESS, TIMEOUT, BoatWorld


def episode_seed(paired_seed: int, episode: int) -> list[int]:
    """The generator seed of episode ``episode`` of a paired evaluation: its map,
    target, start, heading, randomization and per-step noise come from this
    alone, whichever boat runs it and whatever ran before."""
    return [PAIRED_TAG, int(paired_seed), int(episode)]


PAIRED_TAG = 0x9A1BED  # keeps paired episodes apart from the boats' own seed sequences


def run_episodes(world: BoatWorld, policy, episodes: int, progress: bool = False, paired_seed: int | None = None) -> dict:
    """Run ``episodes`` episodes spread over the world's boats with ``policy(world)``.

    Every started episode is finished and recorded (no bias toward short
    ones). Returns per-episode arrays: outcome, length, map_index, start_xy,
    target_xy, the per-episode sums of |du|/dt and |dr|/dt, the geodesic
    distance to the target (m) at the start and the end, the number of
    steps that took the boat farther from the target (geodesic distance up),
    ``episode``, the episode's number in the order they were started, and
    ``escapes``, how often the world's ``escape`` turned the target.

    ``paired_seed``: episode j is drawn from ``episode_seed(paired_seed, j)``
    instead of the boat's own generator, and the arrays are in episode order,
    so every policy evaluated with the same seed, maps and world meets the
    same episodes (same map, start, target, noise), row for row, however
    many boats run them. Without it (the default) boat i draws its episodes
    in turn from its generator, and which episodes a policy meets depends on
    how soon its boats finish theirs."""
    from tqdm import tqdm

    n = world.n
    paired = paired_seed is not None
    if paired:
        for i in range(n):  # boat i starts episode i; boats beyond the count run unrecorded ones
            world.seed_boat(i, episode_seed(paired_seed, i))
    world.reset()
    number = np.arange(n)  # the episode each boat is running
    dt = world.cfg.dt_s
    rec = {k: [] for k in ("outcome", "length", "map_index", "start_xy", "target_xy", "sum_du", "sum_dr", "start_geodesic_m", "end_geodesic_m", "receding_steps", "episode", "escapes")}
    cur = {"map_index": world.map_index.copy(), "start_xy": world.start_xy.copy(), "target_xy": world.target_xy.copy(), "start_geodesic_m": world.geodesic.copy()}
    sum_du = np.zeros(n)
    sum_dr = np.zeros(n)
    receding = np.zeros(n, dtype=np.int64)
    started = min(n, episodes)
    active = np.arange(n) < episodes
    spare = max(n, episodes)
    bar = tqdm(total=episodes, desc="episodes", disable=not progress, unit="ep")
    finished = 0
    while finished < episodes:
        u0, r0, g0 = world.state.u.copy(), world.state.r.copy(), world.geodesic.copy()
        r = world.step(policy(world), auto_reset=not paired)
        done = r.terminated | r.truncated
        receding += world.last_geodesic > g0 + 1e-9
        # The state of a boat that just reset is its new episode's: take the
        # last step's change from the terminal velocities kept in the world.
        u1 = np.where(done, world.last_u, world.state.u)
        r1 = np.where(done, world.last_r, world.state.r)
        sum_du += np.abs(u1 - u0) / dt
        sum_dr += np.abs(r1 - r0) / dt
        for i in np.flatnonzero(done & active):
            rec["outcome"].append(int(r.outcome[i]))
            rec["length"].append(int(r.episode_length[i]))
            rec["sum_du"].append(sum_du[i])
            rec["sum_dr"].append(sum_dr[i])
            rec["end_geodesic_m"].append(world.last_geodesic[i])
            rec["receding_steps"].append(int(receding[i]))
            rec["episode"].append(int(number[i]))
            rec["escapes"].append(int(world.last_escapes[i]))
            for key in cur:
                rec[key].append(cur[key][i].copy())
            finished += 1
            bar.update(1)
            if started < episodes:
                number[i] = started  # its next episode is recorded
                started += 1
            else:
                active[i] = False
        for i in np.flatnonzero(done & ~active):
            number[i] = spare  # an unrecorded episode, never one a recorded one shares
            spare += 1
        if paired and done.any():
            for i in np.flatnonzero(done):
                world.seed_boat(i, episode_seed(paired_seed, number[i]))
            world.reset(done)
        sum_du[done] = 0.0
        sum_dr[done] = 0.0
        receding[done] = 0
        for key, arr in (("map_index", world.map_index), ("start_xy", world.start_xy), ("target_xy", world.target_xy), ("start_geodesic_m", world.geodesic)):
            cur[key][done] = arr[done]
    bar.close()
    out = {k: np.asarray(v) for k, v in rec.items()}
    if paired:
        order = np.argsort(out["episode"], kind="stable")
        out = {k: v[order] for k, v in out.items()}
    return out


def metrics(ep: dict) -> dict:
    outcome, length = ep["outcome"], ep["length"]
    success = outcome == SUCCESS
    steps = max(int(length.sum()), 1)
    mean_len = float(length.mean())
    return {
        "episodes": int(len(outcome)),
        "success_rate": float(success.mean()),
        "depth_break_rate": float((outcome == DEPTH_BREAK).mean()),
        "efficiency_score": float(100.0 * success.mean() / mean_len) if mean_len > 0 else 0.0,
        "mean_episode_length": mean_len,
        "velocity_smoothness": float(ep["sum_du"].sum() / steps),
        "heading_smoothness": float(ep["sum_dr"].sum() / steps),
        **({"by_outcome": by_outcome(ep), "by_detour": by_detour(ep)} if "receding_steps" in ep else {}),
    }


DETOUR_BINS = (1.0, 1.1, 1.3, 1.6, math.inf)
"""Edges of the ``by_detour`` bins: geodesic over straight-line start-target distance."""


def by_detour(ep: dict) -> list[dict]:
    """Outcome rates by how far the safe path bends from the straight line
    (geodesic / straight-line distance at the start): a policy that only
    fails where it must go around a shore or a hole needs memory, not caution."""
    straight = np.hypot(*(ep["target_xy"] - ep["start_xy"]).T)
    ratio = ep["start_geodesic_m"] / np.maximum(straight, 1e-9)
    rows = []
    for lo, hi in zip(DETOUR_BINS[:-1], DETOUR_BINS[1:]):
        m = (ratio >= lo) & (ratio < hi) if lo > DETOUR_BINS[0] else ratio < hi
        n = int(m.sum())
        rate = (lambda code: float((ep["outcome"][m] == code).mean()) if n else None)  # noqa: E731 (None, not NaN: plain JSON)
        rows.append({"detour_from": lo, "detour_to": hi if math.isfinite(hi) else None, "episodes": n, "success_rate": rate(SUCCESS), "depth_break_rate": rate(DEPTH_BREAK), "timeout_rate": rate(TIMEOUT)})
    return rows


def by_outcome(ep: dict) -> dict:
    """Where the episodes of each ending went: how many, how long, how far the
    target was (geodesic, m) at the start and at the end, and the fraction of
    steps that took the boat farther from it (wandering)."""
    from .world import OUTCOME_NAMES

    out = {}
    for code in np.unique(ep["outcome"]):
        m = ep["outcome"] == code
        out[OUTCOME_NAMES[int(code)]] = {
            "episodes": int(m.sum()),
            "mean_length": float(ep["length"][m].mean()),
            "mean_start_geodesic_m": float(ep["start_geodesic_m"][m].mean()),
            "mean_end_geodesic_m": float(ep["end_geodesic_m"][m].mean()),
            "receding_step_fraction": float(ep["receding_steps"][m].sum() / max(int(ep["length"][m].sum()), 1)),
        }
    return out
