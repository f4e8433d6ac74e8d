"""Several exported policies as one ONNX file: their deterministic actions averaged.

SAC's policy moves between evaluations and between seeds by more than most
changes of recipe (docs/training.md, "Choosing the snapshot"); averaging the
actions of networks trained apart smooths out what each got wrong alone.
The file is an ordinary policy for the companion and ``evaluate``: one input
``obs``, one output ``action``, and the metadata of the member whose
observation holds every other member's (``gp_plane``'s frame is ``gp``'s
plus the plane's four slopes, so the two combine; each member reads its own
columns through a ``Gather``).

Members must agree on everything the boat computes for them: the belief,
the depth limit (it scales the depths), the decision step, the probes,
the stacked frames, the source of the gradients and, where both have one,
the readings' plane. Their training worlds (randomization, rewards) may
differ; ``asv.ensemble`` in the metadata lists them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

AGREE = ("dt_s", "probe_distance_m", "gradient_scale", "gradient_reference", "belief")
"""World-config entries every member must share with the one whose observation
it reads (and the task's depth limit, which scales the depth features)."""


def world_config_of(meta: dict, path: Path) -> dict:
    """The full world config (every default filled in) an exported policy's metadata carries."""
    from ..sim.config import WorldConfig

    if "asv.world_config" not in meta:
        raise ValueError(f"{path}: no asv.world_config metadata (export it with `python -m training export`)")
    from companion.policy import trained_world_config

    return WorldConfig.from_any(trained_world_config(json.loads(meta["asv.world_config"]))).to_dict()


def member_columns(base: dict, member: dict) -> np.ndarray:
    """Where each input of ``member``'s observation sits in ``base``'s
    (both world configs as ``WorldConfig.to_dict`` gives them); ValueError
    where the member sees something the base's observation does not hold."""
    from companion.observation import observation_config_of

    bo = observation_config_of(base, base["task"]["depth_limit_m"])
    mo = observation_config_of(member, member["task"]["depth_limit_m"])
    problems = [f"{k} differs ({member[k]!r} against {base[k]!r})" for k in AGREE if member[k] != base[k]]
    if mo.depth_limit_m != bo.depth_limit_m:
        problems.append(f"its depth limit is {mo.depth_limit_m} m, the other's {bo.depth_limit_m} m")
    if mo.lags != bo.lags:
        problems.append(f"its frames are {list(mo.lags)} steps back, the other's {list(bo.lags)}")
    if mo.spec.gradients not in (None, bo.spec.gradients):
        problems.append(f"its gradients come from {mo.spec.gradients!r}, the other's from {bo.spec.gradients!r}")
    if mo.spec.extrapolation != bo.spec.extrapolation and mo.spec.gradients is not None:
        problems.append("one extrapolates the belief's gradients and the other does not")
    if mo.spec.plane and bo.spec.plane and member["plane"] != base["plane"]:
        problems.append(f"plane differs ({member['plane']!r} against {base['plane']!r})")
    missing = [n for n in mo.feature_names if n not in bo.feature_names]
    if missing:
        problems.append(f"the {bo.variant!r} observation has no {', '.join(missing)}")
    if problems:
        raise ValueError(f"variant {mo.variant!r} cannot share an observation with {bo.variant!r}: " + "; ".join(problems))
    where = [bo.feature_names.index(n) for n in mo.feature_names]
    return np.array([f * bo.frame_size + j for f in range(bo.n_frames) for j in where], dtype=np.int64)


def ensemble_onnx(members: list[str | Path], out_path: str | Path) -> Path:
    """One ONNX policy whose action is the mean of ``members``' actions.

    The observation is that of the member with the most inputs (the first of
    equals); every other member must read a subset of it (``member_columns``)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    paths = [Path(p) for p in members]
    if len(paths) < 2:
        raise ValueError("an ensemble needs at least two policies")
    for p in paths:
        if not p.is_file():
            raise FileNotFoundError(f"{p}: no such policy")
    from .export import lean_graph

    models = [lean_graph(onnx.load(str(p))) for p in paths]
    metas = [{e.key: e.value for e in m.metadata_props} for m in models]
    configs = [world_config_of(meta, p) for meta, p in zip(metas, paths)]
    sizes = [int(meta.get("asv.obs_size", -1)) for meta in metas]
    b = int(np.argmax(sizes))
    nodes, inits, outs = [], [], []
    for k, (m, cfg, size, path) in enumerate(zip(models, configs, sizes, paths)):
        cols = member_columns(configs[b], cfg)
        if len(cols) != size:
            raise ValueError(f"{path}: asv.obs_size is {size}, but its variant {cfg['variant']!r} builds {len(cols)} inputs")
        if len(m.graph.input) != 1 or len(m.graph.output) != 1:
            raise ValueError(f"{path}: expected one input and one output, found {len(m.graph.input)} and {len(m.graph.output)}")
        g = onnx.compose.add_prefix(m, f"m{k}_").graph
        if k == b:
            nodes.append(helper.make_node("Identity", ["obs"], [g.input[0].name]))
        else:
            inits.append(numpy_helper.from_array(cols, f"m{k}_columns"))
            nodes.append(helper.make_node("Gather", ["obs", f"m{k}_columns"], [g.input[0].name], axis=1))
        nodes.extend(g.node)
        inits.extend(g.initializer)
        outs.append(g.output[0].name)
    nodes.append(helper.make_node("Mean", outs, ["action"]))
    graph = helper.make_graph(
        nodes, "ensemble",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", sizes[b]])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", 2])],
        initializer=inits,
    )
    opset = max(o.version for m in models for o in m.opset_import if o.domain in ("", "ai.onnx"))
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", opset)])
    model.ir_version = max(m.ir_version for m in models)
    meta = dict(metas[b])
    meta["asv.source_model"] = f"ensemble of {len(paths)}"
    meta["asv.ensemble"] = json.dumps([{"file": p.name, "variant": c["variant"], "source_model": mm.get("asv.source_model")} for p, c, mm in zip(paths, configs, metas)])
    for key, value in meta.items():
        model.metadata_props.add(key=key, value=value)
    onnx.checker.check_model(model)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    from companion.atomic import atomic_path

    with atomic_path(out) as tmp:
        onnx.save(model, str(tmp))
    return out
