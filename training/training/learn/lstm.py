"""Train the LSTM gradient estimator of the paper's LSTM baseline.

    python -m training train-lstm --maps data/maps/train --out models/gradient_lstm.npz

1. Log trajectories in the simulator: boats driven by the band follower on
   true gradients with action noise (the paper logged 65 k steps of
   pre-trained policies); per step the LSTM's inputs
   (``companion.gradient_lstm.INPUT_FEATURES``) and the true gradients toward
   the four probes.
2. Fit a one-layer LSTM + linear head (torch) on whole episodes, masked MSE.
3. Save the frozen weights as ``.npz`` for ``companion.gradient_lstm`` (numpy),
   with a JSON beside it: validation RMSE against predicting zero slope.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from companion.gradient_lstm import INPUT_FEATURES, GradientLSTM, lstm_inputs

from ..sim.baselines import BandFollower
from ..sim.mapset import MapSet
from ..sim.world import BoatWorld

GRADIENT_CLIP = 2.0  # m/m; steeper targets (the shore's edge) are clipped


def collect(maps: MapSet, boats: int, steps: int, seed: int = 0, action_noise: float = 0.3, progress: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
    """Episodes as (inputs (T, 6), true gradients (T, 4)) pairs."""
    from tqdm import tqdm

    world = BoatWorld(boats, {"variant": "privileged"}, seed=seed, maps=maps)
    world.reset()
    follower = BandFollower(world.obs_cfg)
    oc = world.obs_cfg
    rng = np.random.default_rng(seed)
    prev_depth = world.depth_reading.copy()
    zeros = np.zeros(boats)
    xs = [[lstm_inputs(zeros, zeros, world.prev_action, world.depth_reading, prev_depth, oc.surge_accel_scale, oc.yaw_accel_scale, oc.depth_limit_m)[i]] for i in range(boats)]
    ys = [[world.true_gradients(world.state.xy())[i]] for i in range(boats)]
    episodes = []
    for _ in tqdm(range(steps), desc="logging trajectories", disable=not progress, unit="step"):
        action = np.clip(follower(world.obs) + rng.normal(0, action_noise, (boats, 2)), -1, 1)
        u0, r0 = world.state.u.copy(), world.state.r.copy()
        prev_depth = world.depth_reading.copy()
        r = world.step(action, auto_reset=False)
        x = lstm_inputs((world.state.u - u0) / world.cfg.dt_s, (world.state.r - r0) / world.cfg.dt_s, world.prev_action, world.depth_reading, prev_depth, oc.surge_accel_scale, oc.yaw_accel_scale, oc.depth_limit_m)
        y = world.true_gradients(world.state.xy())
        done = r.terminated | r.truncated
        for i in range(boats):
            xs[i].append(x[i])
            ys[i].append(y[i])
        if done.any():
            world.reset(done)
            for i in np.flatnonzero(done):
                episodes.append((np.array(xs[i]), np.array(ys[i])))
                xs[i] = [lstm_inputs(zeros[:1], zeros[:1], world.prev_action[i : i + 1], world.depth_reading[i : i + 1], world.depth_reading[i : i + 1], oc.surge_accel_scale, oc.yaw_accel_scale, oc.depth_limit_m)[0]]
                ys[i] = [world.true_gradients(world.state.xy())[i]]
    # Episodes still running when logging stops are data too.
    episodes += [(np.array(x), np.array(y)) for x, y in zip(xs, ys) if len(x) >= 2]
    return episodes


def _pad(episodes):
    t = max(len(x) for x, _ in episodes)
    n = len(episodes)
    X = np.zeros((n, t, len(INPUT_FEATURES)), np.float32)
    Y = np.zeros((n, t, 4), np.float32)
    M = np.zeros((n, t), np.float32)
    for k, (x, y) in enumerate(episodes):
        X[k, : len(x)] = x
        Y[k, : len(y)] = np.clip(y, -GRADIENT_CLIP, GRADIENT_CLIP)
        M[k, : len(x)] = 1.0
    return X, Y, M


def fit(episodes, hidden: int = 64, epochs: int = 40, batch: int = 32, lr: float = 3e-3, seed: int = 0, progress: bool = True) -> tuple[dict, dict]:
    import torch
    from tqdm import tqdm

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(episodes))
    n_val = max(1, len(episodes) // 10)
    val = [episodes[i] for i in order[:n_val]]
    train = [episodes[i] for i in order[n_val:]]
    allx = np.concatenate([x for x, _ in train])
    mean, std = allx.mean(0), allx.std(0) + 1e-6
    Xt, Yt, Mt = _pad(train)
    Xv, Yv, Mv = _pad(val)
    norm = lambda X: torch.as_tensor((X - mean) / std)  # noqa: E731
    lstm = torch.nn.LSTM(len(INPUT_FEATURES), hidden, batch_first=True)
    head = torch.nn.Linear(hidden, 4)
    opt = torch.optim.Adam([*lstm.parameters(), *head.parameters()], lr=lr)

    def loss_of(X, Y, M):
        out, _ = lstm(norm(X))
        err = ((head(out) - torch.as_tensor(Y)) ** 2).mean(-1)
        m = torch.as_tensor(M)
        return (err * m).sum() / m.sum()

    bar = tqdm(range(epochs), desc="fitting LSTM", disable=not progress, unit="epoch")
    for _ in bar:
        perm = rng.permutation(len(Xt))
        for k in range(0, len(perm), batch):
            idx = perm[k : k + batch]
            loss = loss_of(Xt[idx], Yt[idx], Mt[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
        with torch.no_grad():
            v = float(loss_of(Xv, Yv, Mv))
        bar.set_postfix(val_rmse=f"{np.sqrt(v):.3f}")
    weights = {
        "w_ih": lstm.weight_ih_l0.detach().numpy(),
        "w_hh": lstm.weight_hh_l0.detach().numpy(),
        "b_ih": lstm.bias_ih_l0.detach().numpy(),
        "b_hh": lstm.bias_hh_l0.detach().numpy(),
        "w_out": head.weight.detach().numpy(),
        "b_out": head.bias.detach().numpy(),
        "input_mean": mean.astype(np.float32),
        "input_std": std.astype(np.float32),
    }
    zero_rmse = float(np.sqrt(((Yv**2).mean(-1) * Mv).sum() / Mv.sum()))
    report = {"val_rmse": float(np.sqrt(v)), "val_rmse_zero_slope": zero_rmse, "train_episodes": len(train), "val_episodes": len(val), "train_steps": int(Mt.sum()), "hidden": hidden, "epochs": epochs}
    return weights, report


def numpy_rmse(model: GradientLSTM, episodes) -> float:
    """RMSE of the numpy runtime on episodes (checks the export end to end)."""
    se, n = 0.0, 0
    for x, y in episodes:
        state = model.initial_state(1)
        for t in range(len(x)):
            g, state = model.step(x[t : t + 1], state)
            se += float(((g[0] - np.clip(y[t], -GRADIENT_CLIP, GRADIENT_CLIP)) ** 2).mean())
            n += 1
    return float(np.sqrt(se / max(n, 1)))


def train_lstm(maps_dir: str, out: str, boats: int = 64, steps: int = 1000, epochs: int = 40, hidden: int = 64, seed: int = 0) -> dict:
    t0 = time.time()
    maps = MapSet.from_dir(maps_dir, progress=True)
    episodes = collect(maps, boats, steps, seed=seed)
    if len(episodes) < 4:
        raise ValueError(f"only {len(episodes)} episodes logged; raise --steps")
    weights, report = fit(episodes, hidden=hidden, epochs=epochs, seed=seed)
    out_path = Path(out)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(out_path, **weights)
    model = GradientLSTM.load(out_path)
    report["rmse_numpy_runtime_first_20_episodes"] = numpy_rmse(model, episodes[: min(20, len(episodes))])
    report.update({"logged_steps": int(sum(len(x) for x, _ in episodes)), "episodes": len(episodes), "seconds": round(time.time() - t0, 1), "maps_dir": maps_dir})
    out_path.with_suffix(".json").write_text(json.dumps(report, indent=2) + "\n")
    return report
