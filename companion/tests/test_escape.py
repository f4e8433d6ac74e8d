"""companion.escape: the detour target for a boat that has stopped moving."""

import math

import numpy as np
import pytest

from companion.escape import MISSION_DEFAULT, EscapeConfig, StuckEscape

CFG = EscapeConfig(stuck_s=30.0, move_m=2.0, escape_s=20.0, angle_deg=90.0)
TARGET = np.array([[10.0, 5.0]])  # 10 m east of the boat


def _run(esc, times, xy=(0.0, 5.0)):
    here = np.array([xy])
    return [esc.target(t, here, TARGET) for t in times]


def test_a_parked_boat_is_shown_the_target_turned_right_then_left():
    esc = StuckEscape(CFG, 1)
    esc.reset(0.0, np.array([[0.0, 5.0]]))
    out = _run(esc, np.arange(0.0, 29.9, 0.2))
    assert all(np.array_equal(o, TARGET) for o in out) and esc.escapes[0] == 0
    (first,) = _run(esc, [30.0])
    np.testing.assert_allclose(first, [[0.0, -5.0]], atol=1e-9)  # 10 m to the boat's south: east turned 90 deg to the right
    assert esc.escaping[0] and esc.escapes[0] == 1
    (during,) = _run(esc, [49.8])
    np.testing.assert_allclose(during, first, atol=1e-9)
    # The escape did not move the boat: the other side at once.
    (second,) = _run(esc, [50.0])
    np.testing.assert_allclose(second, [[0.0, 15.0]], atol=1e-9)
    assert esc.escapes[0] == 2


def test_moving_restarts_the_clock_and_a_successful_escape_gives_the_target_back():
    esc = StuckEscape(CFG, 1)
    esc.reset(0.0, np.array([[0.0, 5.0]]))
    # Creeping 1 m every 10 s (3 m in every 30 s) never counts as parked ...
    for t in np.arange(0.0, 200.0, 0.2):
        esc.target(t, np.array([[float(t // 10), 5.0]]), TARGET)
    assert esc.escapes[0] == 0
    # ... 1.5 m in 30 s does (1 m a step: every 20 s) ...
    creep = StuckEscape(CFG, 1)
    creep.reset(0.0, np.array([[0.0, 5.0]]))
    for t in np.arange(0.0, 31.0, 0.2):
        creep.target(t, np.array([[float(t // 20) * 1.5, 5.0]]), TARGET)
    assert creep.escapes[0] == 1
    # ... and so does holding still for 30 s; then moving away during the escape ends it with the real target.
    _run(esc, np.arange(200.0, 231.0, 0.2), xy=(13.5, 5.0))
    assert esc.escaping[0] and esc.escapes[0] == 1
    (after,) = _run(esc, [251.0], xy=(13.5, 9.0))
    np.testing.assert_array_equal(after, TARGET)
    assert not esc.escaping[0] and esc.escapes[0] == 1
    # A new episode starts clean.
    esc.reset(0.0, np.array([[0.0, 5.0]]))
    assert esc.escapes[0] == 0 and not esc.escaping[0] and esc.side[0] == 1.0


def test_boats_outside_the_mask_are_not_advanced():
    esc = StuckEscape(CFG, 2)
    here = np.array([[0.0, 5.0], [0.0, 5.0]])
    esc.reset(0.0, here)
    for t in np.arange(0.0, 31.0, 0.2):
        out = esc.target(t, here, np.repeat(TARGET, 2, axis=0), mask=np.array([True, False]))
    assert list(esc.escapes) == [1, 0]
    np.testing.assert_array_equal(out[1], TARGET[0])


@pytest.mark.parametrize(
    "bad, match",
    [({"stuck_s": -1.0}, "stuck_s"), ({"move_m": 0.0}, "move_m"), ({"escape_s": math.nan}, "escape_s"), ({"angle_deg": 270.0}, "angle_deg")],
)
def test_bad_settings_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        EscapeConfig(**bad)


def test_off_means_off():
    assert not EscapeConfig().enabled and MISSION_DEFAULT.enabled
    with pytest.raises(ValueError, match="off"):
        StuckEscape(EscapeConfig(), 1)


def test_the_mission_default_turns_45_degrees_after_30_s():
    esc = StuckEscape(MISSION_DEFAULT, 1)
    esc.reset(0.0, np.array([[0.0, 5.0]]))
    before = _run(esc, [29.8])[0]
    (turned,) = _run(esc, [30.0])
    np.testing.assert_array_equal(before, TARGET)
    np.testing.assert_allclose(turned, [[10 * math.cos(math.pi / 4), 5.0 - 10 * math.sin(math.pi / 4)]], atol=1e-9)


def test_the_pilots_escape_waits_for_a_position(policy_file):
    """Samples without a fix neither start the escape's clock nor count as parked."""
    from companion.belief import BeliefConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy

    p = Pilot(OnnxPolicy(policy_file), BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0), escape=MISSION_DEFAULT)
    nan = (math.nan, math.nan)
    for k in range(200):  # 40 s without a fix
        assert not p.step(k * 200_000, nan, 0.0, 0.0, None, compass_deg=0.0).escaping
    steps = [p.step((200 + k) * 200_000, (10.0, 10.0), 0.0, 0.0, None, compass_deg=0.0) for k in range(151)]
    assert not any(s.escaping for s in steps[:150]) and steps[150].escaping and steps[150].escape_started  # 30 s after the first fix
    assert p.first_us == 200 * 200_000
