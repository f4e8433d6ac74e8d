"""A run's directory: tlog, per-sample table, summary JSON, PNG report.

The table is flushed after every row and the tlog is unbuffered, so a
``kill -9`` loses at most the sample being written.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np

from .link import TLog

BASE_COLUMNS = [
    "wall_time",
    "time_us",
    "seq",
    "lat",
    "lon",
    "x_m",
    "y_m",
    "heading_rad",
    "heading_source",
    "compass_deg",
    "speed_mps",
    "course_deg",
    "fix_type",
    "fix_time_us",
    "depth_m",
    "depth_fresh",
    "reading_x_m",
    "reading_y_m",
    "failsafe",
    "action_u",
    "action_w",
    "escaping",
    "routing",
    "waypoint_x_m",
    "waypoint_y_m",
    "compute_ms",
    "fw_command_latency_ms",
]


class RunLog:
    def __init__(self, root: Path, feature_names: tuple[str, ...], n_frames: int):
        self.dir = Path(root) / time.strftime("%Y%m%d-%H%M%S")
        k = 1
        while self.dir.exists():
            self.dir = Path(root) / f"{time.strftime('%Y%m%d-%H%M%S')}-{k}"
            k += 1
        self.dir.mkdir(parents=True)
        self.tlog = TLog(self.dir / "mission.tlog")
        self.feature_names = feature_names
        self.obs_columns = [f"obs_{t}_{name}" for t in range(n_frames) for name in feature_names]
        self._f = open(self.dir / "samples.csv", "w", newline="")
        self._w = csv.writer(self._f)
        self._w.writerow(BASE_COLUMNS + self.obs_columns)
        self._f.flush()
        self.rows = 0

    def sample(self, row: dict, obs: np.ndarray | None) -> None:
        values = [row.get(c, "") for c in BASE_COLUMNS]
        values += [f"{v:.6g}" for v in obs] if obs is not None else [""] * len(self.obs_columns)
        self._w.writerow(values)
        self._f.flush()
        self.rows += 1

    def event(self, text: str) -> None:
        with open(self.dir / "events.log", "a") as f:
            f.write(f"{time.strftime('%H:%M:%S')} {text}\n")

    def close(self, summary: dict) -> None:
        self._f.close()
        self.tlog.close()
        (self.dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")


def read_samples(run_dir: Path) -> list[dict]:
    with open(Path(run_dir) / "samples.csv", newline="") as f:
        return list(csv.DictReader(f))


def plot_report(run_dir: Path, belief_mean: np.ndarray | None, cell_size_m: float, target_xy, depth_limit_m: float, shallow_m: float) -> Path | None:
    """Trajectory over the belief map, and depth along the path. Needs matplotlib (optional on the boat)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    rows = [r for r in read_samples(run_dir) if r["x_m"]]
    if not rows:
        return None
    x = np.array([float(r["x_m"]) for r in rows])
    y = np.array([float(r["y_m"]) for r in rows])
    fresh = [r for r in rows if r["depth_fresh"] == "1"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5), dpi=100)
    if belief_mean is not None:
        h, w = belief_mean.shape
        im = a.imshow(belief_mean, origin="lower", extent=(0, w * cell_size_m, 0, h * cell_size_m), cmap="Blues", vmin=0, vmax=2 * depth_limit_m)
        fig.colorbar(im, ax=a, label="belief depth (m)", shrink=0.8)
    a.plot(x, y, "r-", lw=1.5, label="track")
    routed = [r for r in rows if r.get("routing") == "1" and r.get("waypoint_x_m", "nan") not in ("", "nan")]
    if routed:  # the waypoints the route planner showed the policy (companion.route)
        a.plot([float(r["waypoint_x_m"]) for r in routed], [float(r["waypoint_y_m"]) for r in routed], "m.", ms=3, label="route waypoints")
    a.plot(x[0], y[0], "go", label="start")
    a.plot(*target_xy, "k*", ms=14, label="target")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.legend(loc="best")
    a.set_title("track over the GP belief")
    if fresh:
        t = np.array([int(r["time_us"]) for r in fresh]) * 1e-6
        d = np.array([float(r["depth_m"]) for r in fresh])
        b.plot(t - t[0], d, "b.-", ms=3)
    b.axhline(depth_limit_m, color="r", ls="--", label="L_d")
    b.axhline(shallow_m, color="orange", ls="--", label="shallow limit")
    b.invert_yaxis()
    b.set_xlabel("time (s)")
    b.set_ylabel("depth (m)")
    b.legend()
    b.set_title("depth along the path")
    fig.tight_layout()
    path = Path(run_dir) / "report.png"
    fig.savefig(path)
    plt.close(fig)
    return path
