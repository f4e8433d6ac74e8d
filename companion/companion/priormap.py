"""A mission's prior map (``prior_map:``): a depth map of the lake in the
mission's own frame, e.g. what ``companion survey`` made of an earlier run.

It is read and checked once, here, by ``companion check`` and ``companion
run`` alike, so a file the run could not use is refused before the boat
moves, with a line naming what is wrong. The format is the project's map
format (ARCHITECTURE.md): ``.npz`` with ``depth`` (metres, positive down;
NaN or <= 0 where there is land or nothing is known), ``resolution_m`` and
optionally ``origin_lat`` / ``origin_lon`` of its lower-left corner.
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class PriorMapError(ValueError):
    pass


@dataclass(frozen=True)
class PriorMap:
    depth: np.ndarray
    """(H, W) float64, metres."""
    resolution_m: float
    origin: tuple[float, float] | None
    """(lat, lon) of the lower-left corner, if the file says."""
    confidence: np.ndarray | None = None
    """(H, W) in [0, 1], how well each cell is known, if the file says
    (``companion survey`` and ``companion lake merge`` write it)."""

    def depth_at(self, xy: tuple[float, float]) -> float:
        """The map's depth in the cell holding ``xy`` (NaN off the map)."""
        j, i = int(math.floor(xy[0] / self.resolution_m)), int(math.floor(xy[1] / self.resolution_m))
        h, w = self.depth.shape
        return float(self.depth[i, j]) if 0 <= i < h and 0 <= j < w else float("nan")


def load_prior_map(path: str | Path) -> PriorMap:
    """The map, or PriorMapError with one sentence on what is wrong."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            keys = set(f.files)
            missing = [k for k in ("depth", "resolution_m") if k not in keys]
            if missing:
                raise PriorMapError(f"{path}: not a depth map: no {' or '.join(missing)} in it (it holds {', '.join(sorted(keys)) or 'nothing'}; a map from `companion survey` or `tools/import_survey.py` has both)")
            depth = np.asarray(f["depth"])
            res = np.asarray(f["resolution_m"])
            origin = None
            if "origin_lat" in keys and "origin_lon" in keys:
                origin = (float(f["origin_lat"]), float(f["origin_lon"]))
            confidence = np.asarray(f["confidence"], dtype=np.float64) if "confidence" in keys else None
    except PriorMapError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise PriorMapError(f"{path}: not a readable .npz depth map ({type(e).__name__}: {e})") from None
    if depth.ndim != 2 or min(depth.shape) < 1 or not np.issubdtype(depth.dtype, np.number):
        raise PriorMapError(f"{path}: depth must be a 2-D array of numbers, got shape {depth.shape} of {depth.dtype}")
    if res.size != 1 or not np.issubdtype(res.dtype, np.number) or not (math.isfinite(float(res)) and float(res) > 0):
        raise PriorMapError(f"{path}: resolution_m must be one number > 0 (metres per cell), got {res.tolist()!r}")
    if origin is not None and not (-90 <= origin[0] <= 90 and -180 <= origin[1] <= 180):
        raise PriorMapError(f"{path}: origin_lat/origin_lon ({origin[0]}, {origin[1]}) are not a latitude and longitude")
    if confidence is not None and confidence.shape != depth.shape:
        raise PriorMapError(f"{path}: confidence has shape {confidence.shape}, depth {depth.shape}: they must match")
    return PriorMap(depth.astype(np.float64), float(res), origin, confidence)


def prior_map_problems(path: Path, frame, belief_cell_m: float | None, target_xy, shallow_m: float | None) -> list[str]:
    """What keeps a mission from using the prior map at ``path``, one line each
    (``frame``: the mission's LocalFrame, or None if it did not parse)."""
    try:
        prior = load_prior_map(path)
    except PriorMapError as e:
        return [f"prior_map: {e}"]
    problems = []
    if belief_cell_m is not None:
        factor = belief_cell_m / prior.resolution_m
        if round(factor) < 1 or abs(factor - round(factor)) > 1e-6:
            problems.append(f"prior_map: its resolution_m {prior.resolution_m:g} m must divide the belief's cell ({belief_cell_m:g} m): e.g. 0.1, 0.25, 0.5 or 1")
    if frame is not None and prior.origin is not None:
        dx, dy = frame.to_xy(*prior.origin)
        off = math.hypot(float(dx), float(dy))
        if off > max(0.5, prior.resolution_m):
            problems.append(
                f"prior_map: its origin ({prior.origin[0]:.7f}, {prior.origin[1]:.7f}) lies {off:.1f} m from the mission's origin: "
                "the map must be in the mission's frame (a survey of a mission with the same origin)"
            )
    if target_xy is not None and not problems:
        z = prior.depth_at(target_xy)
        if math.isfinite(z) and z <= (shallow_m or 0.0):
            where = "on land" if z <= 0 else f"in {z:.2f} m of water, shallower than shallow_limit_m ({shallow_m:g} m)"
            problems.append(f"target: ({target_xy[0]:.1f}, {target_xy[1]:.1f}) m is {where} in the prior map")
    return problems
