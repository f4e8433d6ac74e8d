"""Random lakes (the paper's depth maps) and the ``.npz`` map format.

A map file is ``.npz`` with ``depth`` (float32 (H, W), metres, positive down;
land is NaN or <= 0), ``resolution_m`` and optionally ``origin_lat``,
``origin_lon`` (lower-left corner) and ``name``. Row ``i`` runs along y
(north), column ``j`` along x (east); cell centres at ``((j+.5)r, (i+.5)r)``.

The generator follows the paper (randomized shoreline, radial depth
gradients, noise and filtering) and adds what makes the straight line to a
target unsafe: shallow shelves along the shore, a central basin and extra
holes deeper than the limit, bays and islands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

TRAIN_SEED_BASE = 1_000
VAL_SEED_BASE = 500_000  # held-out maps for evaluation during training
TEST_SEED_BASE = 900_000  # the unseen maps of the tables; disjoint from both


@dataclass
class DepthMap:
    depth: np.ndarray  # float32 (H, W), metres positive down; land NaN or <= 0
    resolution_m: float
    name: str = ""
    origin_lat: float | None = None
    origin_lon: float | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth.shape  # type: ignore[return-value]

    @property
    def extent_m(self) -> tuple[float, float]:
        """(width along x, height along y) in metres."""
        h, w = self.shape
        return w * self.resolution_m, h * self.resolution_m

    def land_filled(self) -> np.ndarray:
        """Depth with NaN (land) replaced by -1 m, for interpolation."""
        return np.where(np.isfinite(self.depth), self.depth, -1.0).astype(np.float32)

    def save(self, path: str | Path) -> None:
        extra = {}
        if self.origin_lat is not None and self.origin_lon is not None:
            extra = {"origin_lat": np.float64(self.origin_lat), "origin_lon": np.float64(self.origin_lon)}
        from companion.atomic import atomic_path

        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, depth=self.depth.astype(np.float32), resolution_m=np.float64(self.resolution_m), name=np.str_(self.name), **extra)


class MapFormatError(ValueError):
    pass


def load_map(path: str | Path) -> DepthMap:
    """Read one map file, with errors that name the file and what is wrong."""
    import zipfile

    path = Path(path)
    try:
        with open(path, "rb") as f:
            if f.read(2) != b"PK":  # np.load would call it "pickled data"
                raise MapFormatError(f"{path}: not a .npz map (not a zip archive; maps come from generate-maps, import-survey or `companion survey`)")
        with np.load(path, allow_pickle=False) as f:
            keys = set(f.files)
            if "depth" not in keys or "resolution_m" not in keys:
                raise MapFormatError(f"{path}: a map needs 'depth' and 'resolution_m', found {sorted(keys)}")
            depth = np.asarray(f["depth"], dtype=np.float32)
            res = float(f["resolution_m"])
            name = str(f["name"]) if "name" in keys else path.stem
            lat = float(f["origin_lat"]) if "origin_lat" in keys else None
            lon = float(f["origin_lon"]) if "origin_lon" in keys else None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        if isinstance(e, MapFormatError):
            raise
        raise MapFormatError(f"{path}: not a readable .npz map ({e})") from e
    if depth.ndim != 2 or min(depth.shape) < 2:
        raise MapFormatError(f"{path}: 'depth' must be a 2-D array of at least 2x2, got shape {depth.shape}")
    if not (res > 0 and math.isfinite(res)):
        raise MapFormatError(f"{path}: 'resolution_m' must be a positive number, got {res}")
    if np.isinf(depth).any():
        raise MapFormatError(f"{path}: 'depth' holds infinities; use NaN for land")
    return DepthMap(depth=depth, resolution_m=res, name=name, origin_lat=lat, origin_lon=lon)


def list_maps(directory: str | Path) -> list[Path]:
    files = sorted(Path(directory).glob("*.npz"))
    if not files:
        raise FileNotFoundError(f"no .npz maps in {directory}; run `python -m training generate-maps` first")
    return files


# --------------------------------------------------------------------------- generator
@dataclass(frozen=True)
class LakeConfig:
    """Knobs of the lake generator (defaults make the paper-sized task)."""

    size_m: float = 50.0
    resolution_m: float = 0.1
    depth_limit_m: float = 3.0
    """L_d: the basins are made deeper than this."""
    mean_radius_m: tuple[float, float] = (18.0, 22.5)
    shelf_depth_m: tuple[float, float] = (1.1, 1.9)
    """Depth of the shallow shelf along the shore (inside the safe band)."""
    max_depth_m: tuple[float, float] = (4.0, 6.5)
    bays: tuple[int, int] = (1, 3)
    islands: tuple[int, int] = (0, 2)
    holes: tuple[int, int] = (1, 3)


def lake_config_with(overrides: dict, base: LakeConfig = LakeConfig()) -> LakeConfig:
    """``base`` with some fields replaced, checked: a (low, high) range as two numbers with
    low <= high (whole numbers for the counts), a scalar as a positive number. ValueError
    names the field and what it wanted."""
    import dataclasses

    fields = {f.name: f for f in dataclasses.fields(LakeConfig)}
    changes = {}
    for key, value in overrides.items():
        if key not in fields:
            raise ValueError(f"{key!r} is not a lake-generator field; choose from {', '.join(fields)}")
        current = getattr(base, key)
        if isinstance(current, tuple):
            counts = isinstance(current[0], int)
            ok = isinstance(value, (list, tuple)) and len(value) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
            if ok and counts:
                ok = all(float(v).is_integer() and v >= 0 for v in value)
            if not ok or value[0] > value[1]:
                kind = "whole numbers >= 0" if counts else "numbers"
                raise ValueError(f"{key}: expected [low, high], two {kind} with low <= high, e.g. {key}={list(current)}; got {value!r}")
            changes[key] = tuple(int(v) for v in value) if counts else tuple(float(v) for v in value)
        else:
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                raise ValueError(f"{key}: expected a number > 0, e.g. {key}={current}; got {value!r}")
            changes[key] = float(value)
    return dataclasses.replace(base, **changes)


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def generate_lake(seed: int, cfg: LakeConfig = LakeConfig()) -> DepthMap:
    """One random lake, fully determined by ``seed``."""
    rng = np.random.default_rng(seed)
    n = int(round(cfg.size_m / cfg.resolution_m))
    coords = (np.arange(n) + 0.5) * cfg.resolution_m
    x, y = np.meshgrid(coords, coords)  # x along columns, y along rows
    half = cfg.size_m / 2
    cx, cy = half + rng.uniform(-2.5, 2.5), half + rng.uniform(-2.5, 2.5)
    dx, dy = x - cx, y - cy
    r = np.hypot(dx, dy)
    theta = np.arctan2(dy, dx)

    # Shoreline: a wobbly circle with bays cut into it.
    r0 = rng.uniform(*cfg.mean_radius_m)
    shore = np.ones_like(theta)
    for k in range(2, 8):
        shore += rng.normal(0.0, 0.07 / k**0.6) * np.cos(k * theta + rng.uniform(0, 2 * np.pi))
    shore *= r0
    for _ in range(rng.integers(cfg.bays[0], cfg.bays[1] + 1)):
        centre = rng.uniform(-np.pi, np.pi)
        width = rng.uniform(0.12, 0.3)
        dtheta = np.angle(np.exp(1j * (theta - centre)))
        shore -= rng.uniform(4.0, 9.0) * np.exp(-0.5 * (dtheta / width) ** 2)
    # Keep the whole lake inside the map.
    shore = np.minimum(shore, _box_radius(theta, cx, cy, cfg.size_m) - 0.8)
    rho = r / shore  # 0 at the centre, 1 on the shore

    # Radial profile: a shelf in the safe band, then a drop to a basin below L_d.
    s = 1.0 - rho  # 0 at the shore, 1 at the centre
    shelf = rng.uniform(*cfg.shelf_depth_m)
    deep = rng.uniform(*cfg.max_depth_m)
    shelf_w = rng.uniform(0.06, 0.16)
    drop0 = rng.uniform(0.22, 0.42)
    drop1 = drop0 + rng.uniform(0.12, 0.3)
    depth = shelf * _smoothstep(0.0, shelf_w, s) + (deep - shelf) * _smoothstep(drop0, drop1, s)
    # Land rises beyond the shore (1 m per m).
    depth = np.where(s < 0, s * shore, depth)

    # Extra holes deeper than the limit, off the centre.
    for _ in range(rng.integers(cfg.holes[0], cfg.holes[1] + 1)):
        a = rng.uniform(-np.pi, np.pi)
        rr = rng.uniform(0.35, 0.7) * r0
        hx, hy = cx + rr * np.cos(a), cy + rr * np.sin(a)
        sig = rng.uniform(2.0, 4.0)
        depth += rng.uniform(1.5, 3.5) * np.exp(-((x - hx) ** 2 + (y - hy) ** 2) / (2 * sig**2)) * (s > 0)
    # Islands: bumps that break the surface.
    for _ in range(rng.integers(cfg.islands[0], cfg.islands[1] + 1)):
        a = rng.uniform(-np.pi, np.pi)
        rr = rng.uniform(0.25, 0.65) * r0
        ix, iy = cx + rr * np.cos(a), cy + rr * np.sin(a)
        sig = rng.uniform(1.5, 3.0)
        local = float(np.interp(1.0 - rr / r0, [0, 1], [shelf, deep]))
        depth -= (local + rng.uniform(1.5, 3.0)) * np.exp(-((x - ix) ** 2 + (y - iy) ** 2) / (2 * sig**2))

    # Noise at two scales, then the paper's filtering.
    for sigma_m, amp in ((4.0, 0.35), (1.2, 0.12)):
        field = ndimage.gaussian_filter(rng.normal(size=(n, n)), sigma_m / cfg.resolution_m, mode="reflect")
        depth += amp * field / (field.std() + 1e-12)
    depth = ndimage.gaussian_filter(depth, 0.3 / cfg.resolution_m, mode="nearest")
    # The map's border is always land: a boat leaves the lake only over the shore.
    edge = int(round(0.5 / cfg.resolution_m))
    border = np.ones_like(depth, dtype=bool)
    border[edge:-edge, edge:-edge] = False
    depth[border] = np.minimum(depth[border], -0.5)
    return DepthMap(depth=depth.astype(np.float32), resolution_m=cfg.resolution_m, name=f"lake_{seed}")


def _box_radius(theta: np.ndarray, cx: float, cy: float, size: float) -> np.ndarray:
    """Distance from (cx, cy) to the map's border along each direction."""
    c, s = np.cos(theta), np.sin(theta)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (size - cx) / c, np.where(c < 0, -cx / c, np.inf))
        ty = np.where(s > 0, (size - cy) / s, np.where(s < 0, -cy / s, np.inf))
    return np.minimum(tx, ty)


def map_seeds(split: str, count: int) -> list[int]:
    base = {"train": TRAIN_SEED_BASE, "val": VAL_SEED_BASE, "test": TEST_SEED_BASE}[split]
    return [base + i for i in range(count)]


# --------------------------------------------------------------------------- pictures
def plot_map(dmap: DepthMap, path: str | Path, depth_limit_m: float, title: str | None = None, ax=None):
    """PNG of a map: depth colours, the shoreline (black) and the L_d contour (red dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(5, 5), dpi=100)
    w, h = dmap.extent_m
    d = dmap.depth.astype(np.float64)
    water = np.where(np.isfinite(d) & (d > 0), d, np.nan)
    im = ax.imshow(water, origin="lower", extent=(0, w, 0, h), cmap="Blues", vmin=0, vmax=max(depth_limit_m * 2, 1e-3))
    filled = np.where(np.isfinite(d), d, -1.0)
    ax.contour(filled, levels=[0.0], colors="k", linewidths=1.2, extent=(0, w, 0, h), origin="lower")
    ax.contour(filled, levels=[depth_limit_m], colors="r", linewidths=1.0, linestyles="--", extent=(0, w, 0, h), origin="lower")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or dmap.name)
    if own:
        fig.colorbar(im, ax=ax, label="depth (m)", shrink=0.8)
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
    return ax


def generate_maps(
    out_dir: str | Path,
    split: str,
    count: int,
    cfg: LakeConfig = LakeConfig(),
    png: bool = True,
    progress: bool = True,
) -> list[Path]:
    """Write ``count`` lakes of ``split`` ("train", "val" or "test") as .npz (+ PNG)."""
    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in tqdm(map_seeds(split, count), desc=f"{split} maps", disable=not progress, unit="map"):
        path = out / f"lake_{seed}.npz"
        dmap = generate_lake(seed, cfg)
        dmap.save(path)
        if png:
            plot_map(dmap, path.with_suffix(".png"), cfg.depth_limit_m)
        paths.append(path)
    return paths
