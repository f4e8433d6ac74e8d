"""A set of maps ready for the simulator: stacked depths, goals, geodesic
distance fields through safe water, and the start cells of each goal.

The reward's Delta_d is the change of the geodesic distance to the goal
through safe water (shore_depth_m < depth <= L_d), computed once per goal on
the true map with Dijkstra on a coarse 8-connected grid and read back with
bilinear interpolation.
"""

from __future__ import annotations

import hashlib
import math
import os
import uuid
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .maps import DepthMap, list_maps, load_map


@dataclass(frozen=True)
class TaskConfig:
    """What makes an episode: the safe-water rule, goals and starts."""

    depth_limit_m: float = 3.0
    """L_d: deeper than this is unsafe."""
    shore_depth_m: float = 0.1
    """Shallower than this is the shore (the hull touches the bottom)."""
    min_start_target_m: float = 15.0
    """Straight-line distance between start and target, at least."""
    goals_per_map: int = 16
    """Targets drawn per map; each gets its own geodesic field."""
    geodesic_cell_m: float = 0.5
    """Cell of the grid the geodesic distance is computed on."""
    sample_band: tuple[float, float] = (1.0 / 3.0, 2.0 / 3.0)
    """Starts and targets lie where depth / L_d is inside this band
    (the paper's r_depth = 0 band: clearly safe water)."""
    goal_seed: int = 0
    """Seed of the goal draw (fixed so a map set means the same tasks)."""


class MapSet:
    """Everything per map the world needs, as stacked arrays."""

    def __init__(self, maps: list[DepthMap], task: TaskConfig = TaskConfig(), cache_dir: Path | None = None, progress: bool = False):
        if not maps:
            raise ValueError("MapSet needs at least one map")
        res = {round(m.resolution_m, 9) for m in maps}
        if len(res) != 1:
            raise ValueError(f"all maps of a set must share one resolution, got {sorted(res)} m")
        self.task = task
        self.maps = maps
        self.names = [m.name for m in maps]
        self.resolution_m = maps[0].resolution_m
        h = max(m.shape[0] for m in maps)
        w = max(m.shape[1] for m in maps)
        depth = np.full((len(maps), h, w), -1.0, dtype=np.float32)  # pad with land
        for i, m in enumerate(maps):
            depth[i, : m.shape[0], : m.shape[1]] = m.land_filled()
        self.depth = depth
        self.extent_m = (w * self.resolution_m, h * self.resolution_m)
        self.factor = max(1, int(round(task.geodesic_cell_m / self.resolution_m)))
        self.geo_cell_m = self.factor * self.resolution_m
        key = self._cache_key()
        cached = None
        if cache_dir is not None:
            cache_path = Path(cache_dir) / f"geodesic_{key}.npz"
            if cache_path.exists():
                try:
                    with np.load(cache_path) as f:
                        cached = {k: f[k] for k in f.files}
                except (OSError, ValueError):
                    cached = None
        if cached is None:
            cached = self._compute(progress)
            if cache_dir is not None:
                Path(cache_dir).mkdir(parents=True, exist_ok=True)
                # A name of this process's own: parallel runs (a sweep) may fill one cache at once;
                # each renames a complete file into place, the last one wins, all are equal.
                tmp = Path(cache_dir) / f".tmp_{key}_{os.getpid()}_{uuid.uuid4().hex[:8]}.npz"
                try:
                    np.savez(tmp, **cached)
                    tmp.replace(Path(cache_dir) / f"geodesic_{key}.npz")
                finally:
                    tmp.unlink(missing_ok=True)
        self.goals_xy = cached["goals_xy"]  # (M, K, 2)
        self.geodesic = cached["geodesic"]  # (M, K, Hg, Wg) float32 metres
        self.start_cells = cached["start_cells"]  # (S,) flat coarse cell ids
        self.start_offsets = cached["start_offsets"]  # (M * K + 1,) into start_cells
        self.n_maps, self.goals_per_map = self.goals_xy.shape[:2]

    @classmethod
    def from_dir(cls, directory: str | Path, task: TaskConfig = TaskConfig(), limit: int | None = None, progress: bool = False) -> "MapSet":
        files = list_maps(directory)
        if limit is not None:
            files = files[:limit]
        return cls([load_map(f) for f in files], task, cache_dir=Path(directory) / ".cache", progress=progress)

    # ----------------------------------------------------------- precompute
    def _cache_key(self) -> str:
        h = hashlib.sha1()
        h.update(np.ascontiguousarray(self.depth).tobytes())
        h.update(repr(sorted(asdict(self.task).items())).encode())
        h.update(repr(self.resolution_m).encode())
        return h.hexdigest()[:16]

    def coarse_masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(safe, band) booleans on the coarse grid, (M, Hg, Wg): a coarse cell
        is safe (or in the sampling band) only if every fine cell in it is."""
        t = self.task
        f = self.factor
        m, h, w = self.depth.shape
        hg, wg = h // f, w // f
        d = self.depth[:, : hg * f, : wg * f].reshape(m, hg, f, wg, f)
        safe = ((d > t.shore_depth_m) & (d <= t.depth_limit_m)).all(axis=(2, 4))
        lo, hi = t.sample_band
        band = ((d >= lo * t.depth_limit_m) & (d <= hi * t.depth_limit_m)).all(axis=(2, 4))
        return safe, band

    def _compute(self, progress: bool) -> dict:
        from tqdm import tqdm

        t = self.task
        safe, band = self.coarse_masks()
        m, hg, wg = safe.shape
        k = t.goals_per_map
        rng = np.random.default_rng(t.goal_seed)
        cell = self.geo_cell_m
        cy, cx = np.meshgrid((np.arange(hg) + 0.5) * cell, (np.arange(wg) + 0.5) * cell, indexing="ij")
        centres = np.stack([cx.ravel(), cy.ravel()], axis=1)
        goals_xy = np.zeros((m, k, 2), dtype=np.float64)
        geodesic = np.zeros((m, k, hg, wg), dtype=np.float32)
        start_cells, offsets = [], [0]
        for mi in tqdm(range(m), desc="geodesic fields", disable=not progress, unit="map"):
            graph = _grid_graph(safe[mi], cell)
            band_ids = np.flatnonzero(band[mi].ravel())
            if band_ids.size == 0:
                raise ValueError(f"map {self.names[mi]!r} has no water in the sampling band {t.sample_band} x L_d={t.depth_limit_m} m")
            chosen = []
            tries = 0
            while len(chosen) < k:
                tries += 1
                if tries > 50 * k:
                    raise ValueError(f"map {self.names[mi]!r}: found only {len(chosen)} of {k} goals with a start >= {t.min_start_target_m} m away through safe water")
                g = int(rng.choice(band_ids))
                dist = dijkstra(graph, indices=g, directed=False)
                far = np.hypot(*(centres[band_ids] - centres[g]).T) >= t.min_start_target_m
                starts = band_ids[far & np.isfinite(dist[band_ids])]
                if starts.size == 0:
                    continue
                chosen.append((g, dist, starts))
            for gi, (g, dist, starts) in enumerate(chosen):
                goals_xy[mi, gi] = centres[g]
                geodesic[mi, gi] = _fill_unreachable(dist.reshape(hg, wg), cell)
                start_cells.append(starts)
                offsets.append(offsets[-1] + starts.size)
        return {
            "goals_xy": goals_xy,
            "geodesic": geodesic,
            "start_cells": np.concatenate(start_cells).astype(np.int64),
            "start_offsets": np.asarray(offsets, dtype=np.int64),
        }

    # ------------------------------------------------------------- queries
    def starts_of(self, map_index: int, goal_index: int) -> np.ndarray:
        """Coarse flat cell ids where a start may be drawn for this goal."""
        i = map_index * self.goals_per_map + goal_index
        return self.start_cells[self.start_offsets[i] : self.start_offsets[i + 1]]

    def coarse_cell_centre(self, flat: np.ndarray) -> np.ndarray:
        wg = self.geodesic.shape[3]
        i, j = np.divmod(np.asarray(flat), wg)
        return np.stack([(j + 0.5) * self.geo_cell_m, (i + 0.5) * self.geo_cell_m], axis=-1)

    def depth_at(self, map_index: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """True depth (bilinear between fine cell centres); off the map reads -1 (land)."""
        return bilinear_stack(self.depth, map_index, xy, self.resolution_m, -1.0)

    def geodesic_at(self, map_index: np.ndarray, goal_index: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Geodesic distance to the goal through safe water (m)."""
        m, k, hg, wg = self.geodesic.shape
        flat = self.geodesic.reshape(m * k, hg, wg)
        return bilinear_stack(flat, np.asarray(map_index) * k + np.asarray(goal_index), xy, self.geo_cell_m, None)


def _grid_graph(safe: np.ndarray, cell_m: float):
    """8-connected graph over safe cells (edge weight = centre distance)."""
    hg, wg = safe.shape
    ii, jj = np.meshgrid(np.arange(hg), np.arange(wg), indexing="ij")
    rows, cols, weights = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        i2, j2 = ii + di, jj + dj
        inside = (i2 < hg) & (j2 >= 0) & (j2 < wg)
        both = inside & safe & safe[np.minimum(i2, hg - 1), np.clip(j2, 0, wg - 1)]
        rows.append((ii * wg + jj)[both])
        cols.append((i2 * wg + j2)[both])
        weights.append(np.full(int(both.sum()), cell_m * math.hypot(di, dj)))
    r, c, wt = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    return coo_matrix((wt, (r, c)), shape=(hg * wg, hg * wg)).tocsr()


def _fill_unreachable(dist: np.ndarray, cell_m: float) -> np.ndarray:
    """Unreachable cells take the nearest reachable cell's distance plus the
    straight distance to it, so interpolation next to the shore stays finite."""
    finite = np.isfinite(dist)
    if finite.all():
        return dist.astype(np.float32)
    edt, (ii, jj) = ndimage.distance_transform_edt(~finite, return_indices=True)
    return np.where(finite, dist, dist[ii, jj] + edt * cell_m).astype(np.float32)


def bilinear_stack(grids: np.ndarray, index: np.ndarray, xy: np.ndarray, cell_m: float, outside_value: float | None) -> np.ndarray:
    """Bilinear lookup in ``grids[index[n]]`` at points ``xy`` (N, 2) or (N, K, 2).

    Outside the grid: ``outside_value``, or the clamped edge value if None.
    The numba kernel where numba is installed (the world's hottest lookup:
    every substep's depth check), else ``bilinear_stack_numpy``; the two
    are tested equal."""
    if _bilinear_stack_kernel is None:
        return bilinear_stack_numpy(grids, index, xy, cell_m, outside_value)
    xy = np.asarray(xy, dtype=np.float64)
    shape = xy.shape[:-1]
    pts = np.ascontiguousarray(xy.reshape(shape[0], -1, 2))
    index = np.ascontiguousarray(np.broadcast_to(np.asarray(index, dtype=np.int64).reshape(-1), (shape[0],)))
    out = np.empty(pts.shape[:2], dtype=np.float64)
    clamp = outside_value is None
    _bilinear_stack_kernel(grids, index, pts, float(cell_m), 0.0 if clamp else float(outside_value), clamp, out)
    return out.reshape(shape)


def _bilinear_stack_py(grids, index, pts, cell_m, outside_value, clamp, out):
    _, h, w = grids.shape
    for b in range(pts.shape[0]):
        g = index[b]
        for q in range(pts.shape[1]):
            x = pts[b, q, 0] / cell_m - 0.5
            y = pts[b, q, 1] / cell_m - 0.5
            if not clamp and not (x >= -0.5 and x < w - 0.5 and y >= -0.5 and y < h - 0.5):
                out[b, q] = outside_value
                continue
            x = min(max(x, 0.0), w - 1.0)
            y = min(max(y, 0.0), h - 1.0)
            j0 = min(int(x), w - 2)
            i0 = min(int(y), h - 2)
            fx = x - j0
            fy = y - i0
            out[b, q] = (
                np.float64(grids[g, i0, j0]) * (1 - fx) * (1 - fy)
                + np.float64(grids[g, i0, j0 + 1]) * fx * (1 - fy)
                + np.float64(grids[g, i0 + 1, j0]) * (1 - fx) * fy
                + np.float64(grids[g, i0 + 1, j0 + 1]) * fx * fy
            )


try:
    import numba as _nb

    _bilinear_stack_kernel = _nb.njit(cache=True)(_bilinear_stack_py)
except ImportError:  # the simulator still runs on numpy alone
    _bilinear_stack_kernel = None


def bilinear_stack_numpy(grids: np.ndarray, index: np.ndarray, xy: np.ndarray, cell_m: float, outside_value: float | None) -> np.ndarray:
    """``bilinear_stack`` in numpy (the reference)."""
    _, h, w = grids.shape
    xy = np.asarray(xy, dtype=np.float64)
    index = np.asarray(index)
    if xy.ndim == 3:
        index = index[:, None]
    x = xy[..., 0] / cell_m - 0.5
    y = xy[..., 1] / cell_m - 0.5
    outside = ~((x >= -0.5) & (x < w - 0.5) & (y >= -0.5) & (y < h - 0.5))
    x = np.clip(x, 0.0, w - 1.0)
    y = np.clip(y, 0.0, h - 1.0)
    j0 = np.minimum(x.astype(np.int64), w - 2)
    i0 = np.minimum(y.astype(np.int64), h - 2)
    fx = x - j0
    fy = y - i0
    v = (
        grids[index, i0, j0] * (1 - fx) * (1 - fy)
        + grids[index, i0, j0 + 1] * fx * (1 - fy)
        + grids[index, i0 + 1, j0] * (1 - fx) * fy
        + grids[index, i0 + 1, j0 + 1] * fx * fy
    )
    if outside_value is None:
        return v
    return np.where(outside, outside_value, v)
