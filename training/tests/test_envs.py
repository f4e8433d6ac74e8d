import warnings

import numpy as np
import pytest

from training.envs import make_env, make_vec_env


def test_single_boat_env_passes_both_env_checkers(lake_maps):
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unbounded Box and "no spec" notices
        gym_check(make_env({"variant": "gp"}, seed=1, maps=lake_maps), skip_render_check=True)
        sb3_check(make_env({"variant": "privileged"}, seed=1, maps=lake_maps), warn=False)


def test_vec_env_auto_resets_and_reports_terminal_observation(lake_maps):
    env = make_vec_env(16, {"variant": "gp"}, seed=0, maps=lake_maps)
    obs = env.reset()
    rng = np.random.default_rng(0)
    frames = env.world.obs_cfg.n_frames
    seen = 0
    for _ in range(300):
        prev = obs
        obs, rewards, dones, infos = env.step(rng.uniform(-1, 1, (16, 2)))
        assert obs.shape == (16, env.observation_space.shape[0]) and rewards.dtype == np.float32
        for i in np.flatnonzero(dones):
            info = infos[i]
            term = info["terminal_observation"]
            assert set(info) >= {"is_success", "depth_break", "TimeLimit.truncated", "terminal_observation"}
            # The terminal observation continues the old episode's stack...
            f = term.size // frames
            np.testing.assert_array_equal(term[: -f], prev[i][f:])
            # ...and the returned observation is a fresh episode: all frames equal.
            stack = obs[i].reshape(frames, -1)
            assert (stack == stack[0]).all()
            seen += 1
        for i in np.flatnonzero(~dones):
            assert infos[i] == {}
    assert seen > 10


def test_timeouts_are_marked_truncated_for_sac(strip_maps):
    env = make_vec_env(4, {"max_steps": 6}, seed=0, maps=strip_maps)
    env.reset()
    for k in range(6):
        _, _, dones, infos = env.step(np.zeros((4, 2)))
    assert dones.all()
    assert all(i["TimeLimit.truncated"] and not i["is_success"] for i in infos)


def test_boat_i_of_vec_env_runs_the_same_episodes_as_single_env_seeded_s_plus_i(lake_maps):
    cfg = {"variant": "gp", "randomization": "deployment", "max_steps": 40}
    n, seed = 3, 10
    venv = make_vec_env(n, cfg, seed=seed, maps=lake_maps)
    singles = [make_env(cfg, seed=seed + i, maps=lake_maps) for i in range(n)]
    vobs = venv.reset()
    sobs = np.stack([e.reset()[0] for e in singles])
    np.testing.assert_allclose(vobs, sobs, atol=1e-6)
    rng = np.random.default_rng(5)
    resets = 0
    for _ in range(120):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        vobs, vrew, vdone, _ = venv.step(a)
        for i, e in enumerate(singles):
            o, r, term, trunc, _ = e.step(a[i])
            assert vdone[i] == (term or trunc)
            assert vrew[i] == pytest.approx(r, abs=1e-5)
            if term or trunc:
                o, _ = e.reset()
                resets += 1
            np.testing.assert_allclose(vobs[i], o, atol=1e-5)
    assert resets >= n  # the comparison spans episode boundaries


def test_same_seed_same_episodes_other_seed_other_episodes(lake_maps):
    a = make_vec_env(4, None, seed=7, maps=lake_maps).reset()
    b = make_vec_env(4, None, seed=7, maps=lake_maps).reset()
    c = make_vec_env(4, None, seed=8, maps=lake_maps).reset()
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    env = make_vec_env(4, None, seed=0, maps=lake_maps)
    env.reset()
    env.seed(7)  # takes effect at the next reset, as SB3 documents
    np.testing.assert_array_equal(env.reset(), a)


def test_gymnasium_reset_with_seed_is_reproducible(lake_maps):
    env = make_env(None, seed=0, maps=lake_maps)
    o1, _ = env.reset(seed=42)
    env.step(np.array([0.3, 0.1]))
    o2, _ = env.reset(seed=42)
    np.testing.assert_array_equal(o1, o2)


def test_vec_env_get_attr_and_env_method(lake_maps):
    env = make_vec_env(3, None, seed=0, maps=lake_maps)
    assert env.get_attr("n") == [3, 3, 3]
    assert env.env_is_wrapped(object) == [False] * 3
    with pytest.raises(AttributeError):
        env.get_attr("no_such_thing")


@pytest.mark.parametrize("variant", ["gp", "gp_plain", "gp_extrap", "gp_extrap_variance", "privileged", "no_gp", "gp_ring", "gp_plane"])
def test_every_variant_steps_with_finite_observations(lake_maps, variant):
    env = make_vec_env(8, {"variant": variant}, seed=0, maps=lake_maps)
    obs = env.reset()
    rng = np.random.default_rng(1)
    for _ in range(50):
        obs, r, d, _ = env.step(rng.uniform(-1, 1, (8, 2)))
        assert np.isfinite(obs).all() and np.isfinite(r).all()


def test_unknown_config_key_is_refused_with_its_name():
    with pytest.raises(ValueError, match="unknown key 'varaint'"):
        make_env({"varaint": "gp"})
    with pytest.raises(ValueError, match="config.randomization: unknown key 'latency'"):
        make_env({"randomization": {"latency": 0.1}})


def test_a_timeout_can_end_the_episode_as_a_failure_sac_does_not_bootstrap(strip_maps):
    """reward.timeout_ends_episode: the paper's terminal r_fail; SB3 reads no TimeLimit.truncated,
    so its replay buffer stores done = 1 and the target has no bootstrap term."""
    env = make_vec_env(4, {"max_steps": 6, "reward": {"timeout_ends_episode": True}}, seed=0, maps=strip_maps)
    env.reset()
    for k in range(6):
        _, rewards, dones, infos = env.step(np.zeros((4, 2)))
    assert dones.all()
    assert not any(i["TimeLimit.truncated"] for i in infos)
    assert (rewards == -100.0).all()
    assert all(i["outcome"] == "timeout" and not i["is_success"] and not i["depth_break"] for i in infos)
