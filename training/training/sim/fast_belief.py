"""JIT-compiled twin of ``companion.belief.GPBelief`` for training.

Same state arrays, same arithmetic (float64 inside, float32 storage), one
loop over boats. ``tests/test_fast_belief.py`` checks it against the
numpy reference on random trajectories; the companion never imports this.

Threads: every kernel exists twice, serial and ``parallel=True``. The serial
one is the default: numba's parallel loops wait, spinning, for every worker
thread at the end of each call, so when another process holds a core (two
training runs on two cores, a test beside a run) each call loses a
scheduler slice -- ``bench`` measured the ``gp`` world at 6.8 k env-steps/s
with two threads beside a busy process, against 78.7 k with one. Set
``ASV_NUMBA_THREADS`` (e.g. 2) to use the parallel kernels on an otherwise
idle machine.
"""

from __future__ import annotations

import math
import os

import numba as nb
import numpy as np

from companion.belief import GPBelief


@nb.njit(cache=True, inline="always")
def _gp_point(mean, var, b, px, py, z, cs, inv2l2, delta, sigma2, r, kx):
    """Paper Eq. (GP) around one reading; ``kx`` is scratch of size 2r + 1."""
    h, w = mean.shape[1], mean.shape[2]
    ci = int(math.floor(py / cs))
    cj = int(math.floor(px / cs))
    for dj in range(-r, r + 1):  # the kernel is separable: k = kx * ky
        dx = (cj + dj + 0.5) * cs - px
        kx[dj + r] = math.exp(-dx * dx * inv2l2)
    for di in range(-r, r + 1):
        i = ci + di
        if i < 0 or i >= h:
            continue
        dy = (i + 0.5) * cs - py
        ky = math.exp(-dy * dy * inv2l2)
        if ky <= delta:
            continue
        for dj in range(-r, r + 1):
            j = cj + dj
            if j < 0 or j >= w:
                continue
            k = ky * kx[dj + r]
            if k <= delta:
                continue
            v = np.float64(var[b, i, j])
            m = np.float64(mean[b, i, j])
            s2w = sigma2 / (k * k)
            den = v + s2w
            var[b, i, j] = v * s2w / den
            mean[b, i, j] = (s2w * m + v * z) / den


@nb.njit(cache=True, inline="always")
def _in_grid(px, py, h, w, cs):
    return math.isfinite(px) and math.isfinite(py) and px >= 0.0 and px < w * cs and py >= 0.0 and py < h * cs


def _update(mean, var, conf, num, observed, den, cell_kernel, prev_xy, prev_z, has_prev, hist_xy, hist_z, hist_len, xy, z, params, extrapolate):
    cs, lengthscale, delta, sigma, step_m, alpha, min_move, baseline = params[0], params[1], params[2], params[3], params[4], params[5], params[6], params[7]
    depth = hist_z.shape[1]
    inv2l2 = 1.0 / (2.0 * lengthscale * lengthscale)
    sigma2 = sigma * sigma
    n, h, w = mean.shape
    r = (cell_kernel.shape[0] - 1) // 2
    for b in nb.prange(n):
        kx = np.empty(2 * r + 1)
        px, py, zb = xy[b, 0], xy[b, 1], z[b]
        if not (_in_grid(px, py, h, w, cs) and math.isfinite(zb)):
            continue
        _gp_point(mean, var, b, px, py, zb, cs, inv2l2, delta, sigma2, r, kx)
        ci = int(math.floor(py / cs))
        cj = int(math.floor(px / cs))
        if not observed[b, ci, cj]:
            observed[b, ci, cj] = True
            for di in range(-r, r + 1):
                i = ci + di
                if i < 0 or i >= h:
                    continue
                for dj in range(-r, r + 1):
                    j = cj + dj
                    if j < 0 or j >= w:
                        continue
                    kv = cell_kernel[di + r, dj + r]
                    if kv == 0.0:
                        continue
                    num[b, i, j] = num[b, i, j] + kv
                    ratio = min(num[b, i, j] / den[i, j], np.float32(1.0))
                    if ratio > conf[b, i, j]:
                        conf[b, i, j] = ratio
            conf[b, ci, cj] = 1.0
        # The slope's other end: the previous reading, or the newest kept one at least `baseline` away.
        anchor = -1
        if baseline > 0.0:
            for k in range(hist_len[b]):
                if math.hypot(px - hist_xy[b, k, 0], py - hist_xy[b, k, 1]) >= baseline:
                    anchor = k
                    break
        if extrapolate and ((baseline > 0.0 and anchor >= 0) or (baseline <= 0.0 and has_prev[b])):
            ax, ay, az = (hist_xy[b, anchor, 0], hist_xy[b, anchor, 1], hist_z[b, anchor]) if anchor >= 0 else (prev_xy[b, 0], prev_xy[b, 1], prev_z[b])
            sx, sy = px - ax, py - ay
            dist = math.hypot(sx, sy)
            if dist >= min_move:
                qx = px + step_m * sx / dist
                qy = py + step_m * sy / dist
                zq = zb + step_m * (zb - az) / dist
                if _in_grid(qx, qy, h, w, cs) and math.isfinite(zq):
                    _gp_point(mean, var, b, qx, qy, zq, cs, inv2l2, delta, sigma2, r, kx)
                    qi = int(math.floor(qy / cs))
                    qj = int(math.floor(qx / cs))
                    if conf[b, qi, qj] < alpha:
                        conf[b, qi, qj] = alpha
        prev_xy[b, 0] = px
        prev_xy[b, 1] = py
        prev_z[b] = zb
        has_prev[b] = True
        if baseline > 0.0:
            for k in range(depth - 1, 0, -1):
                hist_xy[b, k, 0] = hist_xy[b, k - 1, 0]
                hist_xy[b, k, 1] = hist_xy[b, k - 1, 1]
                hist_z[b, k] = hist_z[b, k - 1]
            hist_xy[b, 0, 0] = px
            hist_xy[b, 0, 1] = py
            hist_z[b, 0] = zb
            hist_len[b] = min(hist_len[b] + 1, depth)


def _bilinear(grids, xy, cs, outside_value, out):
    n, h, w = grids.shape
    kpts = xy.shape[1]
    for b in nb.prange(n):
        for q in range(kpts):
            x = xy[b, q, 0] / cs - 0.5
            y = xy[b, q, 1] / cs - 0.5
            if not (x >= -0.5 and x < w - 0.5 and y >= -0.5 and y < h - 0.5):
                out[b, q] = outside_value
                continue
            x = min(max(x, 0.0), w - 1.0)
            y = min(max(y, 0.0), h - 1.0)
            j0 = min(int(math.floor(x)), w - 2) if w > 1 else 0
            i0 = min(int(math.floor(y)), h - 2) if h > 1 else 0
            fx = x - j0
            fy = y - i0
            j1 = min(j0 + 1, w - 1)
            i1 = min(i0 + 1, h - 1)
            out[b, q] = (
                grids[b, i0, j0] * (1 - fx) * (1 - fy)
                + grids[b, i0, j1] * fx * (1 - fy)
                + grids[b, i1, j0] * (1 - fx) * fy
                + grids[b, i1, j1] * fx * fy
            )


_SERIAL = {"update": nb.njit(cache=True)(_update), "bilinear": nb.njit(cache=True)(_bilinear)}
# Not cached: numba's on-disk cache is keyed by the Python function, which the serial twin already uses.
_PARALLEL = {"update": nb.njit(parallel=True)(_update), "bilinear": nb.njit(parallel=True)(_bilinear)}


def numba_threads() -> int:
    """Threads the kernels use: ``ASV_NUMBA_THREADS`` (default 1), at most numba's pool."""
    raw = os.environ.get("ASV_NUMBA_THREADS", "1")
    try:
        want = int(raw)
    except ValueError:
        raise ValueError(f"ASV_NUMBA_THREADS must be a whole number >= 1, got {raw!r}") from None
    if want < 1:
        raise ValueError(f"ASV_NUMBA_THREADS must be >= 1, got {want}")
    return min(want, nb.config.NUMBA_NUM_THREADS)


def kernels(threads: int | None = None) -> dict:
    """The serial kernels for one thread, else the parallel ones with numba's pool set to ``threads``."""
    threads = numba_threads() if threads is None else int(threads)
    if threads <= 1:
        return _SERIAL
    nb.set_num_threads(min(threads, nb.config.NUMBA_NUM_THREADS))
    return _PARALLEL


class FastGPBelief(GPBelief):
    """``GPBelief`` with its update and interpolation compiled by numba."""

    def __init__(self, *args, threads: int | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self._kernels = kernels(threads)
        self.threads = 1 if self._kernels is _SERIAL else nb.get_num_threads()

    def update(self, xy: np.ndarray, z: np.ndarray) -> None:
        c = self.cfg
        params = np.array(
            [
                c.cell_size_m,
                c.lengthscale_m,
                c.delta,
                c.sigma_sbes_m,
                c.extrapolation_step_m,
                c.extrapolation_confidence,
                c.min_extrapolation_move_m,
                c.extrapolation_baseline_m,
            ]
        )
        self._kernels["update"](
            self.mean,
            self.var,
            self.confidence,
            self.proxy_numerator,
            self.observed,
            self.proxy_den,
            self._cell_kernel,
            self.prev_xy,
            self.prev_z,
            self.has_prev,
            self.hist_xy,
            self.hist_z,
            self.hist_len,
            np.ascontiguousarray(xy, dtype=np.float64).reshape(self.n, 2),
            np.ascontiguousarray(z, dtype=np.float64).reshape(self.n),
            params,
            bool(c.extrapolation),
        )

    def sample(self, xy: np.ndarray, field: str = "mean") -> np.ndarray:
        arr = {"mean": self.mean, "var": self.var, "confidence": self.confidence}[field]
        outside_value = {"mean": self.cfg.prior_mean_m, "var": self.cfg.prior_var, "confidence": 0.0}[field]
        xy = np.ascontiguousarray(xy, dtype=np.float64)
        out = np.empty(xy.shape[:2], dtype=np.float64)
        self._kernels["bilinear"](arr, xy, float(self.cfg.cell_size_m), float(outside_value), out)
        return out

    def sample_fields(self, xy: np.ndarray, fields: tuple[str, ...]) -> list[np.ndarray]:
        return [self.sample(xy, f) for f in fields]
