"""A probe, not a product: can a policy on the belief learn by imitating the map-knowing controller?

DAgger (Ross et al., 2011) with ``training.analysis.difficulty.geodesic_oracle_action``
(99.4 % success on the unseen lakes, it knows the map) as the teacher and the
observation of VARIANT as the student's input: iteration 0 flies the teacher,
later ones fly the student (with the teacher's action at probability 0.5^k
per episode), every visited observation is labelled with the teacher's action,
and a 2x128 MLP (tanh output, SB3's actor shape) is fitted to all of them
(mean squared error). After each iteration the student flies 500 episodes on
the validation lakes (training world, no deployment effects).

    python training/experiments/dagger_oracle_probe.py gp 6 > training/results/imitation/dagger_gp.log
    python training/experiments/dagger_oracle_probe.py gp_plane 5 > training/results/imitation/dagger_gp_plane.log
"""

import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "training"), str(ROOT / "companion")]
from training.sim.config import WorldConfig  # noqa: E402
from training.analysis.difficulty import geodesic_oracle_action  # noqa: E402
from training.sim.mapset import MapSet  # noqa: E402
from training.sim.rollout import metrics, run_episodes  # noqa: E402
from training.sim.world import BoatWorld  # noqa: E402

torch.manual_seed(0)
torch.set_num_threads(2)
variant = sys.argv[1] if len(sys.argv) > 1 else "gp"
iters = int(sys.argv[2]) if len(sys.argv) > 2 else 6
epochs = int(sys.argv[3]) if len(sys.argv) > 3 else (4 if variant == "gp" else 12)
wc = WorldConfig.from_any({"variant": variant, "maps_dir": str(ROOT / "data/maps/train")})
maps = MapSet.from_dir(wc.maps_dir, wc.task, progress=False)
vmaps = MapSet.from_dir(str(ROOT / "data/maps/val"), wc.task, progress=False)
world = BoatWorld(64, wc, seed=1000, maps=maps)
obs_n = world.policy_obs_size
net = torch.nn.Sequential(torch.nn.Linear(obs_n, 128), torch.nn.ReLU(), torch.nn.Linear(128, 128), torch.nn.ReLU(), torch.nn.Linear(128, 2))
opt = torch.optim.Adam(net.parameters(), lr=1e-3)


def student(obs):
    with torch.no_grad():
        return torch.tanh(net(torch.as_tensor(obs, dtype=torch.float32))).numpy().astype(np.float64)


X, Y = [], []
world.reset()
print(f"variant {variant}, {iters} iterations, {epochs} epochs per fit", flush=True)
for it in range(iters):
    beta = 1.0 if it == 0 else 0.5**it
    t0 = time.time()
    use_teacher = np.random.default_rng(it).random(world.n) < beta
    for k in range(1500):
        a_t = geodesic_oracle_action(world)
        X.append(world.obs[:, :obs_n].copy())
        Y.append(a_t.copy())
        a = a_t if it == 0 else np.where(use_teacher[:, None], a_t, student(world.obs[:, :obs_n]))
        r = world.step(a)
        done = r.terminated | r.truncated
        if done.any():
            use_teacher[done] = np.random.default_rng(it * 100000 + k).random(done.sum()) < beta
    tc = time.time() - t0
    Xa = torch.as_tensor(np.concatenate(X), dtype=torch.float32)
    Ya = torch.as_tensor(np.clip(np.concatenate(Y), -1, 1), dtype=torch.float32)
    t0 = time.time()
    for ep in range(epochs):
        perm = torch.randperm(len(Xa))
        for b in range(0, len(Xa), 2048):
            i = perm[b : b + 2048]
            loss = ((torch.tanh(net(Xa[i])) - Ya[i]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    tt = time.time() - t0
    m = metrics(run_episodes(BoatWorld(100, wc, seed=777, maps=vmaps), lambda w: student(w.obs[:, :obs_n]), 500))
    print(
        f"iteration {it}: beta {beta:.2f}, {len(Xa)} labelled observations, last batch loss {loss.item():.4f}, "
        f"collect {tc:.0f} s, fit {tt:.0f} s; validation success {m['success_rate']:.3f}, depth breaks {m['depth_break_rate']:.3f}",
        flush=True,
    )
