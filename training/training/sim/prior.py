"""Prior charts for the route planner in the simulator, made the way a user
gets them (``evaluate --prior``):

- ``true``: the lake's true map on the belief grid, every cell known (land
  as 0 m, so it is unsafe) -- the upper bound;
- ``surveys:K``: what K earlier missions on the same lake measured. K boats
  fly the evaluated policy on the lake (other starts and targets than the
  evaluation's, no route), each until its episode ends; their beliefs at
  that moment (mean and confidence) are merged as ``companion lake merge``
  merges surveys (confidence-weighted mean, confidence ``1 - prod(1 - c)``).
- ``campaign:K``: the same K missions flown one after another as docs/field.md's
  workflow has a user fly them: mission 1 without a chart, mission j routed
  on the lake memory of missions 1 .. j-1 (and its belief seeded from it).
  Mission j has boat j's start and target of ``surveys:K`` (a boat draws its
  episodes from the world seed plus its index), so the two differ only in
  the routing of the later missions.
"""

from __future__ import annotations

import re

import numpy as np

from .mapset import MapSet
from .world import BoatWorld, spaced_seed


def parse_prior(text: str) -> tuple[str, int]:
    """``none`` / ``true`` / ``surveys:K`` / ``campaign:K`` -> (kind, K)."""
    if text in ("none", "true"):
        return text, 0
    m = re.fullmatch(r"(surveys|campaign):(\d+)", text)
    if not m or int(m.group(2)) < 1:
        raise ValueError(f"--prior: expected none, true, surveys:K or campaign:K with K >= 1, got {text!r}")
    return m.group(1), int(m.group(2))


def true_chart(maps: MapSet, m: int, shape: tuple[int, int], cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Map ``m``'s true depth per belief cell (land and off-map as 0 m), all known."""
    d = maps.maps[m]
    k = int(round(cell_m / d.resolution_m))
    h, w = shape
    fine = np.zeros((h * k, w * k))
    src = np.where(np.isfinite(d.depth) & (d.depth > 0), d.depth, 0.0)[: h * k, : w * k]
    fine[: src.shape[0], : src.shape[1]] = src
    return fine.reshape(h, k, w, k).mean(axis=(1, 3)), np.ones(shape)


def merge_beliefs(means: list[np.ndarray], confs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Surveys of one lake on one grid merged: confidence-weighted mean depth, 1 - prod(1 - c)."""
    c = np.clip(np.stack(confs), 0.0, 1.0)
    mu = np.stack(means)
    weight = c.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        depth = np.where(weight > 0, (c * mu).sum(axis=0) / weight, np.nan)
    return depth, 1.0 - np.prod(1.0 - c, axis=0)


def _fly_surveys(world: BoatWorld, policy_fn) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each boat's belief (mean, confidence) when its first episode ends (or at the step limit)."""
    if world.belief is None:
        raise ValueError(f"--prior surveys/campaign: the policy's variant {world.cfg.variant!r} keeps no belief to survey with")
    world.reset()
    n = world.n
    done = np.zeros(n, dtype=bool)
    means, confs = [None] * n, [None] * n
    for _ in range(world.cfg.max_steps):
        r = world.step(policy_fn(world), auto_reset=False)
        ended = (r.terminated | r.truncated) & ~done
        for b in np.flatnonzero(ended):
            means[b], confs[b] = world.belief.mean[b].astype(np.float64), world.belief.confidence[b].astype(np.float64)
        done |= ended
        if done.all():
            break
    for b in np.flatnonzero(~done):
        means[b], confs[b] = world.belief.mean[b].astype(np.float64), world.belief.confidence[b].astype(np.float64)
    return means, confs


def survey_charts(
    policy_fn, cfg: dict, maps: MapSet, k: int, seed: int = 10_000, progress: bool = False, routed_cfg: dict | None = None
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per map, the merged beliefs of ``k`` missions flown by ``policy_fn`` (``policy(world) -> actions``):
    side by side without a route (``routed_cfg`` None: ``surveys:K``), or one after another,
    each after the first flown in ``routed_cfg`` (the world with its route on) on the merged
    surveys before it (``campaign:K``)."""
    from tqdm import tqdm

    charts = {}
    label = "surveys" if routed_cfg is None else "campaign"
    for m in tqdm(range(maps.n_maps), desc=f"{label} ({k} per lake)", unit="lake", disable=not progress):
        one = MapSet([maps.maps[m]], maps.task)
        if routed_cfg is None:
            means, confs = _fly_surveys(BoatWorld(k, cfg, seed=spaced_seed(seed + m, k), maps=one), policy_fn)
        else:
            means, confs = [], []
            for j in range(k):  # boat j's episode of the side-by-side surveys (world seed + boat index)
                world = BoatWorld(1, cfg if j == 0 else routed_cfg, seed=spaced_seed(seed + m, k) + j, maps=one)
                if j:
                    world.set_charts({0: merge_beliefs(means, confs)})
                mean, conf = _fly_surveys(world, policy_fn)
                means += mean
                confs += conf
        charts[m] = merge_beliefs(means, confs)
    return charts
