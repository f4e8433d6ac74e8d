"""Survey once, then route: a mission on a lake, its survey, the lake memory
made of it, and a second mission on the same lake with that memory as its
prior map -- the real companion and firmware SITL on simulated time. (The
conftest then replays both missions from their logs, the route included.)"""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mission import Flight
from training.sim.mapset import MapSet

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = Path(os.environ.get("ASV_HIL_POLICY", ROOT / "models" / "default.onnx"))


@pytest.fixture(scope="module")
def lake(tmp_path_factory):
    from training.sim.maps import generate_lake, map_seeds

    d = tmp_path_factory.mktemp("lake")
    seed = map_seeds("test", 5)[4]
    generate_lake(seed).save(d / f"lake_{seed}.npz")
    return MapSet.from_dir(d)


def fly(workdir: Path, lake: MapSet, extra: str = "") -> Path:
    workdir.mkdir(parents=True)
    f = Flight(workdir, lake, 0, policy=SHIPPED, mission_s=60.0, extra=extra)
    try:
        f.world.wait_until(lambda w: f.proc.poll() is not None, 240)
    finally:
        out = f.close()
    summary = f.summary()
    assert summary["outcome"] in ("success", "stopped", "timeout"), out
    (run,) = (workdir / "runs").iterdir()
    return run


def companion(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    r = subprocess.run([sys.executable, "-m", "companion", *args], capture_output=True, text=True, cwd=cwd, timeout=120)
    assert r.returncode == 0, f"companion {' '.join(args)}\n{r.stdout}\n{r.stderr}"
    return r


def test_survey_lake_memory_then_a_mission_that_routes_on_it(tmp_path, lake):
    first = fly(tmp_path / "first", lake)
    companion("survey", str(first), "--out", str(tmp_path / "survey1.npz"), cwd=tmp_path)
    merged = json.loads(companion("lake", "merge", str(tmp_path / "survey1.npz"), "--out", str(tmp_path / "lake.npz"), cwd=tmp_path).stdout)
    assert merged["known_cells"] > 20 and merged["max_sources"] == 1

    second = fly(tmp_path / "second", lake, extra=f"prior_map: {tmp_path / 'lake.npz'}\n")
    settings = json.loads((second / "settings.json").read_text())
    assert settings["prior_map"] == "prior_map.npz" and settings["route"]["enabled"] is True
    with open(second / "samples.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    planned = [r for r in rows if math.isfinite(float(r["waypoint_x_m"]))]
    assert len(planned) > 0.8 * len(rows), "the route planner ran on (nearly) every sample once the boat had a fix"
    assert {r["routing"] for r in rows} <= {"0", "1"}
    # the first mission, without a prior map, never planned
    with open(first / "samples.csv", newline="") as f:
        assert all(r["routing"] == "0" and r["waypoint_x_m"] == "nan" for r in csv.DictReader(f))
