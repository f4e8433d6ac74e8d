"""Prior charts for the route planner in the simulator, made the way a user
gets them (``evaluate --prior``):

- ``true``: the lake's true map on the belief grid, every cell known (land
  as 0 m, so it is unsafe) -- the upper bound;
- ``surveys:K``: what K earlier missions on the same lake measured. K boats
  fly the evaluated policy on the lake (other starts and targets than the
  evaluation's, no route), each until its episode ends; their beliefs at
  that moment (mean and confidence) are merged as ``companion lake merge``
  merges surveys (confidence-weighted mean, confidence ``1 - prod(1 - c)``).
"""

from __future__ import annotations

import re

import numpy as np

from .mapset import MapSet
from .world import BoatWorld, spaced_seed


def parse_prior(text: str) -> tuple[str, int]:
    """``none`` / ``true`` / ``surveys:K`` -> (kind, K)."""
    if text in ("none", "true"):
        return text, 0
    m = re.fullmatch(r"surveys:(\d+)", text)
    if not m or int(m.group(1)) < 1:
        raise ValueError(f"--prior: expected none, true or surveys:K with K >= 1, got {text!r}")
    return "surveys", int(m.group(1))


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


def survey_charts(policy_fn, cfg: dict, maps: MapSet, k: int, seed: int = 10_000, progress: bool = False) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per map, the merged beliefs of ``k`` missions flown by ``policy_fn`` (``policy(world) -> actions``)."""
    from tqdm import tqdm

    charts = {}
    for m in tqdm(range(maps.n_maps), desc=f"surveys ({k} per lake)", unit="lake", disable=not progress):
        one = MapSet([maps.maps[m]], maps.task)
        world = BoatWorld(k, cfg, seed=spaced_seed(seed + m, k), maps=one)
        if world.belief is None:
            raise ValueError(f"--prior surveys: the policy's variant {world.cfg.variant!r} keeps no belief to survey with")
        world.reset()
        done = np.zeros(k, dtype=bool)
        means, confs = [None] * k, [None] * k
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
        charts[m] = merge_beliefs(means, confs)
    return charts
