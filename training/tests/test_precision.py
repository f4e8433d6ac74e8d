"""The hidden layers' bfloat16 products (training.learn.precision) on real SB3 SAC networks."""

import numpy as np
import pytest
import torch as th
from torch import nn

from training.learn.precision import BF16Linear, bf16_supported, hidden_layers, set_matmul_dtype, set_model_matmul_dtype
from training.learn.train import TrainConfig

needs_bf16 = pytest.mark.skipif(not bf16_supported(), reason="this CPU has no bfloat16 in hardware")


def box():
    import gymnasium as gym

    class Box(gym.Env):
        observation_space = gym.spaces.Box(-1, 1, (12,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

        def reset(self, seed=None, options=None):
            return np.zeros(12, np.float32), {}

        def step(self, a):
            return np.zeros(12, np.float32), 0.0, False, False, {}

    return Box()


def sac(net_arch=(64, 64), algo=None):
    from stable_baselines3 import SAC

    return (algo or SAC)("MlpPolicy", box(), policy_kwargs={"net_arch": list(net_arch)}, buffer_size=2000, batch_size=64, learning_starts=0, device="cpu", seed=0)


def test_only_the_layers_an_activation_follows_are_hidden():
    model = sac()
    layers = hidden_layers(model.policy)
    # actor 2, each of the 2 critics and 2 target critics 2: 10; the outputs (Q, mean, log-std) are not among them
    assert len(layers) == 10
    outputs = [model.policy.actor.mu, model.policy.actor.log_std] + [q[-1] for q in model.policy.critic.q_networks]
    assert not any(any(o is h for h in layers) for o in outputs)


@needs_bf16
def test_bf16_changes_the_products_a_little_and_keeps_the_parameters_float32():
    model = sac()
    obs = th.randn(256, 12)
    act = th.rand(256, 2) * 2 - 1
    with th.no_grad():
        q32 = model.policy.critic(obs, act)[0]
    assert set_matmul_dtype(model.policy, "bfloat16") == 10
    assert sum(type(m) is BF16Linear for m in model.policy.modules()) == 10
    assert type(model.policy.actor.mu) is nn.Linear  # the outputs stay float32
    with th.no_grad():
        q16 = model.policy.critic(obs, act)[0]
    assert q16.dtype == th.float32
    diff = (q16 - q32).abs()
    assert diff.max() > 0  # the products really ran in bfloat16
    assert diff.max() < 0.02 * q32.abs().max() + 1e-3  # ... to bfloat16's ~3 significant digits
    assert all(p.dtype == th.float32 for p in model.policy.parameters())
    set_matmul_dtype(model.policy, "float32")
    with th.no_grad():
        assert th.equal(model.policy.critic(obs, act)[0], q32)  # and back


@needs_bf16
def test_a_bf16_model_learns_saves_and_loads_as_float32_networks(tmp_path):
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure

    model = sac()
    rb = model.replay_buffer
    rng = np.random.default_rng(0)
    rb.observations[:500] = rng.standard_normal((500, 1, 12))
    rb.next_observations[:500] = rng.standard_normal((500, 1, 12))
    rb.actions[:500] = rng.uniform(-1, 1, (500, 1, 2))
    rb.rewards[:500] = rng.standard_normal((500, 1))
    rb.pos = 500
    model.set_logger(configure(None, [""]))
    set_matmul_dtype(model.policy, "bfloat16")
    first = hidden_layers(model.policy.actor)[0]
    before = first.weight.detach().clone()
    model.train(gradient_steps=5, batch_size=64)
    assert not th.equal(first.weight, before) and first.weight.dtype == th.float32  # gradients flow through
    model.save(tmp_path / "m.zip")
    loaded = SAC.load(tmp_path / "m.zip", device="cpu")
    assert not any(type(m) is BF16Linear for m in loaded.policy.modules())
    for (k, a), (k2, b) in zip(model.policy.state_dict().items(), loaded.policy.state_dict().items()):
        assert k == k2 and th.equal(a, b)


def test_a_bad_dtype_is_refused_by_the_config_and_the_switch():
    with pytest.raises(ValueError, match="matmul_dtype"):
        TrainConfig.from_dict({"matmul_dtype": "float16"})
    with pytest.raises(ValueError, match="matmul_dtype"):
        set_matmul_dtype(sac().policy, "half")


@needs_bf16
def test_train_switches_the_hidden_layers_and_again_on_resume(tmp_path, lake_dir, capsys):
    import yaml

    from training.cli import main as cli

    from test_train import write_config

    path = write_config(tmp_path, lake_dir, total=300)
    cfg = yaml.safe_load(path.read_text())
    cfg.update(name="bf16", matmul_dtype="bfloat16", test_episodes=0, keep_snapshots=0, rescore_episodes=0)
    path.write_text(yaml.safe_dump(cfg))
    assert cli(["train", "--config", str(path)]) == 0
    assert "10 hidden layers multiply in bfloat16" in capsys.readouterr().out
    (run,) = (tmp_path / "runs").iterdir()
    assert (run / "final_model.zip").exists()
    assert cli(["train", "--resume", str(run), "--total-timesteps", "400"]) == 0
    assert "10 hidden layers multiply in bfloat16" in capsys.readouterr().out  # a loaded model is switched too


@needs_bf16
def test_a_bf16_saclag_multiplies_its_cost_critics_in_bf16_too():
    """training.learn.train switches the whole model: SAC-Lagrangian keeps its cost
    critic and its target beside the policy, 2 x 2 hidden layers each."""
    from training.learn.saclag import SACLag

    model = sac(algo=SACLag)
    assert set_model_matmul_dtype(model, "bfloat16") == 10 + 8
    cost_layers = hidden_layers(model.cost_critic) + hidden_layers(model.cost_critic_target)
    assert len(cost_layers) == 8 and all(type(m) is BF16Linear for m in cost_layers)
    assert sum(type(m) is BF16Linear for m in model.policy.modules()) == 10
    assert set_model_matmul_dtype(sac(), "bfloat16") == 10  # plain SAC: the policy's only
    set_model_matmul_dtype(model, "float32")
    assert not any(type(m) is BF16Linear for m in [*model.policy.modules(), *model.cost_critic.modules()])

