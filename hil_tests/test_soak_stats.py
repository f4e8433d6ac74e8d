"""soak.py's statistics on hand-made outcomes: the paired test and how loop missions ended."""

import pytest

from soak import loop_ends, mcnemar_p


def row(sim, hil, reason, world):
    return {"sim_success": sim, "hil_success": hil, "hil_reason": reason, "world_outcome": world}


def test_mcnemar_counts_only_discordant_pairs_and_is_two_sided():
    assert mcnemar_p([True] * 10, [True] * 10) == 1.0  # no discordant pair: no evidence
    # 10 discordant, all one way: 2 * 0.5**10
    sim, hil = [True] * 10 + [False] * 5, [False] * 10 + [False] * 5
    assert mcnemar_p(sim, hil) == pytest.approx(2 / 1024)
    assert mcnemar_p(hil, sim) == mcnemar_p(sim, hil)  # either direction
    # 3 one way, 1 the other: 2 * (C(4,0) + C(4,1)) / 16
    assert mcnemar_p([True, True, True, False], [False, False, False, True]) == pytest.approx(2 * 5 / 16)


def test_loop_ends_tell_a_supervisor_stop_on_a_reading_from_a_true_depth_break():
    rows = [
        row(True, False, "depth 3.05 m beyond the limit L_d = 3 m", "running"),
        row(True, False, "depth 3.11 m beyond the limit L_d = 3 m", "depth_break"),
        row(True, False, "depth 0.04 m too shallow (limit 0.1 m)", "running"),
        row(True, False, "mission timeout (80 s)", "running"),
        row(True, True, "target reached", "success"),
        row(True, False, "link lost (no sample for 1 s)", "running"),
    ]
    assert loop_ends(rows) == {
        "supervisor stop on a reading (true depth still safe)": 2,
        "depth break": 1,
        "mission timeout": 1,
        "success": 1,
        "link lost (no sample for 1 s)": 1,
    }


def test_truth_compare_measures_how_far_behind_the_companion_placed_the_boat(tmp_path):
    """A boat at 1 m/s along x whose logged fix is 0.1 s (10 cm) behind, with
    readings another 0.1 s older: compare() reads those lags off the true track."""
    import csv

    from companion.runlog import BASE_COLUMNS
    from truth_compare import compare

    track = [(k * 0.01, 5.0 + k * 0.01, 10.0) for k in range(1001)]  # 10 s at 1 m/s, every 10 ms
    with open(tmp_path / "samples.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=BASE_COLUMNS)
        w.writeheader()
        for k in range(1, 50):
            t = 0.2 * k
            w.writerow(dict.fromkeys(BASE_COLUMNS, "") | {
                "time_us": int((100.0 + t) * 1e6), "x_m": 5.0 + t - 0.1, "y_m": 10.0, "speed_mps": 1.02,
                "depth_fresh": "1", "reading_x_m": 5.0 + t - 0.2, "reading_y_m": 10.0,
            })
    out = compare({"track_since_armed": track, "run_dir": str(tmp_path), "armed_at_s": 100.0})
    assert out["moving_samples"] == 49
    assert out["position_error_m"]["p50"] == pytest.approx(0.1, abs=1e-6)
    assert out["position_behind_s"]["p50"] == pytest.approx(0.1, abs=1e-6)
    assert out["reading_behind_sample_s"]["p50"] == pytest.approx(0.2, abs=1e-6)
    assert out["speed_error_mps"]["p95"] == pytest.approx(0.02, abs=1e-6)


def test_a_soak_from_a_later_first_mission_flies_the_same_missions_under_the_same_numbers(tmp_path):
    """`soak.py --first 2` numbers its missions 2, 3, 4: each flies the lake and
    the episode mission k always has (a soak from 0 gives mission 2 the same
    simulator outcome), and the loop outcomes it reuses are taken by mission
    number, not by position."""
    from pathlib import Path

    from soak import soak
    from training.sim.maps import generate_lake, map_seeds
    from training.sim.mapset import MapSet

    for seed in map_seeds("test", 4):
        generate_lake(seed).save(tmp_path / f"lake_{seed}.npz")
    lakes = MapSet.from_dir(tmp_path)
    policy = Path(__file__).resolve().parents[1] / "models" / "default.onnx"
    # hand-made loop outcomes: mission k succeeded in the loop where k is odd
    loop = {"rows": [{"mission": k, "lake": lakes.names[k % lakes.n_maps], "hil_success": k % 2 == 1, "hil_outcome": "x", "hil_reason": "y"} for k in range(6)]}
    later = soak(policy, lakes, 3, log=lambda line: None, reuse_loop=loop, first=2)
    assert later["first_mission"] == 2 and [r["mission"] for r in later["rows"]] == [2, 3, 4]
    assert [r["lake"] for r in later["rows"]] == [lakes.names[2], lakes.names[3], lakes.names[0]]
    assert [r["hil_success"] for r in later["rows"]] == [False, True, False]
    early = soak(policy, lakes, 3, log=lambda line: None, reuse_loop=loop)
    assert early["rows"][2]["sim_success"] == later["rows"][0]["sim_success"]
