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
