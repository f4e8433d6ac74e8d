"""The depth slope around the boat from its own last readings: a weighted plane fit.

The paper's probe gradients ``(mu(x^m) - z) / d`` read the GP belief's mean
2 m away. That mean is an average of readings taken within a few metres
(each reading updates every cell within the kernel's reach), so ahead of a
moving boat it holds mostly the readings just taken and says little about
the slope there: on the shipped training world its forward probe gradient
correlates 0.13 with the true one (``python -m training probe-error``).
A plane ``z = a + b dx + c dy`` fitted to the last readings, weighted by
distance (the belief's RBF length-scale) and by age, gives the slope the
boat is on in every direction, 0.5-0.6 correlated with the true probe
gradients on the same readings. The ``gp_plane`` variant carries these
four slopes beside the ``gp`` features.

Batched over N boats (numpy only); the companion runs it with N = 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlaneConfig:
    readings: int = 16
    """Readings kept per boat (16 samples: 3.2 s at 5 Hz)."""
    lengthscale_m: float = 3.0
    """A reading's weight falls as exp(-r^2 / 2 l^2) with its distance r from the boat."""
    decay: float = 0.85
    """And by this factor per newer reading."""
    ridge: float = 0.01
    """Added to the slope terms of the normal equations: keeps the slope across
    a straight track (which the readings cannot tell) near zero."""
    max_slope: float = 5.0
    """Slopes are clipped to +/- this (m/m)."""

    def __post_init__(self) -> None:
        if self.readings < 3:
            raise ValueError("PlaneConfig: readings must be >= 3 (a plane has three unknowns)")
        if not (self.lengthscale_m > 0 and 0 < self.decay <= 1 and self.ridge > 0 and self.max_slope > 0):
            raise ValueError("PlaneConfig: lengthscale_m > 0, 0 < decay <= 1, ridge > 0 and max_slope > 0")


class ReadingPlane:
    """The last ``cfg.readings`` echosounder readings of N boats and the plane through them."""

    def __init__(self, n: int, cfg: PlaneConfig | None = None):
        self.cfg = cfg or PlaneConfig()
        self.n = n
        k = self.cfg.readings
        self.xy = np.zeros((n, k, 2))
        self.z = np.zeros((n, k))
        self.count = np.zeros(n, dtype=np.int64)  # readings held, up to k; slot 0 is the newest
        self._slot = np.arange(k)[None, :]
        self._age_weight = self.cfg.decay ** np.arange(k)[None, :]
        self._ridge = np.diag([1e-9, self.cfg.ridge, self.cfg.ridge])[None]

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the selected boats' readings (all if None)."""
        sel = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.count[sel] = 0

    def update(self, xy: np.ndarray, z: np.ndarray) -> None:
        """One reading per boat at ``xy`` (N, 2); a non-finite position or depth is skipped."""
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        z = np.asarray(z, dtype=np.float64).reshape(self.n)
        ok = np.isfinite(z) & np.isfinite(xy).all(axis=1)
        if not ok.any():
            return
        self.xy[ok, 1:] = self.xy[ok, :-1]
        self.z[ok, 1:] = self.z[ok, :-1]
        self.xy[ok, 0] = xy[ok]
        self.z[ok, 0] = z[ok]
        self.count[ok] = np.minimum(self.count[ok] + 1, self.cfg.readings)

    def gradient(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) fitted slope dz/dx, dz/dy at the boats' positions ``xy`` (N, 2);
        zero for a boat with fewer than three readings."""
        c = self.cfg
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        d = self.xy - xy[:, None, :]
        held = self._slot < self.count[:, None]
        w = np.exp(-(d**2).sum(axis=2) / (2 * c.lengthscale_m**2)) * self._age_weight
        w = np.where(held, w, 0.0)
        a = np.concatenate([np.ones((self.n, c.readings, 1)), d], axis=2)  # (N, K, 3)
        aw = a * w[:, :, None]
        m = np.einsum("nki,nkj->nij", aw, a) + self._ridge
        rhs = np.einsum("nki,nk->ni", aw, self.z)
        coef = np.linalg.solve(m, rhs[:, :, None])[:, :, 0]
        g = np.minimum(np.maximum(coef[:, 1:], -c.max_slope), c.max_slope)
        return np.where((self.count >= 3)[:, None] & np.isfinite(g), g, 0.0)

    def slopes(self, xy: np.ndarray, heading_rad: np.ndarray) -> np.ndarray:
        """(N, 4) the plane's slope toward forward, backward, left and right
        (``observation.DIRECTIONS``; heading counter-clockwise from east)."""
        g = self.gradient(xy)
        h = np.asarray(heading_rad, dtype=np.float64).reshape(self.n)
        fwd = g[:, 0] * np.cos(h) + g[:, 1] * np.sin(h)
        left = -g[:, 0] * np.sin(h) + g[:, 1] * np.cos(h)
        return np.stack([fwd, -fwd, left, -left], axis=1)
