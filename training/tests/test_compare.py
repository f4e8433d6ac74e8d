"""Paired evaluation: every policy meets the same episodes; ``compare`` on them."""

import json

import numpy as np
import pytest

from training.cli import main
from training.analysis.compare import mcnemar_p, paired_difference
from training.analysis.difficulty import goal_seeking_action
from training.sim.rollout import run_episodes
from training.sim.world import BoatWorld

DEPLOYMENT = {"variant": "gp", "max_steps": 80, "randomization": "deployment"}


def _same_rows(a, b, keys=("map_index", "start_xy", "target_xy")):
    return all(np.array_equal(a[k], b[k]) for k in keys)


def test_a_paired_episode_is_the_same_on_any_boat_and_for_any_policy(lake_maps):
    three = run_episodes(BoatWorld(3, DEPLOYMENT, seed=0, maps=lake_maps), goal_seeking_action, 7, paired_seed=5)
    five = run_episodes(BoatWorld(5, DEPLOYMENT, seed=40, maps=lake_maps), goal_seeking_action, 7, paired_seed=5)
    assert list(three["episode"]) == list(range(7)) == list(five["episode"])
    # Same episodes (map, start, target, and the noise: same outcome and length under the same policy).
    assert _same_rows(three, five, ("map_index", "start_xy", "target_xy", "outcome", "length", "start_geodesic_m"))
    assert np.allclose(three["sum_dr"], five["sum_dr"])
    # Another policy, whose episodes end at other times, meets them too.
    still = run_episodes(BoatWorld(3, DEPLOYMENT, seed=0, maps=lake_maps), lambda w: np.zeros((w.n, 2)), 7, paired_seed=5)
    assert _same_rows(three, still) and not np.array_equal(three["length"], still["length"])
    other = run_episodes(BoatWorld(3, DEPLOYMENT, seed=0, maps=lake_maps), goal_seeking_action, 7, paired_seed=6)
    assert not np.array_equal(three["start_xy"], other["start_xy"])


def test_unpaired_episodes_follow_the_boats_not_the_episode_number(lake_maps):
    """Without pairing (the default, as every committed result) a policy's
    episodes depend on when its boats finish: the reason for --paired."""
    seek = run_episodes(BoatWorld(3, DEPLOYMENT, seed=0, maps=lake_maps), goal_seeking_action, 7)
    still = run_episodes(BoatWorld(3, DEPLOYMENT, seed=0, maps=lake_maps), lambda w: np.zeros((w.n, 2)), 7)
    assert not _same_rows(seek, still)


def test_mcnemar_exact_p_values():
    assert mcnemar_p(0, 0) == 1.0
    assert mcnemar_p(0, 10) == pytest.approx(2 / 1024)
    assert mcnemar_p(5, 5) == 1.0
    assert mcnemar_p(15, 5) == pytest.approx(2 * 21700 / 2**20)  # sum of C(20, 0..5) = 21700
    assert mcnemar_p(600, 400) < 1e-9  # no overflow at a thousand discordant episodes


def test_paired_difference_counts_and_interval():
    a = np.array([1, 1, 0, 0, 1, 0, 1, 0])
    b = np.array([1, 0, 1, 1, 1, 0, 1, 1])
    d = paired_difference(a, b)
    assert d["a"] == 0.5 and d["b"] == 0.75 and d["difference"] == 0.25
    assert (d["only_a"], d["only_b"]) == (1, 3)
    lo, hi = d["ci95"]
    assert lo < 0.25 < hi and hi - lo == pytest.approx(2 * 1.96 * np.std(b - a, ddof=1) / np.sqrt(8))
    same = paired_difference(a, a)
    assert same["difference"] == 0 and same["se"] == 0 and same["se_if_unpaired"] > 0


def test_compare_cli_on_paired_and_unpaired_evaluations(lake_dir, tmp_path, capsys):
    def ev(policy, name, *extra):
        j = tmp_path / f"{name}.json"
        assert main(["evaluate", "--policy", policy, "--maps", str(lake_dir), "--episodes", "12", "--max-steps", "150", "--json", str(j), *extra]) == 0
        return j

    seek = ev("baseline:goal_seeking", "seek", "--paired")
    band = ev("baseline:band_follower", "band", "--paired")
    assert json.loads(seek.read_text())["paired"] is True
    capsys.readouterr()
    out = tmp_path / "cmp.json"
    assert main(["compare", str(seek), str(band), "--json", str(out), "--md", str(tmp_path / "cmp.md")]) == 0
    printed = capsys.readouterr().out
    rows = json.loads(out.read_text())
    r = rows[0]
    s_seek = json.loads(seek.read_text())["success_rate"]
    s_band = json.loads(band.read_text())["success_rate"]
    assert r["episodes"] == 12 and r["success"]["a"] == pytest.approx(s_seek) and r["success"]["b"] == pytest.approx(s_band)
    assert r["success"]["difference"] == pytest.approx(s_band - s_seek)
    assert "McNemar" in printed and (tmp_path / "cmp.md").read_text() == printed
    # Other episodes (another seed), another episode count, too few files or a missing one are refused.
    other = ev("baseline:band_follower", "other_seed", "--paired", "--seed", "1")
    assert main(["compare", str(seek), str(other)]) == 2
    assert "differ" in capsys.readouterr().err
    j = tmp_path / "short.json"
    assert main(["evaluate", "--policy", "baseline:goal_seeking", "--maps", str(lake_dir), "--episodes", "10", "--max-steps", "150", "--paired", "--json", str(j)]) == 0
    assert main(["compare", str(seek), str(j)]) == 2
    assert "not the same episodes" in capsys.readouterr().err
    assert main(["compare", str(seek)]) == 2
    assert main(["compare", str(seek), str(tmp_path / "missing.json")]) == 2
