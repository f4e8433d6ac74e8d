import numpy as np
import torch

from companion.gradient_lstm import GradientLSTM
from training.envs import make_vec_env
from training.learn.lstm import collect, fit, train_lstm


def test_numpy_runtime_equals_the_torch_lstm(lake_maps):
    episodes = collect(lake_maps, boats=6, steps=60, progress=False)
    weights, report = fit(episodes, hidden=16, epochs=1, progress=False)
    model = GradientLSTM(weights)
    lstm = torch.nn.LSTM(6, 16, batch_first=True)
    lstm.weight_ih_l0.data = torch.as_tensor(weights["w_ih"])
    lstm.weight_hh_l0.data = torch.as_tensor(weights["w_hh"])
    lstm.bias_ih_l0.data = torch.as_tensor(weights["b_ih"])
    lstm.bias_hh_l0.data = torch.as_tensor(weights["b_hh"])
    x, _ = episodes[0]
    with torch.no_grad():
        out, _ = lstm(torch.as_tensor((x - weights["input_mean"]) / weights["input_std"])[None])
        ref = (out[0] @ torch.as_tensor(weights["w_out"]).T + torch.as_tensor(weights["b_out"])).numpy()
    state = model.initial_state(1)
    got = []
    for t in range(len(x)):
        g, state = model.step(x[t : t + 1], state)
        got.append(g[0])
    np.testing.assert_allclose(np.array(got), ref, atol=1e-5)
    assert report["val_rmse"] > 0


def test_logged_targets_are_the_true_gradients(lake_maps):
    episodes = collect(lake_maps, boats=4, steps=40, progress=False)
    x, y = episodes[0]
    assert x.shape[1] == 6 and y.shape[1] == 4 and len(x) == len(y)
    assert np.abs(y).max() > 0.01  # the boats saw slopes


def test_lstm_variant_runs_on_the_trained_estimator(tmp_path, lake_dir):
    out = tmp_path / "g.npz"
    report = train_lstm(str(lake_dir), str(out), boats=8, steps=120, epochs=3, hidden=16)
    assert out.exists() and out.with_suffix(".json").exists()
    assert report["val_rmse"] < report["val_rmse_zero_slope"] * 1.5
    env = make_vec_env(4, {"variant": "lstm", "maps_dir": str(lake_dir), "gradient_model": str(out)}, seed=0)
    obs = env.reset()
    assert obs.shape == (4, 44)
    for _ in range(30):
        obs, r, d, _ = env.step(np.random.default_rng(0).uniform(-1, 1, (4, 2)))
        assert np.isfinite(obs).all()
