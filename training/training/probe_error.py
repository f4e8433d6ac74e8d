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

from .mapset import MapSet
from .world import BoatWorld, spaced_seed


def probe_errors(
    policy: str, maps_dir: str, baselines=(0.0, 1.0), boats: int = 100, steps: int = 400, seed: int = 0, config_overrides: dict | None = None, moving_mps: float = 0.3,
    planes: dict[str, dict] | None = None,
) -> dict:
    from companion.policy import OnnxPolicy

    from .evaluate import merge_config

    onnx = OnnxPolicy(policy)
    cfg = merge_config(dict(onnx.world_config or {}, maps_dir=str(maps_dir), max_maps=None), config_overrides or {})
    world = BoatWorld(boats, cfg, seed=spaced_seed(seed, boats), maps=MapSet.from_dir(maps_dir))
    if world.belief is None:
        raise ValueError(f"variant {world.cfg.variant!r} has no belief to compare")
    shadows = {float(b): GPBelief(dataclasses.replace(world.cfg.belief, extrapolation_baseline_m=float(b)), world.belief_shape, boats) for b in baselines}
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
        for p in plane_objs.values():
            p.update(xy, z)

    def both_reset(mask=None):
        reset(mask)
        for b in shadows.values():
            b.reset(mask)
        for p in plane_objs.values():
            p.reset(mask)

    world.belief.update, world.belief.reset = both_update, both_reset
    world.reset()
    estimates = {b: [] for b in shadows}
    estimates["world"] = []  # the world's own belief (the policy's settings), as a check: its baseline's shadow must equal it
    estimates.update({name: [] for name in plane_objs})
    rows = np.arange(boats)
    d = world.obs_cfg.probe_distance_m
    L = world.cfg.task.depth_limit_m
    truths = []  # the true gradients of the kept samples
    edge = []  # per kept sample: is the true depth at the forward probe outside r_depth's band [L/3, 2L/3]?
    for _ in range(steps):
        world.step(onnx(world.obs), auto_reset=True)
        # After an auto-reset a boat's belief and state are its new episode's: its first sample, as the policy sees it.
        known_xy = world.state.xy() + world.noise_gnss[rows, world.steps]
        heading = world.gnss_heading if (world.cfg.randomization.gnss_heading or world.cfg.randomization.compass) else world.state.psi
        true = world.true_gradients(world.state.xy())
        keep = (np.hypot(world.state.u, world.state.v) > moving_mps) & np.isfinite(true).all(axis=1)
        ahead = world.maps.depth_at(world.map_index, world.state.xy()) + true[:, 0] * d
        edge.append(((ahead < L / 3) | (ahead > 2 * L / 3))[keep])
        truths.append(true[keep])
        for b, belief in [*shadows.items(), ("world", world.belief)]:
            grads, _ = belief_features(belief, known_xy, heading, world.depth_reading, d, None)
            estimates[b].append(grads[keep])
        for name, p in plane_objs.items():
            estimates[name].append(p.slopes(known_xy, heading)[keep])
    out = {"policy": str(policy), "maps_dir": str(maps_dir), "boats": boats, "steps": steps, "randomization": dataclasses.asdict(world.cfg.randomization), "by_baseline": {}}
    if planes:
        out["planes"] = {}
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
        return res

    out["true_magnitude"] = {"all": stats(np.abs(truths)), "near_edge": stats(np.abs(truths[edge]))}  # the same statistics of |true gradient|
    for b, est in estimates.items():
        est = np.concatenate(est)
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
