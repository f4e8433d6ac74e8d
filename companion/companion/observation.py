"""The policy's observation, written once for training (N boats) and the boat (N = 1).

Each frame is the paper's observation o_i (Sec. III-E "Observation space"):

    range to target, bearing to target (boat frame),
    surge acceleration, yaw acceleration,
    previous action [u, w],
    current depth reading,
    depth gradients forward / backward / left / right      (if the variant has them)
    uncertainty forward / backward / left / right          (if the variant has it)

and the policy sees ``n_frames`` frames, oldest first, ``frame_stride`` steps
apart (1: the last ``n_frames`` steps, the paper's stack), or, where
``frame_lags`` is given, the frames of those steps back (0 the newest; e.g.
the last four steps and a few older ones). Every feature
is divided by a fixed scale from the config (no running statistics), so
training and deployment see the same numbers by construction.

Variants (the rows of the paper's tables):

=====================  =========================  ============================
variant                gradients from             uncertainty channel
=====================  =========================  ============================
``gp``                 GP belief + extrapolation  confidence proxy (the paper)
``gp_plain``           GP belief, no extrap.      none
``gp_extrap``          GP belief + extrapolation  none
``gp_extrap_variance`` GP belief + extrapolation  GP variance / prior variance
``privileged``         the true map               none
``no_gp``              none                       none
``lstm``               an external estimator      none
``gp_ring``            as ``gp``                  confidence proxy, and a ring
``gp_plane``           as ``gp``                  confidence proxy, and the
                                                  plane fit's slopes
=====================  =========================  ============================

``gp_ring`` is not a row of the paper: beside the ``gp`` features, each frame
carries the belief's depth (divided by L_d) and its confidence proxy at
``ring_directions`` bearings (from the bow, counter-clockwise) on each circle
of ``ring_radii_m`` around the boat -- what the belief remembers of the water
farther than the four probes, such as a shallow bank the boat met and left.

``gp_plane`` is not a row of the paper either: beside the ``gp`` features,
each frame carries the slope toward the four probe directions of a plane
fitted to the boat's last readings (``companion.plane``), which tells the
slope the boat is on where the belief's probe gradients mostly do not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .belief import GPBelief
from .plane import ReadingPlane


@dataclass(frozen=True)
class VariantSpec:
    gradients: str | None  # "belief", "true", "external" or None
    extrapolation: bool
    uncertainty: str | None  # "proxy", "variance" or None
    ring: bool = False  # belief depth and confidence on rings around the boat
    plane: bool = False  # the slopes of a plane fitted to the last readings (companion.plane)


VARIANTS: dict[str, VariantSpec] = {
    "gp": VariantSpec("belief", True, "proxy"),
    "gp_plain": VariantSpec("belief", False, None),
    "gp_extrap": VariantSpec("belief", True, None),
    "gp_extrap_variance": VariantSpec("belief", True, "variance"),
    "privileged": VariantSpec("true", False, None),
    "no_gp": VariantSpec(None, False, None),
    "lstm": VariantSpec("external", False, None),
    "gp_ring": VariantSpec("belief", True, "proxy", ring=True),
    "gp_plane": VariantSpec("belief", True, "proxy", plane=True),
}

BASE_FEATURES = ("range", "bearing", "surge_accel", "yaw_accel", "prev_u", "prev_w", "depth")
DIRECTIONS = ("forward", "backward", "left", "right")


GRADIENT_REFERENCES = ("reading", "mean")


def variant_spec(variant: str) -> VariantSpec:
    try:
        return VARIANTS[variant]
    except KeyError:
        raise ValueError(f"unknown observation variant {variant!r}; expected one of {sorted(VARIANTS)}") from None


@dataclass(frozen=True)
class ObservationConfig:
    """How frames are built and stacked."""

    variant: str = "gp"
    """Which row of the paper's tables; see the module docstring."""
    n_frames: int = 4
    """Frames stacked (paper's T + 1)."""
    frame_stride: int = 1
    """Steps between stacked frames: 1 is the paper's stack; more spans a
    longer past with the same number of inputs."""
    frame_lags: tuple[int, ...] = ()
    """Steps back of each stacked frame (0: this step's), in any order; the
    observation lists them oldest first. Given, it replaces ``n_frames``
    (set to its length) and ``frame_stride`` (which must stay 1)."""
    probe_distance_m: float = 2.0
    """Distance from the boat of the four gradient probes."""
    depth_limit_m: float = 3.0
    """L_d; depth features are divided by it."""
    range_scale_m: float = 50.0
    """Target range is divided by this (the map's size)."""
    surge_accel_scale: float = 1.0
    """m/s^2 that maps to 1.0."""
    yaw_accel_scale: float = 2.0
    """rad/s^2 that maps to 1.0."""
    gradient_scale: float = 1.0
    """Depth slope (m/m) that maps to 1.0."""
    gradient_reference: str = "mean"
    """What a belief gradient is taken against: ``reading``, the raw depth
    reading, ``(mu(x^m) - z) / d`` (the paper's formula), or ``mean``, the
    belief's own mean at the boat, ``(mu(x^m) - mu(x)) / d`` (both ends
    smoothed alike)."""
    ring_radii_m: tuple[float, ...] = (4.0, 8.0)
    """Circles of the ``gp_ring`` variant's belief samples."""
    ring_directions: int = 8
    """Samples per circle, evenly spaced from the bow."""

    def __post_init__(self) -> None:
        variant_spec(self.variant)
        if self.n_frames < 1:
            raise ValueError("ObservationConfig: n_frames must be >= 1")
        if self.frame_stride < 1:
            raise ValueError("ObservationConfig: frame_stride must be >= 1")
        if self.frame_lags:
            lags = [int(k) for k in self.frame_lags]
            if self.frame_stride != 1:
                raise ValueError("ObservationConfig: give frame_lags or frame_stride, not both")
            if len(set(lags)) != len(lags) or min(lags) != 0:
                raise ValueError(f"ObservationConfig: frame_lags must be distinct steps back >= 0 and hold 0 (this step), got {list(self.frame_lags)}")
            object.__setattr__(self, "frame_lags", tuple(sorted(lags, reverse=True)))
            object.__setattr__(self, "n_frames", len(lags))
        if not self.probe_distance_m > 0:
            raise ValueError("ObservationConfig: probe_distance_m must be > 0")
        if not self.gradient_scale > 0:
            raise ValueError("ObservationConfig: gradient_scale must be > 0")
        if self.gradient_reference not in GRADIENT_REFERENCES:
            raise ValueError(f"ObservationConfig: gradient_reference must be one of {', '.join(GRADIENT_REFERENCES)}, got {self.gradient_reference!r}")
        if not self.depth_limit_m > 0:
            raise ValueError("ObservationConfig: depth_limit_m must be > 0")
        if self.spec.ring and (self.ring_directions < 1 or not self.ring_radii_m or not all(r > 0 for r in self.ring_radii_m)):
            raise ValueError("ObservationConfig: the ring needs ring_directions >= 1 and radii > 0")

    @property
    def spec(self) -> VariantSpec:
        return variant_spec(self.variant)

    @property
    def lags(self) -> tuple[int, ...]:
        """Steps back of the stacked frames, oldest first (the last is 0)."""
        return self.frame_lags or tuple(range((self.n_frames - 1) * self.frame_stride, -1, -self.frame_stride))

    @property
    def feature_names(self) -> tuple[str, ...]:
        names = list(BASE_FEATURES)
        if self.spec.gradients is not None:
            names += [f"grad_{d}" for d in DIRECTIONS]
        if self.spec.uncertainty is not None:
            names += [f"{self.spec.uncertainty}_{d}" for d in DIRECTIONS]
        if self.spec.plane:
            names += [f"plane_{d}" for d in DIRECTIONS]
        if self.spec.ring:
            for field in ("depth", "confidence"):
                names += [f"ring_{field}_{r:g}m_{round(360 * k / self.ring_directions)}deg" for r in self.ring_radii_m for k in range(self.ring_directions)]
        return tuple(names)

    @property
    def frame_size(self) -> int:
        return len(self.feature_names)

    @property
    def size(self) -> int:
        return self.frame_size * self.n_frames


def observation_config_of(world_config: dict, depth_limit_m: float = 3.0) -> ObservationConfig:
    """The observation a policy was trained on, from its ``asv.world_config``
    metadata (``python -m training export``); missing keys take the defaults."""
    wc = world_config
    return ObservationConfig(
        variant=wc.get("variant", "gp"),
        n_frames=int(wc.get("n_frames", 4)),
        frame_stride=int(wc.get("frame_stride", 1)),
        frame_lags=tuple(int(k) for k in wc.get("frame_lags") or ()),
        probe_distance_m=float(wc.get("probe_distance_m", 2.0)),
        gradient_scale=float(wc.get("gradient_scale", 1.0)),
        gradient_reference=str(wc.get("gradient_reference", "reading")),
        depth_limit_m=depth_limit_m,
    )


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def probe_points(xy: np.ndarray, heading_rad: np.ndarray, distance_m: float) -> np.ndarray:
    """(N, 4, 2) points forward, backward, left and right of each boat.

    Heading is counter-clockwise from east (x), so "left" is heading + 90 deg."""
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    fwd = np.stack([c, s], axis=-1)
    left = np.stack([-s, c], axis=-1)
    dirs = np.stack([fwd, -fwd, left, -left], axis=1)  # (N, 4, 2)
    return np.asarray(xy, dtype=np.float64)[:, None, :] + distance_m * dirs


def ring_points(xy: np.ndarray, heading_rad: np.ndarray, radii_m: tuple[float, ...], directions: int) -> np.ndarray:
    """(N, len(radii) * directions, 2): for each radius, points at bearings
    ``360 k / directions`` degrees from the bow, counter-clockwise (k = 0 ahead)."""
    ang = np.asarray(heading_rad, dtype=np.float64)[:, None] + 2.0 * math.pi * np.arange(directions)[None, :] / directions
    unit = np.stack([np.cos(ang), np.sin(ang)], axis=-1)  # (N, D, 2)
    pts = [np.asarray(xy, dtype=np.float64)[:, None, :] + r * unit for r in radii_m]
    return np.concatenate(pts, axis=1)


def target_range_bearing(xy: np.ndarray, heading_rad: np.ndarray, target_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Range (m) and bearing (rad, boat frame, positive = target to the left)."""
    rel = np.asarray(target_xy, dtype=np.float64) - np.asarray(xy, dtype=np.float64)
    rng = np.hypot(rel[:, 0], rel[:, 1])
    bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - heading_rad)
    return rng, bearing


def belief_features(
    belief: GPBelief, xy: np.ndarray, heading_rad: np.ndarray, depth_m: np.ndarray, probe_distance_m: float, uncertainty: str | None, reference: str = "reading"
) -> tuple[np.ndarray, np.ndarray | None]:
    """Gradients ``(mu(x^m) - ref) / |x^m - x|`` (N, 4) and the uncertainty channel
    (N, 4) or None, read from the belief at the four probe points; ``ref`` is
    the reading ``depth_m`` or, with ``reference="mean"``, the belief's mean at ``xy``."""
    channel = {None: (), "proxy": ("confidence",), "variance": ("var",)}
    if uncertainty not in channel:
        raise ValueError(f"unknown uncertainty channel {uncertainty!r}")
    if reference not in GRADIENT_REFERENCES:
        raise ValueError(f"unknown gradient reference {reference!r}")
    pts = probe_points(xy, heading_rad, probe_distance_m)
    if reference == "mean":  # the boat's own position as a fifth point, sampled with the probes
        pts = np.concatenate([pts, np.asarray(xy, dtype=np.float64)[:, None, :]], axis=1)
    mu, *unc = belief.sample_fields(pts, ("mean",) + channel[uncertainty])
    if reference == "mean":
        ref, mu, unc = mu[:, 4], mu[:, :4], [u[:, :4] for u in unc]
    else:
        ref = np.asarray(depth_m, dtype=np.float64)
    grads = (mu - ref[:, None]) / probe_distance_m
    if uncertainty is None:
        return grads, None
    return grads, (unc[0] if uncertainty == "proxy" else unc[0] / belief.cfg.prior_var)


class FrameStack:
    """The frames of ``cfg.lags`` steps back per boat, oldest first."""

    def __init__(self, cfg: ObservationConfig, n: int):
        self.cfg = cfg
        self.n = n
        depth = cfg.lags[0] + 1
        self.frames = np.zeros((n, depth, cfg.frame_size), dtype=np.float32)  # every step's frame, the newest last
        self.slots = np.asarray([depth - 1 - k for k in cfg.lags])

    def reset(self, frame: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """Fill every slot of the selected boats with their first frame."""
        sel = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.frames[sel] = np.asarray(frame, dtype=np.float32)[sel][:, None, :]
        return self.observation()

    def push(self, frame: np.ndarray) -> np.ndarray:
        self.frames[:, :-1] = self.frames[:, 1:]
        self.frames[:, -1] = frame
        return self.observation()

    def observation(self) -> np.ndarray:
        return self.frames[:, self.slots].reshape(self.n, -1)


def build_frame(
    cfg: ObservationConfig,
    *,
    xy: np.ndarray,
    heading_rad: np.ndarray,
    target_xy: np.ndarray,
    surge_accel: np.ndarray,
    yaw_accel: np.ndarray,
    prev_action: np.ndarray,
    depth_m: np.ndarray,
    belief: GPBelief | None = None,
    gradients: np.ndarray | None = None,
    plane: ReadingPlane | None = None,
) -> np.ndarray:
    """One frame (N, frame_size) float32.

    ``belief`` is required for the GP variants; ``gradients`` (N, 4) for the
    ``privileged`` (true-map) and ``lstm`` (external estimator) variants;
    ``plane`` (the boats' last readings) for ``gp_plane``."""
    spec = cfg.spec
    n = np.asarray(xy).shape[0]
    rng, bearing = target_range_bearing(xy, heading_rad, target_xy)
    prev_action = np.asarray(prev_action, dtype=np.float64).reshape(n, 2)
    cols = [
        rng / cfg.range_scale_m,
        bearing / math.pi,
        np.asarray(surge_accel, dtype=np.float64) / cfg.surge_accel_scale,
        np.asarray(yaw_accel, dtype=np.float64) / cfg.yaw_accel_scale,
        prev_action[:, 0],
        prev_action[:, 1],
        np.asarray(depth_m, dtype=np.float64) / cfg.depth_limit_m,
    ]
    out = [np.stack(cols, axis=1)]
    uncertainty = None
    if spec.gradients == "belief":
        if belief is None:
            raise ValueError(f"variant {cfg.variant!r} needs the GP belief")
        grads, uncertainty = belief_features(belief, xy, heading_rad, depth_m, cfg.probe_distance_m, spec.uncertainty, cfg.gradient_reference)
    elif spec.gradients in ("true", "external"):
        if gradients is None:
            raise ValueError(f"variant {cfg.variant!r} needs gradients (N, 4)")
        grads = np.asarray(gradients, dtype=np.float64).reshape(n, 4)
    else:
        grads = None
    if grads is not None:
        out.append(grads / cfg.gradient_scale)
    if uncertainty is not None:
        out.append(uncertainty)
    if spec.plane:
        if plane is None:
            raise ValueError(f"variant {cfg.variant!r} needs the readings' plane (companion.plane.ReadingPlane)")
        out.append(plane.slopes(xy, heading_rad) / cfg.gradient_scale)
    if spec.ring:
        pts = ring_points(xy, heading_rad, cfg.ring_radii_m, cfg.ring_directions)
        ring_mean, ring_conf = belief.sample_fields(pts, ("mean", "confidence"))
        out.append(ring_mean / cfg.depth_limit_m)
        out.append(ring_conf)
    return np.concatenate(out, axis=1).astype(np.float32)
