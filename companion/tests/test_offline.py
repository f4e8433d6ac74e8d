
import pytest
from companion.cli import main as companion
from companion.offline import bench


def test_bench_times_the_real_pipeline(policy_file):
    r = bench(policy_file, samples=200)
    assert r["obs_size"] == 60 and 0 < r["per_sample_ms"]["p50"] <= r["per_sample_ms"]["p99"] and r["peak_rss_mb"] > 10
    assert r["route"] is False and r["route_ms"] is None and r["plans"] == 0


def test_bench_reports_the_route_planners_share_of_each_sample(policy_file, tmp_path):
    import numpy as np

    depth = np.full((50, 50), 1.5, dtype=np.float32)  # 50 x 50 m at 1 m, a deep basin in the middle
    depth[18:32, 18:32] = 4.0
    np.savez(tmp_path / "lake.npz", depth=depth, resolution_m=np.float64(1.0))
    r = bench(policy_file, samples=150, prior=tmp_path / "lake.npz", period_ms=2)
    assert r["route"] is True and r["plans"] >= 10  # one plan every 10 samples
    share, whole = r["route_ms"], r["per_sample_ms"]
    assert 0 < share["p50"] <= share["p99"] <= share["max"] <= whole["max"]
    assert share["p50"] < whole["p50"]  # a part of the sample, not all of it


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


def _write_fix_log(path, fixes, sample_period_s=0.2, repeat_every=0):
    """samples.csv of a boat whose samples carry the fixes ``(t_s, x, y)``;
    with ``repeat_every`` k, every k-th sample carries the previous fix again."""
    import csv

    from companion.runlog import BASE_COLUMNS

    path.mkdir(parents=True, exist_ok=True)
    with open(path / "samples.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=BASE_COLUMNS)
        w.writeheader()
        for k, (t, x, y) in enumerate(fixes):
            row = dict.fromkeys(BASE_COLUMNS, "") | {"time_us": int((t + 0.01) * 1e6), "fix_type": 3, "fix_time_us": int(t * 1e6), "x_m": f"{x:.6f}", "y_m": f"{y:.6f}"}
            w.writerow(row)
            if repeat_every and k % repeat_every == 0:
                w.writerow(row | {"time_us": int((t + 0.01 + sample_period_s / 2) * 1e6)})


def _boat_track(n=600, period=0.2):
    """A boat that speeds up, slows, and turns back and forth: 5 Hz fixes of the truth."""
    import numpy as np

    t = np.arange(n) * period
    speed = 0.3 + 0.25 * np.sin(2 * np.pi * t / 17.0)
    yaw_rate = 0.4 * np.sin(2 * np.pi * t / 9.0)
    psi = np.cumsum(yaw_rate) * period
    x = 20 + np.cumsum(speed * np.cos(psi)) * period
    y = 20 + np.cumsum(speed * np.sin(psi)) * period
    return t, np.stack([x, y], axis=1)


def test_gnss_noise_recovers_the_per_fix_error_of_a_moving_boat(tmp_path):
    import numpy as np

    from companion.offline import gnss_noise

    t, truth = _boat_track()
    rng = np.random.default_rng(3)
    clean = gnss_noise(_log(tmp_path / "clean", t, truth))
    assert clean["gnss_noise_m"] < 0.002  # the track's own jerk at 5 Hz: millimetres
    assert clean["fixes"] == 600 and clean["fix_period_s"] == 0.2
    for sigma in (0.01, 0.03, 0.1):
        r = gnss_noise(_log(tmp_path / f"s{sigma}", t, truth + rng.normal(0, sigma, truth.shape)))
        assert r["gnss_noise_m"] == pytest.approx(sigma, rel=0.12)
        assert r["sigma_x_m"] == pytest.approx(sigma, rel=0.2) and r["sigma_y_m"] == pytest.approx(sigma, rel=0.2)


def _log(path, t, xy, **kw):
    _write_fix_log(path, list(zip(t, xy[:, 0], xy[:, 1])), **kw)
    return path


def test_gnss_noise_counts_a_repeated_fix_once_and_skips_gaps(tmp_path):
    import numpy as np

    from companion.offline import gnss_noise

    t, truth = _boat_track()
    noisy = truth + np.random.default_rng(4).normal(0, 0.02, truth.shape)
    plain = gnss_noise(_log(tmp_path / "plain", t, noisy))
    repeated = gnss_noise(_log(tmp_path / "repeated", t, noisy, repeat_every=5))
    assert repeated == plain  # the same fixes; a sample that carried one twice adds nothing
    # Fixes lost for 2 s in the middle: the differences across the gap are left out,
    # not read as a jump (the boat moved ~0.6 m meanwhile).
    keep = np.ones(len(t), bool)
    keep[300:310] = False
    gap = gnss_noise(_log(tmp_path / "gap", t[keep], noisy[keep]))
    assert gap["fixes"] == 590 and gap["differences_used"] == plain["differences_used"] - 13
    assert gap["gnss_noise_m"] == pytest.approx(plain["gnss_noise_m"], rel=0.05)
    # The firmware rebooted half-way (its clock starts again): both halves count, not the step between.
    restarted = t.copy()
    restarted[300:] -= t[300] - 1.0
    reboot = gnss_noise(_log(tmp_path / "reboot", restarted, noisy))
    assert reboot["fixes"] == 600 and reboot["differences_used"] == plain["differences_used"] - 3


def test_gnss_noise_refuses_a_log_too_short_or_without_fix_times(tmp_path, capsys):
    import numpy as np

    t, truth = _boat_track(n=20)
    _log(tmp_path / "short", t, truth)
    assert companion(["gnss-noise", str(tmp_path / "short")]) == 2
    assert "20 GNSS fixes logged; at least 30 needed" in capsys.readouterr().err
    old = tmp_path / "old"
    old.mkdir()
    (old / "samples.csv").write_text("time_us,x_m,y_m,fix_type\n1,0,0,3\n")
    assert companion(["gnss-noise", str(old)]) == 2
    assert "no fix_time_us column" in capsys.readouterr().err
    t, truth = _boat_track()
    _log(tmp_path / "ok", t, truth + np.random.default_rng(5).normal(0, 0.05, truth.shape))
    assert companion(["gnss-noise", str(tmp_path / "ok")]) == 0
    out = capsys.readouterr()
    assert '"gnss_noise_m": 0.0' in out.out and "randomization.gnss_noise_m=0.0" in out.err
