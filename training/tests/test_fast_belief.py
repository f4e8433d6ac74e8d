import numpy as np
import pytest

from companion.belief import BeliefConfig, GPBelief
from training.fast_belief import FastGPBelief


@pytest.mark.parametrize("extrapolation, baseline", [(True, 0.0), (False, 0.0), (True, 1.0)])
def test_fast_path_equals_numpy_reference_on_random_trajectories(extrapolation, baseline):
    cfg = BeliefConfig(extrapolation=extrapolation, extrapolation_baseline_m=baseline)
    n = 16
    ref, fast = GPBelief(cfg, (50, 50), n), FastGPBelief(cfg, (50, 50), n)
    rng = np.random.default_rng(0)
    xy = rng.uniform(2, 48, (n, 2))
    for t in range(120):
        xy = xy + rng.normal(0, 0.4, (n, 2))  # some boats wander off the grid
        z = rng.uniform(0, 4, n)
        z[rng.random(n) < 0.1] = np.nan
        if t == 60:
            mask = rng.random(n) < 0.5
            ref.reset(mask)
            fast.reset(mask)
        ref.update(xy, z)
        fast.update(xy, z)
    for field in ("mean", "var", "confidence", "proxy_numerator"):
        np.testing.assert_allclose(getattr(fast, field), getattr(ref, field), atol=1e-6, err_msg=field)
    np.testing.assert_array_equal(fast.observed, ref.observed)
    np.testing.assert_array_equal(fast.hist_len, ref.hist_len)
    np.testing.assert_array_equal(fast.hist_z, ref.hist_z)
    pts = rng.uniform(-3, 53, (n, 4, 2))
    for field in ("mean", "var", "confidence"):
        np.testing.assert_allclose(fast.sample(pts, field), ref.sample(pts, field), atol=1e-6)
