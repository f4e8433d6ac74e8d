"""3-DOF surge/sway/yaw boat model with two thrusters (the paper's Eq. (dynamic_model)).

Body frame: x forward, y left, yaw rate r counter-clockwise positive; the map
frame has x east, y north, heading psi counter-clockwise from east.

    (m - X_du) du/dt =  X + (m - Y_dv) v r - (X_u + X_uu |u|) u
    (m - Y_dv) dv/dt =    - (m - X_du) u r - (Y_v + Y_vv |v|) v
    (I - N_dr) dr/dt =  N - (X_du - Y_dv) u v - (N_r + N_rr |r|) r

with X = F_left + F_right and N = (F_right - F_left) * spacing / 2. Each
thruster follows its command with a first-order lag. Everything is batched
over N boats with numpy; no Python loop over boats.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BoatParams:
    """A ~1 m, 15 kg survey catamaran with two small thrusters."""

    mass_kg: float = 15.0
    added_mass_surge_kg: float = 1.5
    added_mass_sway_kg: float = 8.0
    inertia_z_kgm2: float = 1.5
    added_inertia_z_kgm2: float = 0.8
    damping_surge_lin: float = 5.0  # N / (m/s)
    damping_surge_quad: float = 20.0  # N / (m/s)^2
    damping_sway_lin: float = 15.0
    damping_sway_quad: float = 40.0
    damping_yaw_lin: float = 3.0  # N m / (rad/s)
    damping_yaw_quad: float = 3.0  # N m / (rad/s)^2
    thrust_forward_max_n: float = 12.5
    thrust_reverse_max_n: float = 9.0
    thruster_spacing_m: float = 0.5
    thruster_time_constant_s: float = 0.15

    @property
    def m11(self) -> float:
        return self.mass_kg + self.added_mass_surge_kg

    @property
    def m22(self) -> float:
        return self.mass_kg + self.added_mass_sway_kg

    @property
    def m33(self) -> float:
        return self.inertia_z_kgm2 + self.added_inertia_z_kgm2

    def terminal_surge_speed(self, thrust_n: float) -> float:
        """Steady surge speed under a total forward thrust (no sway, no yaw)."""
        a, b = self.damping_surge_quad, self.damping_surge_lin
        return (-b + np.sqrt(b * b + 4 * a * thrust_n)) / (2 * a)


class BoatState:
    """Arrays of shape (N,): position, heading, body velocities, applied thrusts."""

    FIELDS = ("x", "y", "psi", "u", "v", "r", "thrust_left", "thrust_right")

    def __init__(self, n: int):
        self.n = n
        for name in self.FIELDS:
            setattr(self, name, np.zeros(n, dtype=np.float64))

    def xy(self) -> np.ndarray:
        return np.stack([self.x, self.y], axis=1)


def thrust_newtons(fraction: np.ndarray, params: BoatParams, gain: np.ndarray | float = 1.0) -> np.ndarray:
    """Thrust fraction in [-1, 1] -> force (N); reverse is weaker than forward."""
    f = np.asarray(fraction, dtype=np.float64)
    return np.where(f >= 0, f * params.thrust_forward_max_n, f * params.thrust_reverse_max_n) * gain


def substep(
    s: BoatState,
    cmd_left_n: np.ndarray,
    cmd_right_n: np.ndarray,
    dt: float,
    params: BoatParams,
    current_xy: np.ndarray | None = None,
) -> None:
    """Advance every boat by ``dt`` seconds in place.

    Thrust lag is integrated exactly; damping semi-implicitly (stable for any
    dt); position with the new velocities plus the water current (m/s, map
    frame)."""
    p = params
    lag = 1.0 - np.exp(-dt / p.thruster_time_constant_s)
    if _substep_kernel is not None and s.n >= KERNEL_MIN_BOATS:
        cur = np.zeros((0, 2)) if current_xy is None else np.ascontiguousarray(current_xy, dtype=np.float64)
        out = np.empty((6, s.n))  # x, y, psi, u, v, r: new arrays, as the numpy path makes (callers keep the old ones)
        consts = np.array([dt, lag, p.thruster_spacing_m, p.m11, p.m22, p.m33, p.damping_surge_lin, p.damping_surge_quad, p.damping_sway_lin, p.damping_sway_quad, p.damping_yaw_lin, p.damping_yaw_quad])
        cmd_l = np.ascontiguousarray(np.broadcast_to(np.asarray(cmd_left_n, dtype=np.float64), (s.n,)))
        cmd_r = np.ascontiguousarray(np.broadcast_to(np.asarray(cmd_right_n, dtype=np.float64), (s.n,)))
        _substep_kernel(s.x, s.y, s.psi, s.u, s.v, s.r, s.thrust_left, s.thrust_right, cmd_l, cmd_r, cur, consts, out)
        s.x, s.y, s.psi, s.u, s.v, s.r = out
        return
    s.thrust_left += (cmd_left_n - s.thrust_left) * lag
    s.thrust_right += (cmd_right_n - s.thrust_right) * lag
    force_x = s.thrust_left + s.thrust_right
    moment_z = (s.thrust_right - s.thrust_left) * (p.thruster_spacing_m / 2.0)
    u, v, r = s.u, s.v, s.r
    d_u = p.damping_surge_lin + p.damping_surge_quad * np.abs(u)
    d_v = p.damping_sway_lin + p.damping_sway_quad * np.abs(v)
    d_r = p.damping_yaw_lin + p.damping_yaw_quad * np.abs(r)
    u_new = (p.m11 * u + dt * (force_x + p.m22 * v * r)) / (p.m11 + dt * d_u)
    v_new = (p.m22 * v + dt * (-p.m11 * u * r)) / (p.m22 + dt * d_v)
    r_new = (p.m33 * r + dt * (moment_z - (p.m22 - p.m11) * u * v)) / (p.m33 + dt * d_r)
    s.u, s.v, s.r = u_new, v_new, r_new
    s.psi = (s.psi + r_new * dt + np.pi) % (2 * np.pi) - np.pi
    c, sn = np.cos(s.psi), np.sin(s.psi)
    vx = u_new * c - v_new * sn
    vy = u_new * sn + v_new * c
    if current_xy is not None:
        vx = vx + current_xy[:, 0]
        vy = vy + current_xy[:, 1]
    s.x = s.x + vx * dt
    s.y = s.y + vy * dt


KERNEL_MIN_BOATS = 8
"""From this many boats ``substep`` runs the numba kernel (the numpy path's
two dozen array operations cost more than the arithmetic); below it, numpy.
Both do the same arithmetic in the same order (tests/test_dynamics.py)."""


def _substep_py(x, y, psi, u, v, r, tl, tr, cmd_l, cmd_r, cur, consts, out):
    dt, lag, spacing, m11, m22, m33, du_l, du_q, dv_l, dv_q, dr_l, dr_q = consts
    has_cur = cur.shape[0] > 0
    for b in range(x.shape[0]):
        tl[b] += (cmd_l[b] - tl[b]) * lag
        tr[b] += (cmd_r[b] - tr[b]) * lag
        force_x = tl[b] + tr[b]
        moment_z = (tr[b] - tl[b]) * (spacing / 2.0)
        ub, vb, rb = u[b], v[b], r[b]
        d_u = du_l + du_q * abs(ub)
        d_v = dv_l + dv_q * abs(vb)
        d_r = dr_l + dr_q * abs(rb)
        u_new = (m11 * ub + dt * (force_x + m22 * vb * rb)) / (m11 + dt * d_u)
        v_new = (m22 * vb + dt * (-m11 * ub * rb)) / (m22 + dt * d_v)
        r_new = (m33 * rb + dt * (moment_z - (m22 - m11) * ub * vb)) / (m33 + dt * d_r)
        p_new = (psi[b] + r_new * dt + np.pi) % (2 * np.pi) - np.pi
        c, sn = np.cos(p_new), np.sin(p_new)
        vx = u_new * c - v_new * sn
        vy = u_new * sn + v_new * c
        if has_cur:
            vx = vx + cur[b, 0]
            vy = vy + cur[b, 1]
        out[0, b] = x[b] + vx * dt
        out[1, b] = y[b] + vy * dt
        out[2, b] = p_new
        out[3, b] = u_new
        out[4, b] = v_new
        out[5, b] = r_new


try:
    import numba as _nb

    _substep_kernel = _nb.njit(cache=True)(_substep_py)
except ImportError:  # numpy alone still runs the model
    _substep_kernel = None
