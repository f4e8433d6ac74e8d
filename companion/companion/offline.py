"""Work on a finished run: ``companion replay RUN_DIR``, ``companion survey RUN_DIR``
and ``companion gnss-noise RUN_DIR``, and the compute benchmark ``companion bench``."""

from __future__ import annotations

import json
import math
import resource
import time
from pathlib import Path

import numpy as np

from .belief import BeliefConfig, GPBelief
from .escape import EscapeConfig
from .pilot import Pilot, PilotInputs
from .priormap import load_prior_map
from .route import RouteConfig
from .policy import OnnxPolicy
from .runlog import read_samples


def _settings(run_dir: Path) -> dict:
    p = Path(run_dir) / "settings.json"
    if not p.is_file():
        raise FileNotFoundError(f"{run_dir}: not a run directory (no settings.json)")
    return json.loads(p.read_text())


def replay(run_dir: str | Path, policy: str | Path | None = None) -> dict:
    """Re-run belief and policy on the logged samples; compare with the logged actions."""
    run_dir = Path(run_dir)
    st = _settings(run_dir)
    pol = OnnxPolicy(policy or run_dir / "policy.onnx")
    prior = None
    prior_conf = None
    if st.get("prior_map"):
        p = load_prior_map(run_dir / st["prior_map"])
        prior, prior_conf = (p.depth, p.resolution_m), p.confidence
    escape = EscapeConfig(**st["escape"]) if st.get("escape") else None  # runs logged before 2026-12-17 had none
    route = RouteConfig(**{"plan_delay": 0, **st["route"]}) if st.get("route") else None  # runs logged before routes had none; before plan_delay, plans were used at once
    pilot = Pilot(pol, BeliefConfig(**st["belief"]), tuple(st["area_m"]), st["depth_limit_m"], tuple(st["target_xy"]), prior, escape, route, prior_conf)
    rows = read_samples(run_dir)
    if not rows:
        raise ValueError(f"{run_dir}: samples.csv holds no samples")
    diffs = []
    out = run_dir / ("replay.csv" if policy is None else "replay_other_policy.csv")
    with open(out, "w") as f:
        f.write("seq,logged_u,logged_w,replayed_u,replayed_w\n")
        for r in rows:
            step = pilot.step_on(PilotInputs.from_row(r))
            logged = np.array([float(r["action_u"]), float(r["action_w"])])
            pilot.commit(logged)  # the boat acted on what was sent
            if logged.any():  # rows with a stop have no command
                diffs.append(float(np.abs(step.action - logged).max()))
            f.write(f"{r['seq']},{logged[0]:.4f},{logged[1]:.4f},{step.action[0]:.4f},{step.action[1]:.4f}\n")
    return {"samples": len(rows), "max_action_difference": max(diffs) if diffs else 0.0, "replay_csv": str(out)}


GNSS_MIN_FIXES = 30


def gnss_noise(run_dir: str | Path) -> dict:
    """The GNSS receiver's fix-to-fix position error (per axis, metres) from a run's log.

    The simulator's ``randomization.gnss_noise_m`` is this figure: independent
    Gaussian error on each fix. A boat's track is smooth over a second, so the
    third difference of successive fixes, x[k+3] - 3 x[k+2] + 3 x[k+1] - x[k],
    is the noise's (variance 20 sigma^2 for independent errors) plus the
    track's jerk times dt^3 (a few millimetres at 5 Hz). The estimate is the
    RMS of those differences within 4 robust deviations (median absolute
    deviation) of their median, over runs of fixes evenly spaced in time; a
    fix the firmware repeated in two samples counts once. Slow error (a
    receiver's metre-level wander over minutes) does not show, and does not
    matter to the belief: it moves the boat and its readings together.
    """
    rows = read_samples(Path(run_dir))
    if rows and "fix_time_us" not in rows[0]:
        raise ValueError(f"{run_dir}: samples.csv has no fix_time_us column (logged by companions since 2026-12-15)")
    fixes: list[tuple[int, float, float]] = []
    for r in rows:
        if int(r["fix_type"] or 0) < 2:
            continue
        t = int(r["fix_time_us"])
        if fixes and t == fixes[-1][0]:
            continue  # the same fix again in the next sample
        fixes.append((t, float(r["x_m"]), float(r["y_m"])))
    if len(fixes) < GNSS_MIN_FIXES:
        raise ValueError(f"{run_dir}: {len(fixes)} GNSS fixes logged; at least {GNSS_MIN_FIXES} needed")
    t = np.array([f[0] for f in fixes], dtype=np.float64) * 1e-6
    xy = np.array([(f[1], f[2]) for f in fixes])
    dt = np.diff(t)
    period = float(np.median(dt))
    even = np.abs(dt - period) <= 0.2 * period  # a gap, a late fix or a firmware restart (time going back) breaks the run
    d3 = []
    for k in range(len(xy) - 3):
        if even[k : k + 3].all():
            d3.append(xy[k + 3] - 3 * xy[k + 2] + 3 * xy[k + 1] - xy[k])
    if len(d3) < GNSS_MIN_FIXES - 3:
        raise ValueError(f"{run_dir}: only {len(d3)} runs of four evenly spaced fixes (period {period:.3f} s); at least {GNSS_MIN_FIXES - 3} needed")
    d3 = np.array(d3)
    dev = np.abs(d3 - np.median(d3, axis=0))
    spread = 1.4826 * np.median(dev, axis=0)  # robust: a turn's jerk or a glitched fix does not set it
    keep = dev <= 4.0 * np.maximum(spread, 1e-9)
    sigma = np.array([math.sqrt(np.mean(d3[keep[:, a], a] ** 2) / 20.0) for a in range(2)])  # then the RMS of the rest
    return {
        "fixes": len(fixes),
        "fix_period_s": round(period, 4),
        "differences_used": len(d3),
        "sigma_x_m": round(float(sigma[0]), 4),
        "sigma_y_m": round(float(sigma[1]), 4),
        "gnss_noise_m": round(float(np.sqrt(np.mean(sigma**2))), 4),
    }


def survey(run_dir: str | Path, out: str | Path, min_confidence: float = 0.05) -> dict:
    """The bathymetry the boat built, as a map file (mean where confidence >= min_confidence, else NaN)."""
    run_dir, out = Path(run_dir), Path(out)
    st = _settings(run_dir)
    cfg = BeliefConfig(**st["belief"])
    cs = cfg.cell_size_m
    w, h = st["area_m"]
    belief = GPBelief(cfg, (int(math.ceil(h / cs)), int(math.ceil(w / cs))), n=1)
    readings = 0
    for r in read_samples(run_dir):
        rd = PilotInputs.from_row(r).reading
        if rd is not None and math.isfinite(rd[0]):
            belief.update(np.array([rd[:2]]), np.array([rd[2]]))
            readings += 1
    if readings == 0:
        raise ValueError(f"{run_dir}: no depth readings to build a map from")
    conf = belief.confidence[0]
    depth = np.where(conf >= min_confidence, belief.mean[0], np.nan).astype(np.float32)
    from .atomic import atomic_path

    with atomic_path(out, suffix=".npz") as tmp:
        _save_survey(tmp, depth, cs, st, run_dir, belief, conf)
    png = _survey_png(out, belief, st)
    return {"readings": readings, "map": str(out), "png": png, "covered_cells": int((conf >= min_confidence).sum())}


def _save_survey(tmp: Path, depth, cs, st, run_dir: Path, belief, conf) -> None:
    np.savez_compressed(
        tmp, depth=depth, resolution_m=np.float64(cs), origin_lat=np.float64(st["origin"]["lat"]), origin_lon=np.float64(st["origin"]["lon"]),
        name=np.str_(f"survey of {run_dir.name}"), mean=belief.mean[0], var=belief.var[0], confidence=conf,
    )


def _survey_png(out: Path, belief: GPBelief, st: dict) -> str | None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    h, w = belief.shape
    cs = belief.cfg.cell_size_m
    ext = (0, w * cs, 0, h * cs)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), dpi=100)
    L = st["depth_limit_m"]
    for ax, img, title, kw in (
        (axes[0], belief.mean[0], "mean depth (m)", dict(cmap="Blues", vmin=0, vmax=2 * L)),
        (axes[1], belief.var[0], "variance (m^2)", dict(cmap="magma")),
        (axes[2], belief.confidence[0], "confidence proxy", dict(cmap="viridis", vmin=0, vmax=1)),
    ):
        im = ax.imshow(img, origin="lower", extent=ext, **kw)
        ax.set_title(title)
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    png = out.with_suffix(".png")
    fig.savefig(png)
    plt.close(fig)
    return str(png)


def bench(policy: str | Path, samples: int = 3000, belief_cfg: BeliefConfig | None = None, seed: int = 0, prior: str | Path | None = None, period_ms: float = 0.0) -> dict:
    """Per-sample compute (belief + observation + ONNX) on a synthetic survey track;
    with ``prior`` (a map of the 50 x 50 m area) the route planner too. ``period_ms``:
    a sample starts every this many ms (the boat's is 200), so the route's plans run in
    their worker thread between samples as they do on the boat; 0: back to back (a plan
    not done by the sample that uses it is waited for, and that wait is counted)."""
    pol = OnnxPolicy(policy)
    prior_depth = prior_conf = route = None
    if prior is not None:
        p = load_prior_map(prior)
        prior_depth, prior_conf, route = (p.depth, p.resolution_m), p.confidence, RouteConfig(enabled=True)
    pilot = Pilot(pol, belief_cfg or BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0), prior_depth, None, route, prior_conf)
    rng = np.random.default_rng(seed)
    times, route_times = [], []
    for k in range(samples):
        a = 0.02 * k
        xy = (25 + 15 * math.cos(a), 25 + 15 * math.sin(a))
        reading = (xy[0], xy[1], 1.5 + 0.5 * math.sin(3 * a) + rng.normal(0, 0.02))
        t0 = time.perf_counter()
        step = pilot.step(k * 200_000, xy, 0.8, (math.degrees(-a) % 360), reading)
        pilot.commit(step.action)
        t1 = time.perf_counter()
        times.append((t1 - t0) * 1e3)
        route_times.append(pilot.route_ms)
        if period_ms > 0:
            time.sleep(max(period_ms * 1e-3 - (t1 - t0), 0.0))
    t = np.array(times[50:])  # after warm-up
    r = np.array(route_times[50:])
    return {
        "samples": samples,
        "policy": str(policy),
        "obs_size": pol.obs_size,
        "per_sample_ms": {"p50": round(float(np.percentile(t, 50)), 4), "p99": round(float(np.percentile(t, 99)), 4), "max": round(float(t.max()), 4), "mean": round(float(t.mean()), 4)},
        "route": prior is not None,
        # the route planner's own share of each sample (its plans run in the worker thread, between samples, when period_ms > 0)
        "route_ms": {"p50": round(float(np.percentile(r, 50)), 4), "p99": round(float(np.percentile(r, 99)), 4), "max": round(float(r.max()), 4)} if prior is not None else None,
        "plans": pilot.route.plans if pilot.route is not None else 0,
        "period_ms": period_ms,
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
    }
