"""Lake memory: what earlier missions and surveys of one lake know, merged
into one prior map for the next mission.

    companion lake merge RUN1.npz RUN2.npz survey.npz --out lake.npz
    companion lake show lake.npz --png coverage.png

Inputs are maps in the project's format (``companion survey`` output, which
carries the belief's ``confidence``, or ``python -m training import-survey``
output, whose known cells count as measured: confidence 1). They are placed
on one grid in the first map's local frame, each by its own corner
(``origin_lat`` / ``origin_lon``; a map without one must lie in the first
map's frame already), at the finest resolution among them. Per cell the
merged depth is the confidence-weighted mean of the maps that know it, and
the confidence is ``1 - prod(1 - c_i)``: two half-known surveys make a
three-quarters-known cell, never more than one.

The output is a map file (``depth`` NaN where nothing is known,
``resolution_m``, the first map's corner) with ``confidence`` and
``sources`` (how many maps knew each cell), so it works as a mission's
``prior_map:`` and as a route planner's chart (``companion.route``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .geo import LocalFrame
from .priormap import PriorMapError, load_prior_map


class LakeMemoryError(ValueError):
    pass


@dataclass(frozen=True)
class LakeMap:
    depth: np.ndarray
    """(H, W) metres, NaN where nothing is known."""
    confidence: np.ndarray
    """(H, W) in [0, 1]: how well each cell is known (0: not at all)."""
    sources: np.ndarray
    """(H, W) int: how many of the merged maps knew the cell."""
    resolution_m: float
    origin: tuple[float, float] | None

    def save(self, path: str | Path) -> None:
        from .atomic import atomic_path

        extra = {} if self.origin is None else {"origin_lat": np.float64(self.origin[0]), "origin_lon": np.float64(self.origin[1])}
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(
                tmp,
                depth=self.depth.astype(np.float32),
                confidence=self.confidence.astype(np.float32),
                sources=self.sources.astype(np.int16),
                resolution_m=np.float64(self.resolution_m),
                name=np.str_("lake memory"),
                **extra,
            )


def read_known(path: str | Path) -> tuple[np.ndarray, np.ndarray, float, tuple[float, float] | None]:
    """(depth, confidence, resolution, origin) of one map: a survey's own
    confidence where it has one, else 1 on every cell with a depth."""
    try:
        m = load_prior_map(path)
    except PriorMapError as e:
        raise LakeMemoryError(str(e)) from None
    depth = np.where(np.isfinite(m.depth) & (m.depth > 0), m.depth, np.nan)
    conf = m.confidence if m.confidence is not None else np.isfinite(depth).astype(np.float64)
    conf = np.where(np.isfinite(depth), np.clip(np.nan_to_num(conf), 0.0, 1.0), 0.0)
    return depth, conf, m.resolution_m, m.origin


def merge_maps(paths: list[str | Path]) -> LakeMap:
    if not paths:
        raise LakeMemoryError("lake memory: give at least one map to merge")
    maps = [read_known(p) for p in paths]
    res = min(m[2] for m in maps)
    origin = maps[0][3]
    frame = LocalFrame(*origin) if origin is not None else None
    placed = []  # (depth, conf, row offset, col offset, cell factor) on the common grid
    for path, (depth, conf, r, o) in zip(paths, maps):
        k = r / res
        if abs(k - round(k)) > 1e-6:
            raise LakeMemoryError(f"{path}: its resolution {r:g} m is not a multiple of the finest map's {res:g} m; resample it with `python -m training import-survey --resolution {res:g}`")
        k = int(round(k))
        dx = dy = 0.0
        if o is not None and frame is not None:
            dx, dy = (float(v) for v in frame.to_xy(*o))
        elif (o is None) != (frame is None):
            raise LakeMemoryError(f"{path}: {'no' if o is None else 'a'} corner (origin_lat/origin_lon) where the first map has {'one' if o is None else 'none'}: the maps cannot be placed in one frame")
        placed.append((depth, conf, int(round(dy / res)), int(round(dx / res)), k, path))
    lo_i = min(p[2] for p in placed)
    lo_j = min(p[3] for p in placed)
    hi_i = max(p[2] + p[0].shape[0] * p[4] for p in placed)
    hi_j = max(p[3] + p[0].shape[1] * p[4] for p in placed)
    h, w = hi_i - lo_i, hi_j - lo_j
    if h * w > 25_000_000:
        raise LakeMemoryError(f"lake memory: the maps span {w * res:.0f} x {h * res:.0f} m at {res:g} m: too large a grid; are they of one lake?")
    weight = np.zeros((h, w))
    weighted = np.zeros((h, w))
    unknown = np.ones((h, w))
    sources = np.zeros((h, w), dtype=np.int64)
    for depth, conf, di, dj, k, _ in placed:
        d = np.kron(np.nan_to_num(depth), np.ones((k, k)))
        c = np.kron(conf, np.ones((k, k)))
        sl = (slice(di - lo_i, di - lo_i + d.shape[0]), slice(dj - lo_j, dj - lo_j + d.shape[1]))
        weight[sl] += c
        weighted[sl] += c * d
        unknown[sl] *= 1.0 - c
        sources[sl] += c > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        merged = np.where(weight > 0, weighted / weight, np.nan)
    if frame is not None and (lo_i or lo_j):  # the first map's corner moved: the grid's own corner
        lat, lon = frame.to_latlon(lo_j * res, lo_i * res)
        origin = (float(lat), float(lon))
    if not np.isfinite(merged).any():
        raise LakeMemoryError("lake memory: none of the maps knows any cell")
    return LakeMap(merged, 1.0 - unknown, sources, res, origin)


def coverage_png(lake: LakeMap, path: str | Path, depth_limit_m: float = 3.0) -> Path:
    """Depth and confidence side by side, for a person deciding whether a route may rely on it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h, w = lake.depth.shape
    ext = (0, w * lake.resolution_m, 0, h * lake.resolution_m)
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5), dpi=100)
    im = a.imshow(lake.depth, origin="lower", extent=ext, cmap="Blues", vmin=0, vmax=2 * depth_limit_m)
    a.contour(np.where(np.isfinite(lake.depth), lake.depth, 0), levels=[depth_limit_m], origin="lower", extent=ext, colors="r", linewidths=0.8)
    fig.colorbar(im, ax=a, label="depth (m); red: L_d", shrink=0.8)
    a.set_title("merged depth")
    im = b.imshow(lake.confidence, origin="lower", extent=ext, cmap="viridis", vmin=0, vmax=1)
    fig.colorbar(im, ax=b, label="how well known (confidence)", shrink=0.8)
    known = float((lake.confidence >= 0.5).mean())
    b.set_title(f"coverage: {100 * known:.0f} % of cells known >= 0.5, up to {int(lake.sources.max())} maps")
    for ax in (a, b):
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def summary(lake: LakeMap) -> dict:
    return {
        "shape": list(lake.depth.shape),
        "resolution_m": lake.resolution_m,
        "origin": list(lake.origin) if lake.origin else None,
        "known_cells": int(np.isfinite(lake.depth).sum()),
        "cells_known_at_least_0.5": int((lake.confidence >= 0.5).sum()),
        "max_sources": int(lake.sources.max()),
        "depth_range_m": [round(float(np.nanmin(lake.depth)), 3), round(float(np.nanmax(lake.depth)), 3)] if np.isfinite(lake.depth).any() else None,
    }


def load_lake_map(path: str | Path) -> LakeMap:
    depth, conf, res, origin = read_known(path)
    with np.load(path, allow_pickle=False) as f:
        sources = np.asarray(f["sources"]) if "sources" in f.files else (conf > 0).astype(np.int64)
    return LakeMap(depth, conf, sources, res, origin)

