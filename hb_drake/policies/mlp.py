"""The network of a policy checkpoint: an ``rsl_rl.modules.MLP``-shaped multilayer perceptron.

:class:`MlpArch` describes it (and the state-dict keys and shapes it has), :func:`np_activation`
gives NumPy versions of rsl-rl's activations for the runtime's torch-free inference, and
:func:`build_torch_mlp` builds the same network in torch (training, tests).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hb_drake.policies.checkpoint_errors import CheckpointError

ACTIVATIONS = ("elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu",
               "swish", "mish", "identity")  # fmt: skip


@dataclass(frozen=True)
class MlpArch:
    """Architecture of an ``rsl_rl.modules.MLP``-shaped network."""

    input_dim: int
    output_dim: int
    hidden_dims: tuple[int, ...]
    activation: str = "elu"
    output_activation: str = "identity"

    def as_dict(self) -> dict:
        return {"input_dim": self.input_dim, "output_dim": self.output_dim,
                "hidden_dims": list(self.hidden_dims), "activation": self.activation,
                "output_activation": self.output_activation}  # fmt: skip

    @staticmethod
    def from_dict(d: Mapping) -> MlpArch:
        allowed = {"input_dim", "output_dim", "hidden_dims", "activation", "output_activation"}
        unknown = sorted(set(d) - allowed)
        if unknown:
            raise CheckpointError(f"arch: unknown key(s) {unknown}; allowed {sorted(allowed)}")
        missing = sorted({"input_dim", "output_dim", "hidden_dims"} - set(d))
        if missing:
            raise CheckpointError(f"arch: missing key(s) {missing}")
        out_act = d.get("output_activation") or "identity"  # None (rsl-rl's default) = linear
        arch = MlpArch(int(d["input_dim"]), int(d["output_dim"]),
                       tuple(int(h) for h in d["hidden_dims"]), str(d.get("activation", "elu")),
                       str(out_act))  # fmt: skip
        arch.validate()
        return arch

    def validate(self) -> None:
        if self.input_dim < 1 or self.output_dim < 1 or any(h < 1 for h in self.hidden_dims):
            raise CheckpointError(f"arch: dimensions must be >= 1, got {self.as_dict()}")
        if not self.hidden_dims:
            raise CheckpointError("arch: at least one hidden layer (as rsl_rl.modules.MLP)")
        for name in (self.activation, self.output_activation):
            if name.lower() not in ACTIVATIONS:
                raise CheckpointError(f"arch: unknown activation {name!r}; allowed {ACTIVATIONS}")

    def layer_shapes(self) -> list[tuple[str, tuple[int, ...]]]:
        """(state_dict key, shape) of every parameter, in rsl_rl.modules.MLP's layout."""
        dims = [self.input_dim, *self.hidden_dims, self.output_dim]
        out = []
        for i in range(len(dims) - 1):
            idx = 2 * i  # Linear layers sit at even indices, activations between them
            out.append((f"{idx}.weight", (dims[i + 1], dims[i])))
            out.append((f"{idx}.bias", (dims[i + 1],)))
        return out


def np_activation(name: str):
    """NumPy versions of rsl-rl's activations (same definitions as torch's modules)."""
    name = name.lower()
    if name in ("elu", "crelu"):  # CELU with alpha=1 equals ELU
        return lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0.0)))
    if name == "selu":
        a, s = 1.6732632423543772, 1.0507009873554805
        return lambda x: s * np.where(x > 0, x, a * np.expm1(np.minimum(x, 0.0)))
    if name == "relu":
        return lambda x: np.maximum(x, 0.0)
    if name == "lrelu":
        return lambda x: np.where(x > 0, x, 0.01 * x)
    if name == "tanh":
        return np.tanh
    if name == "sigmoid":
        return lambda x: 0.5 * (1.0 + np.tanh(0.5 * x))
    if name == "softplus":
        return lambda x: np.logaddexp(0.0, x)
    if name == "gelu":
        from scipy.special import erf

        return lambda x: 0.5 * x * (1.0 + erf(x / math.sqrt(2.0)))
    if name == "swish":
        return lambda x: x * 0.5 * (1.0 + np.tanh(0.5 * x))
    if name == "mish":
        return lambda x: x * np.tanh(np.logaddexp(0.0, x))
    if name == "identity":
        return lambda x: x
    raise CheckpointError(f"unknown activation {name!r}")


def build_torch_mlp(arch: MlpArch | Mapping):
    """A torch ``nn.Sequential`` with rsl_rl.modules.MLP's layout (same state_dict keys)."""
    import torch.nn as nn

    arch = arch if isinstance(arch, MlpArch) else MlpArch.from_dict(arch)
    acts = {"elu": nn.ELU, "selu": nn.SELU, "relu": nn.ReLU, "crelu": nn.CELU,
            "lrelu": nn.LeakyReLU, "tanh": nn.Tanh, "sigmoid": nn.Sigmoid,
            "softplus": nn.Softplus, "gelu": nn.GELU, "swish": nn.SiLU, "mish": nn.Mish,
            "identity": nn.Identity}  # fmt: skip
    dims = [arch.input_dim, *arch.hidden_dims, arch.output_dim]
    layers = []
    for i in range(len(dims) - 1):
        layers.append(nn.Linear(dims[i], dims[i + 1]))
        if i < len(dims) - 2:
            layers.append(acts[arch.activation.lower()]())
    if arch.output_activation.lower() != "identity":
        layers.append(acts[arch.output_activation.lower()]())
    return nn.Sequential(*layers)

