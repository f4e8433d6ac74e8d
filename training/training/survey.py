"""Import an xyz survey CSV (``x,y,depth`` in metres or ``lat,lon,depth``) into the map format.

Depth is positive down. Points are interpolated linearly (Delaunay) onto the
map grid; cells farther than ``max_gap_m`` from every survey point, or
outside the survey's hull, become NaN (unknown, treated as land: the boat
never plans through water nobody measured).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from scipy.interpolate import griddata
from scipy.spatial import cKDTree

from companion.geo import LocalFrame

from .maps import DepthMap

MAX_CELLS = 25_000_000


class SurveyError(ValueError):
    pass


def read_survey_csv(path: str | Path) -> tuple[str, np.ndarray]:
    """(kind, (P, 3) array) with kind "xy" or "latlon"; errors name the line."""
    path = Path(path)
    try:
        f = open(path, newline="")
    except OSError as e:
        raise SurveyError(f"{path}: cannot read ({e.strerror})") from e
    with f:
        reader = csv.reader(f)
        try:
            header = [h.strip().lower() for h in next(reader)]
        except StopIteration:
            raise SurveyError(f"{path}: empty file") from None
        if {"x", "y", "depth"} <= set(header):
            kind, cols = "xy", ("x", "y", "depth")
        elif {"lat", "lon", "depth"} <= set(header):
            kind, cols = "latlon", ("lat", "lon", "depth")
        else:
            raise SurveyError(f"{path}: line 1: header must name x,y,depth or lat,lon,depth; got {','.join(header)}")
        idx = [header.index(c) for c in cols]
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            try:
                vals = [float(row[i]) for i in idx]
            except (IndexError, ValueError):
                raise SurveyError(f"{path}: line {lineno}: expected numbers in columns {','.join(cols)}, got {row!r}") from None
            if not all(math.isfinite(v) for v in vals):
                raise SurveyError(f"{path}: line {lineno}: non-finite value {row!r}")
            rows.append(vals)
    if len(rows) < 3:
        raise SurveyError(f"{path}: need at least 3 survey points, found {len(rows)}")
    return kind, np.asarray(rows, dtype=np.float64)


def import_survey(path: str | Path, resolution_m: float = 0.1, margin_m: float = 2.0, max_gap_m: float = 2.0, name: str | None = None) -> DepthMap:
    if not resolution_m > 0:
        raise SurveyError("resolution_m must be > 0")
    kind, pts = read_survey_csv(path)
    origin_lat = origin_lon = None
    if kind == "latlon":
        lat, lon = pts[:, 0], pts[:, 1]
        if (np.abs(lat) > 90).any() or (np.abs(lon) > 180).any():
            raise SurveyError(f"{path}: latitude/longitude out of range")
        frame = LocalFrame(float(lat.min()), float(lon.min()))
        x, y = frame.to_xy(lat, lon)
    else:
        x, y = pts[:, 0], pts[:, 1]
    depth = pts[:, 2]
    x0, y0 = x.min() - margin_m, y.min() - margin_m
    x, y = x - x0, y - y0
    w = int(math.ceil((x.max() + margin_m) / resolution_m))
    h = int(math.ceil((y.max() + margin_m) / resolution_m))
    if w * h > MAX_CELLS:
        raise SurveyError(f"{path}: a {w} x {h} grid at {resolution_m} m is too large; use a coarser --resolution")
    if kind == "latlon":
        origin_lat, origin_lon = frame.to_latlon(x0, y0)
        origin_lat, origin_lon = float(origin_lat), float(origin_lon)
    gx, gy = np.meshgrid((np.arange(w) + 0.5) * resolution_m, (np.arange(h) + 0.5) * resolution_m)
    grid = griddata(np.stack([x, y], 1), depth, (gx, gy), method="linear")
    gap, _ = cKDTree(np.stack([x, y], 1)).query(np.stack([gx.ravel(), gy.ravel()], 1), distance_upper_bound=max_gap_m)
    grid[np.isinf(gap).reshape(h, w)] = np.nan
    return DepthMap(depth=grid.astype(np.float32), resolution_m=resolution_m, name=name or Path(path).stem, origin_lat=origin_lat, origin_lon=origin_lon)
