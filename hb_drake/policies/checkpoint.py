"""THE policy checkpoint format: what ``training/`` exports and the Drake policy systems load.

A checkpoint is one ``.npz`` file (a zip of arrays, read with ``allow_pickle=False``, so loading
runs no code and needs no torch) holding:

- ``meta.json`` (a 0-d string array): ``format`` (= ``"hb_drake.policy_checkpoint"``),
  ``format_version``, ``kind`` (``"low_level"`` | ``"planner"`` | ``"skill_encoder"``), ``arch``
  (``input_dim``, ``output_dim``, ``hidden_dims``, ``activation``, ``output_activation``; the
  activation names of ``rsl_rl.utils.resolve_nn_activation``), ``obs_names`` (one name per input
  element, see :mod:`hb_drake.policies.observation_terms`), ``joint_names``, ``policy_rate_hz``,
  ``physics_rate_hz``, ``latent_dim``, ``param_names`` and ``extra`` (any JSON mapping);
- ``obs_mean``, ``obs_std`` (input_dim,): the network sees ``(obs - obs_mean) / obs_std``
  (export rsl-rl's ``EmpiricalNormalization`` as ``std + eps``);
- ``action_scale``, ``action_offset`` (output_dim,): the command is
  ``action_offset + action_scale * network(obs_normalized)`` (joint targets in rad for a
  low-level policy, with the offset usually the home posture; z for a planner, scale 1 offset 0);
- ``param/<name>``: the MLP's state_dict laid out as ``rsl_rl.modules.MLP`` (an
  ``nn.Sequential`` of Linear, activation, ..., Linear[, output activation]; keys ``0.weight``,
  ``0.bias``, ``2.weight``, ...). A common prefix (``actor.``, ``mlp.``) is stripped on save.

Files are written atomically (a temporary file in the same directory, then ``os.replace``), so a
reader never sees half a checkpoint. :func:`load_policy_checkpoint` checks the file's own
consistency (shapes, finite values, ``obs_std > 0``) and, given ``expected``, refuses a
checkpoint whose kind, format version, joint order, rates, observation layout or dimensions
differ, with a :class:`CheckpointMismatch` that lists every difference.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hb_drake.atomic_file import atomic_write

FORMAT_NAME = "hb_drake.policy_checkpoint"
FORMAT_VERSION = 1
SUPPORTED_VERSIONS = (1,)
KINDS = ("low_level", "planner", "skill_encoder")
ACTIVATIONS = ("elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu",
               "swish", "mish", "identity")  # fmt: skip


class CheckpointError(ValueError):
    """The file is not a readable, self-consistent hb_drake policy checkpoint."""


class CheckpointMismatch(CheckpointError):
    """The checkpoint is valid but does not fit what the caller runs (see ``differences``)."""

    def __init__(self, path: str | Path, differences: Sequence[str]):
        self.path = str(path)
        self.differences = tuple(differences)
        lines = "\n  - ".join(self.differences)
        super().__init__(f"{path}: checkpoint refused, it does not match this runtime:"
                         f"\n  - {lines}")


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


def _np_activation(name: str):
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


@dataclass(frozen=True)
class PolicyCheckpoint:
    """A loaded checkpoint: metadata, normalization, action map and the MLP weights (NumPy).

    Inference is plain NumPy (a few small matrix-vector products: tens of microseconds on CPU,
    no torch import, no thread pool), see :meth:`act`.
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
    extra: Mapping[str, Any] = field(default_factory=dict)
    format_version: int = FORMAT_VERSION
    path: str = ""

    def __post_init__(self):
        n = len(self.arch.layer_shapes()) // 2
        layers = [(np.ascontiguousarray(self.params[f"{2 * i}.weight"]),
                   self.params[f"{2 * i}.bias"]) for i in range(n)]  # fmt: skip
        object.__setattr__(self, "_layers", layers)
        object.__setattr__(self, "_act", _np_activation(self.arch.activation))
        object.__setattr__(self, "_out_act", _np_activation(self.arch.output_activation))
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


def _to_numpy(x) -> np.ndarray:
    if hasattr(x, "detach"):  # torch tensor
        x = x.detach().cpu().numpy()
    return np.asarray(x, dtype=np.float64)


def _strip_prefix(state: Mapping[str, Any]) -> dict[str, Any]:
    keys = list(state)
    if keys and all(k.split(".")[0].isdigit() for k in keys):
        return dict(state)
    prefix = os.path.commonprefix(keys)
    prefix = prefix[: prefix.rfind(".") + 1] if "." in prefix else ""
    return {k[len(prefix):]: v for k, v in state.items()}


def _vector(name: str, x, n: int) -> np.ndarray:
    arr = _to_numpy(x)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = arr.reshape(-1)
    if arr.shape != (n,):
        raise CheckpointError(f"{name}: expected {n} values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise CheckpointError(f"{name}: contains non-finite values")
    return arr


def _check_consistency(ck: dict) -> None:
    """Raise CheckpointError when the pieces of a checkpoint do not fit each other."""
    arch: MlpArch = ck["arch"]
    if ck["kind"] not in KINDS:
        raise CheckpointError(f"kind {ck['kind']!r} is not one of {KINDS}")
    expected = dict(arch.layer_shapes())
    params = ck["params"]
    missing = sorted(set(expected) - set(params))
    unknown = sorted(set(params) - set(expected))
    if missing or unknown:
        raise CheckpointError(f"network parameters do not match arch {arch.as_dict()}: "
                              f"missing {missing}, unexpected {unknown} (layout: rsl_rl.modules."
                              f"MLP, keys '0.weight', '0.bias', '2.weight', ...)")  # fmt: skip
    for k, shape in expected.items():
        if tuple(params[k].shape) != shape:
            raise CheckpointError(f"parameter {k}: shape {tuple(params[k].shape)}, arch needs "
                                  f"{shape}")  # fmt: skip
        if not np.all(np.isfinite(params[k])):
            raise CheckpointError(f"parameter {k}: contains non-finite values")
    if len(ck["obs_names"]) != arch.input_dim:
        raise CheckpointError(f"obs_names has {len(ck['obs_names'])} names, arch.input_dim is "
                              f"{arch.input_dim}")  # fmt: skip
    dup = sorted({n for n in ck["obs_names"] if ck["obs_names"].count(n) > 1})
    if dup:
        raise CheckpointError(f"obs_names repeats {dup[:5]}")
    if np.any(ck["obs_std"] <= 0):
        raise CheckpointError(f"obs_std must be > 0 (export std + eps), got min "
                              f"{float(np.min(ck['obs_std']))}")  # fmt: skip
    for name in ("policy_rate_hz", "physics_rate_hz"):
        if not (math.isfinite(ck[name]) and ck[name] > 0):
            raise CheckpointError(f"{name} must be a positive number, got {ck[name]}")
    if ck["kind"] == "planner" and arch.output_dim != ck["latent_dim"]:
        raise CheckpointError(f"planner: output_dim {arch.output_dim} != latent_dim "
                              f"{ck['latent_dim']}")  # fmt: skip
    if ck["kind"] == "low_level" and arch.output_dim != len(ck["joint_names"]):
        raise CheckpointError(f"low_level: output_dim {arch.output_dim} != "
                              f"{len(ck['joint_names'])} joints")  # fmt: skip


def save_policy_checkpoint(path: str | Path, *, kind: str, network, obs_names: Sequence[str],
                           obs_mean, obs_std, action_scale, action_offset,
                           joint_names: Sequence[str], policy_rate_hz: float,
                           physics_rate_hz: float, latent_dim: int, arch=None,
                           extra: Mapping | None = None) -> Path:  # fmt: skip
    """Write a policy checkpoint atomically; returns the path.

    Args:
        path: destination file (conventionally ``*.npz``; the name is used as given).
        kind: ``"low_level"``, ``"planner"`` or ``"skill_encoder"``.
        network: a mapping ``{"arch": {...}, "state_dict": {...}}``, or a torch ``nn.Module``
            (rsl_rl.modules.MLP layout) together with ``arch=``.
        obs_names: one name per network input (:mod:`hb_drake.policies.observation_terms`).
        obs_mean, obs_std: input normalization, (input_dim,) (std already includes any eps).
        action_scale, action_offset: command = offset + scale * output; scalars broadcast.
        joint_names: the joint order of every 29-vector (``hb_drake.models.JOINT_NAMES``).
        policy_rate_hz, physics_rate_hz: the rates the policy was trained at (Hz).
        latent_dim: dimension of the skill latent z.
        arch: the architecture mapping when ``network`` is a module.
        extra: any JSON-serializable mapping (training config, git hash, ...).
    """
    if isinstance(network, Mapping):
        if "state_dict" not in network or ("arch" not in network and arch is None):
            raise CheckpointError("network mapping needs keys 'arch' and 'state_dict'")
        arch = network.get("arch", arch)
        state = network["state_dict"]
    else:
        if arch is None:
            raise CheckpointError("pass arch= (input_dim, output_dim, hidden_dims, activation, "
                                  "output_activation) with a torch module")  # fmt: skip
        state = network.state_dict()
    arch = arch if isinstance(arch, MlpArch) else MlpArch.from_dict(arch)
    params = {k: _to_numpy(v) for k, v in _strip_prefix(state).items()}
    ck = {
        "kind": str(kind), "arch": arch, "params": params,
        "obs_names": [str(n) for n in obs_names],
        "obs_mean": _vector("obs_mean", obs_mean, arch.input_dim),
        "obs_std": _vector("obs_std", obs_std, arch.input_dim),
        "action_scale": _vector("action_scale", action_scale, arch.output_dim),
        "action_offset": _vector("action_offset", action_offset, arch.output_dim),
        "joint_names": [str(n) for n in joint_names],
        "policy_rate_hz": float(policy_rate_hz), "physics_rate_hz": float(physics_rate_hz),
        "latent_dim": int(latent_dim),
    }  # fmt: skip
    _check_consistency(ck)
    meta = {
        "format": FORMAT_NAME, "format_version": FORMAT_VERSION, "kind": ck["kind"],
        "arch": arch.as_dict(), "obs_names": ck["obs_names"], "joint_names": ck["joint_names"],
        "policy_rate_hz": ck["policy_rate_hz"], "physics_rate_hz": ck["physics_rate_hz"],
        "latent_dim": ck["latent_dim"], "param_names": sorted(params),
        "extra": dict(extra or {}),
    }  # fmt: skip
    try:
        meta_json = json.dumps(meta, sort_keys=True)
    except TypeError as e:
        raise CheckpointError(f"extra must be JSON-serializable: {e}") from e
    arrays = {"meta.json": np.array(meta_json),
              **{n: ck[n] for n in ("obs_mean", "obs_std", "action_scale", "action_offset")},
              **{f"param/{k}": v for k, v in params.items()}}  # fmt: skip
    path = Path(path)
    with atomic_write(path) as f:
        np.savez(f, **arrays)
    return path


@dataclass(frozen=True)
class ExpectedCheckpoint:
    """What a runtime needs from a checkpoint; ``None`` fields are not checked."""

    kind: str | None = None
    joint_names: Sequence[str] | None = None
    policy_rate_hz: float | None = None
    physics_rate_hz: float | None = None
    obs_names: Sequence[str] | None = None
    input_dim: int | None = None
    output_dim: int | None = None
    latent_dim: int | None = None


def _sequence_difference(what: str, got: Sequence[str], want: Sequence[str]) -> str | None:
    got, want = list(got), list(want)
    if got == want:
        return None
    missing = [n for n in want if n not in got]
    extra = [n for n in got if n not in want]
    parts = [f"{what} differs: checkpoint has {len(got)} entries, runtime expects {len(want)}"]
    if missing:
        parts.append(f"missing from checkpoint {missing[:6]}{' ...' if len(missing) > 6 else ''}")
    if extra:
        parts.append(f"not in runtime {extra[:6]}{' ...' if len(extra) > 6 else ''}")
    if not missing and not extra:
        i = next(i for i, (a, b) in enumerate(zip(got, want)) if a != b)
        parts.append(f"same names, different order: first difference at index {i} "
                     f"(checkpoint {got[i]!r}, runtime {want[i]!r})")  # fmt: skip
    return "; ".join(parts)


def check_expected(ck: PolicyCheckpoint, expected: ExpectedCheckpoint | Mapping) -> list[str]:
    """Every way ``ck`` differs from ``expected`` (empty list when it fits)."""
    if isinstance(expected, Mapping):
        expected = ExpectedCheckpoint(**expected)
    diffs = []
    if expected.kind is not None and ck.kind != expected.kind:
        diffs.append(f"kind: checkpoint is {ck.kind!r}, runtime needs {expected.kind!r}")
    for name in ("policy_rate_hz", "physics_rate_hz"):
        want = getattr(expected, name)
        if want is not None and not math.isclose(getattr(ck, name), want, rel_tol=1e-9):
            diffs.append(f"{name}: checkpoint {getattr(ck, name)} Hz, runtime {want} Hz")
    for name, got in (("input_dim", ck.arch.input_dim), ("output_dim", ck.arch.output_dim),
                      ("latent_dim", ck.latent_dim)):  # fmt: skip
        want = getattr(expected, name)
        if want is not None and got != want:
            diffs.append(f"{name}: checkpoint {got}, runtime {want}")
    if expected.joint_names is not None:
        d = _sequence_difference("joint order", ck.joint_names, expected.joint_names)
        if d:
            diffs.append(d)
    if expected.obs_names is not None:
        d = _sequence_difference("observation layout", ck.obs_names, expected.obs_names)
        if d:
            diffs.append(d)
    return diffs


def load_policy_checkpoint(path: str | Path,
                           expected: ExpectedCheckpoint | Mapping | None = None
                           ) -> PolicyCheckpoint:  # fmt: skip
    """Read and check a checkpoint.

    Raises:
        CheckpointError: the file is missing, not a checkpoint, of an unsupported format
            version, or internally inconsistent.
        CheckpointMismatch: it is valid but differs from ``expected`` (all differences listed).
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint file not found")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise CheckpointError(f"{path}: not an hb_drake policy checkpoint ({e})") from e
    if "meta.json" not in data:
        raise CheckpointError(f"{path}: not an hb_drake policy checkpoint (no meta.json entry)")
    try:
        meta = json.loads(str(data["meta.json"]))
    except json.JSONDecodeError as e:
        raise CheckpointError(f"{path}: meta.json is not valid JSON ({e})") from e
    if meta.get("format") != FORMAT_NAME:
        raise CheckpointError(f"{path}: format {meta.get('format')!r}, expected {FORMAT_NAME!r}")
    version = meta.get("format_version")
    if version not in SUPPORTED_VERSIONS:
        raise CheckpointMismatch(path, [f"format_version: checkpoint {version}, this runtime "
                                        f"reads {list(SUPPORTED_VERSIONS)}"])  # fmt: skip
    try:
        arch = MlpArch.from_dict(meta["arch"])
        params = {k: data[f"param/{k}"].astype(np.float64) for k in meta["param_names"]}
        ck = {
            "kind": meta["kind"], "arch": arch, "params": params,
            "obs_names": list(meta["obs_names"]), "joint_names": list(meta["joint_names"]),
            "obs_mean": _vector("obs_mean", data["obs_mean"], arch.input_dim),
            "obs_std": _vector("obs_std", data["obs_std"], arch.input_dim),
            "action_scale": _vector("action_scale", data["action_scale"], arch.output_dim),
            "action_offset": _vector("action_offset", data["action_offset"], arch.output_dim),
            "policy_rate_hz": float(meta["policy_rate_hz"]),
            "physics_rate_hz": float(meta["physics_rate_hz"]),
            "latent_dim": int(meta["latent_dim"]),
        }  # fmt: skip
        _check_consistency(ck)
    except KeyError as e:
        raise CheckpointError(f"{path}: checkpoint lacks entry {e}") from e
    except CheckpointError as e:
        raise CheckpointError(f"{path}: {e}") from None
    out = PolicyCheckpoint(
        kind=ck["kind"], arch=arch, params=params, obs_names=tuple(ck["obs_names"]),
        obs_mean=ck["obs_mean"], obs_std=ck["obs_std"], action_scale=ck["action_scale"],
        action_offset=ck["action_offset"], joint_names=tuple(ck["joint_names"]),
        policy_rate_hz=ck["policy_rate_hz"], physics_rate_hz=ck["physics_rate_hz"],
        latent_dim=ck["latent_dim"], extra=meta.get("extra", {}), format_version=version,
        path=str(path))  # fmt: skip
    if expected is not None:
        diffs = check_expected(out, expected)
        if diffs:
            raise CheckpointMismatch(path, diffs)
    return out
