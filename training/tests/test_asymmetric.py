"""The asymmetric actor-critic: critics see training-only features, the actor does not."""

import json

import numpy as np
import pytest
import torch
import yaml

from test_train import write_config
from training.cli import main as cli
from training.sim.world import CRITIC_SIZE, BoatWorld


def test_critic_features_are_appended_without_changing_the_policy_inputs(lake_maps):
    plain = BoatWorld(6, {"variant": "gp", "max_steps": 40}, seed=3, maps=lake_maps)
    asym = BoatWorld(6, {"variant": "gp", "max_steps": 40}, seed=3, maps=lake_maps, critic_features=True)
    n = plain.obs_size
    assert asym.policy_obs_size == n and asym.obs_size == n + CRITIC_SIZE
    o_plain, o_asym = plain.reset(), asym.reset()
    assert o_asym.shape == (6, n + CRITIC_SIZE)
    np.testing.assert_array_equal(o_asym[:, :n], o_plain)
    rng = np.random.default_rng(0)
    scale = asym.obs_cfg.range_scale_m
    finished = 0
    for _ in range(120):
        a = rng.uniform(-1, 1, (6, 2))
        r_plain, r_asym = plain.step(a), asym.step(a)
        np.testing.assert_array_equal(r_asym.obs[:, :n], r_plain.obs)  # same episodes, same policy inputs
        np.testing.assert_array_equal(r_asym.outcome, r_plain.outcome)
        done = r_asym.terminated | r_asym.truncated
        if done.any():
            # The terminal observation carries the extras of the state the episode ended in.
            np.testing.assert_allclose(r_asym.terminal_obs[done, n] * scale, asym.last_geodesic[done], rtol=1e-5)
            finished += int(done.sum())
        live = ~done
        np.testing.assert_allclose(r_asym.obs[live, n] * scale, asym.last_geodesic[live], rtol=1e-5)
        np.testing.assert_allclose(r_asym.obs[:, -3], asym.state.u, rtol=1e-5, atol=1e-6)
    assert finished > 0
    # Slopes of the geodesic distance, bearing 0 = the bow: stepping 2 m toward the
    # lowest-slope bearing gets closer to the target through safe water.
    slopes = o_asym[:, n + 1 : n + 9]
    assert np.all(slopes.min(axis=1) < 0) and np.all(np.abs(slopes) <= 1.5)


@pytest.fixture()
def asym_run(tmp_path, lake_dir):
    path = write_config(tmp_path, lake_dir, total=400)
    cfg = yaml.safe_load(path.read_text())
    cfg.update(name="asym", critic_features=True, eval_every_steps=200, checkpoint_every_steps=200)
    path.write_text(yaml.safe_dump(cfg))
    assert cli(["train", "--config", str(path)]) == 0
    (run,) = (tmp_path / "runs").iterdir()
    return run


def test_asymmetric_sac_trains_and_exports_the_actor_alone(asym_run):
    from companion.policy import OnnxPolicy
    from training.learn.export import load_model

    model = load_model(asym_run / "best_model.zip")
    n = model.policy.actor_obs_size
    full = model.observation_space.shape[0]
    assert full == n + CRITIC_SIZE
    # The critics read every input (and the action); the actor only the policy's own.
    assert model.policy.critic.qf0[0].in_features == full + 2
    assert model.policy.actor.latent_pi[0].in_features == n
    obs = np.random.default_rng(1).normal(0, 1, (64, full)).astype(np.float32)
    other = obs.copy()
    other[:, n:] += 3.0  # change what only the critics see
    a1, _ = model.predict(obs, deterministic=True)
    a2, _ = model.predict(other, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    with torch.no_grad():
        act = torch.as_tensor(a1)
        q1 = model.policy.critic(torch.as_tensor(obs), act)[0]
        q2 = model.policy.critic(torch.as_tensor(other), act)[0]
    assert not torch.allclose(q1, q2)
    # The exported ONNX takes the deployable observation only, and matches SB3.
    policy = OnnxPolicy(asym_run / "policy.onnx")
    np.testing.assert_allclose(policy(obs[:, :n]), a1, atol=1e-5)
    res = json.loads((asym_run / "eval_test.json").read_text())
    assert res["onnx_max_abs_difference"] <= 1e-5 and res["episodes"] == 10
    # Resume keeps the asymmetric policy.
    assert cli(["train", "--resume", str(asym_run), "--total-timesteps", "600"]) == 0
    assert load_model(asym_run / "final_model.zip").policy.actor_obs_size == n


def test_critic_features_are_refused_where_they_cannot_work(tmp_path):
    from training.learn.train import TrainConfig

    with pytest.raises(ValueError, match="critic_features"):
        TrainConfig.from_dict({"algo": "ppo", "critic_features": True})
    with pytest.raises(ValueError, match="critic_features"):
        TrainConfig.from_dict({"critic_features": True, "init_model": "runs/x/best_model.zip"})
