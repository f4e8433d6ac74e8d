import math

import numpy as np
import pytest

from companion.belief import BeliefConfig, GPBelief, proxy_denominator


def cell_centres(shape, cs):
    h, w = shape
    yy, xx = np.meshgrid((np.arange(h) + 0.5) * cs, (np.arange(w) + 0.5) * cs, indexing="ij")
    return xx, yy


def direct_update(mean, var, cfg, x, y, z):
    """Paper Eq. (GP), transcribed cell by cell with plain Python floats."""
    mean = mean.astype(np.float64).copy()
    var = var.astype(np.float64).copy()
    h, w = mean.shape
    for i in range(h):
        for j in range(w):
            cx, cy = (j + 0.5) * cfg.cell_size_m, (i + 0.5) * cfg.cell_size_m
            k = math.exp(-((cx - x) ** 2 + (cy - y) ** 2) / (2 * cfg.lengthscale_m**2))
            if k <= cfg.delta:
                continue
            s2w = cfg.sigma_sbes_m**2 / k**2
            v, m = var[i, j], mean[i, j]
            var[i, j] = v * s2w / (v + s2w)
            mean[i, j] = (s2w * m + v * z) / (v + s2w)
    return mean, var


def test_gp_update_matches_direct_transcription_of_the_equations():
    cfg = BeliefConfig(extrapolation=False, sigma_sbes_m=0.2, prior_mean_m=2.0, prior_var=0.8)
    b = GPBelief(cfg, (30, 40), n=1)
    mean = np.full((30, 40), cfg.prior_mean_m)
    var = np.full((30, 40), cfg.prior_var)
    for x, y, z in [(10.3, 12.7, 1.2), (11.1, 13.4, 1.5), (25.0, 5.2, 3.1), (11.0, 12.9, 0.9)]:
        b.update(np.array([[x, y]]), np.array([z]))
        mean, var = direct_update(mean, var, cfg, x, y, z)
    np.testing.assert_allclose(b.mean[0], mean, atol=2e-6)
    np.testing.assert_allclose(b.var[0], var, rtol=2e-6)


def test_only_cells_with_kernel_above_delta_change():
    cfg = BeliefConfig(extrapolation=False, lengthscale_m=3.0)
    b = GPBelief(cfg, (50, 50), n=1)
    x, y = 20.4, 30.6
    b.update(np.array([[x, y]]), np.array([0.5]))
    xx, yy = cell_centres((50, 50), cfg.cell_size_m)
    k = np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / (2 * cfg.lengthscale_m**2))
    changed = b.var[0] != np.float32(cfg.prior_var)
    np.testing.assert_array_equal(changed, k > cfg.delta)
    assert changed.sum() > 200  # the neighbourhood, not a single cell


def test_update_lowers_variance_and_pulls_mean_toward_reading():
    cfg = BeliefConfig(extrapolation=False)
    b = GPBelief(cfg, (20, 20), n=1)
    b.update(np.array([[10.5, 10.5]]), np.array([4.0]))
    assert b.var[0, 10, 10] < 0.02 * cfg.prior_var
    assert abs(b.mean[0, 10, 10] - 4.0) < 0.05
    # Farther cells move less.
    assert b.mean[0, 10, 14] < b.mean[0, 10, 12] < b.mean[0, 10, 10]


def test_invalid_readings_change_nothing_and_raise_nothing():
    cfg = BeliefConfig()
    b = GPBelief(cfg, (20, 20), n=4)
    before = (b.mean.copy(), b.var.copy(), b.confidence.copy())
    b.update(np.array([[-1.0, 5.0], [5.0, 20.0], [np.nan, 3.0], [4.0, 4.0]]), np.array([1.0, 1.0, 1.0, np.inf]))
    for arr, old in zip((b.mean, b.var, b.confidence), before):
        np.testing.assert_array_equal(arr, old)
    assert not b.has_prev.any()


def test_boats_are_independent_and_batched_equals_single():
    cfg = BeliefConfig()
    rng = np.random.default_rng(1)
    n = 5
    batched = GPBelief(cfg, (40, 40), n=n)
    singles = [GPBelief(cfg, (40, 40), n=1) for _ in range(n)]
    xy = rng.uniform(5, 35, (n, 2))
    for _ in range(30):
        xy += rng.normal(0, 0.6, (n, 2))
        z = rng.uniform(0.5, 3.0, n)
        batched.update(xy, z)
        for i, s in enumerate(singles):
            s.update(xy[i : i + 1], z[i : i + 1])
    for i, s in enumerate(singles):
        np.testing.assert_array_equal(batched.mean[i], s.mean[0])
        np.testing.assert_array_equal(batched.confidence[i], s.confidence[0])


def test_reset_mask_forgets_only_selected_boats():
    cfg = BeliefConfig()
    b = GPBelief(cfg, (20, 20), n=3)
    b.update(np.array([[5.0, 5.0], [6.0, 6.0], [7.0, 7.0]]), np.array([1.0, 2.0, 3.0]))
    kept = b.mean[1].copy()
    b.reset(np.array([True, False, True]))
    assert (b.mean[0] == cfg.prior_mean_m).all() and (b.confidence[0] == 0).all() and not b.has_prev[0]
    np.testing.assert_array_equal(b.mean[1], kept)
    assert b.has_prev[1]


def direct_proxy(observed, cfg):
    h, w = observed.shape
    xx, yy = cell_centres((h, w), cfg.cell_size_m)
    obs_i, obs_j = np.nonzero(observed)
    out = np.zeros((h, w))
    for i in range(h):
        for j in range(w):
            k_all = np.exp(-((xx - xx[i, j]) ** 2 + (yy - yy[i, j]) ** 2) / (2 * cfg.lengthscale_m**2))
            k_all[k_all <= cfg.delta] = 0.0
            out[i, j] = k_all[obs_i, obs_j].sum() / k_all.sum()
    out[observed] = 1.0
    return out


def test_proxy_matches_its_definition_away_from_the_edge():
    cfg = BeliefConfig(extrapolation=False)
    b = GPBelief(cfg, (40, 40), n=1)
    rng = np.random.default_rng(3)
    xy = np.array([20.0, 20.0])
    for _ in range(60):
        xy = xy + rng.normal(0, 0.8, 2)
        b.update(xy[None], np.array([1.0]))
    expected = direct_proxy(b.observed[0], cfg)
    r = cfg.patch_radius_cells
    inner = (slice(r, 40 - r), slice(r, 40 - r))
    np.testing.assert_allclose(b.confidence[0][inner], expected[inner], atol=1e-5)


def test_proxy_in_unit_range_one_where_observed_and_never_decreasing():
    cfg = BeliefConfig(extrapolation=True)
    b = GPBelief(cfg, (30, 30), n=2)
    rng = np.random.default_rng(7)
    xy = np.array([[3.0, 3.0], [25.0, 15.0]])
    prev = b.confidence.copy()
    for _ in range(150):
        xy = np.clip(xy + rng.normal(0, 0.7, (2, 2)), 0.1, 29.9)
        b.update(xy, rng.uniform(0, 3, 2))
        assert (b.confidence >= prev).all()
        assert b.confidence.min() >= 0.0 and b.confidence.max() <= 1.0
        prev = b.confidence.copy()
    assert (b.confidence[b.observed] == 1.0).all()
    # A fully observed patch at the edge reaches 1 too (edge-aware denominator).
    den = proxy_denominator(cfg, (30, 30))
    assert den[0, 0] < den[15, 15]


def test_extrapolation_on_a_linear_slope_predicts_the_depth_ahead():
    cfg = BeliefConfig(extrapolation=True, extrapolation_step_m=2.0, extrapolation_confidence=0.4)
    b = GPBelief(cfg, (50, 50), n=1)
    slope, heading = 0.15, math.radians(30)
    direction = np.array([math.cos(heading), math.sin(heading)])
    start = np.array([10.0, 10.0])

    def depth(p):
        return 1.0 + slope * float(p @ direction)

    p0, p1 = start, start + 0.4 * direction
    b.update(p0[None], np.array([depth(p0)]))
    x_pseudo, z_pseudo, ok = b.pseudo_observation(p1[None], np.array([depth(p1)]))
    assert ok[0]
    np.testing.assert_allclose(x_pseudo[0], p1 + 2.0 * direction, atol=1e-12)
    assert z_pseudo[0] == pytest.approx(depth(p1 + 2.0 * direction), abs=1e-9)
    b.update(p1[None], np.array([depth(p1)]))
    i, j = int(x_pseudo[0, 1]), int(x_pseudo[0, 0])
    assert b.confidence[0, i, j] >= 0.4
    # Without extrapolation the cell ahead stays nearer the prior.
    plain = GPBelief(BeliefConfig(extrapolation=False), (50, 50), n=1)
    plain.update(p0[None], np.array([depth(p0)]))
    plain.update(p1[None], np.array([depth(p1)]))
    truth = depth(np.array([(j + 0.5), (i + 0.5)]))
    assert abs(b.mean[0, i, j] - truth) < abs(plain.mean[0, i, j] - truth)


def test_no_extrapolation_from_first_reading_or_without_motion():
    cfg = BeliefConfig(extrapolation=True)
    b = GPBelief(cfg, (20, 20), n=1)
    _, _, ok = b.pseudo_observation(np.array([[5.0, 5.0]]), np.array([1.0]))
    assert not ok[0]
    b.update(np.array([[5.0, 5.0]]), np.array([1.0]))
    _, _, ok = b.pseudo_observation(np.array([[5.01, 5.0]]), np.array([1.3]))
    assert not ok[0]  # moved 1 cm: the slope would be noise


def test_extrapolation_baseline_takes_the_slope_over_the_newest_reading_far_enough_back():
    """0.2 m between readings on a 0.1 m/m slope, readings off by +/- 2 cm in turn:
    over one step the slope is off by 0.2 m/m (the pseudo-observation 2 m ahead by
    0.4 m); with a 1 m baseline the anchor is the reading five steps back, and
    until the boat has come 1 m there is no extrapolation at all."""
    noise = [0.02 * (-1) ** k for k in range(12)]
    xs = [5.0 + 0.2 * k for k in range(12)]
    depth = [1.0 + 0.1 * (x - 5.0) + e for x, e in zip(xs, noise)]
    beliefs = {b: GPBelief(BeliefConfig(extrapolation_baseline_m=b, extrapolation_step_m=2.0), (20, 20), n=1) for b in (0.0, 1.0)}
    for k in range(11):
        for b in beliefs.values():
            b.update(np.array([[xs[k], 10.0]]), np.array([depth[k]]))
    here = (np.array([[xs[11], 10.0]]), np.array([depth[11]]))
    x0, z0, ok0 = beliefs[0.0].pseudo_observation(*here)
    x1, z1, ok1 = beliefs[1.0].pseudo_observation(*here)
    assert ok0[0] and ok1[0]
    assert z0[0] == pytest.approx(depth[11] + 2.0 * (depth[11] - depth[10]) / 0.2)
    assert z1[0] == pytest.approx(depth[11] + 2.0 * (depth[11] - depth[6]) / 1.0)  # 5 readings, 1.0 m back
    truth = 1.0 + 0.1 * (xs[11] + 2.0 - 5.0)
    assert abs(z1[0] - truth) < 0.15 and abs(z0[0] - truth) > 0.4  # 0.10 m off, against 0.42 m
    np.testing.assert_allclose(x1[0], [xs[11] + 2.0, 10.0])
    # Under way for less than 1 m: nothing far enough back yet.
    fresh = GPBelief(BeliefConfig(extrapolation_baseline_m=1.0, extrapolation_step_m=2.0), (20, 20), n=1)
    for k in range(5):
        fresh.update(np.array([[xs[k], 10.0]]), np.array([depth[k]]))
    assert not fresh.pseudo_observation(np.array([[xs[5] - 0.01, 10.0]]), np.array([depth[5]]))[2][0]
    assert fresh.pseudo_observation(np.array([[xs[5], 10.0]]), np.array([depth[5]]))[2][0]


def test_bad_config_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="lengthscale_m"):
        BeliefConfig(lengthscale_m=0.0)
    with pytest.raises(ValueError, match="extrapolation_confidence"):
        BeliefConfig(extrapolation_confidence=1.0)


def test_sampling_is_bilinear_between_cell_centres_clamped_at_the_edge_and_the_prior_outside():
    cfg = BeliefConfig(cell_size_m=0.5, prior_mean_m=1.7, prior_var=0.9)
    b = GPBelief(cfg, (8, 12), n=2)
    xx, yy = cell_centres((8, 12), 0.5)
    b.mean[0] = 0.3 + 0.2 * xx - 0.1 * yy  # an affine field: bilinear interpolation is exact
    b.mean[1] = 2.0
    b.confidence[0] = 0.25
    b.var[1] = 0.4
    inner = np.array([[0.25, 0.25], [3.1, 2.2], [5.75, 3.75], [1.0, 3.3]])  # from the first to the last centre
    edge = np.array([[0.1, 2.0], [5.9, 0.05]])  # within half a cell of the edge: the edge cells' value
    off = np.array([[-0.1, 2.0], [6.0, 1.0], [3.0, 4.0], [np.nan, 1.0], [np.inf, 1.0]])
    pts = np.stack([np.concatenate([inner, edge, off])] * 2)
    mean, conf, var = b.sample_fields(pts, ("mean", "confidence", "var"))
    np.testing.assert_allclose(mean[0, :4], 0.3 + 0.2 * inner[:, 0] - 0.1 * inner[:, 1], atol=1e-6)
    clamped = np.clip(edge, 0.25, [5.75, 3.75])
    np.testing.assert_allclose(mean[0, 4:6], 0.3 + 0.2 * clamped[:, 0] - 0.1 * clamped[:, 1], atol=1e-6)
    np.testing.assert_array_equal(mean[:, 6:], 1.7)
    np.testing.assert_allclose(mean[1, :6], 2.0, atol=1e-6)
    np.testing.assert_allclose(conf[0, :6], 0.25, atol=1e-7)
    np.testing.assert_array_equal(conf[:, 6:], 0.0)
    np.testing.assert_allclose(var[1, :6], 0.4, atol=1e-7)
    np.testing.assert_array_equal(var[:, 6:], 0.9)
    for field, got in (("mean", mean), ("confidence", conf), ("var", var)):
        np.testing.assert_array_equal(b.sample(pts, field), got)
