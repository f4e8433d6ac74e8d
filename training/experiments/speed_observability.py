"""Does the policy's observation tell the boat's speed?

The actions are thrust, not velocities as in the paper, so the observation has
no speed or yaw rate: they must be read off the stacked frames (accelerations,
previous actions, the target's range and bearing moving). This drives boats on
the validation lakes with a policy in its own world and fits ridge regressions
from the observation (all frames, and the newest frame alone) to the true
surge speed u and yaw rate r, scored on the last quarter of the samples (R²).

    PYTHONPATH=training:companion .venv/bin/python training/experiments/speed_observability.py \\
        --policy training/results/retrain/runs/gp__paper__2__20261223-180831/policy.onnx
"""

from __future__ import annotations

import argparse

import numpy as np


def r2(features: np.ndarray, y: np.ndarray, ridge: float = 1e-3) -> float:
    n = len(y)
    k = n * 3 // 4
    f = np.hstack([features, np.ones((n, 1))])
    beta = np.linalg.solve(f[:k].T @ f[:k] + ridge * np.eye(f.shape[1]), f[:k].T @ y[:k])
    return float(1.0 - np.var(y[k:] - f[k:] @ beta) / np.var(y[k:]))


def main() -> None:
    from companion.policy import OnnxPolicy
    from training.sim.mapset import MapSet
    from training.sim.world import BoatWorld, spaced_seed

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", required=True)
    ap.add_argument("--maps", default="data/maps/val")
    ap.add_argument("--boats", type=int, default=64)
    ap.add_argument("--steps", type=int, default=400)
    a = ap.parse_args()
    policy = OnnxPolicy(a.policy)
    cfg = dict(policy.world_config or {}) | {"maps_dir": a.maps, "max_maps": None}
    world = BoatWorld(a.boats, cfg, seed=spaced_seed(7, a.boats), maps=MapSet.from_dir(a.maps, progress=False))
    world.reset()
    obs, u, r = [], [], []
    for _ in range(a.steps):
        world.step(policy(world.obs))
        obs.append(world.obs[:, : world.policy_obs_size].copy())
        u.append(world.state.u.copy())
        r.append(world.state.r.copy())
    x, u, r = np.concatenate(obs), np.concatenate(u), np.concatenate(r)
    fs = world.obs_cfg.frame_size
    print(f"{len(u)} samples; u mean {u.mean():.2f} m/s, std {u.std():.2f}; r std {r.std():.2f} rad/s")
    for name, f in (("all frames", x), ("the newest frame", x[:, -fs:])):
        print(f"{name} ({f.shape[1]} inputs): R² u {r2(f, u):.3f}, r {r2(f, r):.3f}")


if __name__ == "__main__":
    main()
