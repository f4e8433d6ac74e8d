"""A whole mission in the loop on the wall clock: firmware SITL (real time), simulated boat and lake, the real companion."""

from pathlib import Path

import pytest

from mission import run

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def test_maps(tmp_path_factory):
    from training.sim.maps import generate_lake, map_seeds

    d = tmp_path_factory.mktemp("lakes")
    seed = map_seeds("test", 1)[0]
    generate_lake(seed).save(d / f"lake_{seed}.npz")
    return d


def test_mission_on_an_unseen_lake_ends_and_agrees_with_the_world(tmp_path, test_maps):
    res = run(str(test_maps), 0, seed=3, policy=ROOT / "models" / "gp_seed0.onnx", workdir=tmp_path, max_geodesic_m=22, mission_s=60, clock="real")
    s = res["summary"]
    assert res["world_track_length_m"] > 0.5  # the policy's commands moved the simulated boat
    assert s["samples"] > 10 and s["compute_ms"]["p99"] < 50
    lo, hi = res["world_depth_range_m"]
    if res["outcome"] == "success":
        assert res["world_end_distance_to_target_m"] <= 1.5
    elif res["reason"].startswith("depth") and "beyond" in res["reason"]:
        assert hi >= 3.0 - 0.15  # the world did take the boat that deep
    elif "too shallow" in res["reason"]:
        assert lo <= 0.1 + 0.15
    else:
        assert res["outcome"] in ("stopped", "aborted") and res["reason"]
