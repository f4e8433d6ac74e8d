"""Teach a policy on the belief by imitating a trained policy that sees more (DAgger).

``python -m training distill --teacher RUN/best_model.zip --variant gp --out DIR``

The teacher is a trained SB3 SAC model of another observation variant --
``privileged``, which reads the true depth slopes 2 m around the boat where
``gp`` reads the belief's estimate of them. The student is a fresh SB3 SAC
model of ``--variant`` with the same world otherwise (maps, dynamics, depth
limit, randomization); only its actor is trained here.

DAgger (Ross, Gordon and Bagnell, AISTATS 2011): two worlds with the same
seed and maps run in lockstep, one building the teacher's observation and
one the student's, so every step the boats are in the same state in both
(checked every step: the worlds' positions must agree exactly). Iteration 0
the teacher drives; iteration k the student drives, each episode handed to
the teacher with probability ``beta ** k``. Every visited state is labelled
with the teacher's deterministic action, and the student's actor is fitted
to all labels so far (mean squared error on the squashed action). After
each iteration the student flies ``val_episodes`` episodes on the held-out
lakes; the best iteration's model is kept.

Written to ``--out``: ``student.zip`` (the best iteration's SB3 model, loadable
by ``export``, ``evaluate`` and as a training config's ``init_model``),
``world_config.yaml`` (the student's world), ``distill.csv`` (one row per
iteration), ``teacher.json`` (the teacher on the same held-out episodes)
and ``command.txt``. Why a teacher that sees the true slopes and
not the map-knowing controller: docs/training.md, "Not by imitating the
controller that knows the map".
"""

from __future__ import annotations

import csv
import json
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class DistillConfig:
    teacher: str
    variant: str = "gp"
    out: str = "runs/distill"
    iterations: int = 6
    steps_per_iteration: int = 1500
    n_envs: int = 64
    epochs: int = 6
    batch_size: int = 2048
    learning_rate: float = 1e-3
    beta: float = 0.5
    net_arch: tuple[int, ...] = (128, 128)
    maps_dir: str | None = None
    """Lakes to collect on (default: the teacher's world's maps_dir)."""
    val_maps_dir: str = "data/maps/val"
    val_episodes: int = 500
    seed: int = 0
    torch_threads: int = 2
    student_std: float = 0.3
    """The saved student's exploration noise (SAC's Gaussian before the squash,
    the same for every state): DAgger fits only the mean, and an untrained
    log-std head would leave a SAC fine-tune (``init_model`` with ``warmup:
    policy``) starting from actions near uniform noise. The saved entropy
    coefficient is 0.1 (``set_student_std``)."""

    def __post_init__(self) -> None:
        if self.iterations < 1 or self.steps_per_iteration < 1 or self.n_envs < 1 or self.epochs < 1:
            raise ValueError("distill: iterations, steps_per_iteration, n_envs and epochs must be at least 1")
        if not 0.0 <= self.beta <= 1.0:
            raise ValueError(f"distill: beta must be in [0, 1], got {self.beta}")
        if not self.student_std > 0:
            raise ValueError(f"distill: student_std must be positive, got {self.student_std}")
        if self.val_episodes < 1:
            raise ValueError("distill: val_episodes must be at least 1")


def _student_model(world_cfg, net_arch, seed: int, maps):
    from stable_baselines3 import SAC

    from .vec_env import BoatVecEnv

    env = BoatVecEnv(1, world_cfg, seed=seed, maps=maps)
    return SAC("MlpPolicy", env, policy_kwargs={"net_arch": list(net_arch)}, seed=seed, device="cpu", verbose=0, buffer_size=1, learning_starts=0)


def set_student_std(model, std: float, ent_coef: float = 0.1) -> None:
    """The actor's log-std head made constant (log(std) for every observation),
    and SAC's entropy coefficient set to ``ent_coef``: a model loaded as
    ``init_model`` keeps the file's coefficient, and SB3's starting 1.0 would
    reward noise over the fitted mean in the fine-tune's first steps."""
    import math

    import torch

    head = model.policy.actor.log_std
    with torch.no_grad():
        head.weight.zero_()
        head.bias.fill_(math.log(std))
        if getattr(model, "log_ent_coef", None) is not None:
            model.log_ent_coef.fill_(math.log(ent_coef))


def distill(cfg: DistillConfig, argv: list[str] | None = None, progress: bool = True) -> Path:
    import torch
    import yaml
    from tqdm import tqdm

    from ..sim.config import WorldConfig
    from .export import deterministic_actor, load_model, load_world_config
    from ..sim.mapset import MapSet
    from ..sim.rollout import metrics, run_episodes
    from .train import _plain
    from ..sim.world import BoatWorld

    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.torch_threads)
    teacher_path = Path(cfg.teacher)
    if not teacher_path.is_file():
        raise FileNotFoundError(f"teacher: {teacher_path} not found")
    teacher_wc = load_world_config(teacher_path)
    if teacher_wc is None:
        raise FileNotFoundError(f"teacher: no world_config.yaml beside {teacher_path} or in its run directory")
    teacher = load_model(teacher_path)
    t_actor = deterministic_actor(teacher)
    twc = WorldConfig.from_any(teacher_wc)
    swc = WorldConfig.from_any({**_plain(twc.to_dict()), "variant": cfg.variant})
    if cfg.maps_dir:
        twc = WorldConfig.from_any({**_plain(twc.to_dict()), "maps_dir": cfg.maps_dir})
        swc = WorldConfig.from_any({**_plain(swc.to_dict()), "maps_dir": cfg.maps_dir})
    if swc.variant == twc.variant:
        raise ValueError(f"distill: the student's variant is the teacher's ({twc.variant}); nothing to distil")

    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "world_config.yaml").write_text(yaml.safe_dump(_plain(swc.to_dict()), sort_keys=False))
    with open(out / "command.txt", "a") as f:
        f.write(shlex.join(argv if argv is not None else sys.argv) + "\n")

    maps = MapSet.from_dir(twc.maps_dir, twc.task, progress=progress)
    vmaps = MapSet.from_dir(cfg.val_maps_dir, swc.task, progress=progress)
    tw = BoatWorld(cfg.n_envs, twc, seed=cfg.seed, maps=maps)
    sw = BoatWorld(cfg.n_envs, swc, seed=cfg.seed, maps=maps)
    if teacher.observation_space.shape[0] != tw.obs_size:
        raise ValueError(f"teacher: its model reads {teacher.observation_space.shape[0]} inputs, its world builds {tw.obs_size}")
    model = _student_model(swc, cfg.net_arch, cfg.seed, vmaps)
    actor = model.policy.actor
    opt = torch.optim.Adam(actor.parameters(), lr=cfg.learning_rate)

    def teacher_act(obs):
        with torch.no_grad():
            return t_actor(torch.as_tensor(obs, dtype=torch.float32)).numpy().astype(np.float64)

    def student_act(obs):
        with torch.no_grad():
            return actor(torch.as_tensor(obs, dtype=torch.float32), deterministic=True).numpy().astype(np.float64)

    # The teacher on the held-out episodes the student will fly (same seed): the bar to reach.
    tm = metrics(run_episodes(BoatWorld(min(100, cfg.val_episodes), twc, seed=777, maps=vmaps), lambda w: teacher_act(w.obs), cfg.val_episodes))
    (out / "teacher.json").write_text(json.dumps({"teacher": str(teacher_path), "variant": twc.variant, "val_maps": cfg.val_maps_dir, **{k: tm[k] for k in ("episodes", "success_rate", "depth_break_rate", "mean_episode_length")}}, indent=2) + "\n")
    print(f"teacher ({twc.variant}) on the held-out episodes: success {tm['success_rate']:.3f}, depth breaks {tm['depth_break_rate']:.3f}", flush=True)

    X, Y = [], []
    tw.reset()
    sw.reset()
    rows, best = [], (-np.inf, None)
    rng = np.random.default_rng(cfg.seed)
    fields = ["iteration", "beta", "labelled", "fit_loss", "collect_s", "fit_s", "val_success", "val_depth_breaks", "val_mean_length"]
    for it in range(cfg.iterations):
        beta = 1.0 if it == 0 else cfg.beta**it
        t0 = time.time()
        by_teacher = rng.random(cfg.n_envs) < beta
        bar = tqdm(range(cfg.steps_per_iteration), desc=f"distill {it}: collect", disable=not progress, leave=False)
        for _ in bar:
            a_t = teacher_act(tw.obs)
            X.append(sw.obs.copy())
            Y.append(a_t)
            a = a_t if it == 0 else np.where(by_teacher[:, None], a_t, student_act(sw.obs))
            rt, rs = tw.step(a), sw.step(a)
            if not np.array_equal(tw.state.xy(), sw.state.xy()):
                raise RuntimeError("distill: the teacher's and the student's worlds drifted apart (their randomization must not depend on the observation)")
            done = rs.terminated | rs.truncated
            if done.any():
                by_teacher[done] = rng.random(int(done.sum())) < beta
        tc = time.time() - t0
        Xa = torch.as_tensor(np.concatenate(X), dtype=torch.float32)
        Ya = torch.as_tensor(np.clip(np.concatenate(Y), -1, 1), dtype=torch.float32)
        t0 = time.time()
        for _ in tqdm(range(cfg.epochs), desc=f"distill {it}: fit", disable=not progress, leave=False):
            perm = torch.randperm(len(Xa))
            total = 0.0
            for b in range(0, len(Xa), cfg.batch_size):
                i = perm[b : b + cfg.batch_size]
                loss = ((actor(Xa[i], deterministic=True) - Ya[i]) ** 2).mean()
                opt.zero_grad()
                loss.backward()
                opt.step()
                total += loss.item() * len(i)
        tt = time.time() - t0
        m = metrics(run_episodes(BoatWorld(min(100, cfg.val_episodes), swc, seed=777, maps=vmaps), lambda w: student_act(w.obs), cfg.val_episodes))
        row = dict(iteration=it, beta=round(beta, 4), labelled=len(Xa), fit_loss=round(total / len(Xa), 5), collect_s=round(tc, 1), fit_s=round(tt, 1),
                   val_success=m["success_rate"], val_depth_breaks=m["depth_break_rate"], val_mean_length=round(m["mean_episode_length"], 1))
        rows.append(row)
        with open(out / "distill.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(rows)
        print(f"iteration {it}: beta {beta:.3f}, {len(Xa)} labels, loss {row['fit_loss']:.4f}, collect {tc:.0f} s, fit {tt:.0f} s; "
              f"held-out success {m['success_rate']:.3f}, depth breaks {m['depth_break_rate']:.3f}", flush=True)
        if m["success_rate"] > best[0]:
            best = (m["success_rate"], it)
            set_student_std(model, cfg.student_std)  # not fitted; the deterministic action does not read it
            model.save(out / "student.zip")
    print(f"best iteration {best[1]} (held-out success {best[0]:.3f}): {out / 'student.zip'}", flush=True)
    return out / "student.zip"
