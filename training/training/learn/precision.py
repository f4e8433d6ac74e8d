"""The hidden layers' matrix products in bfloat16 (``TrainConfig.matmul_dtype``).

SAC's gradient steps, not the simulator, bound a run here ("Cost" in
docs/training.md): about 18 ms a step with 2 x 256 networks on one core, two
thirds of it in the linear layers' forward and backward products. On a CPU with
AVX512-BF16 (or AMX) those products run about 1.7 times as fast in bfloat16.

Only the hidden layers change: each ``nn.Linear`` of an ``nn.Sequential``
that an activation follows multiplies its bfloat16-rounded input by its
bfloat16-rounded weights and hands on float32. The weights themselves, Adam's
state, the output layers (the critics' Q-values, the actor's mean and log-std),
the losses, the log-probabilities and the target networks' Polyak averaging
stay float32, so a Q-value keeps float32's resolution. The layer keeps its
class's parameters and ``state_dict`` keys: a saved model loads into plain
float32 networks, and the exported ONNX policy is float32.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

DTYPES = ("float32", "bfloat16")


class BF16Linear(nn.Linear):
    """An ``nn.Linear`` whose product runs in bfloat16 and returns float32."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        bf = torch.bfloat16
        return F.linear(x.to(bf), self.weight.to(bf), None if self.bias is None else self.bias.to(bf)).float()


def bf16_supported() -> bool:
    """Whether this CPU multiplies bfloat16 in hardware (elsewhere torch emulates it, slowly)."""
    cpu = torch.cpu
    return bool(getattr(cpu, "_is_avx512_bf16_supported", lambda: False)() or getattr(cpu, "_is_amx_tile_supported", lambda: False)())


def hidden_layers(module: nn.Module) -> list[nn.Linear]:
    """The ``nn.Linear`` layers of ``module``'s ``nn.Sequential``s that an activation follows."""
    out = []
    for seq in module.modules():
        if not isinstance(seq, nn.Sequential):
            continue
        layers = list(seq)
        for i, layer in enumerate(layers[:-1]):
            if type(layer) in (nn.Linear, BF16Linear) and not isinstance(layers[i + 1], nn.Linear):
                out.append(layer)
    return out


def set_matmul_dtype(policy: nn.Module, dtype: str) -> int:
    """Switch ``policy``'s hidden layers to ``dtype`` ("float32" or "bfloat16"); the number switched.

    Raises ValueError for another dtype, and for bfloat16 on a CPU without it in hardware."""
    if dtype not in DTYPES:
        raise ValueError(f"matmul_dtype must be one of {', '.join(DTYPES)}, not {dtype!r}")
    if dtype == "bfloat16" and not bf16_supported():
        raise ValueError("matmul_dtype: bfloat16 needs a CPU with AVX512-BF16 or AMX (torch would emulate it, slower than float32); use float32")
    cls = BF16Linear if dtype == "bfloat16" else nn.Linear
    layers = hidden_layers(policy)
    for layer in layers:
        layer.__class__ = cls
    return len(layers)


def set_model_matmul_dtype(model, dtype: str) -> int:
    """``set_matmul_dtype`` for every network of an SB3 ``model``: its policy and any
    network it keeps beside the policy (SAC-Lagrangian's cost critic and its target);
    the number of hidden layers switched, each counted once."""
    nets = [model.policy] + [m for m in vars(model).values() if isinstance(m, nn.Module) and m is not model.policy]
    layers = {id(layer) for net in nets for layer in hidden_layers(net)}
    for net in nets:
        set_matmul_dtype(net, dtype)
    return len(layers)
