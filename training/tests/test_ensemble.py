import json

import numpy as np
import pytest

from companion.policy import OnnxPolicy
from training.learn.ensemble import ensemble_onnx
from training.learn.export import export_onnx

DEPLOYMENT = {"randomization": "deployment", "mixer": {"slew_per_s": 4.0}}


def _policy(tmp_path, lake_dir, name, seed, **world):
    """An untrained SAC actor (random weights) exported with its world config."""
    from stable_baselines3 import SAC

    from training.sim.config import WorldConfig
    from training.envs import make_vec_env

    wc = WorldConfig.from_any({"maps_dir": str(lake_dir), **world}).to_dict()
    model = SAC("MlpPolicy", make_vec_env(2, wc, seed=0), policy_kwargs={"net_arch": [16, 16]}, device="cpu", seed=seed)
    model.save(tmp_path / f"{name}.zip")
    return export_onnx(tmp_path / f"{name}.zip", tmp_path / f"{name}.onnx", world_config=wc)


def test_the_ensemble_acts_as_the_mean_of_its_members_on_their_own_observations(tmp_path, lake_dir):
    """The members read their own observations of the same boats: the gp
    network the gp world's, the gp_plane network the gp_plane world's (same
    seed, same commands); the ensemble, given only the gp_plane observation,
    returns the mean of their actions."""
    from training.sim.config import WorldConfig
    from training.sim.world import BoatWorld

    gp = _policy(tmp_path, lake_dir, "gp", 1, variant="gp", **DEPLOYMENT)
    plane = _policy(tmp_path, lake_dir, "plane", 2, variant="gp_plane", **DEPLOYMENT)
    ens = ensemble_onnx([gp, plane], tmp_path / "ens.onnx")
    obs = {}
    for v in ("gp", "gp_plane"):
        world = BoatWorld(6, WorldConfig.from_any({"variant": v, "maps_dir": str(lake_dir), **DEPLOYMENT}), seed=4)
        world.reset()
        rng = np.random.default_rng(0)
        for _ in range(25):
            o = world.step(rng.uniform(-1, 1, (6, 2)).astype(np.float32)).obs
        obs[v] = o
    pol = OnnxPolicy(ens)
    assert pol.variant == "gp_plane" and pol.obs_size == 76 and pol.world_config["variant"] == "gp_plane"
    want = (OnnxPolicy(gp)(obs["gp"]) + OnnxPolicy(plane)(obs["gp_plane"])) / 2
    got = pol(obs["gp_plane"])
    assert np.abs(got - want).max() < 1e-6
    assert np.abs(OnnxPolicy(gp)(obs["gp"]) - OnnxPolicy(plane)(obs["gp_plane"])).max() > 1e-2  # the members do differ
    members = json.loads(pol.metadata["asv.ensemble"])
    assert [m["variant"] for m in members] == ["gp", "gp_plane"] and pol.metadata["asv.source_model"] == "ensemble of 2"


def test_the_ensemble_refuses_members_that_see_another_world(tmp_path, lake_dir):
    from training.cli import main

    gp = _policy(tmp_path, lake_dir, "gp", 1, variant="gp")
    cases = {
        "gradients come from 'true'": _policy(tmp_path, lake_dir, "priv", 2, variant="privileged"),  # same names, other source
        "extrapolates": _policy(tmp_path, lake_dir, "plain", 3, variant="gp_plain"),
        "belief differs": _policy(tmp_path, lake_dir, "ls", 4, variant="gp", belief={"lengthscale_m": 5.0}),
        "steps back": _policy(tmp_path, lake_dir, "lags", 5, variant="gp", frame_stride=2),
        "depth limit": _policy(tmp_path, lake_dir, "deep", 6, variant="gp", task={"depth_limit_m": 4.0}),
    }
    for message, other in cases.items():
        with pytest.raises(ValueError, match=message):
            ensemble_onnx([gp, other], tmp_path / "bad.onnx")
    assert not (tmp_path / "bad.onnx").exists()
    with pytest.raises(ValueError, match="at least two"):
        ensemble_onnx([gp], tmp_path / "one.onnx")
    assert main(["ensemble", str(gp), str(cases["belief differs"]), "--out", str(tmp_path / "bad.onnx")]) == 2
    assert main(["ensemble", str(gp), str(tmp_path / "missing.onnx"), "--out", str(tmp_path / "bad.onnx")]) == 2
    # the same variant twice (two seeds) is the plain case; the world's randomization may differ
    assert main(["ensemble", str(gp), str(_policy(tmp_path, lake_dir, "gp2", 7, variant="gp", **DEPLOYMENT)), "--out", str(tmp_path / "two.onnx")]) == 0
    assert OnnxPolicy(tmp_path / "two.onnx").obs_size == 60


def test_the_shipped_policy_is_the_ensemble_of_the_committed_networks_it_names():
    """models/default.onnx is built by `python -m training ensemble` from
    networks committed beside it: each named member exists, and the file's
    action is their mean, each reading its own columns of the observation."""
    from pathlib import Path

    from training.learn.ensemble import member_columns, world_config_of

    models = Path(__file__).resolve().parents[2] / "models"
    shipped = OnnxPolicy(models / "default.onnx")
    members = json.loads(shipped.metadata["asv.ensemble"])
    assert len(members) >= 2
    obs = np.random.default_rng(0).normal(0, 1, (200, shipped.obs_size)).astype(np.float32)
    base = world_config_of(shipped.metadata, models / "default.onnx")
    actions = []
    for m in members:
        pol = OnnxPolicy(models / m["file"])
        cols = member_columns(base, world_config_of(pol.metadata, pol.path))
        actions.append(pol(obs[:, cols]))
    assert np.abs(shipped(obs) - np.mean(actions, axis=0)).max() < 1e-6


def test_greedy_selection_adds_the_best_member_until_the_score_stops_rising():
    """A known objective over sets: c alone is best, a helps c, b helps c + a and
    nothing helps the three; with b's help made a harm it stops at {c, a}, where
    adding d only ties."""
    from training.analysis.ensemble_select import greedy_select

    value = {"a": 0.50, "b": 0.40, "c": 0.60, "d": 0.55}

    def score(members, b_bonus=0.1):
        s = sum(value[m] for m in members) / len(members)
        if "a" in members and "c" in members:
            s += 0.10
        if "b" in members and len(members) == 3:
            s += b_bonus
        return s

    chosen, trail = greedy_select(list("abcd"), score)
    assert chosen == ("c", "a", "b")
    assert [t["members"] for t in trail if t["round"] == 0] == [["a"], ["b"], ["c"], ["d"]]
    assert [t["members"] for t in trail if t["round"] == 1] == [["c", "a"], ["c", "b"], ["c", "d"]]
    assert max(t["round"] for t in trail) == 3  # round 3 tried d and stopped
    chosen, _ = greedy_select(list("abcd"), lambda m: score(m, b_bonus=-0.5))
    assert chosen == ("c", "a")
    chosen, _ = greedy_select(list("abcd"), score, max_members=1)
    assert chosen == ("c",)
    assert greedy_select(["x", "y"], lambda m: 1.0)[0] == ("x",)  # ties keep the smaller set, the first of equals
    with pytest.raises(ValueError, match="twice"):
        greedy_select(["a", "a"], score)


def test_ensemble_select_writes_the_set_it_scored_best(tmp_path, lake_dir):
    """Three untrained networks: the command's JSON holds every scored set, the chosen
    set is the best of its round, and the file it writes scores what the JSON says
    when evaluated again on the same paired episodes."""
    from training.analysis.evaluate import evaluate
    from training.cli import main

    pols = [str(_policy(tmp_path, lake_dir, f"n{k}", k, variant="gp")) for k in range(3)]
    out, rep_path = tmp_path / "chosen.onnx", tmp_path / "sel.json"
    rc = main(["ensemble-select", *pols, "--maps", str(lake_dir), "--episodes", "12", "--out", str(out), "--json", str(rep_path), "--break-weight", "0.5"])
    assert rc == 0
    rep = json.loads(rep_path.read_text())
    singles = [t for t in rep["rounds"] if t["round"] == 0]
    assert [t["members"][0] for t in singles] == pols
    best_single = max(singles, key=lambda t: t["score"])["members"][0]
    assert rep["chosen"][0] == best_single
    for row in rep["sets"]:
        assert row["score"] == pytest.approx(row["success_rate"] - 0.5 * row["depth_break_rate"])
    res, _ = evaluate(str(out), str(lake_dir), episodes=12, paired=True, progress=False)
    assert res["success_rate"] == pytest.approx(rep["chosen_result"]["success_rate"])
    assert res["depth_break_rate"] == pytest.approx(rep["chosen_result"]["depth_break_rate"])
    pol = OnnxPolicy(out)
    n = len(rep["chosen"])
    assert pol.metadata.get("asv.source_model") == (f"ensemble of {n}" if n > 1 else OnnxPolicy(best_single).metadata.get("asv.source_model"))
    # a missing candidate is refused before anything runs
    assert main(["ensemble-select", pols[0], str(tmp_path / "missing.onnx"), "--out", str(tmp_path / "other.onnx")]) == 2
    assert not (tmp_path / "other.onnx").exists()


def test_ensemble_select_scores_every_set_as_the_mean_over_its_priors(tmp_path, lake_dir):
    """With --prior none true each set is evaluated twice, routed on the true map and not;
    its rates and score are the means, each prior's own rates are the ones `evaluate
    --prior` gives for that set, and a bad prior is refused before anything runs."""
    from training.analysis.evaluate import evaluate
    from training.cli import main

    pols = [str(_policy(tmp_path, lake_dir, f"p{k}", k, variant="gp")) for k in range(2)]
    out, rep_path = tmp_path / "chosen.onnx", tmp_path / "sel.json"
    rc = main(["ensemble-select", *pols, "--maps", str(lake_dir), "--episodes", "8", "--out", str(out), "--json", str(rep_path), "--prior", "none", "true"])
    assert rc == 0
    rep = json.loads(rep_path.read_text())
    assert rep["priors"] == ["none", "true"]
    for row in rep["sets"]:
        assert set(row["by_prior"]) == {"none", "true"}
        assert row["success_rate"] == pytest.approx((row["by_prior"]["none"]["success_rate"] + row["by_prior"]["true"]["success_rate"]) / 2)
        assert row["depth_break_rate"] == pytest.approx((row["by_prior"]["none"]["depth_break_rate"] + row["by_prior"]["true"]["depth_break_rate"]) / 2)
        assert row["score"] == pytest.approx(row["success_rate"] - row["depth_break_rate"])
    # the route changes what the boats are shown, so some set's two evaluations differ
    assert any(row["by_prior"]["none"] != row["by_prior"]["true"] for row in rep["sets"])
    chosen = rep["chosen_result"]["by_prior"]
    for prior in ("none", "true"):
        res, _ = evaluate(str(out), str(lake_dir), episodes=8, paired=True, progress=False, prior=prior)
        assert res["success_rate"] == pytest.approx(chosen[prior]["success_rate"])
        assert res["depth_break_rate"] == pytest.approx(chosen[prior]["depth_break_rate"])
    assert main(["ensemble-select", *pols, "--maps", str(lake_dir), "--out", str(tmp_path / "bad.onnx"), "--prior", "surveys:0"]) == 2
    assert not (tmp_path / "bad.onnx").exists()
