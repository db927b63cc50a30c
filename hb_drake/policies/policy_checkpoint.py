"""A loaded policy checkpoint (:class:`PolicyCheckpoint`): its metadata, the input
normalization, the action map and the MLP weights, with NumPy inference."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hb_drake.policies.mlp import MlpArch, build_torch_mlp, np_activation


@dataclass(frozen=True)
class PolicyCheckpoint:
    """A loaded checkpoint: metadata, normalization, action map and the MLP weights (NumPy).

    Inference is plain NumPy (a few small matrix-vector products: tens of microseconds on CPU,
    no torch import, no thread pool), see :meth:`act`. ``method`` is the training method that
    produced it (``hb_drake.policies.checkpoint.METHODS``; "" when the file does not say).
    """

    kind: str
    arch: MlpArch
    params: Mapping[str, np.ndarray]
    obs_names: tuple[str, ...]
    obs_mean: np.ndarray
    obs_std: np.ndarray
    action_scale: np.ndarray
    action_offset: np.ndarray
    joint_names: tuple[str, ...]
    policy_rate_hz: float
    physics_rate_hz: float
    latent_dim: int
    format_version: int
    method: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)
    path: str = ""

    def __post_init__(self):
        n = len(self.arch.layer_shapes()) // 2
        layers = [(np.ascontiguousarray(self.params[f"{2 * i}.weight"]),
                   self.params[f"{2 * i}.bias"]) for i in range(n)]  # fmt: skip
        object.__setattr__(self, "_layers", layers)
        object.__setattr__(self, "_act", np_activation(self.arch.activation))
        object.__setattr__(self, "_out_act", np_activation(self.arch.output_activation))
        object.__setattr__(self, "_inv_std", 1.0 / self.obs_std)

    def network(self, obs_normalized: np.ndarray) -> np.ndarray:
        """The raw network output for an already normalized input ((..., input_dim))."""
        x = np.asarray(obs_normalized, dtype=np.float64)
        layers = self._layers
        if x.ndim == 1:  # one observation (the runtime's case): matrix-vector products
            for W, b in layers[:-1]:
                x = self._act(W @ x + b)
            W, b = layers[-1]
            return self._out_act(W @ x + b)
        for W, b in layers[:-1]:
            x = self._act(x @ W.T + b)
        W, b = layers[-1]
        return self._out_act(x @ W.T + b)

    def raw_action(self, obs: np.ndarray) -> np.ndarray:
        """Network output for a raw observation (normalization applied here)."""
        return self.network((np.asarray(obs, dtype=np.float64) - self.obs_mean) * self._inv_std)

    def command(self, raw_action: np.ndarray) -> np.ndarray:
        """``action_offset + action_scale * raw_action`` (joint targets rad, or z)."""
        return self.action_offset + self.action_scale * raw_action

    def act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(raw action, command) for a raw observation."""
        a = self.raw_action(obs)
        return a, self.command(a)

    def torch_module(self):
        """The network as a torch ``nn.Sequential`` with these weights (for training/tests)."""
        import torch

        net = build_torch_mlp(self.arch)
        net.load_state_dict({k: torch.as_tensor(v, dtype=torch.float32)
                             for k, v in self.params.items()})  # fmt: skip
        return net
