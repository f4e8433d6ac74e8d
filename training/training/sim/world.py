"""The vectorized boat world: N boats on depth maps, stepped together in numpy.

One ``BoatWorld`` owns the boats' dynamics, their echosounder, their GP
beliefs and observation stacks, the reward and the terminations. The SB3
``VecEnv`` (``training.learn.vec_env``), the single-boat ``gymnasium.Env``
(``training.envs``) and the HIL world all drive this one class.

Seeding: boat i draws its episodes (map, target, start, heading,
randomization and per-step noise) from its own generator, so boat i of a
world seeded ``s`` has the same episodes as a one-boat world seeded ``s + i``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from companion.belief import GPBelief
from companion.observation import FrameStack, ObservationConfig, build_frame, probe_points

from .config import WorldConfig
from .dynamics import BoatState, substep, thrust_newtons
from .mapset import MapSet
from .mixer import mix, sanitize

def spaced_seed(seed: int, n: int) -> int:
    """The world seed for run seed ``seed`` of ``n`` boats: boat i draws from
    ``world seed + i``, so seeds s and s + 1 would otherwise share n - 1 boats'
    episodes; spaced by ``n`` they share none (seed 0 stays 0)."""
    return seed * n


# Outcome codes of a finished episode.
RUNNING, SUCCESS, DEPTH_BREAK, LEFT_MAP, TIMEOUT = 0, 1, 2, 3, 4
OUTCOME_NAMES = {RUNNING: "running", SUCCESS: "success", DEPTH_BREAK: "depth_break", LEFT_MAP: "left_map", TIMEOUT: "timeout"}


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def r_depth(z_m: np.ndarray, depth_limit_m: float) -> np.ndarray:
    """Paper Eq. (r_depth): 0 in [L/3, 2L/3), rising linearly to 1 at 0 and at L.

    The printed equation's shallow branch, (3/L)(z - L/3), is negative for
    z < L/3, which would reward approaching the shore; the text and its
    figure say the penalty grows toward both bounds, so that branch is
    implemented as (3/L)(L/3 - z)."""
    L = depth_limit_m
    z = np.clip(np.nan_to_num(np.asarray(z_m, dtype=np.float64), nan=L / 2), 0.0, L)
    return np.where(z < L / 3, (3.0 / L) * (L / 3 - z), np.where(z >= 2 * L / 3, (3.0 / L) * (z - 2 * L / 3), 0.0))


@dataclass
class StepResult:
    obs: np.ndarray  # (N, obs_size) float32, already reset where done (if auto_reset)
    reward: np.ndarray  # (N,) float32
    terminated: np.ndarray  # (N,) bool
    truncated: np.ndarray  # (N,) bool
    outcome: np.ndarray  # (N,) int, RUNNING unless done
    terminal_obs: np.ndarray | None  # (N, obs_size): last real observation where done
    episode_length: np.ndarray  # (N,) steps of the episode that just ended (0 otherwise)
    cost: np.ndarray  # (N,) r_depth of this step, the safe-RL cost (also inside the reward unless its weight is 0)


def make_belief(cfg: WorldConfig, shape: tuple[int, int], n: int) -> GPBelief:
    if cfg.fast_belief:
        try:
            from .fast_belief import FastGPBelief
        except ImportError:  # numba missing: the numpy reference still works
            return GPBelief(cfg.belief, shape, n)
        return FastGPBelief(cfg.belief, shape, n)
    return GPBelief(cfg.belief, shape, n)


# Critic-only features (``critic_features=True``), appended after the policy's observation:
# the geodesic distance to the target, its slopes toward 8 bearings 2 m out, the true depth at
# those bearings 2 m and 5 m out, and the true velocities. Training-time knowledge only.
CRITIC_BEARINGS = 8
CRITIC_RADII_M = (2.0, 5.0)
CRITIC_SIZE = 1 + CRITIC_BEARINGS + CRITIC_BEARINGS * len(CRITIC_RADII_M) + 3


class BoatWorld:
    def __init__(self, n: int, config=None, seed: int | None = 0, maps: MapSet | None = None, critic_features: bool = False):
        """``critic_features``: append ``CRITIC_SIZE`` privileged features to every
        observation (for an asymmetric actor-critic, ``training.learn.asymmetric``);
        the policy's own inputs stay the first ``policy_obs_size``."""
        self.critic_features = bool(critic_features)
        cfg = WorldConfig.from_any(config)
        self.cfg = cfg
        self.n = int(n)
        if maps is None:
            maps = MapSet.from_dir(cfg.maps_dir, cfg.task, limit=cfg.max_maps, progress=False)
        else:
            cfg = replace(cfg, task=maps.task)  # a given MapSet defines the tasks
        self.maps = maps
        spec_cfg = ObservationConfig(variant=cfg.variant).spec
        cfg_belief = replace(cfg.belief, extrapolation=spec_cfg.extrapolation)
        self.cfg = cfg = replace(cfg, belief=cfg_belief)
        self.obs_cfg = cfg.observation_config(range_scale_m=max(self.maps.extent_m))
        self.uses_belief = self.obs_cfg.spec.gradients == "belief"
        w_m, h_m = self.maps.extent_m
        cs = cfg.belief.cell_size_m
        self.belief_shape = (int(np.ceil(h_m / cs - 1e-9)), int(np.ceil(w_m / cs - 1e-9)))
        self.belief = make_belief(cfg, self.belief_shape, self.n) if self.uses_belief else None
        self.plane = None
        if self.obs_cfg.spec.plane:
            from companion.plane import ReadingPlane

            self.plane = ReadingPlane(self.n, cfg.plane)
        self.grad_model = None
        if self.obs_cfg.spec.gradients == "external":
            from companion.gradient_lstm import GradientLSTM

            self.grad_model = GradientLSTM.load(cfg.gradient_model)
            self.grad_state = self.grad_model.initial_state(self.n)
            self.grad_prev_depth = np.zeros(self.n)
        self.frames = FrameStack(self.obs_cfg, self.n)
        self.escape = None
        if cfg.escape.enabled:
            from companion.escape import StuckEscape

            self.escape = StuckEscape(cfg.escape, self.n)
        self.route = None
        self.charts: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # map index -> (depth, confidence) on the belief grid
        if cfg.route.enabled:
            from companion.route import RoutePlanner

            self.route = RoutePlanner(cfg.route, self.n, self.belief_shape, cfg.belief.cell_size_m, cfg.task.depth_limit_m)
        self.state = BoatState(self.n)
        n = self.n
        self.map_index = np.zeros(n, dtype=np.int64)
        self.goal_index = np.zeros(n, dtype=np.int64)
        self.target_xy = np.zeros((n, 2))
        self.start_xy = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.prev_action = np.zeros((n, 2))
        self.applied_cmd = np.zeros((n, 2))  # thrust commands (N) now at the thrusters
        self.applied_frac = np.zeros((n, 2))  # with a slew limit: the thrust fractions the ESCs now get
        self.target_frac = np.zeros((n, 2))  # ... and the last command's, which they move towards
        self.depth_reading = np.zeros(n)  # last valid echosounder reading (m)
        self.geodesic = np.zeros(n)
        self.current_xy = np.zeros((n, 2))
        self.thruster_gain = np.ones((n, 2))
        self.sbes_sigma = np.zeros(n)  # this episode's echosounder noise (m)
        steps = cfg.max_steps + 1
        self.noise_sbes = np.zeros((n, steps))
        self.noise_dropout = np.zeros((n, steps), dtype=bool)
        self.noise_latency = np.zeros((n, steps))
        self.noise_age = np.zeros((n, steps))
        self.compass_bias = np.zeros(n)  # this episode's compass error (rad)
        self.noise_compass = np.zeros((n, steps))
        self.noise_compass_age = np.zeros((n, steps))
        self.noise_gnss = np.zeros((n, steps, 2))  # error of the position the boat knows (m)
        self.rngs = [np.random.default_rng(None if seed is None else seed + i) for i in range(n)]
        self.episodes = np.zeros(n, dtype=np.int64)
        self.last_u = np.zeros(n)  # velocities at the end of the last step, before any reset
        self.last_geodesic = np.zeros(n)  # geodesic distance to the target at the end of the last step, before any reset
        self.last_r = np.zeros(n)
        self.last_escapes = np.zeros(n, dtype=np.int64)  # escapes (cfg.escape) of each boat's episode so far, before any reset
        # What the boat knows without a compass (randomization.gnss_heading), as companion.pilot computes it.
        self.gnss_heading = np.zeros(n)
        self.gnss_heading_known = np.zeros(n, dtype=bool)
        self.gnss_speed = np.zeros(n)
        self.gnss_yaw_rate = np.zeros(n)
        self.obs: np.ndarray | None = None  # set by the first reset()

    # ------------------------------------------------------------ seeding
    def seed(self, seed: int | None) -> None:
        """Boat i draws its next episodes from ``default_rng(seed + i)``."""
        self.rngs = [np.random.default_rng(None if seed is None else seed + i) for i in range(self.n)]

    def seed_boat(self, i: int, seed: int | None) -> None:
        self.rngs[i] = np.random.default_rng(seed)

    @property
    def policy_obs_size(self) -> int:
        return self.obs_cfg.size

    @property
    def obs_size(self) -> int:
        return self.obs_cfg.size + (CRITIC_SIZE if self.critic_features else 0)

    def critic_extra(self) -> np.ndarray:
        """(N, CRITIC_SIZE) what only a critic may see, at the boats' present state."""
        ms, s = self.maps, self.state
        xy = s.xy()
        scale = self.obs_cfg.range_scale_m
        geo = self.geodesic  # kept at the boats' present positions by reset() and step()
        bearings = s.psi[:, None] + np.arange(CRITIC_BEARINGS) * (2 * np.pi / CRITIC_BEARINGS)
        unit = np.stack([np.cos(bearings), np.sin(bearings)], axis=-1)  # (N, B, 2)
        r0 = CRITIC_RADII_M[0]
        geo_near = ms.geodesic_at(self.map_index, self.goal_index, xy[:, None, :] + r0 * unit)
        slopes = np.clip((geo_near - geo[:, None]) / r0, -1.5, 1.5)
        depths = [ms.depth_at(self.map_index, xy[:, None, :] + r * unit) for r in CRITIC_RADII_M]
        depth = np.clip(np.concatenate(depths, axis=1) / self.cfg.task.depth_limit_m, -0.5, 2.0)
        vel = np.stack([s.u, s.v, s.r], axis=1)
        return np.concatenate([geo[:, None] / scale, slopes, depth, vel], axis=1).astype(np.float32)

    def _with_critic(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, self.critic_extra()], axis=1) if self.critic_features else obs

    # ------------------------------------------------------------- resets
    def reset(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Start new episodes for all boats (or those in ``mask``); returns obs (N, size)."""
        mask = np.ones(self.n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        idx = np.flatnonzero(mask)
        if self.obs is None and idx.size != self.n:
            raise RuntimeError("the first reset() must start every boat")
        if idx.size == 0:
            return self.obs
        cfg, rz = self.cfg, self.cfg.randomization
        ms = self.maps
        s = self.state
        for i in idx:
            rng = self.rngs[i]
            m = int(rng.integers(ms.n_maps))
            g = int(rng.integers(ms.goals_per_map))
            starts = ms.starts_of(m, g)
            start = ms.coarse_cell_centre(starts[rng.integers(starts.size)])
            start = start + rng.uniform(-0.2, 0.2, size=2) * ms.geo_cell_m
            self.map_index[i], self.goal_index[i] = m, g
            self.target_xy[i] = ms.goals_xy[m, g]
            self.start_xy[i] = start
            s.x[i], s.y[i] = start
            s.psi[i] = rng.uniform(-np.pi, np.pi)
            speed = rng.uniform(0.0, rz.current_max_mps)
            ang = rng.uniform(-np.pi, np.pi)
            self.current_xy[i] = speed * np.cos(ang), speed * np.sin(ang)
            self.thruster_gain[i] = rng.uniform(1 - rz.thruster_asymmetry, 1 + rz.thruster_asymmetry, size=2)
            sigma = rng.uniform(*rz.sbes_noise_m)
            self.sbes_sigma[i] = sigma
            t = cfg.max_steps + 1
            self.noise_sbes[i] = rng.normal(0.0, 1.0, t) * sigma
            self.noise_dropout[i] = rng.random(t) < rz.sbes_dropout
            self.noise_dropout[i, 0] = False  # an episode starts with a reading
            self.noise_latency[i] = np.clip(rz.latency_mean_s + rng.uniform(-1, 1, t) * rz.latency_jitter_s, 0.0, cfg.dt_s)
            self.noise_age[i] = rng.uniform(0.0, rz.sbes_age_max_s, t)
            if rz.compass:  # drawn last, and only with a compass: other worlds keep their episodes
                self.compass_bias[i] = np.radians(rng.uniform(-rz.compass_bias_deg, rz.compass_bias_deg))
                self.noise_compass[i] = np.radians(rng.normal(0.0, 1.0, t) * rz.compass_noise_deg)
                self.noise_compass_age[i] = rng.uniform(0.0, rz.compass_age_max_s, t)
            if rz.gnss_noise_m > 0:  # drawn last, and only with GNSS noise: other worlds keep their episodes
                self.noise_gnss[i] = rng.normal(0.0, rz.gnss_noise_m, (t, 2))
        for name in ("u", "v", "r", "thrust_left", "thrust_right"):
            getattr(s, name)[idx] = 0.0
        if rz.compass:  # known from the first sample on
            self.gnss_heading[idx] = _wrap(s.psi[idx] + self.compass_bias[idx] + self.noise_compass[idx, 0])
            self.gnss_heading_known[idx] = True
        else:
            self.gnss_heading[idx] = 0.0  # unknown until the boat moves
            self.gnss_heading_known[idx] = False
        self.gnss_speed[idx] = 0.0
        self.gnss_yaw_rate[idx] = 0.0
        self.steps[idx] = 0
        self.prev_action[idx] = 0.0
        self.applied_cmd[idx] = 0.0
        self.applied_frac[idx] = 0.0
        self.target_frac[idx] = 0.0
        self.episodes[idx] += 1
        xy = s.xy()
        true_depth = ms.depth_at(self.map_index, xy)
        z = true_depth + self.noise_sbes[:, 0]
        self.depth_reading[idx] = z[idx]
        self.geodesic[idx] = ms.geodesic_at(self.map_index[idx], self.goal_index[idx], xy[idx])
        known_xy = xy + self.noise_gnss[:, 0]  # where the boat thinks it is
        if self.escape is not None:
            self.escape.reset(0.0, known_xy, mask)
        if self.route is not None:
            self.route.reset(mask)
            for i in idx:
                chart = self.charts.get(int(self.map_index[i]))
                if chart is None:
                    self.route.clear_chart(np.arange(self.n) == i)
                else:
                    self.route.set_chart(int(i), *chart)
        if self.belief is not None:
            self.belief.reset(mask)
            if self.charts and cfg.chart_seeds_belief:  # as the companion seeds its belief from a mission's prior map (Pilot.seed_belief)
                for i in idx:
                    chart = self.charts.get(int(self.map_index[i]))
                    if chart is not None:
                        self.belief.mean[i] = np.where(chart[0] > 0, chart[0], self.cfg.belief.prior_mean_m).astype(np.float32)
            self.belief.update(known_xy, np.where(mask, z, np.nan))
        if self.plane is not None:
            self.plane.reset(mask)
            self.plane.update(known_xy, np.where(mask, z, np.nan))
        zeros = np.zeros(self.n)
        if self.grad_model is not None:
            for part in self.grad_state:
                part[idx] = 0.0
            self.grad_prev_depth[idx] = self.depth_reading[idx]
        frame = self._frame(known_xy, zeros, zeros, mask)
        self.obs = self._with_critic(self.frames.reset(frame, mask))
        return self.obs

    # --------------------------------------------------------------- step
    def set_charts(self, charts: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """Prior charts, map index -> (depth, confidence) on the belief grid
        (``companion.route.chart_on_grid``), for the route planner; boats take
        their map's chart at their next episode."""
        self.charts = dict(charts)  # with route.enabled off they only seed the belief (chart_seeds_belief)

    def true_gradients(self, xy: np.ndarray, probe_distance_m: float | None = None) -> np.ndarray:
        """(N, 4) true depth slopes toward the four probes (the privileged signal),
        at the observation's probe distance unless another is given."""
        d = self.obs_cfg.probe_distance_m if probe_distance_m is None else float(probe_distance_m)
        pts = probe_points(xy, self.state.psi, d)
        here = self.maps.depth_at(self.map_index, xy)
        return (self.maps.depth_at(self.map_index, pts) - here[:, None]) / d

    def _lstm_gradients(self, surge_accel: np.ndarray, yaw_accel: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
        """Step the frozen LSTM; only the boats in ``mask`` (all if None) keep the new state."""
        from companion.gradient_lstm import lstm_inputs

        oc = self.obs_cfg
        x = lstm_inputs(surge_accel, yaw_accel, self.prev_action, self.depth_reading, self.grad_prev_depth, oc.surge_accel_scale, oc.yaw_accel_scale, oc.depth_limit_m)
        grads, (h, c) = self.grad_model.step(x, self.grad_state)
        keep = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.grad_state[0][keep] = h[keep]
        self.grad_state[1][keep] = c[keep]
        self.grad_prev_depth[keep] = self.depth_reading[keep]
        return grads

    def _frame(self, xy: np.ndarray, surge_accel: np.ndarray, yaw_accel: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        grads = None
        spec = self.obs_cfg.spec
        if spec.gradients == "true":
            grads = self.true_gradients(self.state.xy())  # the true map at the true position
        elif spec.gradients == "external":
            grads = self._lstm_gradients(surge_accel, yaw_accel, mask)
        rz = self.cfg.randomization
        heading = self.gnss_heading if (rz.gnss_heading or rz.compass) else self.state.psi
        target = self.target_xy
        if self.route is not None:  # a waypoint along the route the chart shows
            mean, conf = (self.belief.mean, self.belief.confidence) if self.belief is not None else (self.route.chart_depth, np.zeros_like(self.route.chart_conf))
            target = self.route.target(xy, target, mean, conf, mask)
        if self.escape is not None:  # a parked boat is shown a turned target for a while
            target = self.escape.target(self.steps * self.cfg.dt_s, xy, target, mask)
        return build_frame(
            self.obs_cfg,
            xy=xy,
            heading_rad=heading,
            target_xy=target,
            surge_accel=surge_accel,
            yaw_accel=yaw_accel,
            prev_action=self.prev_action,
            depth_m=self.depth_reading,
            belief=self.belief,
            gradients=grads,
            plane=self.plane,
        )

    def _gnss_motion(self, xy_before: np.ndarray, xy: np.ndarray, dts: float, compass: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Speed and course over ground as a GNSS reports them, then the pilot's
        estimates: the heading is the compass's if given, else estimated from the course."""
        from companion.pilot import estimate_heading

        dt = self.cfg.dt_s
        vel = (xy - xy_before) / dts  # over the last substep, current included
        speed = np.hypot(vel[:, 0], vel[:, 1])
        course = np.arctan2(vel[:, 1], vel[:, 0])
        if compass is not None:
            heading = compass
        else:
            heading, self.gnss_heading_known = estimate_heading(self.gnss_heading, self.gnss_heading_known, speed, course, self.prev_action, dt)
        yaw_rate = ((heading - self.gnss_heading + np.pi) % (2 * np.pi) - np.pi) / dt
        surge_accel = (speed - self.gnss_speed) / dt
        yaw_accel = (yaw_rate - self.gnss_yaw_rate) / dt
        self.gnss_heading, self.gnss_speed, self.gnss_yaw_rate = heading, speed, yaw_rate
        return surge_accel, yaw_accel

    def step(self, actions: np.ndarray, auto_reset: bool = True) -> StepResult:
        if self.obs is None:
            raise RuntimeError("BoatWorld.step() before reset()")
        cfg, rz, ms, s = self.cfg, self.cfg.randomization, self.maps, self.state
        n = self.n
        rows = np.arange(n)
        t = self.steps
        action = sanitize(np.asarray(actions, dtype=np.float64).reshape(n, 2))
        left, right = mix(action[:, 0], action[:, 1], cfg.mixer)
        new_cmd = np.stack(
            [thrust_newtons(left, cfg.boat, self.thruster_gain[:, 0]), thrust_newtons(right, cfg.boat, self.thruster_gain[:, 1])], axis=1
        )
        delay = self.noise_latency[rows, t]
        dts = cfg.dt_s / cfg.substeps
        u0, r0 = s.u.copy(), s.r.copy()
        positions = [s.xy()]
        headings = [s.psi.copy()] if rz.compass else None  # the compass reads a past heading
        unsafe = np.zeros(n, dtype=bool)
        left_map = np.zeros(n, dtype=bool)
        w_m, h_m = ms.extent_m
        current = self.current_xy if rz.current_max_mps > 0 else None
        slew = cfg.mixer.slew_per_s * dts
        new_frac = np.stack([left, right], axis=1)
        for k in range(cfg.substeps):
            use_new = (k * dts) >= delay - 1e-12
            if slew > 0:  # the firmware moves the ESCs towards the command at SLEW per second
                target = np.where(use_new[:, None], new_frac, self.target_frac)
                self.applied_frac += np.clip(target - self.applied_frac, -slew, slew)
                f = self.applied_frac
                cmd = np.stack([thrust_newtons(f[:, 0], cfg.boat, self.thruster_gain[:, 0]), thrust_newtons(f[:, 1], cfg.boat, self.thruster_gain[:, 1])], axis=1)
            else:
                cmd = np.where(use_new[:, None], new_cmd, self.applied_cmd)
            substep(s, cmd[:, 0], cmd[:, 1], dts, cfg.boat, current)
            xy = s.xy()
            positions.append(xy)
            if headings is not None:
                headings.append(s.psi.copy())
            off = (xy[:, 0] < 0) | (xy[:, 0] >= w_m) | (xy[:, 1] < 0) | (xy[:, 1] >= h_m)
            d = ms.depth_at(self.map_index, xy)
            unsafe |= ~off & ((d > cfg.task.depth_limit_m) | (d < cfg.task.shore_depth_m))
            left_map |= off
        self.applied_cmd = new_cmd
        self.target_frac = new_frac
        self.steps = t = t + 1
        xy = positions[-1]

        # Echosounder: a reading taken `age` before the sample, maybe missing.
        back = np.clip(np.rint(self.noise_age[rows, t] / dts).astype(np.int64), 0, cfg.substeps)
        reading_xy = np.stack(positions, axis=1)[rows, cfg.substeps - back]
        z = ms.depth_at(self.map_index, reading_xy) + self.noise_sbes[rows, t]
        z = np.where(self.noise_dropout[rows, t], np.nan, z)
        gnss_error = self.noise_gnss[rows, t]  # this step's fix: the boat places its reading and itself with it
        if self.belief is not None:
            self.belief.update(reading_xy + gnss_error, z)
        if self.route is not None:
            self.route.note_readings(reading_xy + gnss_error, z)
        if self.plane is not None:
            self.plane.update(reading_xy + gnss_error, z)
        self.depth_reading = np.where(np.isfinite(z), z, self.depth_reading)

        # Reward and terminations (paper Eq. (reward)).
        rw = cfg.reward
        geo = ms.geodesic_at(self.map_index, self.goal_index, xy)
        delta_d = geo - self.geodesic
        self.geodesic = geo
        cost = r_depth(self.depth_reading, cfg.task.depth_limit_m)
        shaped = -rw.progress_weight * delta_d - rw.backward_weight * np.abs(np.minimum(action[:, 0], 0.0)) - rw.depth_weight * cost - rw.step_cost
        reached = np.hypot(*(xy - self.target_xy).T) <= cfg.goal_radius_m
        outcome = np.full(n, RUNNING)
        outcome[reached] = SUCCESS
        outcome[unsafe] = DEPTH_BREAK
        outcome[left_map] = LEFT_MAP
        terminated = outcome != RUNNING
        truncated = ~terminated & (t >= cfg.max_steps)
        outcome[truncated] = TIMEOUT
        if cfg.reward.timeout_ends_episode:  # a terminal failure, not a time limit to bootstrap through
            terminated, truncated = terminated | truncated, np.zeros_like(truncated)
        reward = shaped
        reward = np.where(outcome == SUCCESS, rw.success, reward)
        broke = (outcome == DEPTH_BREAK) | (outcome == LEFT_MAP)
        reward = np.where((outcome == TIMEOUT) & rw.timeout_is_failure, rw.failure, reward)
        reward = np.where(broke, rw.failure if rw.depth_break_failure is None else rw.depth_break_failure, reward)

        self.prev_action = action
        self.last_u, self.last_r = s.u.copy(), s.r.copy()  # survive the auto-reset below
        self.last_geodesic = geo.copy()
        if rz.compass:  # the heading read up to compass_age_max_s before the sample
            back_c = np.clip(np.rint(self.noise_compass_age[rows, t] / dts).astype(np.int64), 0, cfg.substeps)
            psi_read = np.stack(headings, axis=1)[rows, cfg.substeps - back_c]
            compass = _wrap(psi_read + self.compass_bias + self.noise_compass[rows, t])
            surge_accel, yaw_accel = self._gnss_motion(positions[-2], xy, dts, compass)
        elif rz.gnss_heading:
            surge_accel, yaw_accel = self._gnss_motion(positions[-2], xy, dts)
        else:
            surge_accel, yaw_accel = (s.u - u0) / cfg.dt_s, (s.r - r0) / cfg.dt_s
        frame = self._frame(xy + gnss_error, surge_accel, yaw_accel)
        obs = self._with_critic(self.frames.push(frame))  # extras at the boats' final state, before any reset
        done = terminated | truncated
        episode_length = np.where(done, t, 0)
        if self.escape is not None:  # this step's escape counts, before any reset
            self.last_escapes = self.escape.escapes.copy()
        terminal_obs = None
        if done.any():
            terminal_obs = obs.copy()
            if auto_reset:
                obs = self.reset(done)
        self.obs = obs
        return StepResult(obs, reward.astype(np.float32), terminated, truncated, outcome, terminal_obs, episode_length, cost)
