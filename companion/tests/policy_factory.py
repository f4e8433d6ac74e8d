"""A small ONNX policy for tests (onnx only, no torch)."""

import json

import numpy as np


def make_policy(path, variant="gp", n_frames=4, obs_size=None, seed=0, frame_stride=1, frame_lags=(), belief=None, world_extra=None):
    """A small deterministic ONNX policy (tanh of a linear map) with the metadata
    `python -m training export` writes (`belief`: its world's belief settings);
    built with onnx alone (no torch)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    from companion.observation import ObservationConfig

    size = obs_size or ObservationConfig(variant=variant, n_frames=n_frames, frame_stride=frame_stride, frame_lags=tuple(frame_lags)).size
    rng = np.random.default_rng(seed)
    w = numpy_helper.from_array((rng.normal(0, 0.3, (size, 2))).astype(np.float32), "w")
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["obs", "w"], ["z"]), helper.make_node("Tanh", ["z"], ["action"])],
        "policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", size])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", 2])],
        [w],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    wc = {"variant": variant, "n_frames": n_frames, "frame_stride": frame_stride, "frame_lags": list(frame_lags)}
    if belief is not None:
        wc["belief"] = belief
    wc.update(world_extra or {})  # more of the training world's settings, e.g. {"plane": {...}}
    for k, v in {"asv.variant": variant, "asv.obs_size": str(size), "asv.world_config": json.dumps(wc)}.items():
        e = model.metadata_props.add()
        e.key, e.value = k, v
    onnx.save(model, str(path))
    return path
