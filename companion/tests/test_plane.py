"""The plane fitted to the boat's last readings (gp_plane's slopes)."""

import math

import numpy as np
import pytest

from companion.plane import PlaneConfig, ReadingPlane


def bottom(xy):
    """A tilted lake bed: 1 m at the origin, 0.2 m/m deeper eastward, 0.1 m/m shallower northward."""
    return 1.0 + 0.2 * xy[..., 0] - 0.1 * xy[..., 1]


def test_a_zigzag_over_a_tilted_bed_recovers_its_slope_in_every_direction():
    plane = ReadingPlane(1)
    for k in range(16):  # 0.2 m steps east, 1 m side to side
        xy = np.array([[10.0 + 0.2 * k, 10.0 + (1.0 if k % 2 else 0.0)]])
        plane.update(xy, bottom(xy))
    np.testing.assert_allclose(plane.gradient(xy)[0], [0.2, -0.1], atol=2e-3)
    # facing east: forward +0.2, backward -0.2, left (north) -0.1, right +0.1
    np.testing.assert_allclose(plane.slopes(xy, np.array([0.0]))[0], [0.2, -0.2, -0.1, 0.1], atol=2e-3)
    # facing north: forward -0.1, left (west) -0.2
    np.testing.assert_allclose(plane.slopes(xy, np.array([math.pi / 2]))[0], [-0.1, 0.1, -0.2, 0.2], atol=2e-3)


def test_a_straight_track_gives_the_slope_along_it_and_next_to_none_across():
    plane = ReadingPlane(1)
    for k in range(16):
        xy = np.array([[10.0 + 0.2 * k, 10.0]])
        plane.update(xy, bottom(xy))
    fwd, _, left, _ = plane.slopes(xy, np.array([0.0]))[0]
    assert fwd == pytest.approx(0.2, abs=2e-3)
    assert abs(left) < 0.02  # the readings cannot tell it; the ridge keeps it near 0, not at the true -0.1


def test_fewer_than_three_readings_give_zero_and_bad_readings_are_skipped():
    plane = ReadingPlane(2)
    xy = np.array([[1.0, 1.0], [5.0, 5.0]])
    plane.update(xy, np.array([1.0, np.nan]))  # boat 1's dropout changes nothing
    plane.update(xy + [0.2, 0.0], np.array([1.1, 2.0]))
    assert plane.count.tolist() == [2, 1]
    assert (plane.slopes(xy, np.zeros(2)) == 0).all()
    plane.update(np.array([[1.4, 1.2], [np.nan, 5.0]]), np.array([1.2, 2.0]))
    assert plane.count.tolist() == [3, 1]
    assert plane.slopes(xy, np.zeros(2))[0, 0] > 0.3 and (plane.slopes(xy, np.zeros(2))[1] == 0).all()


def test_old_and_far_readings_weigh_less():
    """Readings of an old, steeper patch far behind move the fit less than the recent ones."""
    plane = ReadingPlane(1, PlaneConfig(readings=16))
    for k in range(8):  # far west, steep: 1.0 m/m eastward
        xy = np.array([[2.0 + 0.2 * k, 10.0 + 0.3 * (k % 2)]])
        plane.update(xy, 1.0 * xy[:, 0])
    for k in range(8):  # here, 0.2 m/m
        xy = np.array([[20.0 + 0.2 * k, 10.0 + 0.3 * (k % 2)]])
        plane.update(xy, 3.0 + 0.2 * xy[:, 0])
    assert plane.gradient(xy)[0, 0] == pytest.approx(0.2, abs=0.01)


def test_reset_forgets_only_the_selected_boats():
    plane = ReadingPlane(2)
    for k in range(10):
        xy = np.array([[10.0 + 0.2 * k, 10.0 + 1.0 * (k % 2)]] * 2)
        plane.update(xy, bottom(xy))
    plane.reset(np.array([True, False]))
    assert plane.count.tolist() == [0, 10]
    s = plane.slopes(xy, np.zeros(2))
    assert (s[0] == 0).all() and s[1, 0] == pytest.approx(0.2, abs=5e-3)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="readings"):
        PlaneConfig(readings=2)
    with pytest.raises(ValueError, match="decay"):
        PlaneConfig(decay=0.0)


def test_the_pilot_of_a_gp_plane_policy_fits_the_plane_to_its_readings(tmp_path):
    """The companion runs gp_plane: the mission check accepts the policy, and the
    pilot's observation carries the slope of the bed its readings lie on."""
    from policy_factory import make_policy

    from companion.belief import BeliefConfig
    from companion.mission import policy_problems
    from companion.observation import ObservationConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy

    path = make_policy(tmp_path / "plane.onnx", variant="gp_plane")
    assert policy_problems(path) == []
    pilot = Pilot(OnnxPolicy(path), BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0))
    names = ObservationConfig(variant="gp_plane").feature_names
    for k in range(12):  # north at 1 m/s, 0.5 m side to side, compass on; the bed 0.1 m/m shallower northward
        x, y = 10.0 + (0.5 if k % 2 else 0.0), 10.0 + 0.2 * k
        step = pilot.step(k * 200_000, (x, y), 1.0, 0.0, (x, y, 2.0 - 0.1 * (y - 10.0)), compass_deg=0.0)
        pilot.commit(step.action)
    frame = step.obs.reshape(4, -1)[-1]
    assert frame[names.index("plane_forward")] == pytest.approx(-0.1, abs=0.01)
    assert frame[names.index("plane_left")] == pytest.approx(0.0, abs=0.01)


def test_the_pilot_uses_the_plane_settings_the_policy_was_trained_with(tmp_path):
    from policy_factory import make_policy

    from companion.belief import BeliefConfig
    from companion.mission import policy_problems
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy

    path = make_policy(tmp_path / "p.onnx", variant="gp_plane", world_extra={"plane": {"readings": 6, "decay": 0.7}})
    pilot = Pilot(OnnxPolicy(path), BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0))
    assert pilot.plane.cfg == PlaneConfig(readings=6, decay=0.7)
    odd = make_policy(tmp_path / "odd.onnx", variant="gp_plane", world_extra={"plane": {"readings": 6, "window_s": 2.0}})
    assert policy_problems(odd) == ["policy: trained with plane settings this companion does not have (window_s): update the companion"]
