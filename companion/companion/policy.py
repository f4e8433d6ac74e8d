"""The deployed policy: an ONNX file run with onnxruntime (no torch).

The file carries what the boat must agree with, as ONNX metadata:
``asv.variant``, ``asv.obs_size`` and ``asv.world_config`` (the simulator
settings it was trained with, JSON), so the companion can refuse a policy
whose observation does not match its belief settings.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


class PolicyError(ValueError):
    pass


LEGACY_WORLD_CONFIG = {
    "gradient_scale": 1.0,
    "gradient_reference": "reading",
    "belief": {"lengthscale_m": 3.0, "extrapolation_step_m": 2.0, "extrapolation_baseline_m": 0.0},
}
"""What a policy exported before a setting existed was trained with, where
its metadata does not name it (the defaults have changed since: the belief's
length-scale from 3 m to 1 m, the gradients' reference from the reading to
the belief's mean, the extrapolation's step from 2 m to 1.5 m and its
baseline from the previous reading to 0.3 m; docs/training.md "The belief's
features")."""


def trained_world_config(world_config: dict) -> dict:
    """A policy's ``asv.world_config`` with ``LEGACY_WORLD_CONFIG`` filled in where missing."""
    wc = dict(world_config)
    for key, value in LEGACY_WORLD_CONFIG.items():
        if isinstance(value, dict):
            wc[key] = {**value, **(wc.get(key) or {})}
        else:
            wc.setdefault(key, value)
    return wc


class OnnxPolicy:
    def __init__(self, path: str | Path, threads: int = 1):
        import onnxruntime as ort

        self.path = Path(path)
        if not self.path.is_file():
            raise PolicyError(f"{self.path}: policy file not found")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(str(self.path), sess_options=opts, providers=["CPUExecutionProvider"])
        except Exception as e:  # onnxruntime raises its own exception types
            raise PolicyError(f"{self.path}: not a loadable ONNX model ({e})") from e
        meta = self.session.get_modelmeta().custom_metadata_map
        inp = self.session.get_inputs()[0]
        self.input_name = inp.name
        self.obs_size = int(inp.shape[1]) if isinstance(inp.shape[1], int) else int(meta.get("asv.obs_size", -1))
        self.variant = meta.get("asv.variant")
        self.world_config = trained_world_config(json.loads(meta["asv.world_config"])) if "asv.world_config" in meta else None
        self.metadata = dict(meta)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (N, 2) in [-1, 1] for observations (N, obs_size)."""
        obs = np.asarray(obs, dtype=np.float32)
        if obs.ndim == 1:
            obs = obs[None]
        if obs.shape[1] != self.obs_size:
            raise PolicyError(f"{self.path}: expects observations of size {self.obs_size}, got {obs.shape[1]}")
        return self.session.run(None, {self.input_name: obs})[0]
