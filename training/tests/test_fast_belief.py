import numpy as np
import pytest

from companion.belief import BeliefConfig, GPBelief
from training.sim.fast_belief import FastGPBelief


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


def test_serial_and_parallel_kernels_give_the_same_belief(monkeypatch):
    """One thread (the default: no spin-waiting beside another process) and the
    parallel kernels compute the same numbers."""
    from training.sim import fast_belief

    cfg = BeliefConfig()
    n = 12
    serial = FastGPBelief(cfg, (40, 40), n, threads=1)
    parallel = FastGPBelief(cfg, (40, 40), n, threads=2)
    assert serial._kernels is fast_belief._SERIAL and parallel._kernels is fast_belief._PARALLEL
    rng = np.random.default_rng(3)
    xy = rng.uniform(5, 35, (n, 2))
    for _ in range(40):
        xy = xy + rng.normal(0, 0.3, (n, 2))
        z = rng.uniform(0.5, 3.5, n)
        serial.update(xy, z)
        parallel.update(xy, z)
    for field in ("mean", "var", "confidence"):
        np.testing.assert_array_equal(getattr(serial, field), getattr(parallel, field))
        pts = rng.uniform(0, 40, (n, 5, 2))
        np.testing.assert_array_equal(serial.sample(pts, field), parallel.sample(pts, field))


def test_thread_count_comes_from_the_environment_and_bad_values_are_named(monkeypatch):
    from training.sim.fast_belief import numba_threads

    monkeypatch.delenv("ASV_NUMBA_THREADS", raising=False)
    assert numba_threads() == 1
    monkeypatch.setenv("ASV_NUMBA_THREADS", "2")
    assert numba_threads() == min(2, __import__("numba").config.NUMBA_NUM_THREADS)
    for bad in ("0", "two"):
        monkeypatch.setenv("ASV_NUMBA_THREADS", bad)
        with pytest.raises(ValueError, match="ASV_NUMBA_THREADS"):
            numba_threads()
