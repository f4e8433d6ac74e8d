import math

import numpy as np
import pytest

from training.sim.dynamics import BoatParams, BoatState, substep, thrust_newtons

P = BoatParams()


def run(state, left_n, right_n, seconds, dt=0.05, current=None):
    trace = []
    for _ in range(int(round(seconds / dt))):
        substep(state, np.full(state.n, left_n), np.full(state.n, right_n), dt, P, current)
        trace.append((state.u[0], state.r[0], state.psi[0]))
    return np.array(trace)


def test_terminal_speed_under_constant_thrust_matches_damping_balance():
    s = BoatState(1)
    run(s, P.thrust_forward_max_n, P.thrust_forward_max_n, 60.0)
    assert s.u[0] == pytest.approx(P.terminal_surge_speed(2 * P.thrust_forward_max_n), rel=1e-4)
    assert s.u[0] == pytest.approx(1.0, abs=0.01)  # the boat's design speed
    assert abs(s.v[0]) < 1e-9 and abs(s.r[0]) < 1e-9


def test_more_right_thrust_turns_left_counter_clockwise():
    s = BoatState(1)
    trace = run(s, 0.0, P.thrust_forward_max_n, 2.0)
    assert (trace[5:, 1] > 0).all()
    assert s.psi[0] > 0.3


def test_speed_decays_without_thrust_and_never_reverses():
    s = BoatState(1)
    s.u[:] = 1.0
    s.r[:] = 0.8
    trace = run(s, 0.0, 0.0, 20.0)
    assert (np.diff(trace[:, 0]) <= 0).all() and (trace[:, 0] >= 0).all()
    assert trace[-1, 0] < 0.05 and abs(trace[-1, 1]) < 0.01


def test_thruster_lag_reaches_63_percent_after_one_time_constant():
    s = BoatState(1)
    run(s, 10.0, 10.0, P.thruster_time_constant_s, dt=P.thruster_time_constant_s / 10)
    assert s.thrust_left[0] == pytest.approx(10.0 * (1 - math.exp(-1)), rel=1e-9)


def test_heading_north_moves_north_and_current_drifts_the_boat():
    s = BoatState(1)
    s.psi[:] = math.pi / 2
    run(s, 5.0, 5.0, 3.0)
    assert s.y[0] > 0.5 and abs(s.x[0]) < 1e-9
    d = BoatState(1)
    run(d, 0.0, 0.0, 10.0, current=np.array([[0.1, 0.0]]))
    assert d.x[0] == pytest.approx(1.0, rel=1e-6)


def test_reverse_thrust_is_weaker_than_forward():
    f = thrust_newtons(np.array([1.0, -1.0, 0.5]), P)
    assert f[0] == P.thrust_forward_max_n and f[1] == -P.thrust_reverse_max_n and f[2] == 0.5 * P.thrust_forward_max_n


@pytest.mark.parametrize("with_current", [False, True])
def test_numba_kernel_and_numpy_path_step_boats_identically(with_current, monkeypatch):
    """The world's many boats take the kernel, the HIL world's one boat numpy: bit for bit the same model."""
    import training.sim.dynamics as dyn

    rng = np.random.default_rng(4)
    n, steps = 64, 100
    left, right = rng.uniform(-20, 30, (steps, n)), rng.uniform(-20, 30, (steps, n))
    current = rng.uniform(-0.1, 0.1, (n, 2)) if with_current else None

    def fly(kernel):
        if not kernel:
            monkeypatch.setattr(dyn, "_substep_kernel", None)
        s = BoatState(n)
        s.psi[:] = np.linspace(-3, 3, n)
        u_before = s.u
        for k in range(steps):
            substep(s, left[k], right[k], 0.05, P, current)
        monkeypatch.undo()
        assert s.u is not u_before and not u_before.any()  # new arrays: a caller's old velocities stay (accelerations)
        return np.array([getattr(s, f) for f in s.FIELDS])

    assert dyn._substep_kernel is not None
    np.testing.assert_array_equal(fly(True), fly(False))
