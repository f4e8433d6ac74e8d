"""Reward branches and every termination, on a lake of known geometry."""

import math

import numpy as np
import pytest

from training.sim.world import DEPTH_BREAK, LEFT_MAP, RUNNING, SUCCESS, TIMEOUT, BoatWorld, r_depth


def test_r_depth_each_branch():
    L = 3.0
    assert r_depth(np.array([1.0, 1.5, 1.999]), L).tolist() == [0.0, 0.0, 0.0]
    assert r_depth(2.0, L) == pytest.approx(0.0)
    assert r_depth(2.5, L) == pytest.approx(0.5)  # (3/L)(z - 2L/3)
    assert r_depth(3.0, L) == pytest.approx(1.0)
    assert r_depth(0.5, L) == pytest.approx(0.5)  # (3/L)(L/3 - z): a penalty, not a reward
    assert r_depth(0.0, L) == pytest.approx(1.0)
    z = np.linspace(0, L, 301)
    r = r_depth(z, L)
    assert (r >= 0).all() and (r <= 1).all()
    assert (np.diff(r[z < 1.0]) < 0).all() and (np.diff(r[z > 2.0]) > 0).all()


def place(world, xy, psi, target=None):
    """Put boat 0 somewhere after a reset (the geodesic follows)."""
    s = world.state
    s.x[0], s.y[0] = xy
    s.psi[0] = psi
    if target is not None:
        world.target_xy[0] = target
    world.geodesic[0] = world.maps.geodesic_at(world.map_index[:1], world.goal_index[:1], np.array([xy]))[0]


def run_until_done(world, action, max_steps=200):
    for k in range(max_steps):
        r = world.step(np.array([action]), auto_reset=False)
        if r.terminated[0] or r.truncated[0]:
            return r, k + 1
    raise AssertionError("episode did not end")


@pytest.fixture
def world(strip_maps):
    w = BoatWorld(1, {"variant": "gp"}, seed=0, maps=strip_maps)
    w.reset()
    return w


def test_entering_water_deeper_than_the_limit_ends_with_r_fail(world):
    place(world, (20.0, 11.0), math.pi / 2, target=(35.0, 8.0))
    r, steps = run_until_done(world, [1.0, 0.0])
    assert r.outcome[0] == DEPTH_BREAK and r.terminated[0] and not r.truncated[0]
    assert r.reward[0] == world.cfg.reward.failure
    assert world.state.y[0] > 12.0 - 0.3 and steps < 20


def test_running_onto_the_shore_is_a_depth_break(world):
    place(world, (20.0, 5.0), -math.pi / 2, target=(35.0, 8.0))
    r, _ = run_until_done(world, [1.0, 0.0])
    assert r.outcome[0] == DEPTH_BREAK and r.reward[0] == world.cfg.reward.failure
    assert world.state.y[0] < 4.0 + 0.3


def test_reaching_the_target_ends_with_r_suc(world):
    place(world, (20.0, 8.0), 0.0, target=(23.0, 8.0))
    r, _ = run_until_done(world, [1.0, 0.0])
    assert r.outcome[0] == SUCCESS and r.terminated[0]
    assert r.reward[0] == world.cfg.reward.success
    assert math.hypot(world.state.x[0] - 23.0, world.state.y[0] - 8.0) <= world.cfg.goal_radius_m


def test_leaving_the_map_ends_the_episode(world):
    place(world, (0.8, 8.0), math.pi, target=(35.0, 8.0))
    r, _ = run_until_done(world, [1.0, 0.0])
    assert r.outcome[0] == LEFT_MAP and r.reward[0] == world.cfg.reward.failure


@pytest.mark.parametrize("timeout_is_failure", [True, False])
def test_timeout_truncates(strip_maps, timeout_is_failure):
    w = BoatWorld(1, {"max_steps": 5, "reward": {"timeout_is_failure": timeout_is_failure}}, seed=0, maps=strip_maps)
    w.reset()
    place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    r, steps = run_until_done(w, [0.0, 0.0])
    assert steps == 5 and r.outcome[0] == TIMEOUT and r.truncated[0] and not r.terminated[0]
    if timeout_is_failure:
        assert r.reward[0] == w.cfg.reward.failure
    else:
        assert abs(r.reward[0]) < 1.0


def test_a_depth_break_can_cost_more_than_a_timeout(strip_maps):
    cfg = {"max_steps": 5, "reward": {"depth_break_failure": -250.0}}
    w = BoatWorld(1, cfg, seed=0, maps=strip_maps)
    w.reset()
    place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    r, _ = run_until_done(w, [0.0, 0.0])
    assert r.outcome[0] == TIMEOUT and r.reward[0] == w.cfg.reward.failure == -100.0
    w = BoatWorld(1, {**cfg, "max_steps": 400}, seed=0, maps=strip_maps)
    w.reset()
    place(w, (20.0, 11.0), math.pi / 2, target=(35.0, 8.0))
    r, _ = run_until_done(w, [1.0, 0.0])
    assert r.outcome[0] == DEPTH_BREAK and r.reward[0] == -250.0
    w.reset()
    place(w, (0.8, 8.0), math.pi, target=(35.0, 8.0))
    r, _ = run_until_done(w, [1.0, 0.0])
    assert r.outcome[0] == LEFT_MAP and r.reward[0] == -250.0


def place_before_goal(world, distance_m=8.0):
    """Boat 0 on the strip, ``distance_m`` from its goal, facing it."""
    goal = world.maps.goals_xy[0, world.goal_index[0]]
    east = goal[0] - distance_m > 1.0
    start = (goal[0] - distance_m, goal[1]) if east else (goal[0] + distance_m, goal[1])
    place(world, start, 0.0 if east else math.pi, target=goal)


def test_progress_reward_is_alpha1_times_geodesic_gain(world):
    place_before_goal(world)
    world.step(np.array([[1.0, 0.0]]), auto_reset=False)  # get moving
    geo_before = world.geodesic[0]
    r = world.step(np.array([[1.0, 0.0]]), auto_reset=False)
    gain = geo_before - world.geodesic[0]
    assert r.outcome[0] == RUNNING and gain > 0.05
    depth_pen = world.cfg.reward.depth_weight * float(r_depth(world.depth_reading[0], 3.0))
    assert r.reward[0] == pytest.approx(world.cfg.reward.progress_weight * gain - depth_pen, abs=1e-5)


def test_step_cost_is_paid_every_step_and_not_on_the_last(strip_maps):
    plain = BoatWorld(1, {"max_steps": 5}, seed=0, maps=strip_maps)
    costly = BoatWorld(1, {"max_steps": 5, "reward": {"step_cost": 0.25}}, seed=0, maps=strip_maps)
    plain.reset(), costly.reset()
    for t in range(5):
        a, b = plain.step(np.zeros((1, 2)), auto_reset=False), costly.step(np.zeros((1, 2)), auto_reset=False)
        if t < 4:
            assert b.reward[0] == pytest.approx(a.reward[0] - 0.25)
    assert b.outcome[0] == TIMEOUT and b.reward[0] == a.reward[0] == plain.cfg.reward.failure


def test_backing_up_is_penalised(world):
    place_before_goal(world)
    still = world.step(np.array([[0.0, 0.0]]), auto_reset=False).reward[0]
    back = world.step(np.array([[-1.0, 0.0]]), auto_reset=False).reward[0]
    # Backing away from the goal loses progress, and r_back adds alpha2 * |u|.
    assert back < still - world.cfg.reward.backward_weight


def test_sbes_dropout_keeps_the_last_reading(strip_maps):
    w = BoatWorld(1, {"randomization": {"sbes_dropout": 1.0}}, seed=0, maps=strip_maps)
    w.reset()
    first = w.depth_reading[0]
    for _ in range(5):
        w.step(np.array([[0.5, 0.0]]), auto_reset=False)
    assert w.depth_reading[0] == first  # no new reading ever arrived


def test_command_latency_delays_the_thrust(strip_maps):
    fast = BoatWorld(1, {"variant": "no_gp"}, seed=0, maps=strip_maps)
    slow = BoatWorld(1, {"variant": "no_gp", "randomization": {"latency_mean_s": 0.15}}, seed=0, maps=strip_maps)
    for w in (fast, slow):
        w.reset()
        place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
        w.step(np.array([[1.0, 0.0]]), auto_reset=False)
    assert 0 < slow.state.u[0] < 0.5 * fast.state.u[0]


def test_the_firmware_slew_limit_ramps_the_thrust_and_off_changes_nothing(strip_maps):
    """mixer.slew_per_s as the firmware's SLEW: full thrust from rest takes 1/slew
    seconds (at 4 per s, 0.25 s: longer than the first 0.2 s step), a reversal twice
    that; 0 is the unlimited world, bit for bit."""
    worlds = {s: BoatWorld(1, {"variant": "no_gp", "mixer": {"slew_per_s": s}}, seed=0, maps=strip_maps) for s in (0.0, 4.0, 1.0)}
    for w in worlds.values():
        w.reset()
        place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    fractions = {s: [] for s in worlds}
    for k in range(8):
        a = np.array([[1.0, 0.0]]) if k < 4 else np.array([[-1.0, 0.0]])
        for s, w in worlds.items():
            w.step(a, auto_reset=False)
            fractions[s].append(w.applied_frac[0, 0])
    # 4 per s, 50 ms substeps: 0.2 per substep, full forward within the first step; reverse takes two steps.
    assert fractions[4.0][0] == pytest.approx(0.8) and fractions[4.0][1:4] == pytest.approx([1.0] * 3)
    assert fractions[4.0][4] == pytest.approx(0.2) and fractions[4.0][5] == pytest.approx(-0.6) and fractions[4.0][6] == pytest.approx(-1.0)
    assert fractions[1.0][:4] == pytest.approx([0.2, 0.4, 0.6, 0.8])
    assert worlds[1.0].state.x[0] < worlds[4.0].state.x[0]  # the slower ramp got the boat less far before the reversal
    plain = BoatWorld(1, {"variant": "no_gp"}, seed=0, maps=strip_maps)
    plain.reset()
    place(plain, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    for k in range(8):
        plain.step(np.array([[1.0, 0.0]]) if k < 4 else np.array([[-1.0, 0.0]]), auto_reset=False)
    assert plain.state.x[0] == worlds[0.0].state.x[0] and plain.state.u[0] == worlds[0.0].state.u[0]
    with pytest.raises(ValueError, match="slew_per_s"):
        BoatWorld(1, {"mixer": {"slew_per_s": -1.0}}, seed=0, maps=strip_maps)


def test_gnss_heading_observes_the_course_over_ground_like_the_pilot(strip_maps):
    from companion.observation import target_range_bearing

    w = BoatWorld(1, {"variant": "no_gp", "randomization": {"gnss_heading": True}}, seed=0, maps=strip_maps)
    w.reset()
    place(w, (20.0, 8.0), math.pi / 2, target=(35.0, 8.0))  # facing north, target east
    obs = w.step(np.array([[0.0, 0.0]]), auto_reset=False).obs.reshape(4, -1)[-1]
    _, bearing_unknown = target_range_bearing(w.state.xy(), np.array([0.0]), w.target_xy)
    assert obs[1] == pytest.approx(bearing_unknown[0] / math.pi, abs=1e-5)  # at rest the heading is unknown (0)
    for _ in range(10):
        r = w.step(np.array([[1.0, 0.0]]), auto_reset=False)
    _, bearing_true = target_range_bearing(w.state.xy(), w.state.psi, w.target_xy)
    assert r.obs.reshape(4, -1)[-1][1] == pytest.approx(bearing_true[0] / math.pi, abs=0.02)  # moving: course ~ heading


@pytest.mark.parametrize("yaw_cmd", [0.25, 0.5, 1.0, -0.5])
def test_dead_reckoned_turn_rate_matches_the_dynamics_turning_in_place(yaw_cmd):
    from companion.pilot import dead_reckoned_yaw_rate
    from training.sim.dynamics import BoatParams, BoatState, substep, thrust_newtons
    from training.sim.mixer import MixerConfig, mix

    p, s = BoatParams(), BoatState(1)
    left, right = mix(np.array([0.0]), np.array([yaw_cmd]), MixerConfig())
    for _ in range(400):
        substep(s, thrust_newtons(left, p), thrust_newtons(right, p), 0.05, p)
    assert abs(s.u[0]) < 0.15  # slow: the case the dead reckoning is for
    assert dead_reckoned_yaw_rate(yaw_cmd) == pytest.approx(s.r[0], rel=0.12)


def test_gnss_heading_turning_in_place_is_dead_reckoned_and_the_pilot_computes_the_same(strip_maps):
    """The world's observed heading and companion.pilot's, fed the same GNSS, agree step by step."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "companion" / "tests"))
    from companion.belief import BeliefConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy
    from policy_factory import make_policy  # a small ONNX policy without torch

    w = BoatWorld(1, {"variant": "no_gp", "randomization": {"gnss_heading": True}}, seed=0, maps=strip_maps)
    w.reset()
    place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    w.gnss_heading[:] = 0.0
    with tempfile.TemporaryDirectory() as d:
        make_policy(f"{d}/p.onnx", variant="no_gp")
        pilot = Pilot(OnnxPolicy(f"{d}/p.onnx"), BeliefConfig(), w.maps.extent_m, 3.0, (35.0, 8.0))
    pilot.step(0, tuple(w.state.xy()[0]), 0.0, 0.0, None)
    actions = [(0.0, 0.5)] * 10 + [(1.0, 0.0)] * 10 + [(0.0, -1.0)] * 8
    psi0 = w.state.psi[0]
    for k, a in enumerate(actions, start=1):
        pilot.commit(np.array(a))
        w.step(np.array([a]), auto_reset=False)
        speed = w.gnss_speed[0]
        # What the firmware would report: the world's own speed and course over ground.
        course = 90.0 - math.degrees(w.gnss_heading[0]) if speed > 0.15 else 0.0
        pilot.step(int(k * 200_000), tuple(w.state.xy()[0]), float(speed), course, None)
        assert ((pilot.heading - w.gnss_heading[0] + math.pi) % (2 * math.pi) - math.pi) == pytest.approx(0.0, abs=1e-6), k
        if k == 10:  # two seconds turning in place at half command: the estimate turned with the boat
            assert w.gnss_speed[0] < 0.15
            turned_true = (w.state.psi[0] - psi0 + math.pi) % (2 * math.pi) - math.pi
            assert w.gnss_heading[0] == pytest.approx(turned_true, abs=0.35)


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def test_compass_heading_is_the_true_heading_plus_this_episodes_bias_and_noise(strip_maps):
    rz = {"compass": True, "compass_noise_deg": 2.0, "compass_bias_deg": 5.0}
    w = BoatWorld(1, {"variant": "no_gp", "randomization": rz}, seed=3, maps=strip_maps)
    w.reset()
    assert w.gnss_heading_known[0]  # known from the first sample, at rest
    bias = w.compass_bias[0]
    assert 0 < abs(bias) <= math.radians(5.0)
    place(w, (20.0, 8.0), 0.3, target=(35.0, 8.0))
    errors = []
    for _ in range(150):
        w.step(np.array([[0.1, 0.6]]), auto_reset=False)  # slow circles: every heading
        errors.append(_wrap(w.gnss_heading[0] - w.state.psi[0]))
    errors = np.array(errors)
    assert np.mean(errors) == pytest.approx(bias, abs=math.radians(0.5))
    assert np.std(errors) == pytest.approx(math.radians(2.0), rel=0.2)


def test_compass_age_lags_the_heading_while_turning(strip_maps):
    rz = {"compass": True, "compass_age_max_s": 0.1}
    w = BoatWorld(1, {"variant": "no_gp", "randomization": rz}, seed=0, maps=strip_maps)
    w.reset()
    place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    lags = []
    for _ in range(40):
        w.step(np.array([[0.0, 1.0]]), auto_reset=False)  # turning left in place
        lags.append(_wrap(w.state.psi[0] - w.gnss_heading[0]) / max(w.state.r[0], 1e-6))
    lags = np.array(lags[10:])  # steady turn
    assert (lags >= -1e-9).all() and (lags <= 0.1 + 0.05 + 1e-9).all()  # never ahead, at most the age (one substep of rounding)
    assert 0.02 < lags.mean() < 0.08  # on average half the age


def test_a_compass_changes_no_other_draw_of_the_episodes(strip_maps):
    plain = BoatWorld(4, {"variant": "no_gp", "randomization": {"sbes_dropout": 0.1}}, seed=5, maps=strip_maps)
    withc = BoatWorld(4, {"variant": "no_gp", "randomization": {"sbes_dropout": 0.1, "compass": True, "compass_noise_deg": 2}}, seed=5, maps=strip_maps)
    for w in (plain, withc):
        w.reset()
    assert np.array_equal(plain.start_xy, withc.start_xy) and np.array_equal(plain.state.psi, withc.state.psi)
    assert np.array_equal(plain.noise_sbes, withc.noise_sbes) and np.array_equal(plain.noise_dropout, withc.noise_dropout)


def test_gnss_noise_moves_what_the_boat_knows_of_its_position_not_where_it_is(strip_maps):
    """The observation's range and the belief's readings use the true position plus
    this step's GNSS error; the true position moves as without it, and every other
    draw of the episodes stays the same."""
    from companion.observation import target_range_bearing

    rz = {"sbes_dropout": 0.1, "sbes_noise_m": (0.0, 0.0)}
    plain = BoatWorld(2, {"variant": "gp", "randomization": rz}, seed=4, maps=strip_maps)
    noisy = BoatWorld(2, {"variant": "gp", "randomization": dict(rz, gnss_noise_m=0.3)}, seed=4, maps=strip_maps)
    for w in (plain, noisy):
        w.reset()
    assert np.array_equal(plain.start_xy, noisy.start_xy) and np.array_equal(plain.noise_dropout, noisy.noise_dropout)
    assert not noisy.noise_gnss.any() or noisy.noise_gnss.std() == pytest.approx(0.3, rel=0.1)
    range_col = noisy.obs_cfg.feature_names.index("range") + 3 * noisy.obs_cfg.frame_size  # newest frame
    errors = []
    for t in range(1, 30):
        a = np.array([[0.6, 0.2], [0.5, -0.3]])
        plain.step(a, auto_reset=False)
        noisy.step(a, auto_reset=False)
        assert np.array_equal(plain.state.xy(), noisy.state.xy())  # the boats are where they would be
        known = noisy.state.xy() + noisy.noise_gnss[:, t]
        rng, _ = target_range_bearing(known, noisy.gnss_heading, noisy.target_xy)
        assert noisy.obs[:, range_col] == pytest.approx(rng / noisy.obs_cfg.range_scale_m, abs=1e-6)
        errors.append(np.abs(noisy.obs[:, range_col] - plain.obs[:, range_col]) * noisy.obs_cfg.range_scale_m)
    assert 0.1 < np.mean(errors) < 0.5  # |N(0, 0.3)| along the line to the target: mean 0.24 m
    # The readings went into the belief at the known positions: where its variance fell differs.
    assert np.abs(plain.belief.var - noisy.belief.var).max() > 0.01
    with pytest.raises(ValueError, match="gnss_noise_m"):
        BoatWorld(1, {"randomization": {"gnss_noise_m": -0.1}}, seed=0, maps=strip_maps)


def test_named_randomizations_and_exclusive_heading_models():
    from training.sim.config import DEPLOYMENT_RANDOMIZATION, WorldConfig

    d = WorldConfig.from_any({"randomization": "deployment"}).randomization
    assert d == DEPLOYMENT_RANDOMIZATION and d.compass and not d.gnss_heading
    n = WorldConfig.from_any({"randomization": "deployment_no_compass"}).randomization
    assert n.gnss_heading and not n.compass and n.latency_mean_s == d.latency_mean_s and n.current_max_mps == d.current_max_mps
    with pytest.raises(ValueError, match="exclude each other"):
        WorldConfig.from_any({"randomization": {"gnss_heading": True, "compass": True}})
    with pytest.raises(ValueError, match="unknown 'deploy'"):
        WorldConfig.from_any({"randomization": "deploy"})


@pytest.mark.parametrize("stack, lags", [({"frame_stride": 3}, (9, 6, 3, 0)), ({"frame_lags": [0, 1, 4, 9]}, (9, 4, 1, 0))])
def test_strided_frames_are_the_worlds_and_the_pilots_frames_of_steps_before(strip_maps, stack, lags):
    """frame_stride = 3 or frame_lags: the observation holds the frames of those
    steps before (t-9, t-6, t-3, t; or t-9, t-4, t-1, t), in the world and in the
    companion's pilot built from the policy's metadata."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "companion" / "tests"))
    from companion.belief import BeliefConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy
    from policy_factory import make_policy

    w = BoatWorld(1, {"variant": "no_gp", **stack}, seed=0, maps=strip_maps)
    plain = BoatWorld(1, {"variant": "no_gp"}, seed=0, maps=strip_maps)
    assert w.obs_cfg.size == plain.obs_cfg.size == 4 * 7
    w.reset()
    place(w, (20.0, 8.0), 0.0, target=(35.0, 8.0))
    with tempfile.TemporaryDirectory() as d:
        make_policy(f"{d}/p.onnx", variant="no_gp", **stack)
        pilot = Pilot(OnnxPolicy(f"{d}/p.onnx"), BeliefConfig(), w.maps.extent_m, 3.0, (35.0, 8.0))
    assert pilot.obs_cfg.lags == w.obs_cfg.lags == lags
    newest = []
    for k in range(12):
        obs = w.step(np.array([[0.8, 0.3 if k < 6 else -0.3]]), auto_reset=False).obs.reshape(4, 7)
        newest.append(obs[-1].copy())
        if k >= 9:
            np.testing.assert_array_equal(obs, np.stack([newest[k - lag] for lag in lags]))
    assert len({round(float(f[0]), 6) for f in newest}) == 12  # the range changed every step: the frames differ


def test_gp_plane_world_feeds_its_plane_each_reading_and_starts_it_again_each_episode(lake_maps):
    w = BoatWorld(8, {"variant": "gp_plane", "max_steps": 30, "plane": {"readings": 40}, "randomization": {"sbes_dropout": 0.3}}, seed=0, maps=lake_maps)
    assert w.plane.cfg.readings == 40 and w.obs_cfg.size == 4 * 19
    w.reset()
    assert (w.plane.count == 1).all()  # the first reading of the episode
    rng = np.random.default_rng(0)
    for t in range(20):
        r = w.step(rng.uniform(-1, 1, (8, 2)) * [1.0, 0.3], auto_reset=True)
    running = w.steps == 20
    assert running.any() and (w.plane.count[running] < 21).all() and (w.plane.count[running] >= 5).all()  # dropouts are skipped
    assert np.isfinite(r.obs).all()
    for t in range(10):
        r = w.step(rng.uniform(-1, 1, (8, 2)), auto_reset=True)
    fresh = w.steps == 0  # timed out at 30 (or ended earlier and started again at just this step)
    assert fresh.any() and (w.plane.count[fresh] == 1).all()


def test_the_worlds_escape_turns_the_target_as_the_pilots_does(strip_maps):
    """A parked boat: after escape.stuck_s the world and the companion's pilot
    (fed the world's positions, headings and times) show the policy the same
    turned bearing, at the same steps, and the true target again after it."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "companion" / "tests"))
    from companion.belief import BeliefConfig
    from companion.escape import EscapeConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy
    from policy_factory import make_policy

    esc = {"stuck_s": 2.0, "move_m": 0.5, "escape_s": 1.0, "angle_deg": 90.0}
    w = BoatWorld(1, {"variant": "no_gp", "escape": esc}, seed=0, maps=strip_maps)
    w.reset()
    with tempfile.TemporaryDirectory() as d:
        make_policy(f"{d}/p.onnx", variant="no_gp")
        pilot = Pilot(OnnxPolicy(f"{d}/p.onnx"), BeliefConfig(), w.maps.extent_m, 3.0, tuple(w.target_xy[0]), escape=EscapeConfig(**esc))
    i_bearing = w.obs_cfg.feature_names.index("bearing")
    compass = lambda: 90.0 - math.degrees(w.state.psi[0])  # noqa: E731

    def bearings():
        return w.obs.reshape(w.obs_cfg.n_frames, -1)[-1, i_bearing]

    p = pilot.step(0, tuple(w.state.xy()[0]), 0.0, 0.0, None, compass_deg=compass())
    seen = [(bearings(), p.obs.reshape(w.obs_cfg.n_frames, -1)[-1, i_bearing], p.escaping)]
    for k in range(1, 26):
        w.step(np.zeros((1, 2)), auto_reset=False)
        p = pilot.step(k * 200_000, tuple(w.state.xy()[0]), 0.0, 0.0, None, compass_deg=compass())
        pilot.commit(np.zeros(2))
        seen.append((bearings(), p.obs.reshape(w.obs_cfg.n_frames, -1)[-1, i_bearing], p.escaping))
    world_b, pilot_b, escaping = map(np.array, zip(*seen))
    np.testing.assert_allclose(world_b, pilot_b, atol=1e-5)
    # 2 s parked (10 steps), then 1 s to the right, 1 s to the left, ...: it never moves, so each escape follows the last.
    assert not escaping[:10].any() and escaping[10:].all()
    assert w.escape.escapes[0] == pilot.escape.escapes[0] == 4
    b0 = world_b[0]  # bearing / pi
    np.testing.assert_allclose(world_b[10:15], b0 - 0.5, atol=1e-6)
    np.testing.assert_allclose(world_b[15:20], b0 + 0.5, atol=1e-6)
    np.testing.assert_allclose(world_b[20:25], b0 - 0.5, atol=1e-6)
    # A new episode starts without an escape.
    w.reset()
    assert not w.escape.escaping[0] and w.escape.escapes[0] == 0
