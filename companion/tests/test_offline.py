
from companion.cli import main as companion
from companion.offline import bench


def test_bench_times_the_real_pipeline(policy_file):
    r = bench(policy_file, samples=200)
    assert r["obs_size"] == 60 and 0 < r["per_sample_ms"]["p50"] <= r["per_sample_ms"]["p99"] and r["peak_rss_mb"] > 10


def test_replay_and_survey_refuse_a_directory_that_is_not_a_run(tmp_path, capsys):
    assert companion(["replay", str(tmp_path)]) == 2
    assert "not a run directory" in capsys.readouterr().err
    assert companion(["survey", str(tmp_path), "--out", str(tmp_path / "m.npz")]) == 2


def test_a_prior_map_seeds_the_belief_mean(policy_file):
    import numpy as np

    from companion.belief import BeliefConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy

    depth = np.full((500, 500), 2.5, dtype=np.float32)  # 50 x 50 m at 10 cm
    depth[:, :100] = np.nan  # the western 10 m unknown
    depth[:50, 200:] = -1.0  # land
    p = Pilot(OnnxPolicy(policy_file), BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0), prior_depth=(depth, 0.1))
    mean = p.belief.mean[0]
    assert mean[30, 30] == 2.5 and mean[30, 5] == 1.5  # known water; unknown keeps the prior
    assert mean[2, 30] == 1.5  # land is not water depth
    assert (p.belief.confidence[0] == 0).all()
