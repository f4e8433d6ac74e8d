import pytest

from companion.cli import main as companion
from companion.offline import bench


def test_bench_times_the_real_pipeline(policy_file):
    r = bench(policy_file, samples=200)
    assert r["obs_size"] == 60 and 0 < r["per_sample_ms"]["p50"] <= r["per_sample_ms"]["p99"] and r["peak_rss_mb"] > 10


def test_replay_and_survey_refuse_a_directory_that_is_not_a_run(tmp_path, capsys):
    assert companion(["replay", str(tmp_path)]) == 2
    assert "not a run directory" in capsys.readouterr().err
    assert companion(["survey", str(tmp_path), "--out", str(tmp_path / "m.npz")]) == 2
