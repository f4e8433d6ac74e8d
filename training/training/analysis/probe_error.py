"""How far the belief's probe gradients are from the true ones, for several
belief settings on the very same readings.

    python -m training probe-error --policy models/default.onnx --maps data/maps/test \\
        --randomization deployment --set randomization.gnss_noise_m=0.05 --baselines 0 0.5 1

The policy drives the boats in the world its settings (and the overrides)
describe; every echosounder reading the world's belief receives, at the
position the boat believes it was taken, also goes into one shadow belief per
``extrapolation_baseline_m``. After each step, for the boats under way
(faster than ``moving_mps``), the four probe gradients ``(mu(probe) - z) / d``
of each shadow are compared with the true map's at the true position (the
``privileged`` variant's gradients), over all those samples and over those
``near_edge``, where the true depth at the forward probe is outside r_depth's
band [L_d/3, 2 L_d/3] (median and 90th percentile of the absolute error, and
the correlation with the true gradient, per direction). The slopes of a plane
fitted to the same readings (``companion.plane``, the ``gp_plane`` variant's
extra features) are compared the same way (``plane``, with the world's plane
settings), and so is every other plane setting asked for (``planes``: name ->
``PlaneConfig`` overrides, e.g. ``{"l4": {"lengthscale_m": 4}}``). So the
settings are judged on the observation they would give, without training a
policy for each.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from companion.belief import GPBelief
from companion.observation import DIRECTIONS, belief_features
from companion.plane import ReadingPlane

from ..sim.mapset import MapSet
from ..sim.world import BoatWorld, spaced_seed


FEATURE_KEYS = ("probe_m", "reference")
"""Keys of a ``beliefs`` setting that are not ``BeliefConfig`` fields: the
probe distance (m) and the gradient's reference, ``reading`` (the paper's
``(mu(x^m) - z) / d``, the raw reading) or ``mean`` (``(mu(x^m) - mu(x)) / d``,
the belief's own mean at the boat); unset, the policy's own."""

DRIVERS = ("policy", "weave")
"""Who drives the boats: the policy, or a scripted weave to the target
(goal seeking on the observation's bearing with a slow sinusoidal turn, so
the track curves and lateral slopes get sampled), which no setting's
features influence."""


def _weave(obs: np.ndarray, step: int, frame_size: int) -> np.ndarray:
    from ..sim.baselines import goal_seeking

    bearing = obs[:, -frame_size + 1].astype(np.float64) * np.pi  # the newest frame's bearing column
    a = goal_seeking(bearing)
    phase = 0.25 * step + np.arange(len(obs))  # a different phase per boat
    a[:, 1] = np.clip(a[:, 1] + 0.6 * np.sin(phase), -1.0, 1.0)
    a[:, 0] = np.maximum(a[:, 0], 0.5)
    return a


def _shadow_setting(world: BoatWorld, name: str, over: dict) -> tuple[GPBelief, float, str]:
    """The shadow belief, probe distance and reference of one ``beliefs`` entry."""
    over = dict(over)
    probe = float(over.pop("probe_m", world.obs_cfg.probe_distance_m))
    reference = str(over.pop("reference", world.obs_cfg.gradient_reference))
    if reference not in ("reading", "mean"):
        raise ValueError(f"probe-error: belief setting {name!r}: reference must be 'reading' or 'mean', got {reference!r}")
    if not probe > 0:
        raise ValueError(f"probe-error: belief setting {name!r}: probe_m must be > 0, got {probe}")
    try:
        bcfg = dataclasses.replace(world.cfg.belief, **over)
    except TypeError as e:
        known = ", ".join([f.name for f in dataclasses.fields(world.cfg.belief)] + list(FEATURE_KEYS))
        raise ValueError(f"probe-error: belief setting {name!r}: {e} (known: {known})") from None
    w_m, h_m = world.maps.extent_m
    cs = bcfg.cell_size_m
    shape = (int(np.ceil(h_m / cs - 1e-9)), int(np.ceil(w_m / cs - 1e-9)))
    return _belief(bcfg, shape, world.n), probe, reference


def _belief(cfg, shape, n) -> GPBelief:
    """The numba twin where numba is installed (tested equal to the numpy reference), else the reference."""
    try:
        from ..sim.fast_belief import FastGPBelief
    except ImportError:
        return GPBelief(cfg, shape, n)
    return FastGPBelief(cfg, shape, n)


def probe_errors(
    policy: str, maps_dir: str, baselines=(0.0, 1.0), boats: int = 100, steps: int = 400, seed: int = 0, config_overrides: dict | None = None, moving_mps: float = 0.3,
    planes: dict[str, dict] | None = None, beliefs: dict[str, dict] | None = None, driver: str = "policy",
) -> dict:
    """``beliefs``: name -> overrides of the world's ``BeliefConfig`` and the
    ``FEATURE_KEYS``; each is one more shadow belief fed the same readings,
    its features compared at its own probe distance (``by_setting``)."""
    from companion.policy import OnnxPolicy

    from .evaluate import merge_config

    if driver not in DRIVERS:
        raise ValueError(f"probe-error: --driver must be one of {', '.join(DRIVERS)}, got {driver!r}")
    if boats < 1 or steps < 1:
        raise ValueError(f"probe-error: --boats and --steps must be >= 1, got {boats} and {steps}")
    onnx = OnnxPolicy(policy)
    cfg = merge_config(dict(onnx.world_config or {}, maps_dir=str(maps_dir), max_maps=None), config_overrides or {})
    world = BoatWorld(boats, cfg, seed=spaced_seed(seed, boats), maps=MapSet.from_dir(maps_dir))
    if world.belief is None:
        raise ValueError(f"variant {world.cfg.variant!r} has no belief to compare")
    shadows = {float(b): _belief(dataclasses.replace(world.cfg.belief, extrapolation_baseline_m=float(b)), world.belief_shape, boats) for b in baselines}
    settings = {}
    for name, over in (beliefs or {}).items():
        if name in ("plane", "world") or name in (planes or {}):
            raise ValueError(f"probe-error: belief setting {name!r} clashes with another name; give it another")
        settings[name] = _shadow_setting(world, name, over)
    # the gp_plane variant's slopes from the same readings: the world's settings, and each asked-for variation of them
    plane_cfgs = {"plane": world.cfg.plane}
    for name, over in (planes or {}).items():
        if name in ("plane", "world"):
            raise ValueError(f"probe-error: {name!r} names the world's own plane or belief; give the plane variation another name")
        try:
            plane_cfgs[name] = dataclasses.replace(world.cfg.plane, **over)
        except TypeError as e:
            known = ", ".join(f.name for f in dataclasses.fields(world.cfg.plane))
            raise ValueError(f"probe-error: plane setting {name!r}: {e} (known: {known})") from None
    plane_objs = {name: ReadingPlane(boats, pc) for name, pc in plane_cfgs.items()}
    update, reset = world.belief.update, world.belief.reset

    def both_update(xy, z):
        update(xy, z)
        for b in shadows.values():
            b.update(xy, z)
        for b, _, _ in settings.values():
            b.update(xy, z)
        for p in plane_objs.values():
            p.update(xy, z)

    def both_reset(mask=None):
        reset(mask)
        for b in shadows.values():
            b.reset(mask)
        for b, _, _ in settings.values():
            b.reset(mask)
        for p in plane_objs.values():
            p.reset(mask)

    world.belief.update, world.belief.reset = both_update, both_reset
    world.reset()
    estimates = {b: [] for b in shadows}
    estimates["world"] = []  # the world's own belief (the policy's settings), as a check: its baseline's shadow must equal it
    estimates.update({name: [] for name in plane_objs})
    estimates.update({name: [] for name in settings})
    rows = np.arange(boats)
    d = world.obs_cfg.probe_distance_m
    L = world.cfg.task.depth_limit_m
    truths = []  # the true gradients of the kept samples (at the world's probe distance)
    setting_truths = {name: [] for name in settings}  # ... and at each setting's own
    edge = []  # per kept sample: is the true depth at the forward probe outside r_depth's band [L/3, 2L/3]?
    for step in range(steps):
        action = onnx(world.obs) if driver == "policy" else _weave(world.obs, step, world.obs_cfg.frame_size)
        world.step(action, auto_reset=True)
        # After an auto-reset a boat's belief and state are its new episode's: its first sample, as the policy sees it.
        known_xy = world.state.xy() + world.noise_gnss[rows, world.steps]
        heading = world.gnss_heading if (world.cfg.randomization.gnss_heading or world.cfg.randomization.compass) else world.state.psi
        true = world.true_gradients(world.state.xy())
        true_at = {p: world.true_gradients(world.state.xy(), p) for p in {probe for _, probe, _ in settings.values()} if p != d}
        keep = (np.hypot(world.state.u, world.state.v) > moving_mps) & np.isfinite(true).all(axis=1)
        for t_p in true_at.values():
            keep &= np.isfinite(t_p).all(axis=1)
        ahead = world.maps.depth_at(world.map_index, world.state.xy()) + true[:, 0] * d
        edge.append(((ahead < L / 3) | (ahead > 2 * L / 3))[keep])
        truths.append(true[keep])
        for b, belief in [*shadows.items(), ("world", world.belief)]:
            grads, _ = belief_features(belief, known_xy, heading, world.depth_reading, d, None, world.obs_cfg.gradient_reference)
            estimates[b].append(grads[keep])
        for name, p in plane_objs.items():
            estimates[name].append(p.slopes(known_xy, heading)[keep])
        for name, (b, probe, reference) in settings.items():
            grads, _ = belief_features(b, known_xy, heading, world.depth_reading, probe, None, reference)
            estimates[name].append(grads[keep])
            setting_truths[name].append((true if probe == d else true_at[probe])[keep])
    out = {"policy": str(policy), "maps_dir": str(maps_dir), "boats": boats, "steps": steps, "randomization": dataclasses.asdict(world.cfg.randomization), "by_baseline": {}}
    out["driver"] = driver
    if planes:
        out["planes"] = {}
    if settings:
        out["by_setting"] = {}
    edge = np.concatenate(edge)
    truths = np.concatenate(truths)

    def stats(e: np.ndarray, est: np.ndarray | None = None, true: np.ndarray | None = None) -> dict:
        if len(e) == 0:
            return {"samples": 0}
        res = {
            "samples": int(len(e)),
            **{f"median_{name}": round(float(np.median(e[:, k])), 4) for k, name in enumerate(DIRECTIONS)},
            **{f"p90_{name}": round(float(np.percentile(e[:, k], 90)), 4) for k, name in enumerate(DIRECTIONS)},
        }
        if est is not None and len(e) > 2:
            with np.errstate(invalid="ignore", divide="ignore"):
                res.update({f"corr_{name}": round(float(np.corrcoef(est[:, k], true[:, k])[0, 1]), 4) for k, name in enumerate(DIRECTIONS)})
                # least-squares slope of the estimate on the truth: 1 reads the slope at its size, 0 not at all
                res.update({f"slope_{name}": round(float(np.cov(est[:, k], true[:, k])[0, 1] / np.var(true[:, k], ddof=1)), 4) for k, name in enumerate(DIRECTIONS)})
                res.update({f"std_{name}": round(float(np.std(est[:, k])), 4) for k, name in enumerate(DIRECTIONS)})
        return res

    out["true_magnitude"] = {"all": stats(np.abs(truths)), "near_edge": stats(np.abs(truths[edge]))}  # the same statistics of |true gradient|
    for b, est in estimates.items():
        est = np.concatenate(est)
        if b in settings:
            t = np.concatenate(setting_truths[b])
            e = np.abs(est - t)
            over = dict((beliefs or {})[b])
            out["by_setting"][b] = {**stats(e, est, t), "near_edge": stats(e[edge], est[edge], t[edge]), "settings": over}
            continue
        e = np.abs(est - truths)
        # near_edge: the samples where the water 2 m ahead is outside the band r_depth leaves unpenalised,
        # where the forward gradient is what the policy must brake or turn on
        entry = {**stats(e, est, truths), "near_edge": stats(e[edge], est[edge], truths[edge])}
        if b == "plane":
            out["plane"] = {**entry, "settings": dataclasses.asdict(plane_cfgs[b])}
        elif b in plane_cfgs:
            out["planes"][b] = {**entry, "settings": dataclasses.asdict(plane_cfgs[b])}
        else:
            out["by_baseline"][b if isinstance(b, str) else f"{b:g}"] = entry
    return out
