import numpy as np
import pytest

from companion.policy import OnnxPolicy, PolicyError
from training.analysis.evaluate import evaluate
from training.learn.export import export_onnx, lean_graph, max_abs_difference
from training.sim.rollout import metrics, run_episodes
from training.sim.world import DEPTH_BREAK, SUCCESS, TIMEOUT, BoatWorld

REQUIRED = {"success_rate", "efficiency_score", "depth_break_rate", "velocity_smoothness", "heading_smoothness", "mean_episode_length", "episodes"}


def test_metric_definitions_on_hand_made_episodes():
    ep = {
        "outcome": np.array([SUCCESS, DEPTH_BREAK, TIMEOUT, SUCCESS]),
        "length": np.array([100, 50, 400, 110]),
        "sum_du": np.array([10.0, 5.0, 0.0, 18.0]),
        "sum_dr": np.array([1.0, 1.0, 1.0, 3.0]),
    }
    m = metrics(ep)
    assert m["success_rate"] == 0.5 and m["depth_break_rate"] == 0.25
    assert m["mean_episode_length"] == 165.0
    assert m["efficiency_score"] == pytest.approx(50.0 / 165.0)
    assert m["velocity_smoothness"] == pytest.approx(33.0 / 660.0)
    assert m["heading_smoothness"] == pytest.approx(6.0 / 660.0)
    # The paper's own numbers: 76.26 % over ~102 steps -> ~0.745.
    paper = metrics({"outcome": np.array([SUCCESS] * 7626 + [TIMEOUT] * 2374), "length": np.full(10000, 102), "sum_du": np.zeros(10000), "sum_dr": np.zeros(10000)})
    assert paper["efficiency_score"] == pytest.approx(0.7476, abs=1e-4)


def test_rollout_smoothness_matches_a_step_by_step_count(strip_maps):
    cfg = {"variant": "no_gp", "max_steps": 30}
    pulse = lambda w: np.tile([[1.0, 0.5]] if w.steps[0] % 4 < 2 else [[0.0, -0.5]], (w.n, 1))  # noqa: E731
    ep = run_episodes(BoatWorld(1, cfg, seed=3, maps=strip_maps), pulse, 1)
    w = BoatWorld(1, cfg, seed=3, maps=strip_maps)
    w.reset()
    du = dr = 0.0
    for _ in range(ep["length"][0]):
        u0, r0 = w.state.u[0], w.state.r[0]
        w.step(pulse(w), auto_reset=False)
        du += abs(w.state.u[0] - u0) / w.cfg.dt_s
        dr += abs(w.state.r[0] - r0) / w.cfg.dt_s
    assert ep["sum_du"][0] == pytest.approx(du) and du > 0
    assert ep["sum_dr"][0] == pytest.approx(dr) and dr > 0


def test_rollout_records_where_each_episode_went(lake_maps):
    from training.analysis.difficulty import goal_seeking_action
    from training.sim.rollout import by_outcome

    cfg = {"variant": "no_gp", "max_steps": 60}
    still = run_episodes(BoatWorld(4, cfg, seed=1, maps=lake_maps), lambda w: np.zeros((w.n, 2)), 4)
    assert (still["outcome"] == TIMEOUT).all()
    assert np.allclose(still["end_geodesic_m"], still["start_geodesic_m"]) and (still["start_geodesic_m"] > 5).all()
    assert (still["receding_steps"] == 0).all()
    backward = run_episodes(BoatWorld(4, cfg, seed=1, maps=lake_maps), lambda w: np.tile([[-1.0, 0.0]], (w.n, 1)), 4)
    assert (backward["receding_steps"] > 0).any()  # reversing away from a target ahead
    seek = run_episodes(BoatWorld(8, dict(cfg, max_steps=400), seed=2, maps=lake_maps), goal_seeking_action, 16)
    won = seek["outcome"] == SUCCESS
    assert won.any() and (seek["end_geodesic_m"][won] < 2.0).all() and (seek["end_geodesic_m"][won] < seek["start_geodesic_m"][won]).all()
    table = by_outcome(seek)
    assert sum(v["episodes"] for v in table.values()) == 16
    assert table["success"]["mean_length"] == pytest.approx(seek["length"][won].mean())
    assert 0.0 <= table["success"]["receding_step_fraction"] < 0.5
    assert "by_outcome" in metrics(seek)


def test_outcomes_by_detour_on_hand_made_episodes():
    from training.sim.rollout import by_detour

    ep = {
        "outcome": np.array([SUCCESS, SUCCESS, TIMEOUT, DEPTH_BREAK, SUCCESS]),
        "start_xy": np.zeros((5, 2)),
        "target_xy": np.tile([[20.0, 0.0]], (5, 1)),
        "start_geodesic_m": np.array([20.0, 21.0, 25.0, 40.0, 24.0]),  # ratios 1.0, 1.05, 1.25, 2.0, 1.2
    }
    rows = by_detour(ep)
    assert [r["episodes"] for r in rows] == [2, 2, 0, 1]
    assert rows[0]["success_rate"] == 1.0 and rows[1]["success_rate"] == 0.5 and rows[1]["timeout_rate"] == 0.5
    assert rows[3]["depth_break_rate"] == 1.0 and rows[3]["detour_to"] is None  # open-ended, and plain JSON
    assert rows[2]["success_rate"] is None


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory, lake_dir):
    from stable_baselines3 import SAC

    from training.envs import make_vec_env

    d = tmp_path_factory.mktemp("model")
    env = make_vec_env(4, {"variant": "gp", "maps_dir": str(lake_dir)}, seed=0)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [32, 32]}, learning_starts=50, batch_size=32, buffer_size=2000, device="cpu", seed=0)
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(None, []))  # no output (SB3's default logger leaves a folder in /tmp)
    model.learn(200)
    path = d / "model.zip"
    model.save(path)
    return path


def test_onnx_export_matches_the_sb3_actor_and_carries_its_settings(tiny_model, tmp_path, lake_dir):
    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "maps_dir": str(lake_dir)})
    assert max_abs_difference(tiny_model, out, n=1000) <= 1e-5
    import onnx

    assert "Expand" not in [n.op_type for n in onnx.load(str(out)).graph.node]  # lean_graph took the noise branch out
    pol = OnnxPolicy(out)
    assert pol.variant == "gp" and pol.obs_size == 60 and pol.world_config["variant"] == "gp"
    a = pol(np.zeros((5, 60), dtype=np.float32))
    assert a.shape == (5, 2) and (np.abs(a) <= 1).all()
    with pytest.raises(PolicyError, match="size 60"):
        pol(np.zeros((1, 59)))
    with pytest.raises(PolicyError, match="not found"):
        OnnxPolicy(tmp_path / "missing.onnx")


def test_lean_graph_drops_the_traced_noise_branch_and_keeps_every_action():
    import onnx
    import onnxruntime as ort
    from onnx import TensorProto, helper

    from pathlib import Path

    member = Path(__file__).resolve().parents[2] / "models" / "gp_seed0.onnx"  # exported before lean_graph
    full = onnx.load(str(member))
    lean = lean_graph(full)
    assert [n.op_type for n in lean.graph.node] == ["Cast", "Flatten", "Gemm", "Relu", "Gemm", "Relu", "Gemm", "Tanh"]
    assert not any("log_std" in t.name for t in lean.graph.initializer)
    assert [(p.key, p.value) for p in lean.metadata_props] == [(p.key, p.value) for p in full.metadata_props]
    x = {"obs": np.random.default_rng(3).normal(0, 3, (500, 60)).astype(np.float32)}
    a, b = (ort.InferenceSession(m.SerializeToString(), providers=["CPUExecutionProvider"]).run(None, x)[0] for m in (full, lean))
    np.testing.assert_array_equal(a, b)
    assert len(lean_graph(lean).graph.node) == 8  # nothing more to drop

    # An Expand that does broadcast is not an identity: the graph is returned as it was.
    nodes = [
        helper.make_node("ReduceSum", ["obs"], ["s"], keepdims=1, noop_with_empty_axes=0),
        helper.make_node("Shape", ["obs"], ["shape"]),
        helper.make_node("Expand", ["s", "shape"], ["e"]),
        helper.make_node("Tanh", ["e"], ["action"]),
        helper.make_node("Shape", ["s"], ["unused"]),
    ]
    g = helper.make_graph(nodes, "g", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", 2])], [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", 2])])
    m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)])
    m.ir_version = 8
    assert lean_graph(m) is m


def test_evaluate_an_onnx_policy_and_the_baselines(tiny_model, tmp_path, lake_dir):
    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 60})
    for policy in (str(out), "baseline:goal_seeking", "baseline:band_follower"):
        res, ep = evaluate(policy, str(lake_dir), episodes=24, progress=False)
        assert REQUIRED <= set(res) and res["episodes"] == 24 == len(ep["outcome"])
        assert 0 <= res["success_rate"] <= 1 and 0 <= res["straight_line_unsafe_fraction"] <= 1
        assert res["mean_start_target_distance_m"] >= 15.0
    assert res["variant"] == "gp"


def test_evaluate_seeds_draw_other_episodes(lake_dir):
    """Boat i of a world seeded s is boat i - 1 of one seeded s + 1; evaluation
    seeds are spaced so that seed 1 is not seed 0 shifted by a boat."""

    def starts(seed):
        _, ep = evaluate("baseline:goal_seeking", str(lake_dir), episodes=12, seed=seed, progress=False)
        return {tuple(np.round(xy, 6)) for xy in ep["start_xy"]}

    s0, s1 = starts(0), starts(1)
    assert len(s0) == len(s1) == 12
    assert not s0 & s1  # no episode of seed 0 again under seed 1
    assert starts(0) == s0  # and a seed is still repeatable


def test_evaluate_cli_can_put_the_deployment_randomization_on(tiny_model, tmp_path, lake_dir):
    import json

    from training.cli import main

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    for choice, compass, gnss_heading in (("deployment", True, False), ("deployment_no_compass", False, True), (None, False, False)):
        j = tmp_path / f"{choice}.json"
        main(["evaluate", "--policy", str(out), "--maps", str(lake_dir), "--episodes", "8", "--json", str(j)] + (["--randomization", choice] if choice else []))
        rz = json.loads(j.read_text())["randomization"]
        assert rz["compass"] is compass and rz["gnss_heading"] is gnss_heading and (rz["latency_mean_s"] > 0) is (choice is not None)
    j = tmp_path / "short.json"
    main(["evaluate", "--policy", str(out), "--maps", str(lake_dir), "--episodes", "4", "--max-steps", "3", "--json", str(j)])
    short = json.loads(j.read_text())
    assert short["max_steps"] == 3 and short["mean_episode_length"] <= 3  # the time limit overridden
    assert main(["evaluate", "--policy", str(out), "--maps", str(lake_dir), "--episodes", "4", "--max-steps", "0"]) == 2
    # --set: one field on top of the named randomization (the rest stays the deployment's), or of the policy's own world.
    j = tmp_path / "set.json"
    base = ["evaluate", "--policy", str(out), "--maps", str(lake_dir), "--episodes", "4", "--json", str(j)]
    main(base + ["--randomization", "deployment", "--set", "randomization.gnss_noise_m=0.05", "--set", "randomization.sbes_noise_m=[0.08, 0.08]"])
    rz = json.loads(j.read_text())["randomization"]
    assert rz["gnss_noise_m"] == 0.05 and rz["sbes_noise_m"] == [0.08, 0.08] and rz["compass"] and rz["latency_mean_s"] == 0.05
    main(base + ["--set", "randomization.gnss_noise_m=0.1"])
    rz = json.loads(j.read_text())["randomization"]
    assert rz["gnss_noise_m"] == 0.1 and not rz["compass"] and rz["latency_mean_s"] == 0.0
    assert json.loads(j.read_text())["thruster_slew_per_s"] == 0.0  # the policy's world has no slew ...
    main(base + ["--set", "mixer.slew_per_s=4"])
    assert json.loads(j.read_text())["thruster_slew_per_s"] == 4.0  # ... and the record says when one was set
    assert main(base + ["--set", "randomization.gnss_noise=0.1"]) == 2  # no such field: refused, named
    assert main(base + ["--set", "gnss_noise_m"]) == 2


def test_probe_error_feeds_every_shadow_belief_the_worlds_readings(tiny_model, tmp_path, lake_dir):
    """The shadow with the world's own settings gives exactly the world's errors;
    a 1 m baseline, other ones; the CLI writes them with the randomization used."""
    import json

    from training.cli import main
    from training.analysis.probe_error import probe_errors

    from companion.belief import BeliefConfig

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    own = BeliefConfig().extrapolation_baseline_m  # the world's (today's default), and a 1 m one
    res = probe_errors(str(out), str(lake_dir), baselines=(own, 1.0), boats=8, steps=60)
    by = res["by_baseline"]
    w = by[f"{own:g}"]
    assert w == by["world"] and by["1"] != w
    assert w["samples"] > 50 and all(np.isfinite(v) for k, v in by["1"].items() if k != "near_edge")
    assert res["plane"]["samples"] == w["samples"] and res["plane"] != w and -1 <= res["plane"]["corr_forward"] <= 1
    assert "planes" not in res
    # near the band's edges: a strict subset of the same samples, the same for the world and its shadow
    near = w["near_edge"]
    assert 0 < near["samples"] < w["samples"] and near == by["world"]["near_edge"]
    assert res["true_magnitude"]["near_edge"]["samples"] == near["samples"] and res["true_magnitude"]["all"]["samples"] == w["samples"]
    j = tmp_path / "probe.json"
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--set", "randomization.gnss_noise_m=0.05", "--json", str(j)]) == 0
    assert json.loads(j.read_text())["randomization"]["gnss_noise_m"] == 0.05


def test_probe_error_compares_plane_settings_on_the_same_readings(tiny_model, tmp_path, lake_dir):
    """A variation with nothing changed reproduces the world's plane exactly; a
    changed setting gives other errors and is recorded; a bad setting is refused."""
    import json

    from training.cli import main
    from training.analysis.probe_error import probe_errors

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    res = probe_errors(str(out), str(lake_dir), baselines=(0.0,), boats=8, steps=60, planes={"same": {}, "wide": {"lengthscale_m": 8.0, "readings": 6}})
    strip = lambda e: {k: v for k, v in e.items() if k != "settings"}  # noqa: E731
    assert strip(res["planes"]["same"]) == strip(res["plane"])
    assert res["planes"]["wide"]["settings"]["lengthscale_m"] == 8.0 and res["planes"]["wide"]["settings"]["readings"] == 6
    assert res["planes"]["wide"]["samples"] == res["plane"]["samples"] and strip(res["planes"]["wide"]) != strip(res["plane"])
    j = tmp_path / "probe.json"
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--plane", "readings=8,decay=0.9", "--json", str(j)]) == 0
    assert json.loads(j.read_text())["planes"]["readings=8,decay=0.9"]["settings"]["decay"] == 0.9
    with pytest.raises(ValueError, match="another name"):
        probe_errors(str(out), str(lake_dir), boats=4, steps=5, planes={"world": {"readings": 8}})
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--plane", "radius=3"]) == 2
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--plane", "readings=2"]) == 2
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--plane", "readings"]) == 2


def test_probe_error_compares_belief_settings_on_the_same_readings(tiny_model, tmp_path, lake_dir):
    """A setting with nothing changed reproduces the world's own belief row; the world
    (exported now) takes its gradients against the belief's mean, so ``reference=reading``
    differs; a probe distance of its own is scored against the truth at that distance;
    the weave driver drives without the policy; bad settings are refused, named."""
    import json

    from training.cli import main
    from training.analysis.probe_error import probe_errors

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    beliefs = {"same": {}, "raw": {"reference": "reading"}, "l3": {"lengthscale_m": 3.0}, "far": {"probe_m": 3.0}}
    res = probe_errors(str(out), str(lake_dir), baselines=(0.0,), boats=8, steps=60, beliefs=beliefs)
    world = res["by_baseline"]["world"]
    strip = lambda e: {k: v for k, v in e.items() if k != "settings"}  # noqa: E731
    assert strip(res["by_setting"]["same"]) == world
    for name in ("raw", "l3", "far"):
        assert strip(res["by_setting"][name]) != world and res["by_setting"][name]["settings"] == beliefs[name]
    assert all(-1 <= res["by_setting"]["l3"][f"corr_{d}"] <= 1 for d in ("forward", "left"))
    assert "slope_forward" in world and world["std_forward"] > 0
    assert res["by_setting"]["far"]["samples"] <= world["samples"]
    weave = probe_errors(str(out), str(lake_dir), baselines=(0.0,), boats=8, steps=60, driver="weave")
    assert weave["driver"] == "weave" and weave["by_baseline"]["world"]["samples"] > 50 and weave["by_baseline"]["world"] != world
    j = tmp_path / "probe.json"
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--belief", "l1:lengthscale_m=1,reference=reading", "--json", str(j)]) == 0
    assert json.loads(j.read_text())["by_setting"]["l1"]["settings"] == {"lengthscale_m": 1, "reference": "reading"}
    for bad in ("l1", "x:lengthscale=1", "x:reference=raw", "x:probe_m=0", "world:lengthscale_m=1"):
        assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "5", "--belief", bad]) == 2, bad
    assert main(["probe-error", "--policy", str(out), "--maps", str(lake_dir), "--boats", "0", "--steps", "5"]) == 2


def test_policies_exported_before_the_belief_change_keep_their_length_scale_and_reference():
    """The shipped networks were trained at 3 m and against the reading; their metadata
    names the length-scale but not the reference, which the loader fills in."""
    from pathlib import Path

    from companion.observation import observation_config_of
    from companion.policy import OnnxPolicy

    pol = OnnxPolicy(Path(__file__).resolve().parents[2] / "models" / "gp_seed0.onnx")
    assert pol.world_config["belief"]["lengthscale_m"] == 3.0
    assert pol.world_config["gradient_reference"] == "reading" and observation_config_of(pol.world_config).gradient_reference == "reading"


def test_break_anatomy_accounts_for_every_stay_in_the_margin(tiny_model, tmp_path, lake_dir):
    """With the margin as wide as the limit every decision is inside it: nothing
    recovers, every break starts inside, every ended episode is a stay that
    ended; with 0.5 m the breaks split into those from inside and outside."""
    import json

    from training.analysis.break_anatomy import break_anatomy
    from training.cli import main

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    wide = break_anatomy(str(out), str(lake_dir), boats=16, steps=120, margin_m=3.0)
    st = wide["stays_in_margin"]
    assert wide["episodes_ended"] > 16 and wide["breaks"] > 0
    assert st["recovered"] == 0 and wide["breaks_from_outside_the_margin"] == 0
    assert st["broke"] + st["episode_ended_otherwise"] == wide["episodes_ended"] and st["broke"] == wide["breaks"]
    assert wide["steps_in_margin_before_break"]["p10"] >= 1 and 0 <= wide["deep_side"] <= 1
    narrow = break_anatomy(str(out), str(lake_dir), boats=16, steps=120, margin_m=0.5)
    assert narrow["breaks"] == wide["breaks"]  # the same boats on the same seeds: the margin only changes the bookkeeping
    assert narrow["stays_in_margin"]["broke"] + narrow["breaks_from_outside_the_margin"] == narrow["breaks"]
    assert narrow["margin_band_m"] == [0.6, 2.5]
    j = tmp_path / "breaks.json"
    assert main(["break-anatomy", "--policy", str(out), "--maps", str(lake_dir), "--boats", "4", "--steps", "20", "--json", str(j)]) == 0
    assert json.loads(j.read_text())["boats"] == 4
    assert main(["break-anatomy", "--policy", str(out), "--maps", str(lake_dir), "--margin", "0"]) == 2


def test_rollout_counts_escapes_and_evaluate_escape_flies_as_the_companion(lake_maps, lake_dir, tmp_path):
    """A boat that never moves is shown a turned target at 30, 50 and 70 s of an 80 s
    episode (each escape that did not move it is followed at once by the other side)."""
    import csv
    import json

    from training.cli import main

    cfg = {"variant": "no_gp", "max_steps": 400, "escape": {"stuck_s": 30.0}}
    still = run_episodes(BoatWorld(3, cfg, seed=0, maps=lake_maps), lambda w: np.zeros((w.n, 2)), 5)
    assert (still["outcome"] == TIMEOUT).all() and (still["escapes"] == 3).all()
    off = run_episodes(BoatWorld(3, dict(cfg, escape={"stuck_s": 0.0}), seed=0, maps=lake_maps), lambda w: np.zeros((w.n, 2)), 5)
    assert (off["escapes"] == 0).all()
    j = tmp_path / "esc.json"
    assert main(["evaluate", "--policy", "baseline:band_follower", "--maps", str(lake_dir), "--episodes", "6", "--max-steps", "300", "--escape", "--set", "escape.escape_s=10", "--json", str(j)]) == 0
    res = json.loads(j.read_text())
    assert res["escape"]["stuck_s"] == 30.0 and res["escape"]["escape_s"] == 10.0 and 0 <= res["escape"]["episodes_with_escapes"] <= 6
    rows = list(csv.DictReader(open(j.with_suffix(".episodes.csv"))))
    assert len(rows) == 6 and sum(int(r["escapes"]) > 0 for r in rows) == res["escape"]["episodes_with_escapes"]
    assert main(["evaluate", "--policy", "baseline:band_follower", "--maps", str(lake_dir), "--episodes", "2", "--escape", "--set", "escape.angle_deg=400"]) == 2


def test_evaluate_with_a_prior_routes_on_charts_made_as_a_user_gets_them(tiny_model, tmp_path, lake_dir):
    """--prior true: every lake's true map as the chart; surveys:K: the merged beliefs of K
    earlier flights of the same policy; none flies as before. Paired: the same episodes."""
    import json

    from training.cli import main
    from training.analysis.evaluate import evaluate
    from training.sim.prior import merge_beliefs, parse_prior

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    base, ep0 = evaluate(str(out), str(lake_dir), episodes=12, paired=True, progress=False)
    true, ep1 = evaluate(str(out), str(lake_dir), episodes=12, paired=True, progress=False, prior="true")
    surv, ep2 = evaluate(str(out), str(lake_dir), episodes=12, paired=True, progress=False, prior="surveys:2")
    assert base["prior"] == "none" and true["prior"] == "true" and surv["prior"] == "surveys:2"
    np.testing.assert_array_equal(ep0["start_xy"], ep1["start_xy"])
    np.testing.assert_array_equal(ep0["target_xy"], ep2["target_xy"])
    again, _ = evaluate(str(out), str(lake_dir), episodes=12, paired=True, progress=False)
    assert again == base  # no prior: untouched by the planner's existence
    assert parse_prior("surveys:3") == ("surveys", 3)
    for bad in ("surveys:0", "map", "surveys:x"):
        with pytest.raises(ValueError, match="--prior"):
            parse_prior(bad)
    assert main(["evaluate", "--policy", str(out), "--maps", str(lake_dir), "--episodes", "2", "--prior", "surveys", "--json", str(tmp_path / "e.json")]) == 2
    assert not (tmp_path / "e.json").exists()
    d, c = merge_beliefs([np.array([[1.0, 2.0]]), np.array([[3.0, 2.0]])], [np.array([[0.5, 0.0]]), np.array([[0.5, 1.0]])])
    np.testing.assert_allclose(d, [[2.0, 2.0]])
    np.testing.assert_allclose(c, [[0.75, 1.0]])
    assert json.loads(json.dumps(true))["success_rate"] >= 0


def test_a_campaign_flies_the_side_by_side_surveys_missions_one_after_another(tiny_model, tmp_path, lake_dir):
    """campaign:K: mission j is boat j's episode of surveys:K, flown after the missions
    before it -- with neither a route nor the chart's seed the two priors are the same
    charts; with the route on, the later missions fly on the chart and the prior differs."""
    from training.analysis.evaluate import _policy_and_config, evaluate
    from training.sim.mapset import MapSet
    from training.sim.prior import parse_prior, survey_charts

    out = export_onnx(tiny_model, tmp_path / "p.onnx", world_config={"variant": "gp", "max_steps": 40})
    fn, cfg = _policy_and_config(str(out), None)
    cfg.update({"maps_dir": str(lake_dir), "max_maps": None})
    maps = MapSet.from_dir(lake_dir)
    side = survey_charts(fn, cfg, maps, 3)
    inert = survey_charts(fn, cfg, maps, 3, routed_cfg=dict(cfg, chart_seeds_belief=False))
    for m in side:
        for a, b in zip(side[m], inert[m]):
            np.testing.assert_allclose(a, b, atol=1e-5)
    seen = []  # per world flown: (routed?, the chart it flew on)

    def watching(world):
        if not seen or seen[-1][0] is not world:
            seen.append((world, world.route is not None, world.charts.get(0)))
        return fn(world)

    routed = survey_charts(watching, cfg, maps, 3, routed_cfg=dict(cfg, route={"enabled": True}))
    assert len(seen) == 3 * maps.n_maps
    for lake in range(maps.n_maps):
        (_, r1, c1), (_, r2, c2), (_, r3, c3) = seen[3 * lake : 3 * lake + 3]
        assert (r1, c1) == (False, None) and r2 and r3  # mission 1 as a first visit, then routed
        assert c2[1].max() > 0 and np.all(c3[1] >= c2[1]) and c3[1].sum() > c2[1].sum()  # on what the missions before it measured
        assert np.all(routed[lake][1] >= c3[1])
    assert parse_prior("campaign:3") == ("campaign", 3)
    res, ep = evaluate(str(out), str(lake_dir), episodes=6, paired=True, progress=False, prior="campaign:2")
    base, ep0 = evaluate(str(out), str(lake_dir), episodes=6, paired=True, progress=False)
    assert res["prior"] == "campaign:2"
    np.testing.assert_array_equal(ep0["start_xy"], ep["start_xy"])


def test_the_world_and_the_pilot_show_the_same_waypoint_on_the_same_chart(lake_dir):
    """One planner for both: a boat in the world and the companion's pilot at the same
    place with the same chart and belief are shown the same point."""
    from companion.route import RouteConfig, RoutePlanner
    from training.sim.mapset import MapSet
    from training.sim.prior import true_chart
    from training.sim.world import BoatWorld

    maps = MapSet.from_dir(lake_dir)
    w = BoatWorld(3, {"variant": "gp", "route": {"enabled": True}}, seed=0, maps=maps)
    charts = {m: true_chart(maps, m, w.belief_shape, 1.0) for m in range(maps.n_maps)}
    w.set_charts(charts)
    w.reset()
    xy = w.state.xy()
    shown = w._frame(xy, np.zeros(3), np.zeros(3))  # builds the frame with the routed target
    assert shown.shape[0] == 3
    for b in range(3):
        alone = RoutePlanner(RouteConfig(enabled=True), 1, w.belief_shape, 1.0, w.cfg.task.depth_limit_m)
        alone.set_chart(0, *charts[int(w.map_index[b])])
        for _ in range(2):  # the world's reset already planned once
            t = alone.target(xy[b : b + 1], w.target_xy[b : b + 1], w.belief.mean[b : b + 1], w.belief.confidence[b : b + 1])
        np.testing.assert_allclose(w.route.waypoint[b], alone.waypoint[0])
        assert t.shape == (1, 2)
