"""A training run's configuration (``TrainConfig`` and the algorithms' settings, read
from a row's YAML), its run name, and the deterministic evaluation of an SB3 model
in the world: what ``train`` writes and ``report`` reads, in a module of their
own so that neither imports the other for them.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..sim.config import BEST_BY, WorldConfig, snapshot_score


@dataclass
class SACSettings:
    """SB3 SAC hyperparameters (RL Zoo style; no eval of strings)."""

    learning_rate: float = 3e-4
    buffer_size: int = 1_000_000
    batch_size: int = 256
    gamma: float = 0.99
    tau: float = 0.005
    train_freq: int = 1
    """Vectorized steps between updates (each adds n_envs transitions)."""
    gradient_steps: int = 4
    """Gradient steps per update; with n_envs = 16 this is 1 per 4 transitions."""
    learning_starts: int = 10_000
    ent_coef: str | float = "auto"
    net_arch: list[int] = field(default_factory=lambda: [256, 256])


@dataclass
class PPOSettings:
    """SB3 PPO hyperparameters (``algo: ppo``): on-policy, many boats, big batches.

    With n_envs = 256 and n_steps = 128 a rollout is 32,768 transitions and
    costs n_epochs * 32,768 / batch_size gradient steps: ~400 transitions per
    gradient step, against SAC's 4 -- it trades samples for wall time."""

    learning_rate: float = 3e-4
    n_steps: int = 128
    """Vectorized steps per rollout (each adds n_envs transitions)."""
    batch_size: int = 4096
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    target_kl: float | None = None
    net_arch: list[int] = field(default_factory=lambda: [256, 256])
    """Separate actor and critic MLPs of these sizes."""
    log_std_init: float = 0.0
    """Initial log standard deviation of the Gaussian policy (0: std 1, as wide as the action range)."""


@dataclass
class SACLagSettings:
    """SAC-Lagrangian's constraint (cost = r_depth per step, in [0, 1])."""

    cost_limit: float = 10.0
    """Allowed mean episode cost J_c."""
    lagrangian_lr: float = 0.01
    lagrangian_init: float = 0.0
    cost_window: int = 100
    """Episodes in the moving mean J_c."""


@dataclass
class TrainConfig:
    name: str = "default"
    """Experiment name (part of the run directory)."""
    seed: int = 0
    algo: str = "sac"
    """"sac", "saclag" (the safe-RL baseline; set world.reward.depth_weight: 0) or "ppo"."""
    total_timesteps: int = 2_000_000
    """Environment transitions (all boats together)."""
    n_envs: int = 16
    world: dict[str, Any] = field(default_factory=dict)
    """Overrides of training.sim.config.WorldConfig (variant, randomization, ...)."""
    sac: SACSettings = field(default_factory=SACSettings)
    ppo: PPOSettings = field(default_factory=PPOSettings)
    saclag: SACLagSettings = field(default_factory=SACLagSettings)
    eval_maps_dir: str = "data/maps/val"
    eval_every_steps: int = 50_000
    eval_episodes: int = 200
    checkpoint_every_steps: int = 250_000
    test_maps_dir: str = "data/maps/test"
    """After training: the best model is exported to ONNX and evaluated here."""
    test_episodes: int = 1000
    """Episodes of that final evaluation (0: skip it)."""
    runs_dir: str = "runs/train"
    torch_threads: int = 2
    matmul_dtype: str = "float32"
    """The hidden layers' matrix products: "float32", or "bfloat16" on a CPU with
    AVX512-BF16 or AMX (about 1.7 times the gradient steps a second there; weights,
    output layers and losses stay float32: ``training.learn.precision``)."""
    init_model: str | None = None
    """Start from this model's networks (e.g. fine-tune the paper policy with the
    deployment randomization on); the replay buffer starts empty (see ``warmup``).
    A model of another observation variant is transplanted (``transplant``)."""
    critic_features: bool = False
    """Asymmetric actor-critic (SAC and SAC-Lag only, ``training.learn.asymmetric``):
    the critics also see training-only features of the true state (geodesic
    distance to the target, true depths around the boat); the actor, the
    exported policy, sees only the variant's observation."""
    warmup: str = "random"
    """Who acts for the first ``sac.learning_starts`` transitions, before any
    gradient step: "random" (SB3's uniform actions) or "policy" (the model's
    own stochastic policy -- with ``init_model``, the buffer is filled with the
    loaded policy's behaviour in the new world before its critic is trained)."""

    best_by: str = "success"
    """Which held-out evaluation ``best_model.zip`` keeps: "success" (the
    highest success rate) or "success_minus_depth_breaks" (the highest success
    rate less the depth-break rate: a snapshot that wins by breaking depth more
    often does not replace a safer one)."""
    best_min_success: float = 0.0
    """Held-out evaluations with a success rate below this one rank below
    every evaluation at or above it (``training.sim.config.snapshot_score``): with
    ``success_minus_depth_breaks``, say 0.4 keeps a snapshot that barely moves
    from winning by breaking depth rarely. If no evaluation reaches it, the
    best of those below it is kept."""

    keep_snapshots: int = 5
    """The networks of the best N held-out evaluations (by ``best_by``) are
    kept as ``snapshots/step_<n>.zip`` for ``finalize`` to re-score. The
    held-out evaluation replays the same episodes every time (one seed), so
    the best of 40 evaluations flatters the snapshot it picks: measured up to
    17 points (docs/training.md, "Choosing the snapshot"). 0 keeps none."""
    rescore_episodes: int = 1000
    """``finalize`` runs each kept snapshot and the final model for this many
    fresh episodes on the held-out lakes (another seed than the evaluations
    during training), exports the best of them by ``best_by`` as the run's
    policy and records them in ``rescore.csv``; 0: export ``best_model.zip``
    as before."""

    def __post_init__(self) -> None:
        if self.warmup not in ("random", "policy"):
            raise ValueError(f"warmup: expected 'random' or 'policy', got {self.warmup!r}")
        if self.best_by not in BEST_BY:
            raise ValueError(f"best_by: expected one of {sorted(BEST_BY)}, got {self.best_by!r}")
        if not 0.0 <= self.best_min_success <= 1.0:
            raise ValueError(f"best_min_success: a success rate in [0, 1], got {self.best_min_success!r}")
        if self.keep_snapshots < 0 or self.rescore_episodes < 0:
            raise ValueError(f"keep_snapshots and rescore_episodes: 0 or more, got {self.keep_snapshots!r} and {self.rescore_episodes!r}")
        if self.matmul_dtype not in ("float32", "bfloat16"):
            raise ValueError(f"matmul_dtype: expected 'float32' or 'bfloat16', got {self.matmul_dtype!r}")

    def score(self, res: dict) -> float:
        """The held-out evaluation's score that ``best_by`` ranks snapshots by."""
        return snapshot_score(self.best_by, self.best_min_success, res)

    @property
    def variant(self) -> str:
        return WorldConfig.from_any(self.world).variant

    @classmethod
    def load(cls, path: str | Path, **overrides) -> "TrainConfig":
        try:
            with open(path) as f:
                raw = yaml.safe_load(f) or {}
        except UnicodeDecodeError:
            raise ValueError(f"{path}: not a text file (a training config is YAML)") from None
        except yaml.YAMLError as e:
            raise ValueError(f"{path}: not valid YAML ({e})") from None
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: expected a mapping of settings, got {type(raw).__name__}")
        raw.update({k: v for k, v in overrides.items() if v is not None})
        return cls.from_dict(raw, where=str(path))

    @classmethod
    def from_dict(cls, raw: dict, where: str = "config") -> "TrainConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(raw) - names
        if unknown:
            raise ValueError(f"{where}: unknown keys {sorted(unknown)}; expected some of {sorted(names)}")
        raw = dict(raw)
        parts = {}
        for key, klass in (("sac", SACSettings), ("ppo", PPOSettings), ("saclag", SACLagSettings)):
            part = raw.pop(key, {}) or {}
            part_names = {f.name for f in dataclasses.fields(klass)}
            if set(part) - part_names:
                raise ValueError(f"{where}: {key}: unknown keys {sorted(set(part) - part_names)}")
            parts[key] = klass(**part)
        cfg = cls(**parts, **raw)
        if cfg.algo not in ("sac", "saclag", "ppo"):
            raise ValueError(f"{where}: algo must be 'sac', 'saclag' or 'ppo', got {cfg.algo!r}")
        if cfg.algo == "ppo" and (cfg.init_model or cfg.warmup != "random"):
            raise ValueError(f"{where}: algo ppo takes neither init_model nor warmup (they are SAC's replay-buffer tools)")
        if cfg.critic_features and (cfg.algo == "ppo" or cfg.init_model):
            raise ValueError(f"{where}: critic_features is for SAC and SAC-Lag trained from scratch (not with algo ppo or init_model)")
        WorldConfig.from_any(cfg.world)  # validate now, not an hour into the run
        return cfg

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d.pop("ppo" if self.algo != "ppo" else "sac")  # only the algorithm's own settings in config.yaml
        return d

    @property
    def net_arch(self) -> list[int]:
        return list((self.ppo if self.algo == "ppo" else self.sac).net_arch)


def run_name(cfg: TrainConfig) -> str:
    label = cfg.variant if cfg.algo == "sac" else f"{cfg.algo}-{cfg.variant}"
    return f"{label}__{cfg.name}__{cfg.seed}__{time.strftime('%Y%m%d-%H%M%S')}"


HELDOUT_SEED = 12345
"""The held-out evaluations during training: the same episodes every time."""
RESCORE_SEED = 777
"""``finalize``'s re-scoring: other episodes on the same lakes."""


def evaluate_sb3(model, world, episodes: int, seed: int = HELDOUT_SEED) -> dict:
    """Deterministic episodes of an SB3 model in a BoatWorld (fixed seed each call)."""
    from ..sim.rollout import run_episodes
    from ..sim.world import DEPTH_BREAK, SUCCESS

    world.seed(seed)
    ep = run_episodes(world, lambda w: model.predict(w.obs, deterministic=True)[0], episodes)
    success = ep["outcome"] == SUCCESS
    return {
        "success_rate": float(success.mean()),
        "depth_break_rate": float((ep["outcome"] == DEPTH_BREAK).mean()),
        "mean_episode_length": float(ep["length"].mean()),
    }
