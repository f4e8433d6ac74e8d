import pytest
import numpy as np

from training.analysis.bench import run_bench
from training.analysis.difficulty import difficulty_report, straight_line_unsafe


def test_bench_reports_positive_rates_for_each_variant(lake_dir):
    res = run_bench(str(lake_dir), n_envs=32, steps=20, sync_steps=5, variants=("gp", "no_gp"), progress=lambda *_: None)
    assert res["n_envs"] == 32 and res["env_steps_per_s"] > 0 and res["sync_vector_env_steps_per_s"] > 0
    assert set(res["variants"]) == {"gp", "no_gp"} and res["peak_rss_mb"] > 0


def test_straight_line_check_sees_the_deep_water(strip_maps):
    idx = np.zeros(2, int)
    start = np.array([[5.0, 8.0], [5.0, 8.0]])
    target = np.array([[35.0, 8.0], [35.0, 14.0]])  # along the strip / into the deep
    assert straight_line_unsafe(strip_maps, idx, start, target).tolist() == [False, True]


def test_depth_blind_controller_fails_where_the_line_is_unsafe(lake_maps):
    r = difficulty_report(lake_maps, episodes=120, n_boats=40)
    assert r["episodes"] == 120
    assert 0.0 <= r["straight_line_unsafe_fraction"] <= 1.0
    if r["goal_seeking_success_rate_when_line_unsafe"] is not None:
        assert r["goal_seeking_success_rate_when_line_unsafe"] < 0.2
    if r["goal_seeking_success_rate_when_line_safe"] is not None:
        assert r["goal_seeking_success_rate_when_line_safe"] > 0.6
    # The map-knowing controller goes around what the depth-blind one hits.
    assert r["oracle_success_rate"] > max(0.9, r["goal_seeking_success_rate"])
    assert r["oracle_depth_break_rate"] < 0.05 and 0 < r["oracle_mean_length_steps"] <= r["max_steps"]


def test_sac_gradient_rate_is_measured_and_threads_are_restored():
    import torch

    from training.analysis.bench import sac_gradient_rate

    before = torch.get_num_threads()
    rate = sac_gradient_rate([16, 16], threads=1, batch_size=32, obs_size=8, steps=20)
    assert rate > 0 and torch.get_num_threads() == before



def test_bench_times_the_world_again_beside_a_busy_neighbour_and_stops_it(lake_dir):
    import os

    from training.analysis.bench import busy_neighbour

    with busy_neighbour() as pid:
        with open(f"/proc/{pid}/stat") as f:
            assert f.read().split()[2] in "RS"  # alive: running (or between slices)
    assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] in "ZX"
    res = run_bench(str(lake_dir), n_envs=16, steps=10, sync_steps=3, variants=("gp",), progress=lambda *_: None)
    assert res["neighbour_process"] is True
    assert res["env_steps_per_s_with_neighbour"] == res["variants"]["gp"]["env_steps_per_s_with_neighbour"] > 0
    quiet = run_bench(str(lake_dir), n_envs=16, steps=10, sync_steps=3, variants=("gp",), progress=lambda *_: None, neighbour=False)
    assert quiet["neighbour_process"] is False and "env_steps_per_s_with_neighbour" not in quiet
    with pytest.raises(ValueError, match="--n-envs"):
        run_bench(str(lake_dir), n_envs=0, steps=10, variants=("gp",), progress=lambda *_: None)
