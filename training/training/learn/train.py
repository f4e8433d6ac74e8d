"""Train a policy with Stable-Baselines3 SAC on the vectorized boat world.

    python -m training train --config training/training/configs/gp.yaml [--seed 1]
    python -m training train --resume runs/train/<run>      # continue from its last checkpoint

Every run writes, under ``runs/train/{variant}__{name}__{seed}__{time}/``:
``config.yaml`` (the resolved config), ``command.txt``, ``world_config.yaml``,
``progress.csv`` and TensorBoard events (SB3's logger), ``eval.csv``
(success / depth breaks on held-out maps), ``checkpoints/`` (model and the
replay buffer for resume), ``best_model.zip`` and ``final_model.zip``.
A resume keeps the log so far as ``progress_to_<step>.csv`` and moves
evaluations made after the checkpoint to ``eval_discarded_after_<step>.csv``.

Ctrl-C or SIGTERM (a session or job scheduler ending) stops a run cleanly: it
checkpoints at the next vectorized step and exits without the final test
(``TrainingStopped``), so ``--resume`` goes on from there and ``finalize``
scores what it has; a second signal stops at once.
"""

from __future__ import annotations

import csv
import dataclasses
import shlex
import shutil
import signal
import sys
import time
from pathlib import Path

import yaml

from ..sim.config import WorldConfig


from .runconfig import (  # noqa: F401 (this module's names since the start)
    HELDOUT_SEED,
    RESCORE_SEED,
    PPOSettings,
    SACLagSettings,
    SACSettings,
    TrainConfig,
    evaluate_sb3,
    run_name,
)


class TrainingStopped(Exception):
    """A run stopped by a signal, checkpointed at ``step``: resume or finalize it."""

    def __init__(self, run_dir: Path, step: int, signum: int):
        self.run_dir, self.step, self.signum = run_dir, step, signum
        super().__init__(
            f"{run_dir.name}: stopped by {signal.Signals(signum).name} at {step:,} steps, checkpointed; "
            f"go on with `python -m training train --resume {run_dir}`, or score it with `python -m training finalize {run_dir}`"
        )


class _StopRequest:
    """SIGINT / SIGTERM while ``learn`` runs: the first asks the callback to checkpoint and
    stop at the next step, a second stops at once (KeyboardInterrupt)."""

    def __init__(self):
        self.signum = None

    def __enter__(self):
        self._old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def _handle(self, signum, frame):
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum
        sys.stderr.write(f"\n{signal.Signals(signum).name}: checkpointing at the next step, then stopping (again to stop at once)\n")

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False


def make_callbacks(cfg: TrainConfig, run_dir: Path, eval_world, stop: _StopRequest | None = None):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Progress(BaseCallback):
        def _on_training_start(self):
            self.bar = tqdm(total=cfg.total_timesteps, initial=self.model.num_timesteps, unit="step", desc=run_dir.name, mininterval=5)
            self.last = self.model.num_timesteps

        def _on_step(self):
            self.bar.update(self.model.num_timesteps - self.last)
            self.last = self.model.num_timesteps
            return True

        def _on_training_end(self):
            self.bar.close()

    class EvalAndCheckpoint(BaseCallback):
        def __init__(self):
            super().__init__()
            self.best = -100.0
            self.next_eval = 0
            self.next_ckpt = 0

        def _on_training_start(self):
            n = self.model.num_timesteps
            self.next_eval = (n // cfg.eval_every_steps + 1) * cfg.eval_every_steps
            self.next_ckpt = (n // cfg.checkpoint_every_steps + 1) * cfg.checkpoint_every_steps
            rows = _eval_rows(run_dir / "eval.csv")
            self.best = max([cfg.score(r) for r in rows] or [-100.0])
            # the kept snapshots that this run's evaluations still list (a resume
            # set aside the later ones: their files stay, and stay candidates)
            self.top = [(cfg.score(r), int(r["timesteps"])) for r in rows if snapshot_path(run_dir, int(r["timesteps"])).exists()]
            self.wall_offset = float(rows[-1]["wall_s"]) if rows else 0.0

        def _on_step(self):
            n = self.model.num_timesteps
            if n >= self.next_eval:
                self.next_eval += cfg.eval_every_steps
                t0 = time.time()
                res = evaluate_sb3(self.model, eval_world, cfg.eval_episodes)
                for k, v in res.items():
                    self.logger.record(f"eval/{k}", v)
                path = run_dir / "eval.csv"
                new = not path.exists()
                with open(path, "a", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=["timesteps", "wall_s", *res])
                    if new:
                        w.writeheader()
                    w.writerow({"timesteps": n, "wall_s": round(self.wall_offset + time.time() - start_time, 1), **{k: round(v, 4) for k, v in res.items()}})
                if cfg.score(res) > self.best:
                    self.best = cfg.score(res)
                    self.model.save(run_dir / "best_model.zip")
                keep_snapshot(self.model, run_dir, n, cfg.score(res), cfg.keep_snapshots, self.top)
                tqdm.write(f"[{n:,} steps] eval: success {res['success_rate']:.3f}, depth breaks {res['depth_break_rate']:.3f} ({time.time() - t0:.0f} s)")
            if n >= self.next_ckpt:
                self.next_ckpt += cfg.checkpoint_every_steps
                save_checkpoint(self.model, run_dir)
            if stop is not None and stop.signum is not None:
                save_checkpoint(self.model, run_dir)
                return False
            return True

    start_time = time.time()
    return [Progress(), EvalAndCheckpoint()]


def snapshot_path(run_dir: Path, step: int) -> Path:
    return Path(run_dir) / "snapshots" / f"step_{step:09d}.zip"


def keep_snapshot(model, run_dir: Path, step: int, score: float, keep: int, top: list[tuple[float, int]]) -> None:
    """Save ``model`` as the snapshot of ``step`` if its held-out score is
    among the ``keep`` best so far (``top``: (score, step) of the kept ones,
    updated here); the one it pushes out is deleted. Ties keep the earlier."""
    if keep <= 0:
        return
    rank = lambda t: (-t[0], t[1])  # noqa: E731 -- higher score first, then earlier
    if len(top) >= keep and rank((score, step)) >= max(rank(t) for t in top):
        return
    path = snapshot_path(run_dir, step)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    top.append((score, step))
    top.sort(key=rank)
    while len(top) > keep:
        _, dropped = top.pop()
        snapshot_path(run_dir, dropped).unlink(missing_ok=True)


def _eval_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def set_aside_after_checkpoint(run_dir: Path, step: int) -> None:
    """Before a resume from the checkpoint at ``step``: nothing the run wrote is lost.

    SB3's logger rewrites ``progress.csv``, so the log so far moves to
    ``progress_to_<step>.csv``. Evaluations after the checkpoint belong to a
    continuation that the resume discards; they move from ``eval.csv`` to
    ``eval_discarded_after_<step>.csv`` so the curve has one row per step and
    its wall time goes on from the checkpoint's. (``best_model.zip`` stays
    what it is: if one of those evaluations was the best, it still is.)
    """
    progress = run_dir / "progress.csv"
    if progress.exists():
        target = run_dir / f"progress_to_{step}.csv"
        k = 1
        while target.exists():
            k += 1
            target = run_dir / f"progress_to_{step}.{k}.csv"
        progress.rename(target)
    path = run_dir / "eval.csv"
    rows = _eval_rows(path)
    kept = [r for r in rows if int(r["timesteps"]) <= step]
    later = [r for r in rows if int(r["timesteps"]) > step]
    if not later:
        return
    with open(run_dir / f"eval_discarded_after_{step}.csv", "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        if f.tell() == 0:
            w.writeheader()
        w.writerows(later)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(kept)


def save_checkpoint(model, run_dir: Path) -> None:
    """Model, replay buffer and step into ``checkpoints/``, all or nothing: they
    are written to ``checkpoints.new/`` (the step last) and swapped in by
    renames, so a run stopped mid-write (the buffer is ~0.5 GB) keeps its
    previous checkpoint whole instead of a new model beside an old step."""
    ck, new, old = run_dir / "checkpoints", run_dir / "checkpoints.new", run_dir / "checkpoints.old"
    shutil.rmtree(new, ignore_errors=True)
    new.mkdir()
    model.save(new / "last_model.zip")
    if hasattr(model, "save_replay_buffer"):  # off-policy only
        model.save_replay_buffer(new / "last_replay_buffer.pkl")
    (new / "last_step.txt").write_text(f"{model.num_timesteps}\n")
    shutil.rmtree(old, ignore_errors=True)
    if ck.exists():
        ck.rename(old)
    new.rename(ck)
    shutil.rmtree(old, ignore_errors=True)


def complete_checkpoint(run_dir: Path) -> Path | None:
    """The run's last whole checkpoint directory (``checkpoints/``, or after a
    stop between the two renames of ``save_checkpoint`` the one that has its
    step file), moved back to ``checkpoints/``; None if there is none."""
    ck = run_dir / "checkpoints"
    if not (ck / "last_step.txt").exists():
        for alt in (run_dir / "checkpoints.new", run_dir / "checkpoints.old"):
            if (alt / "last_step.txt").exists() and (alt / "last_model.zip").exists():
                shutil.rmtree(ck, ignore_errors=True)
                alt.rename(ck)
                break
        else:
            return None
    return ck


def train(cfg: TrainConfig, run_dir: Path | None = None, resume: bool = False, argv: list[str] | None = None) -> Path:
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.logger import configure

    from .saclag import SACLag
    from .vec_env import BoatVecEnv
    from stable_baselines3.common.vec_env import VecMonitor

    from ..sim.mapset import MapSet
    from ..sim.world import BoatWorld

    torch.set_num_threads(cfg.torch_threads)
    world_cfg = WorldConfig.from_any(cfg.world)
    run_dir = Path(run_dir) if run_dir else Path(cfg.runs_dir) / run_name(cfg)
    if resume and (run_dir / "world_config.yaml").exists():
        # the world the run was trained in, every setting written out at its start: the config's
        # world names only what it changed, and a default changed since must not change the run
        from companion.policy import trained_world_config

        world_cfg = WorldConfig.from_any(trained_world_config(yaml.safe_load((run_dir / "world_config.yaml").read_text()) or {}))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    (run_dir / "world_config.yaml").write_text(yaml.safe_dump(_plain(world_cfg.to_dict()), sort_keys=False))
    with open(run_dir / "command.txt", "a") as f:
        f.write(shlex.join(argv if argv is not None else sys.argv) + "\n")

    train_maps = MapSet.from_dir(world_cfg.maps_dir, world_cfg.task, limit=world_cfg.max_maps, progress=True)
    env = VecMonitor(BoatVecEnv(cfg.n_envs, world_cfg, seed=cfg.seed, maps=train_maps, emit_cost=cfg.algo == "saclag", critic_features=cfg.critic_features))
    algo = {"saclag": SACLag, "ppo": PPO}.get(cfg.algo, SAC)
    if cfg.warmup == "policy":
        algo = policy_warmup(algo)
    extra = dataclasses.asdict(cfg.saclag) if cfg.algo == "saclag" else {}
    eval_maps = MapSet.from_dir(cfg.eval_maps_dir, world_cfg.task, progress=True)
    eval_world = BoatWorld(min(100, cfg.eval_episodes), world_cfg, seed=0, maps=eval_maps, critic_features=cfg.critic_features)
    ckpt = run_dir / "checkpoints" / "last_model.zip"
    if resume:
        if complete_checkpoint(run_dir) is None:
            raise FileNotFoundError(f"{run_dir}: no checkpoint to resume from ({ckpt})")
        set_aside_after_checkpoint(run_dir, int((run_dir / "checkpoints" / "last_step.txt").read_text()))
    logger = configure(str(run_dir), ["csv", "tensorboard"])
    if resume:
        model = algo.load(ckpt, env=env, device="cpu")
        if hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(run_dir / "checkpoints" / "last_replay_buffer.pkl")
    elif cfg.init_model:
        if not Path(cfg.init_model).is_file():
            raise FileNotFoundError(f"init_model: {cfg.init_model} not found")
        src = algo.load(cfg.init_model, device="cpu")
        if src.observation_space.shape == env.observation_space.shape:
            model = algo.load(cfg.init_model, env=env, device="cpu", seed=cfg.seed, **_sac_kwargs(cfg.sac))  # the networks stay the file's
        else:  # another observation: a network of the file's shape, the shared features' weights copied
            src_obs = _saved_observation_config(Path(cfg.init_model))
            arch = src.policy.net_arch
            policy_kwargs = {"net_arch": arch if isinstance(arch, list) else dict(arch)}
            model = algo("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=cfg.seed, device="cpu", verbose=0, **_sac_kwargs(cfg.sac), **extra)
            transplant(src, model, input_index(src_obs, _world_observation_config(world_cfg)))
        model.num_timesteps = 0
    else:
        policy, policy_kwargs = "MlpPolicy", {"net_arch": cfg.net_arch}
        if cfg.algo == "ppo":
            policy_kwargs["log_std_init"] = cfg.ppo.log_std_init
        if cfg.critic_features:
            from .asymmetric import AsymmetricSACPolicy

            policy = AsymmetricSACPolicy
            policy_kwargs["actor_obs_size"] = env.get_attr("policy_obs_size")[0]
        kwargs = _sac_kwargs(cfg.ppo) if cfg.algo == "ppo" else _sac_kwargs(cfg.sac)
        model = algo(policy, env, policy_kwargs=policy_kwargs, seed=cfg.seed, device="cpu", verbose=0, **kwargs, **extra)
    from .precision import set_model_matmul_dtype

    switched = set_model_matmul_dtype(model, cfg.matmul_dtype)  # after any load: a saved model is float32 networks
    if cfg.matmul_dtype != "float32":
        print(f"{switched} hidden layers multiply in {cfg.matmul_dtype}", flush=True)
    model.set_logger(logger)
    remaining = cfg.total_timesteps - model.num_timesteps
    if remaining > 0:
        with _StopRequest() as stop:
            model.learn(remaining, callback=make_callbacks(cfg, run_dir, eval_world, stop), reset_num_timesteps=not resume, log_interval=10)
        if stop.signum is not None:
            env.close()
            raise TrainingStopped(run_dir, int(model.num_timesteps), stop.signum)
    model.save(run_dir / "final_model.zip")
    save_checkpoint(model, run_dir)
    env.close()
    return run_dir


def _world_observation_config(world_cfg: WorldConfig):
    return world_cfg.observation_config()


def _saved_observation_config(model_path: Path):
    """The observation a saved model was trained on, from the world_config.yaml
    of its run directory (beside it, or above its checkpoints/ folder)."""
    from .export import load_world_config

    wc = load_world_config(model_path)
    if wc is not None:
        return _world_observation_config(WorldConfig.from_any(wc))
    raise FileNotFoundError(f"init_model: no world_config.yaml beside {model_path} or in its run directory")


def input_index(src_obs, dst_obs) -> "np.ndarray":
    """For each input of ``dst_obs``'s observation, the index of the same
    feature of the frame the same steps back in ``src_obs``'s, or -1 where it
    has none (a new feature, or a frame the model did not see: both stacks
    hold this step's frame, so they always share one)."""
    import numpy as np

    src_frame = {lag: f for f, lag in enumerate(src_obs.lags)}
    pos = {name: i for i, name in enumerate(src_obs.feature_names)}
    per_frame = [pos.get(name, -1) for name in dst_obs.feature_names]
    if all(i < 0 for i in per_frame):
        raise ValueError(f"init_model: variant {src_obs.variant!r} shares no feature with {dst_obs.variant!r}")
    idx = [(src_frame[lag] * src_obs.frame_size + i) if i >= 0 and lag in src_frame else -1 for lag in dst_obs.lags for i in per_frame]
    return np.asarray(idx, dtype=np.int64)


def transplant(src, dst, index) -> None:
    """Copy ``src``'s SAC networks into ``dst``, whose observation differs: the
    first layers' weights of inputs both have are copied, new inputs start at
    weight 0, so ``dst`` first acts and values exactly as ``src`` and learns
    to use the new inputs from there. The entropy coefficient is copied too."""
    import numpy as np
    import torch

    n_src = src.observation_space.shape[0]
    have = np.flatnonzero(index >= 0)
    sd_src, sd_dst = src.policy.state_dict(), dst.policy.state_dict()
    with torch.no_grad():
        for k, v in sd_src.items():
            t = sd_dst[k]
            if t.shape == v.shape:
                t.copy_(v)
                continue
            if t.ndim != 2 or t.shape[0] != v.shape[0] or v.shape[1] < n_src:
                raise ValueError(f"init_model: cannot transplant {k}: {tuple(v.shape)} -> {tuple(t.shape)}")
            tail = v.shape[1] - n_src  # the critics' action inputs follow the observation
            t.zero_()
            t[:, torch.as_tensor(have)] = v[:, torch.as_tensor(index[have])]
            if tail:
                t[:, -tail:] = v[:, -tail:]
        dst.policy.load_state_dict(sd_dst)
        if getattr(src, "log_ent_coef", None) is not None and getattr(dst, "log_ent_coef", None) is not None:
            dst.log_ent_coef.copy_(src.log_ent_coef)


def policy_warmup(algo):
    """``algo`` whose warm-up transitions come from its own policy, not uniform
    actions (SB3 samples uniformly while num_timesteps < learning_starts)."""

    class PolicyWarmup(algo):
        def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
            return super()._sample_action(0, action_noise, n_envs)

    PolicyWarmup.__name__ = f"{algo.__name__}PolicyWarmup"
    return PolicyWarmup


def _sac_kwargs(s: SACSettings | PPOSettings) -> dict:
    """The SB3 keyword arguments of the settings (all but the policy's shape)."""
    return {k: v for k, v in dataclasses.asdict(s).items() if k not in ("net_arch", "log_std_init")}


def _plain(obj):
    """Tuples to lists, so the YAML is plain."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def train_from_cli(config: str | None, resume: str | None, seed: int | None, total_timesteps: int | None, argv: list[str], init_model: str | None = None) -> Path:
    if resume:
        run_dir = Path(resume)
        cfg = TrainConfig.load(run_dir / "config.yaml", total_timesteps=total_timesteps)
        return train(cfg, run_dir, resume=True, argv=argv)
    if not config:
        raise ValueError("train: give --config FILE (or --resume RUN_DIR)")
    cfg = TrainConfig.load(config, seed=seed, total_timesteps=total_timesteps, init_model=init_model)
    return train(cfg, argv=argv)
