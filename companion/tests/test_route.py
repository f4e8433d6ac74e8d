import math

import numpy as np
import pytest

from companion.route import RouteConfig, RoutePlanner, chart_on_grid

ON = RouteConfig(enabled=True, plan_delay=0)  # the geometry tests: a plan used at the sample it is made (the delay has its own tests)


def wall_chart(gap_at_north: bool = True):
    """50 x 50 m of band water (1.5 m) with a deep wall (5 m) across x = 24..26 m,
    open only in the north (y >= 42) or south (y < 8)."""
    depth = np.full((50, 50), 1.5)
    depth[:, 24:27] = 5.0
    if gap_at_north:
        depth[42:, 24:27] = 1.5
    else:
        depth[:8, 24:27] = 1.5
    return depth, np.ones((50, 50))


def planner(depth, conf, n=1):
    p = RoutePlanner(ON, n, (50, 50), 1.0, 3.0)
    p.set_chart(slice(None), depth, conf)
    return p


def test_the_policy_is_shown_a_waypoint_around_a_deep_wall_on_the_open_side():
    unknown = np.zeros((1, 50, 50))
    for north in (True, False):
        p = planner(*wall_chart(north))
        shown = p.target(np.array([[10.0, 25.0]]), np.array([[40.0, 25.0]]), np.full((1, 50, 50), 1.5), unknown)[0]
        assert not np.allclose(shown, [40.0, 25.0])  # not the target: the straight way crosses the wall
        assert (shown[1] > 25.0) == north  # toward the gap
        assert p.route_m[0] > 30.0 + 2 * 10  # the way around is much longer than the straight 30 m


def test_a_clear_chart_shows_the_true_target_and_so_does_no_chart():
    p = planner(np.full((50, 50), 1.5), np.ones((50, 50)))
    args = (np.array([[10.0, 25.0]]), np.array([[40.0, 25.0]]), np.full((1, 50, 50), 1.5), np.zeros((1, 50, 50)))
    assert np.allclose(p.target(*args)[0], [40.0, 25.0])
    assert p.route_m[0] == pytest.approx(30.0, abs=1.5)
    bare = RoutePlanner(ON, 1, (50, 50), 1.0, 3.0)  # no chart: nothing planned
    assert np.allclose(bare.target(*args)[0], [40.0, 25.0]) and bare.plans == 0


def test_a_reading_beyond_the_limit_makes_its_cells_unsafe_for_the_rest_of_the_mission():
    p = planner(np.full((50, 50), 1.5), np.ones((50, 50)))
    p.note_readings(np.array([[20.5, 25.5]]), np.array([2.8]))  # deeper than L_d - 0.6
    assert p.hazard[0, 24:27, 19:22].all() and p.hazard[0].sum() == 9
    cost = p.cell_costs(np.full((1, 50, 50), 1.5), np.zeros((1, 50, 50)))[0]
    assert cost[25, 20] > 30 and cost[25, 40] == pytest.approx(1.0)
    p.reset()
    assert not p.hazard.any()


def test_many_boats_plan_as_each_would_alone():
    """One Dijkstra over all boats' grids: each boat's waypoint is the one it gets planned alone."""
    n_chart, s_chart = wall_chart(True), wall_chart(False)
    both = RoutePlanner(ON, 2, (50, 50), 1.0, 3.0)
    both.set_chart(0, *n_chart)
    both.set_chart(1, *s_chart)
    xy, tgt = np.array([[10.0, 25.0], [12.0, 20.0]]), np.array([[40.0, 25.0], [38.0, 30.0]])
    mean, conf = np.full((2, 50, 50), 1.5), np.zeros((2, 50, 50))
    together = both.target(xy, tgt, mean, conf)
    for b, chart in enumerate((n_chart, s_chart)):
        alone = planner(*chart).target(xy[b : b + 1], tgt[b : b + 1], mean[b : b + 1], conf[b : b + 1])
        np.testing.assert_array_equal(together[b], alone[0])


def test_a_fine_map_becomes_a_chart_on_the_belief_grid():
    fine = np.full((500, 500), 1.5)
    fine[:, :100] = np.nan  # unknown
    fine[:50, 200:] = -1.0  # land
    depth, conf = chart_on_grid(fine, 0.1, None, (50, 50), 1.0)
    assert depth[30, 30] == pytest.approx(1.5) and conf[30, 30] == 1.0
    assert math.isnan(depth[30, 5]) and conf[30, 5] == 0.0
    assert math.isnan(depth[2, 30]) and conf[2, 30] == 0.0  # land reads as nothing known here; a chart of the shore gives 0 m
    with pytest.raises(ValueError, match="must divide"):
        chart_on_grid(fine, 0.3, None, (50, 50), 1.0)


def test_a_mission_without_a_prior_map_flies_exactly_as_before(policy_file):
    """The route is on by default with a prior map only; without one the pilot's
    actions are those of a pilot built without any route setting."""
    from companion.belief import BeliefConfig
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy

    pol = OnnxPolicy(policy_file)
    plain = Pilot(pol, BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0))
    routed = Pilot(pol, BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0), route=ON)
    assert routed.route is None
    rng = np.random.default_rng(1)
    xy = np.array([10.0, 10.0])
    for k in range(60):
        xy = xy + rng.normal(0.15, 0.05, 2)
        reading = (float(xy[0]), float(xy[1]), float(rng.uniform(1.0, 2.0)))
        a = plain.step(k * 200_000, tuple(xy), 0.6, 45.0, reading, 44.0)
        b = routed.step(k * 200_000, tuple(xy), 0.6, 45.0, reading, 44.0)
        np.testing.assert_array_equal(a.action, b.action)
        np.testing.assert_array_equal(a.obs, b.obs)
        assert not b.routing and b.waypoint_xy is None
        plain.commit(a.action)
        routed.commit(b.action)


def test_with_a_prior_map_the_pilot_shows_the_policy_the_routes_waypoint(policy_file):
    from companion.belief import BeliefConfig
    from companion.observation import target_range_bearing
    from companion.pilot import Pilot
    from companion.policy import OnnxPolicy

    depth, _ = wall_chart(True)
    fine = np.kron(depth, np.ones((10, 10)))  # the chart as a 10 cm map
    p = Pilot(OnnxPolicy(policy_file), BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 25.0), prior_depth=(fine, 0.1), route=ON)
    step = p.step(0, (10.0, 25.0), 0.0, 90.0, (10.0, 25.0, 1.5), 90.0)
    assert step.routing and step.waypoint_xy[1] > 25.0
    names = p.obs_cfg.feature_names
    rng_m, _ = target_range_bearing(np.array([[10.0, 25.0]]), np.array([0.0]), np.array([step.waypoint_xy]))
    assert step.obs[-len(names) + names.index("range")] == pytest.approx(rng_m[0] / p.obs_cfg.range_scale_m, rel=1e-5)


def test_over_water_nobody_measured_the_policy_sees_the_true_target():
    """The same wall, but the chart knows only the wall itself: the way around runs over
    unknown water, and below min_known_ahead the planner shows the true target (as
    without a chart); with the gate off it routes on its guess."""
    depth, _ = wall_chart(True)
    conf = np.zeros((50, 50))
    conf[:, 22:29] = 1.0  # a survey that went along the wall only
    args = (np.array([[10.0, 25.0]]), np.array([[40.0, 25.0]]), np.full((1, 50, 50), 1.5), np.zeros((1, 50, 50)))
    gated = planner(np.where(conf > 0, depth, np.nan), conf)
    assert np.allclose(gated.target(*args)[0], [40.0, 25.0])
    assert np.isfinite(gated.waypoint[0]).all()  # planned all the same (logged), just not shown
    free = RoutePlanner(RouteConfig(enabled=True, min_known_ahead=0.0, plan_delay=0), 1, (50, 50), 1.0, 3.0)
    free.set_chart(slice(None), np.where(conf > 0, depth, np.nan), conf)
    assert not np.allclose(free.target(*args)[0], [40.0, 25.0])


def test_a_plan_is_used_from_the_sample_after_the_one_it_was_made_on():
    """plan_delay 1: sample 0 shows the target (no plan yet), sample 1 the waypoint of the plan
    made on sample 0's knowledge -- even though the wall moved in between."""
    delayed = RoutePlanner(RouteConfig(enabled=True), 1, (50, 50), 1.0, 3.0)
    at_once = planner(*wall_chart(True))
    delayed.set_chart(slice(None), *wall_chart(True))
    xy, tgt = np.array([[10.0, 25.0]]), np.array([[40.0, 25.0]])
    mean, unknown = np.full((1, 50, 50), 1.5), np.zeros((1, 50, 50))
    first = delayed.target(xy, tgt, mean, unknown)[0]
    np.testing.assert_array_equal(first, tgt[0])  # nothing planned yet to use
    north = at_once.target(xy, tgt, mean, unknown)[0]
    assert north[1] > 25.0  # the gap is in the north
    delayed.set_chart(slice(None), *wall_chart(False))  # what sample 1 knows: the gap in the south
    second = delayed.target(xy, tgt, mean, unknown)[0]
    np.testing.assert_array_equal(second, north)  # sample 0's plan
    for _ in range(10):  # the next plan (sample 10, used from 11) is the southern way
        shown = delayed.target(xy, tgt, mean, unknown)[0]
    assert shown[1] < 25.0


def test_planning_in_a_worker_thread_gives_the_waypoints_of_planning_at_once():
    """The companion's background plans: the same waypoints at the same samples as the
    simulator's, though the belief and the hazards change while the worker runs."""
    runs = []
    for background in (False, True):
        p = RoutePlanner(RouteConfig(enabled=True, replan_every=3), 1, (50, 50), 1.0, 3.0, background=background)
        p.set_chart(slice(None), *wall_chart(True))
        mean, conf = np.full((1, 50, 50), 1.5), np.zeros((1, 50, 50))
        shown = []
        for k in range(40):
            xy = np.array([[8.0 + 0.4 * k, 22.0 + 0.1 * k]])
            shown.append(p.target(xy, np.array([[40.0, 25.0]]), mean, conf)[0].copy())
            p.start_plans()  # as the pilot does once the policy has acted: the worker takes the plan
            mean[0, :, 10 + k] = 5.0  # sample k+1 learns of deep water column by column (in place,
            conf[0, :, 10 + k] = 1.0  # while a plan made on sample k may still be running)
            if k % 7 == 0:
                p.note_readings(xy, np.array([3.0]))  # a reading beyond the limit: a hazard
        runs.append((np.array(shown), p.plans, p.worker_plans))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1] >= 12 and runs[1][2] >= runs[1][1] and runs[0][2] == 0  # the worker made them all (and one still in flight)
    assert len({tuple(s) for s in runs[0][0]}) > 3  # the waypoint moved: the test saw plans change


def test_a_plan_delay_must_leave_one_plan_in_flight():
    with pytest.raises(ValueError, match="plan_delay"):
        RouteConfig(enabled=True, replan_every=2, plan_delay=2)
    with pytest.raises(ValueError, match="one boat"):
        RoutePlanner(RouteConfig(enabled=True), 2, (50, 50), 1.0, 3.0, background=True)


def test_a_missions_route_mapping_sets_the_plan_delay_as_a_whole_number(tmp_path):
    from companion.mission import parse_route

    problems: list = []
    cfg = parse_route({"plan_delay": 2, "replan_every": 5}, problems, has_prior=True)
    assert problems == [] and cfg.plan_delay == 2 and isinstance(cfg.plan_delay, int)
    parse_route({"plan_delay": 5, "replan_every": 5}, problems, has_prior=True)
    assert any("plan_delay" in p for p in problems)
