import numpy as np
import pytest

from training.envs import make_vec_env
from training.learn.export import export_onnx, load_model, max_abs_difference
from training.learn.saclag import SACLag


@pytest.fixture(scope="module")
def env(lake_dir):
    return make_vec_env(4, {"variant": "gp", "maps_dir": str(lake_dir), "reward": {"depth_weight": 0.0}, "max_steps": 40}, seed=0, emit_cost=True)


def tiny(env, **kw):
    from stable_baselines3.common.logger import Logger

    m = SACLag("MlpPolicy", env, policy_kwargs={"net_arch": [32, 32]}, learning_starts=64, batch_size=32, buffer_size=4000, device="cpu", seed=0, **kw)
    m.set_logger(Logger(None, []))  # no output (SB3's default logger leaves a folder in /tmp)
    return m


def test_every_info_carries_the_r_depth_cost(env):
    env.reset()
    _, _, _, infos = env.step(np.zeros((4, 2)))
    assert all(0.0 <= i["cost"] <= 1.0 for i in infos)


def test_lagrange_multiplier_rises_while_cost_exceeds_the_limit_and_stays_nonnegative(env):
    strict = tiny(env, cost_limit=0.0, lagrangian_lr=0.05)
    strict.learn(600)
    assert strict.episode_costs and np.mean(strict.episode_costs) > 0
    assert strict.lagrangian > 0.0
    loose = tiny(env, cost_limit=1e6, lagrangian_lr=0.05)
    loose.learn(400)
    assert loose.lagrangian == 0.0  # clipped at zero, never negative


def test_saclag_saves_loads_and_exports_like_sac(env, tmp_path):
    m = tiny(env, cost_limit=5.0)
    m.learn(200)
    m.save(tmp_path / "m.zip")
    back = load_model(tmp_path / "m.zip")
    assert isinstance(back, SACLag) and back.cost_limit == 5.0
    for a, b in zip(m.cost_critic.parameters(), back.cost_critic.parameters()):
        assert (a.detach() == b.detach()).all()
    out = export_onnx(tmp_path / "m.zip", tmp_path / "m.onnx", world_config={"variant": "gp"})
    assert max_abs_difference(tmp_path / "m.zip", out) <= 1e-5


def test_replay_buffer_refuses_transitions_without_cost(lake_dir):
    plain = make_vec_env(2, {"maps_dir": str(lake_dir)}, seed=0)
    with pytest.raises(KeyError, match="emit_cost"):
        tiny(plain).learn(100)
