"""The LSTM gradient estimator (the paper's LSTM baseline), run in numpy.

Trained by ``training.learn.lstm`` (torch) on logged trajectories to predict the
true depth gradients in the four probe directions from what the boat
measures each step; frozen and saved as ``.npz``; run here batched over N
boats so that the simulator and the boat use the same code, without torch.

Inputs per step (``INPUT_FEATURES``), all from the observation frame's
scaling: surge acceleration, yaw acceleration, previous action (u, w),
depth reading / L_d, and the change of that reading since the previous step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

INPUT_FEATURES = ("surge_accel", "yaw_accel", "prev_u", "prev_w", "depth", "depth_change")


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))


class GradientLSTM:
    """One LSTM layer and a linear head: inputs (N, 6) -> gradients (N, 4)."""

    def __init__(self, weights: dict[str, np.ndarray]):
        self.w_ih = weights["w_ih"].astype(np.float32)  # (4H, I), gates i, f, g, o (torch order)
        self.w_hh = weights["w_hh"].astype(np.float32)  # (4H, H)
        self.b = (weights["b_ih"] + weights["b_hh"]).astype(np.float32)
        self.w_out = weights["w_out"].astype(np.float32)  # (4, H)
        self.b_out = weights["b_out"].astype(np.float32)
        self.input_mean = weights["input_mean"].astype(np.float32)
        self.input_std = weights["input_std"].astype(np.float32)
        self.hidden = self.w_hh.shape[1]
        if self.w_ih.shape[1] != len(INPUT_FEATURES):
            raise ValueError(f"GradientLSTM: expects {len(INPUT_FEATURES)} inputs, weights have {self.w_ih.shape[1]}")

    @classmethod
    def load(cls, path: str | Path) -> "GradientLSTM":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: LSTM gradient estimator not found (train it with `python -m training train-lstm`)")
        with np.load(path) as f:
            return cls({k: f[k] for k in f.files})

    def initial_state(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((n, self.hidden), np.float32), np.zeros((n, self.hidden), np.float32)

    def step(self, x: np.ndarray, state: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        h, c = state
        x = (np.asarray(x, np.float32) - self.input_mean) / self.input_std
        gates = x @ self.w_ih.T + h @ self.w_hh.T + self.b
        H = self.hidden
        i = _sigmoid(gates[:, :H])
        f = _sigmoid(gates[:, H : 2 * H])
        g = np.tanh(gates[:, 2 * H : 3 * H])
        o = _sigmoid(gates[:, 3 * H :])
        c = f * c + i * g
        h = o * np.tanh(c)
        return h @ self.w_out.T + self.b_out, (h, c)


def lstm_inputs(
    surge_accel: np.ndarray,
    yaw_accel: np.ndarray,
    prev_action: np.ndarray,
    depth_m: np.ndarray,
    prev_depth_m: np.ndarray,
    surge_accel_scale: float,
    yaw_accel_scale: float,
    depth_limit_m: float,
) -> np.ndarray:
    """(N, 6) inputs in ``INPUT_FEATURES`` order, scaled as the observation frame is."""
    prev_action = np.asarray(prev_action, np.float64)
    return np.stack(
        [
            np.asarray(surge_accel) / surge_accel_scale,
            np.asarray(yaw_accel) / yaw_accel_scale,
            prev_action[:, 0],
            prev_action[:, 1],
            np.asarray(depth_m) / depth_limit_m,
            (np.asarray(depth_m) - np.asarray(prev_depth_m)) / depth_limit_m,
        ],
        axis=1,
    ).astype(np.float32)
