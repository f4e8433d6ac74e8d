import math

import numpy as np
import pytest

from companion.belief import BeliefConfig, GPBelief
from companion.observation import VARIANTS, FrameStack, ObservationConfig, build_frame, probe_points, target_range_bearing


def test_frame_sizes_per_variant():
    sizes = {v: ObservationConfig(variant=v).frame_size for v in VARIANTS}
    assert sizes["gp"] == 15 and sizes["gp_extrap_variance"] == 15
    assert sizes["gp_plain"] == sizes["gp_extrap"] == sizes["privileged"] == sizes["lstm"] == 11
    assert sizes["no_gp"] == 7
    assert sizes["gp_plane"] == 19 and ObservationConfig(variant="gp_plane").feature_names[-4:] == ("plane_forward", "plane_backward", "plane_left", "plane_right")
    assert ObservationConfig(variant="gp", n_frames=4).size == 60


def test_unknown_variant_is_refused():
    with pytest.raises(ValueError, match="unknown observation variant"):
        ObservationConfig(variant="gps")


def test_probe_points_follow_the_heading():
    pts = probe_points(np.array([[10.0, 10.0]]), np.array([math.pi / 2]), 2.0)  # facing north
    np.testing.assert_allclose(pts[0], [[10, 12], [10, 8], [8, 10], [12, 10]], atol=1e-12)


def test_target_bearing_is_positive_to_the_left():
    rng_, bearing = target_range_bearing(np.array([[0.0, 0.0]]), np.array([0.0]), np.array([[3.0, 4.0]]))
    assert rng_[0] == pytest.approx(5.0)
    assert bearing[0] == pytest.approx(math.atan2(4, 3))
    _, behind = target_range_bearing(np.array([[0.0, 0.0]]), np.array([0.0]), np.array([[-1.0, -1e-9]]))
    assert behind[0] == pytest.approx(-math.pi, abs=1e-6)


def test_gp_frame_reads_gradients_and_confidence_from_the_belief():
    bcfg = BeliefConfig(extrapolation=False, prior_mean_m=1.5)
    belief = GPBelief(bcfg, (30, 30), n=1)
    xy = np.array([[15.0, 15.0]])
    belief.update(xy, np.array([1.0]))
    cfg = ObservationConfig(variant="gp", probe_distance_m=2.0, depth_limit_m=3.0, gradient_reference="reading")
    f = build_frame(
        cfg,
        xy=xy,
        heading_rad=np.array([0.0]),
        target_xy=np.array([[25.0, 15.0]]),
        surge_accel=np.array([0.5]),
        yaw_accel=np.array([-1.0]),
        prev_action=np.array([[0.3, -0.2]]),
        depth_m=np.array([1.0]),
        belief=belief,
    )[0]
    names = cfg.feature_names
    v = dict(zip(names, f))
    assert v["range"] == pytest.approx(10 / 50)
    assert v["bearing"] == pytest.approx(0.0)
    assert v["surge_accel"] == pytest.approx(0.5) and v["yaw_accel"] == pytest.approx(-0.5)
    assert v["prev_u"] == pytest.approx(0.3) and v["prev_w"] == pytest.approx(-0.2)
    assert v["depth"] == pytest.approx(1 / 3)
    mu = belief.sample(probe_points(xy, np.array([0.0]), 2.0), "mean")[0]
    for k, d in enumerate(("forward", "backward", "left", "right")):
        assert v[f"grad_{d}"] == pytest.approx((mu[k] - 1.0) / 2.0, abs=1e-6)
        assert 0.0 < v[f"proxy_{d}"] < 1.0
    # Symmetric belief around one reading: equal gradients in all four directions.
    assert np.ptp([v[f"grad_{d}"] for d in ("forward", "backward", "left", "right")]) < 1e-5


def test_privileged_frame_needs_and_uses_given_gradients():
    cfg = ObservationConfig(variant="privileged")
    kw = dict(
        xy=np.zeros((2, 2)) + 5,
        heading_rad=np.zeros(2),
        target_xy=np.zeros((2, 2)),
        surge_accel=np.zeros(2),
        yaw_accel=np.zeros(2),
        prev_action=np.zeros((2, 2)),
        depth_m=np.ones(2),
    )
    with pytest.raises(ValueError, match="needs gradients"):
        build_frame(cfg, **kw)
    g = np.array([[0.1, -0.1, 0.2, -0.2], [0, 0, 0, 0.5]])
    f = build_frame(cfg, gradients=g, **kw)
    np.testing.assert_allclose(f[:, 7:11], g, atol=1e-7)


def test_frame_stack_keeps_oldest_first_and_resets_by_mask():
    cfg = ObservationConfig(variant="no_gp", n_frames=3)
    st = FrameStack(cfg, 2)
    first = np.arange(14, dtype=np.float32).reshape(2, 7)
    obs = st.reset(first)
    assert np.array_equal(obs[0], np.tile(first[0], 3))
    second = first + 100
    obs = st.push(second)
    assert np.array_equal(obs[0, -7:], second[0]) and np.array_equal(obs[0, :7], first[0])
    obs = st.reset(first * 0 - 1, np.array([False, True]))
    assert np.array_equal(obs[1], np.full(21, -1.0))
    assert np.array_equal(obs[0, -7:], second[0])


def test_frame_stack_with_a_stride_shows_frames_that_many_steps_apart():
    cfg = ObservationConfig(variant="no_gp", n_frames=3, frame_stride=2)
    assert cfg.size == 21  # the same inputs as three consecutive frames
    st = FrameStack(cfg, 2)
    f = [np.full((2, 7), k, dtype=np.float32) for k in range(7)]
    obs = st.reset(f[0])
    for k in range(1, 5):
        obs = st.push(f[k])
    assert obs[0, ::7].tolist() == [0, 2, 4]  # oldest first, two steps apart
    obs = st.push(f[5])
    assert obs[1, ::7].tolist() == [1, 3, 5]
    obs = st.reset(f[6], np.array([True, False]))
    assert obs[0, ::7].tolist() == [6, 6, 6] and obs[1, ::7].tolist() == [1, 3, 5]
    with pytest.raises(ValueError, match="frame_stride"):
        ObservationConfig(frame_stride=0)


def test_frame_stack_with_lags_shows_the_last_steps_and_older_ones():
    cfg = ObservationConfig(variant="no_gp", frame_lags=(0, 1, 6, 3))
    assert cfg.n_frames == 4 and cfg.lags == (6, 3, 1, 0) and cfg.size == 28
    assert ObservationConfig(variant="no_gp", n_frames=3, frame_stride=2).lags == (4, 2, 0)
    st = FrameStack(cfg, 2)
    f = [np.full((2, 7), k, dtype=np.float32) for k in range(12)]
    obs = st.reset(f[0])
    assert obs[0, ::7].tolist() == [0, 0, 0, 0]  # before there is a past, the first frame stands for it
    for k in range(1, 10):
        obs = st.push(f[k])
    assert obs[0, ::7].tolist() == [3, 6, 8, 9]  # steps 9-6, 9-3, 9-1 and 9, oldest first
    obs = st.reset(f[10], np.array([False, True]))
    obs = st.push(f[11])
    assert obs[0, ::7].tolist() == [4, 7, 9, 11] and obs[1, ::7].tolist() == [10, 10, 10, 11]
    for bad, match in (({"frame_lags": (1, 2)}, "hold 0"), ({"frame_lags": (0, 1, 1)}, "distinct"), ({"frame_lags": (0, -2)}, ">= 0"), ({"frame_lags": (0, 4), "frame_stride": 2}, "not both")):
        with pytest.raises(ValueError, match=match):
            ObservationConfig(**bad)


def test_ring_points_start_at_the_bow_and_turn_left():
    from companion.observation import ring_points

    pts = ring_points(np.array([[10.0, 10.0]]), np.array([math.pi / 2]), (4.0, 8.0), 4)  # facing north
    np.testing.assert_allclose(pts[0], [[10, 14], [6, 10], [10, 6], [14, 10], [10, 18], [2, 10], [10, 2], [18, 10]], atol=1e-12)


def test_gp_ring_frame_remembers_a_shallow_bank_beside_the_boat():
    cfg = ObservationConfig(variant="gp_ring", probe_distance_m=2.0, depth_limit_m=3.0)
    assert cfg.frame_size == 15 + 2 * 2 * 8
    assert cfg.feature_names[:15] == ObservationConfig(variant="gp").feature_names
    bcfg = BeliefConfig(extrapolation=False, prior_mean_m=1.5, lengthscale_m=3.0)  # a bank 4 m away reaches the ring
    belief = GPBelief(bcfg, (60, 60), n=1)
    bank = np.array([[15.0, 19.0]])  # 4 m to the left of a boat at (15, 15) facing east
    for _ in range(5):
        belief.update(bank, np.array([0.3]))
    f = build_frame(
        cfg,
        xy=np.array([[15.0, 15.0]]),
        heading_rad=np.array([0.0]),
        target_xy=np.array([[25.0, 15.0]]),
        surge_accel=np.zeros(1),
        yaw_accel=np.zeros(1),
        prev_action=np.zeros((1, 2)),
        depth_m=np.array([1.5]),
        belief=belief,
    )[0]
    v = dict(zip(cfg.feature_names, f))
    left, ahead, far = v["ring_depth_4m_90deg"], v["ring_depth_4m_0deg"], v["ring_depth_8m_270deg"]
    assert left == pytest.approx(0.3 / 3.0, abs=0.02)  # the bank reads shallow
    assert left < ahead < far  # nearer the bank, shallower
    assert far == pytest.approx(1.5 / 3.0, abs=1e-6)  # 12 m from it: the prior
    assert v["ring_confidence_4m_90deg"] > v["ring_confidence_4m_0deg"] > v["ring_confidence_8m_270deg"] == 0.0


def test_ring_needs_directions():
    with pytest.raises(ValueError, match="ring"):
        ObservationConfig(variant="gp_ring", ring_directions=0)


def test_gp_plane_frame_carries_the_readings_slope_and_needs_the_readings():
    from companion.plane import ReadingPlane

    cfg = ObservationConfig(variant="gp_plane", probe_distance_m=2.0, depth_limit_m=3.0)
    belief = GPBelief(BeliefConfig(), (50, 50), 1)
    plane = ReadingPlane(1)
    for k in range(10):  # east over a bed 0.25 m/m deeper eastward
        xy = np.array([[10.0 + 0.2 * k, 10.0 + 0.3 * (k % 2)]])
        z = 1.0 + 0.25 * (xy[:, 0] - 10.0)
        belief.update(xy, z)
        plane.update(xy, z)
    kw = dict(xy=xy, heading_rad=np.array([0.0]), target_xy=np.array([[40.0, 10.0]]), surge_accel=np.zeros(1), yaw_accel=np.zeros(1), prev_action=np.zeros((1, 2)), depth_m=z)
    frame = build_frame(cfg, belief=belief, plane=plane, **kw)[0]
    names = cfg.feature_names
    assert frame[names.index("plane_forward")] == pytest.approx(0.25, abs=0.01)
    assert frame[names.index("plane_backward")] == pytest.approx(-0.25, abs=0.01)
    # the gp features are the gp variant's, unchanged
    gp = build_frame(ObservationConfig(variant="gp", probe_distance_m=2.0, depth_limit_m=3.0), belief=belief, **kw)[0]
    np.testing.assert_array_equal(frame[:15], gp)
    with pytest.raises(ValueError, match="plane"):
        build_frame(cfg, belief=belief, **kw)


def test_mean_reference_takes_the_gradient_against_the_belief_at_the_boat_not_the_reading():
    """(mu(x^m) - mu(x)) / d: a reading that disagrees with the belief at the boat moves
    every ``reading`` gradient by the same amount and no ``mean`` gradient."""
    bcfg = BeliefConfig(extrapolation=False, prior_mean_m=1.5)
    belief = GPBelief(bcfg, (30, 30), n=1)
    xy = np.array([[15.0, 15.0]])
    for k in range(5):  # a short descent toward +x: deeper ahead
        belief.update(np.array([[12.0 + k, 15.0]]), np.array([1.0 + 0.2 * k]))
    kw = dict(xy=xy, heading_rad=np.array([0.0]), target_xy=np.array([[25.0, 15.0]]), surge_accel=np.zeros(1), yaw_accel=np.zeros(1), prev_action=np.zeros((1, 2)), belief=belief)
    pts = probe_points(xy, np.array([0.0]), 2.0)
    mu = belief.sample(pts, "mean")[0]
    mu_here = belief.sample(xy[:, None, :], "mean")[0, 0]
    frames = {}
    for ref in ("mean", "reading"):
        cfg = ObservationConfig(variant="gp", probe_distance_m=2.0, depth_limit_m=3.0, gradient_reference=ref)
        names = cfg.feature_names
        frames[ref] = [dict(zip(names, build_frame(cfg, depth_m=np.array([z]), **kw)[0])) for z in (1.0, 2.0)]
    for k, d in enumerate(("forward", "backward", "left", "right")):
        for v in frames["mean"]:
            assert v[f"grad_{d}"] == pytest.approx((mu[k] - mu_here) / 2.0, abs=1e-6)
        assert frames["reading"][0][f"grad_{d}"] - frames["reading"][1][f"grad_{d}"] == pytest.approx(0.5, abs=1e-6)
    assert frames["mean"][0]["grad_forward"] > 0 > frames["mean"][0]["grad_backward"]  # it reads the descent
    with pytest.raises(ValueError, match="gradient_reference"):
        ObservationConfig(variant="gp", gradient_reference="raw")
