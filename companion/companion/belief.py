"""Localized GP belief of the bathymetry, batched over N boats (numpy only).

This is the reference implementation of the contract in ARCHITECTURE.md and
the paper's Eq. (GP), Eq. (proxy) and the gradient-based extrapolation. The
companion runs it with N = 1; training runs it (or its JIT twin in
``training.sim.fast_belief``, tested equal to this) with N in the hundreds.

Units: metres everywhere. The belief grid has square cells of
``cell_size_m`` (default 1 m); the length-scale is 1 m (the paper's "3.0"
has no units; a feature study chose 1 m, see ``BeliefConfig.lengthscale_m``).
Depth is positive down.

Grid convention: cell ``(i, j)`` (row ``i`` along y, column ``j`` along x)
has its centre at ``((j + 0.5) * cell_size_m, (i + 0.5) * cell_size_m)`` in
the map frame (origin at the map's lower-left corner, x east, y north).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


EXTRAPOLATION_HISTORY = 16
"""Readings each boat keeps for ``extrapolation_baseline_m`` (16 steps: 3.2 s)."""


@dataclass(frozen=True)
class BeliefConfig:
    """Settings of the localized GP belief (paper defaults)."""

    cell_size_m: float = 1.0
    """Side of a belief cell in metres."""
    lengthscale_m: float = 1.0
    """RBF length-scale in metres. The paper gives "3.0" without units; 3 m
    (this project's setting until 2026-12) leaves the forward gradient feature
    near zero (the readings behind the boat and the pseudo-observations ahead
    balance at the boat); 1 m lets the extrapolation show the slope ahead
    (docs/training.md "The belief's features"). ``lengthscale_m: 3`` is the
    earlier reading."""
    sigma_sbes_m: float = 0.1
    """Standard deviation of one echosounder reading in metres."""
    prior_mean_m: float = 1.5
    """Prior depth of every cell before any reading, metres."""
    prior_var: float = 1.0
    """Prior variance of every cell, m^2."""
    delta: float = 0.01
    """A reading updates only cells with kernel value k > delta (paper: 0.01)."""
    extrapolation: bool = True
    """Apply the gradient-based pseudo-observation ahead of the boat."""
    extrapolation_step_m: float = 1.5
    """Distance ahead of the boat of the pseudo-observation (paper's Delta s; 2 m
    until 2026-12-18 evening: 1.5 m with the 0.3 m baseline keeps the forward and
    lateral features' correlation with the true slopes at or above 0.5 under the
    shipped policy and under 5 cm GNSS noise, where 2 m and the one-step
    baseline fell to 0.43 and 0.34; docs/training.md "The belief's features")."""
    extrapolation_confidence: float = 0.5
    """Confidence given to the pseudo-observation's cell (paper's alpha < 1)."""
    min_extrapolation_move_m: float = 0.05
    """No extrapolation when the boat moved less than this since its previous
    reading: the finite-difference slope would be dominated by sensor noise."""
    extrapolation_baseline_m: float = 0.3
    """0: the slope and direction of travel come from the previous reading (the
    paper; the default until 2026-12-18 evening). More: from the newest of the last ``EXTRAPOLATION_HISTORY`` readings
    at least this far away (no extrapolation while none is). Echosounder and
    GNSS noise enter the slope divided by the baseline: over one 0.2 s step at
    1 m/s (0.2 m) 2 cm of noise is a slope error of 0.14; over 1 m, of 0.03."""

    def __post_init__(self) -> None:
        problems = []
        if not self.cell_size_m > 0:
            problems.append("cell_size_m must be > 0")
        if not self.lengthscale_m > 0:
            problems.append("lengthscale_m must be > 0")
        if not self.sigma_sbes_m > 0:
            problems.append("sigma_sbes_m must be > 0")
        if not self.prior_var > 0:
            problems.append("prior_var must be > 0")
        if not 0 < self.delta < 1:
            problems.append("delta must be in (0, 1)")
        if not 0 <= self.extrapolation_confidence < 1:
            problems.append("extrapolation_confidence must be in [0, 1)")
        if not self.extrapolation_step_m > 0:
            problems.append("extrapolation_step_m must be > 0")
        if not self.extrapolation_baseline_m >= 0:
            problems.append("extrapolation_baseline_m must be >= 0")
        if problems:
            raise ValueError("BeliefConfig: " + "; ".join(problems))

    @property
    def radius_m(self) -> float:
        """Distance at which the kernel falls to ``delta``."""
        return self.lengthscale_m * math.sqrt(2.0 * math.log(1.0 / self.delta))

    @property
    def patch_radius_cells(self) -> int:
        """Half-width R of the (2R+1)^2 box that holds every cell with k > delta
        around a reading anywhere inside its cell."""
        return int(math.ceil(self.radius_m / self.cell_size_m + 0.5))


def kernel(cfg: BeliefConfig, sq_dist_m2: np.ndarray) -> np.ndarray:
    """RBF kernel ``exp(-d^2 / (2 l^2))`` of squared distances in m^2."""
    return np.exp(-sq_dist_m2 / (2.0 * cfg.lengthscale_m**2))


def cell_offsets_kernel(cfg: BeliefConfig) -> np.ndarray:
    """Kernel between a cell centre and the cell centres of its (2R+1)^2 box,
    zero where k <= delta. Shape ``(2R+1, 2R+1)``, indexed ``[di + R, dj + R]``."""
    r = cfg.patch_radius_cells
    off = np.arange(-r, r + 1, dtype=np.float64) * cfg.cell_size_m
    k = kernel(cfg, off[:, None] ** 2 + off[None, :] ** 2)
    k[k <= cfg.delta] = 0.0
    return k


def proxy_denominator(cfg: BeliefConfig, shape: tuple[int, int]) -> np.ndarray:
    """For each cell c, the sum of k(c, m) over in-grid cells m with k > delta.

    Away from the edge this is the same constant everywhere; at the edge only
    cells inside the grid count, so a fully observed edge still reaches 1."""
    h, w = shape
    k = cell_offsets_kernel(cfg)
    r = cfg.patch_radius_cells
    den = np.zeros((h, w), dtype=np.float64)
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            kv = k[di + r, dj + r]
            if kv == 0.0:
                continue
            i0, i1 = max(0, -di), min(h, h - di)
            j0, j1 = max(0, -dj), min(w, w - dj)
            if i0 < i1 and j0 < j1:
                den[i0:i1, j0:j1] += kv
    return den


class GPBelief:
    """Per-cell conjugate GP update restricted to the neighbourhood k > delta.

    Attributes ``mean``, ``var`` and ``confidence`` are ``(N, H, W)`` float32.
    """

    def __init__(self, cfg: BeliefConfig, shape: tuple[int, int], n: int = 1):
        if len(shape) != 2 or shape[0] < 1 or shape[1] < 1:
            raise ValueError(f"GPBelief: shape must be (H, W) with H, W >= 1, got {shape!r}")
        if n < 1:
            raise ValueError(f"GPBelief: n must be >= 1, got {n}")
        self.cfg = cfg
        self.shape = (int(shape[0]), int(shape[1]))
        self.n = int(n)
        h, w = self.shape
        self.mean = np.empty((n, h, w), dtype=np.float32)
        self.var = np.empty((n, h, w), dtype=np.float32)
        self.confidence = np.empty((n, h, w), dtype=np.float32)
        # Sum over observed cells o of k(c, o), the proxy's numerator.
        self.proxy_numerator = np.empty((n, h, w), dtype=np.float32)
        self.observed = np.empty((n, h, w), dtype=bool)
        self.prev_xy = np.empty((n, 2), dtype=np.float64)
        self.prev_z = np.empty(n, dtype=np.float64)
        self.has_prev = np.empty(n, dtype=bool)
        # The last readings, newest first (kept only with extrapolation_baseline_m > 0).
        self.hist_xy = np.zeros((n, EXTRAPOLATION_HISTORY, 2), dtype=np.float64)
        self.hist_z = np.zeros((n, EXTRAPOLATION_HISTORY), dtype=np.float64)
        self.hist_len = np.zeros(n, dtype=np.int64)
        self.proxy_den = proxy_denominator(cfg, self.shape).astype(np.float32)
        self._cell_kernel = cell_offsets_kernel(cfg).astype(np.float32)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget all readings, for all boats or those where ``mask`` is True."""
        sel = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.mean[sel] = self.cfg.prior_mean_m
        self.var[sel] = self.cfg.prior_var
        self.confidence[sel] = 0.0
        self.proxy_numerator[sel] = 0.0
        self.observed[sel] = False
        self.prev_xy[sel] = np.nan
        self.prev_z[sel] = np.nan
        self.has_prev[sel] = False
        self.hist_len[sel] = 0

    # ----------------------------------------------------------------- update
    def update(self, xy: np.ndarray, z: np.ndarray) -> None:
        """Fold one echosounder reading per boat into the belief.

        ``xy``: (N, 2) metres in the map frame; ``z``: (N,) metres. Readings
        outside the grid or non-finite change nothing (that boat's previous
        reading is kept for the next extrapolation)."""
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        z = np.asarray(z, dtype=np.float64).reshape(self.n)
        valid = self._in_grid(xy) & np.isfinite(z)
        if not valid.any():
            return
        self._gp_update(xy, z, valid)
        self._mark_observed(xy, valid)
        if self.cfg.extrapolation:
            self._extrapolate(xy, z, valid)
        self.prev_xy[valid] = xy[valid]
        self.prev_z[valid] = z[valid]
        self.has_prev |= valid
        if self.cfg.extrapolation_baseline_m > 0:
            self.hist_xy[valid, 1:] = self.hist_xy[valid, :-1]
            self.hist_z[valid, 1:] = self.hist_z[valid, :-1]
            self.hist_xy[valid, 0] = xy[valid]
            self.hist_z[valid, 0] = z[valid]
            self.hist_len[valid] = np.minimum(self.hist_len[valid] + 1, EXTRAPOLATION_HISTORY)

    def _in_grid(self, xy: np.ndarray) -> np.ndarray:
        h, w = self.shape
        cs = self.cfg.cell_size_m
        with np.errstate(invalid="ignore"):
            return (
                np.isfinite(xy).all(axis=1)
                & (xy[:, 0] >= 0.0)
                & (xy[:, 0] < w * cs)
                & (xy[:, 1] >= 0.0)
                & (xy[:, 1] < h * cs)
            )

    def _gp_update(self, xy: np.ndarray, z: np.ndarray, valid: np.ndarray) -> None:
        """Paper Eq. (GP) at every cell with k > delta around each reading.

        One boat at a time over the box of cells around its reading (slices,
        not fancy indexing: the companion runs N = 1, where numpy's per-call
        overhead is what costs)."""
        h, w = self.shape
        cfg = self.cfg
        cs = cfg.cell_size_m
        r = cfg.patch_radius_cells
        inv = 1.0 / (2.0 * cfg.lengthscale_m**2)
        s2 = cfg.sigma_sbes_m**2
        for b in np.flatnonzero(valid):
            px, py = float(xy[b, 0]), float(xy[b, 1])
            ci, cj = math.floor(py / cs), math.floor(px / cs)
            i0, i1 = max(0, ci - r), min(h, ci + r + 1)
            j0, j1 = max(0, cj - r), min(w, cj + r + 1)
            # Separable kernel: exp(-(dx^2 + dy^2)/2l^2) = kx * ky.
            ky = np.exp(-(((np.arange(i0, i1) + 0.5) * cs - py) ** 2) * inv)
            kx = np.exp(-(((np.arange(j0, j1) + 0.5) * cs - px) ** 2) * inv)
            k = ky[:, None] * kx[None, :]
            touch = k > cfg.delta
            var = self.var[b, i0:i1, j0:j1]  # views into the state
            mean = self.mean[b, i0:i1, j0:j1]
            kv = k[touch]
            v = var[touch].astype(np.float64)
            m = mean[touch].astype(np.float64)
            s2w = s2 / (kv * kv)
            denom = v + s2w
            var[touch] = v * s2w / denom
            mean[touch] = (s2w * m + v * z[b]) / denom

    def _cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cs = self.cfg.cell_size_m
        xy_safe = np.where(np.isfinite(xy), xy, 0.0)
        return (np.floor(xy_safe[:, 1] / cs).astype(np.int64), np.floor(xy_safe[:, 0] / cs).astype(np.int64))

    def _mark_observed(self, xy: np.ndarray, valid: np.ndarray) -> None:
        """A cell's first real reading adds its kernel row to the proxy's
        numerator of every neighbour and sets its own confidence to 1."""
        ci, cj = self._cell_of(xy)
        boats = np.nonzero(valid)[0]
        h, w = self.shape
        r = self.cfg.patch_radius_cells
        for b in boats:  # only boats entering a new cell; a few per step
            i, j = ci[b], cj[b]
            if self.observed[b, i, j]:
                continue
            self.observed[b, i, j] = True
            i0, i1 = max(0, i - r), min(h, i + r + 1)
            j0, j1 = max(0, j - r), min(w, j + r + 1)
            kpatch = self._cell_kernel[i0 - i + r : i1 - i + r, j0 - j + r : j1 - j + r]
            num = self.proxy_numerator[b, i0:i1, j0:j1]
            num += kpatch
            ratio = np.minimum(num / self.proxy_den[i0:i1, j0:j1], 1.0)
            conf = self.confidence[b, i0:i1, j0:j1]
            np.maximum(conf, ratio, out=conf)
            self.confidence[b, i, j] = 1.0

    def pseudo_observation(self, xy: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The gradient-based pseudo-observation a reading ``(xy, z)`` would add
        (paper Sec. III-D): position ``x_t + ds * u_t`` and depth
        ``z_t + ds * (z_t - z_{t-1}) / |x_t - x_{t-1}|``, and for which boats one
        applies (second reading on, moved at least ``min_extrapolation_move_m``,
        the point inside the grid). With ``extrapolation_baseline_m`` > 0,
        ``t-1`` is the newest kept reading at least that far away."""
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        z = np.asarray(z, dtype=np.float64).reshape(self.n)
        base = self.cfg.extrapolation_baseline_m
        if base > 0:
            with np.errstate(invalid="ignore"):
                d = np.hypot(xy[:, None, 0] - self.hist_xy[:, :, 0], xy[:, None, 1] - self.hist_xy[:, :, 1])
                far = (np.arange(EXTRAPOLATION_HISTORY)[None, :] < self.hist_len[:, None]) & (d >= base)
            k = far.argmax(axis=1)  # the newest far enough
            rows = np.arange(self.n)
            anchor_xy, anchor_z, has_anchor = self.hist_xy[rows, k], self.hist_z[rows, k], far.any(axis=1)
        else:
            anchor_xy, anchor_z, has_anchor = self.prev_xy, self.prev_z, self.has_prev
        step = xy - anchor_xy
        with np.errstate(invalid="ignore"):
            dist = np.hypot(step[:, 0], step[:, 1])
            can = self._in_grid(xy) & np.isfinite(z) & has_anchor & (dist >= self.cfg.min_extrapolation_move_m)
        ds = self.cfg.extrapolation_step_m
        safe_dist = np.where(can, dist, 1.0)
        x_pseudo = np.where(can[:, None], xy + ds * step / safe_dist[:, None], np.nan)
        z_pseudo = np.where(can, z + ds * (z - anchor_z) / safe_dist, np.nan)
        ok = can & self._in_grid(x_pseudo) & np.isfinite(z_pseudo)
        return x_pseudo, z_pseudo, ok

    def _extrapolate(self, xy: np.ndarray, z: np.ndarray, valid: np.ndarray) -> None:
        x_pseudo, z_pseudo, ok = self.pseudo_observation(xy, z)
        ok &= valid
        if not ok.any():
            return
        self._gp_update(x_pseudo, z_pseudo, ok)
        ci, cj = self._cell_of(x_pseudo)
        b = np.nonzero(ok)[0]
        cur = self.confidence[b, ci[b], cj[b]]
        self.confidence[b, ci[b], cj[b]] = np.maximum(cur, self.cfg.extrapolation_confidence)

    # ------------------------------------------------------------------ query
    def sample(self, xy: np.ndarray, field: str = "mean") -> np.ndarray:
        """Bilinear interpolation of ``mean``, ``var`` or ``confidence`` between
        cell centres at points ``xy`` of shape (N, K, 2); points off the grid
        read the prior (mean: prior mean, var: prior var, confidence: 0)."""
        return self.sample_fields(xy, (field,))[0]

    def sample_fields(self, xy: np.ndarray, fields: tuple[str, ...]) -> list[np.ndarray]:
        """``sample`` of several fields at the same points (the interpolation
        weights computed once)."""
        arrs = {"mean": self.mean, "var": self.var, "confidence": self.confidence}
        outside = {"mean": self.cfg.prior_mean_m, "var": self.cfg.prior_var, "confidence": 0.0}
        return bilinear_fields([arrs[f] for f in fields], xy, self.cfg.cell_size_m, [outside[f] for f in fields])


def bilinear(grids: np.ndarray, xy: np.ndarray, cell_size_m: float, outside_value: float) -> np.ndarray:
    """Bilinear interpolation between cell centres of per-boat grids.

    ``grids`` (N, H, W); ``xy`` (N, K, 2) metres. Points outside the grid
    return ``outside_value``; points within half a cell of the edge are
    clamped to the edge cells."""
    return bilinear_fields([grids], xy, cell_size_m, [outside_value])[0]


def bilinear_fields(grids: list[np.ndarray], xy: np.ndarray, cell_size_m: float, outside_values: list[float]) -> list[np.ndarray]:
    """``bilinear`` of several (N, H, W) grids at the same points."""
    n, h, w = grids[0].shape
    xy = np.asarray(xy, dtype=np.float64)
    x = xy[..., 0] / cell_size_m - 0.5
    y = xy[..., 1] / cell_size_m - 0.5
    with np.errstate(invalid="ignore"):
        outside = ~((x >= -0.5) & (x < w - 0.5) & (y >= -0.5) & (y < h - 0.5))
    x = np.where(outside, 0.0, x)  # also every non-finite coordinate
    y = np.where(outside, 0.0, y)
    np.clip(x, 0.0, w - 1.0, out=x)
    np.clip(y, 0.0, h - 1.0, out=y)
    # x, y >= 0: truncation is the floor.
    j0 = np.minimum(x.astype(np.int64), w - 2) if w > 1 else np.zeros(x.shape, dtype=np.int64)
    i0 = np.minimum(y.astype(np.int64), h - 2) if h > 1 else np.zeros(y.shape, dtype=np.int64)
    fx = x - j0
    fy = y - i0
    gx = 1 - fx
    gy = 1 - fy
    base = (np.arange(n)[:, None] * h + i0) * w + j0  # flat index of (b, i0, j0)
    dj = 1 if w > 1 else 0  # to (i0, j1), j1 = min(j0 + 1, w - 1)
    di = w if h > 1 else 0  # to (i1, j0)
    out = []
    for g, value in zip(grids, outside_values):
        f = g.reshape(-1)
        v = f[base] * gx * gy + f[base + dj] * fx * gy + f[base + di] * gx * fy + f[base + di + dj] * fx * fy
        v[outside] = value
        out.append(v)
    return out
