"""Import an xyz survey CSV (``x,y,depth`` in metres or ``lat,lon,depth``) into the map format,
or a map made by ``companion survey`` (``.npz``: every known cell is a survey point).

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
    try:
        return _read_csv(path, f)
    except UnicodeDecodeError:
        raise SurveyError(f"{path}: not a text CSV (x,y,depth or lat,lon,depth) nor a map (.npz)") from None
    finally:
        f.close()


def _read_csv(path: Path, f) -> tuple[str, np.ndarray]:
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


def read_survey_map(path: str | Path) -> tuple[str, np.ndarray]:
    """A map file (``companion survey`` output, or any map in the project's
    format) as survey points: one per cell with a depth, at the cell's centre;
    in latitude/longitude if the map says where its corner is."""
    from companion.priormap import PriorMapError, load_prior_map

    try:
        m = load_prior_map(path)
    except PriorMapError as e:
        raise SurveyError(str(e)) from None
    i, j = np.nonzero(np.isfinite(m.depth) & (m.depth > 0))
    if len(i) < 3:
        raise SurveyError(f"{path}: need at least 3 cells with a depth, found {len(i)}")
    x, y = (j + 0.5) * m.resolution_m, (i + 0.5) * m.resolution_m
    if m.origin is None:
        return "xy", np.stack([x, y, m.depth[i, j]], axis=1)
    lat, lon = LocalFrame(*m.origin).to_latlon(x, y)
    return "latlon", np.stack([lat, lon, m.depth[i, j]], axis=1)


def read_survey(path: str | Path) -> tuple[str, np.ndarray]:
    """An xyz CSV or a map file, told apart by their first bytes (a map is a zip archive)."""
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        raise SurveyError(f"{path}: cannot read ({e.strerror})") from e
    return read_survey_map(path) if magic.startswith(b"PK") else read_survey_csv(path)


def import_survey(path: str | Path, resolution_m: float = 0.1, margin_m: float = 2.0, max_gap_m: float = 2.0, name: str | None = None) -> DepthMap:
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise SurveyError(f"--resolution must be a number > 0 (metres per cell), got {resolution_m}")
    if not (math.isfinite(margin_m) and margin_m >= 0):
        raise SurveyError(f"--margin must be a number >= 0 (m), got {margin_m}")
    if not (math.isfinite(max_gap_m) and max_gap_m > 0):
        raise SurveyError(f"--max-gap must be a number > 0 (m), got {max_gap_m}")
    kind, pts = read_survey(path)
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
    with np.errstate(over="ignore"):
        w_m, h_m = (x.max() + margin_m) / resolution_m, (y.max() + margin_m) / resolution_m
    if not (math.isfinite(w_m) and math.isfinite(h_m)) or w_m * h_m > MAX_CELLS:  # e.g. one point at 1e308 m
        raise SurveyError(f"{path}: the points span {x.max():.3g} x {y.max():.3g} m: too large a grid at {resolution_m} m (at most {MAX_CELLS:,} cells); check for a stray point or use a coarser --resolution")
    w, h = int(math.ceil(w_m)), int(math.ceil(h_m))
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
