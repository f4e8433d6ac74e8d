"""Export a trained SB3 SAC (or PPO) actor to ONNX (the artifact that deploys).

The observation the ONNX takes is exactly ``companion.observation``'s
vector: its scaling is fixed inside the builder (no running statistics), so
there is no separate normalization to carry; the output is the squashed,
deterministic action in [-1, 1]^2 (SAC's squashed mean; PPO's Gaussian mean
clipped to the bounds, as SB3's ``predict`` does). torch 2.15's default (dynamo) exporter
fails on SB3's actor, so the TorchScript exporter is used
(``dynamo=False``, opset 17). Its trace of SAC's deterministic action keeps
the log-std head and the zero noise only to give ``Expand`` a shape;
``lean_graph`` drops them (14 of 22 nodes, a third of onnxruntime's time
for one observation) where the result is unchanged.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def load_world_config(model_path: Path) -> dict | None:
    """The world config saved beside a model by ``train`` (run directory); a
    run from before a setting existed gets what it was trained with
    (``companion.policy.trained_world_config``)."""
    import yaml

    from companion.policy import trained_world_config

    for d in (model_path.parent, model_path.parent.parent):
        p = d / "world_config.yaml"
        if p.exists():
            return trained_world_config(yaml.safe_load(p.read_text()) or {})
    return None


def actor_obs_size(model) -> int:
    """The inputs the model's actor reads: all of the observation, unless the
    critics also get training-only features (``training.learn.asymmetric``)."""
    return int(getattr(model.policy, "actor_obs_size", model.observation_space.shape[0]))


def load_model(model_path: str | Path):
    """An SB3 SAC, SACLag or PPO model, whichever the file holds."""
    import zipfile

    from stable_baselines3 import PPO, SAC

    from .saclag import SACLag

    try:
        with zipfile.ZipFile(model_path) as z:
            data = z.read("data").decode()
    except (zipfile.BadZipFile, KeyError, UnicodeDecodeError) as e:
        raise ValueError(f"{model_path}: not a Stable-Baselines3 model (.zip with its data, as train saves: {type(e).__name__})") from None
    if '"cost_limit"' in data:
        return SACLag.load(model_path, device="cpu")
    if '"n_epochs"' in data:
        return PPO.load(model_path, device="cpu")
    return SAC.load(model_path, device="cpu")


def deterministic_actor(model):
    """A torch module: observation batch -> the deterministic action in [-1, 1]."""
    import torch

    class SACActor(torch.nn.Module):
        def __init__(self, actor):
            super().__init__()
            self.actor = actor

        def forward(self, obs):
            return self.actor(obs, deterministic=True)

    class PPOActor(torch.nn.Module):
        def __init__(self, policy):
            super().__init__()
            self.policy = policy

        def forward(self, obs):
            p = self.policy
            latent = p.mlp_extractor.forward_actor(p.extract_features(obs, p.pi_features_extractor))
            return torch.clamp(p.action_net(latent), -1.0, 1.0)

    if hasattr(model.policy, "actor"):
        return SACActor(model.policy.actor).eval()
    return PPOActor(model.policy).eval()


def export_onnx(model_path: str | Path, out_path: str | Path, world_config: dict | None = None) -> Path:
    model_path, out_path = Path(model_path), Path(out_path)
    if not model_path.is_file():
        raise FileNotFoundError(f"{model_path}: no such model")
    model = load_model(model_path)
    obs_size = actor_obs_size(model)  # an asymmetric actor-critic's actor reads only the deployable inputs
    from ..sim.config import WorldConfig

    # every setting written out: a reader never fills in defaults that may since have changed
    world_config = json.loads(json.dumps(WorldConfig.from_any(world_config or load_world_config(model_path) or {}).to_dict()))

    from companion.atomic import atomic_path

    actor = deterministic_actor(model)
    with atomic_path(out_path) as tmp:
        _export_to(actor, obs_size, tmp, world_config, model_path)
    return out_path


def _export_to(actor, obs_size: int, out_path: Path, world_config: dict, model_path: Path) -> None:
    import onnx
    import torch

    dummy = torch.zeros(1, obs_size, dtype=torch.float32)
    torch.onnx.export(
        actor,
        (dummy,),
        str(out_path),
        input_names=["obs"],
        output_names=["action"],
        dynamic_axes={"obs": {0: "batch"}, "action": {0: "batch"}},
        opset_version=17,
        dynamo=False,
    )
    m = lean_graph(onnx.load(str(out_path)))
    meta = {
        "asv.variant": str(world_config.get("variant", "unknown")),
        "asv.obs_size": str(obs_size),
        "asv.world_config": json.dumps(world_config),
        "asv.source_model": model_path.name,
    }
    for k, v in meta.items():
        entry = m.metadata_props.add()
        entry.key, entry.value = k, v
    onnx.save(m, str(out_path))


def lean_graph(model, check_batches: tuple[int, ...] = (1, 7, 64)):
    """``model`` without what cannot change its output: a ``Tanh`` of
    ``Expand(x, shape)`` reads ``x`` itself (SB3's squashed mode expands the
    mean to the shape of ``mean + 0 * std``, its own), then every node and
    initializer the outputs do not need is removed. The result is run against
    the original on random observations of each size in ``check_batches``;
    unless every action is bit-identical the original is returned unchanged."""
    import copy

    import onnxruntime as ort

    lean = copy.deepcopy(model)
    g = lean.graph
    producer = {o: n for n in g.node for o in n.output}
    for n in g.node:
        src = producer.get(n.input[0]) if n.op_type == "Tanh" else None
        if src is not None and src.op_type == "Expand":
            n.input[0] = src.input[0]
    need = {o.name for o in g.output}
    keep = []
    for n in reversed(list(g.node)):
        if any(o in need for o in n.output):
            keep.append(n)
            need.update(i for i in n.input if i)
    keep.reverse()
    if len(keep) == len(g.node):
        return model
    del g.node[:]
    g.node.extend(keep)
    inits = [t for t in g.initializer if t.name in need]
    del g.initializer[:]
    g.initializer.extend(inits)
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sessions = [ort.InferenceSession(m.SerializeToString(), opts, providers=["CPUExecutionProvider"]) for m in (model, lean)]
    inp = sessions[0].get_inputs()[0]
    rng = np.random.default_rng(0)
    for batch in check_batches:
        x = {inp.name: rng.normal(0.0, 2.0, (batch, int(inp.shape[1]))).astype(np.float32)}
        a, b = (s.run(None, x)[0] for s in sessions)
        if a.shape != b.shape or not np.array_equal(a, b):
            return model
    return lean


def max_abs_difference(model_path: str | Path, onnx_path: str | Path, n: int = 1000, seed: int = 0) -> float:
    """Largest |ONNX - SB3 (deterministic ``predict``)| over ``n`` random observations."""
    from companion.policy import OnnxPolicy

    model = load_model(model_path)
    obs = np.random.default_rng(seed).normal(0, 1, (n, model.observation_space.shape[0])).astype(np.float32)
    ref, _ = model.predict(obs, deterministic=True)  # SB3's own path, not the module exported
    got = OnnxPolicy(onnx_path)(obs[:, : actor_obs_size(model)])  # (critic-only inputs, if any, are last)
    return float(np.abs(got - ref).max())
