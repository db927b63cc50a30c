"""THE policy checkpoint format: what ``training/`` exports and the Drake policy systems load.

A checkpoint is one ``.npz`` file (a zip of arrays, read with ``allow_pickle=False``, so loading
runs no code and needs no torch) holding:

- ``meta.json`` (a 0-d string array): ``format`` (= ``"hb_drake.policy_checkpoint"``),
  ``format_version``, ``kind`` (``"low_level"`` | ``"planner"`` | ``"skill_encoder"`` |
  ``"joint_policy"``), ``method`` (the training method that wrote it, a key of
  :data:`METHOD_KINDS`, or ``""``), ``arch``
  (``input_dim``, ``output_dim``, ``hidden_dims``, ``activation``, ``output_activation``; the
  activation names of ``rsl_rl.utils.resolve_nn_activation``), ``obs_names`` (one name per input
  element, see :mod:`hb_drake.policies.observation_terms`), ``joint_names``, ``policy_rate_hz``,
  ``physics_rate_hz``, ``latent_dim`` (0 for a joint policy, which reads no z), ``param_names``
  and ``extra`` (any JSON mapping);
- ``obs_mean``, ``obs_std`` (input_dim,): the network sees ``(obs - obs_mean) / obs_std``
  (export rsl-rl's ``EmpiricalNormalization`` as ``std + eps``);
- ``action_scale``, ``action_offset`` (output_dim,): the command is
  ``action_offset + action_scale * network(obs_normalized)`` (joint targets in rad for a
  low-level or joint policy, with the offset usually the home posture; z for a planner, scale 1
  offset 0);
- ``param/<name>``: the MLP's state_dict laid out as ``rsl_rl.modules.MLP`` (an
  ``nn.Sequential`` of Linear, activation, ..., Linear[, output activation]; keys ``0.weight``,
  ``0.bias``, ``2.weight``, ...). A common prefix (``actor.``, ``mlp.``) is stripped on save.

Kinds: ``low_level`` (z + robot context -> joint targets), ``planner`` (planner observation +
robot state -> z), ``skill_encoder`` (Stage 1's encoder, not run by the Drake runtime) and
``joint_policy`` (the joint-space baselines direct-ppo and AMP: planner observation + robot state
+ last action -> joint targets, in the layout of
:data:`hb_drake.policies.observation_layouts.JOINT_POLICY_GROUPS`). Version 1 files (no
``joint_policy`` kind, no top-level ``method``) are read with the method of ``extra["method"]``.

The pieces live in :mod:`~hb_drake.policies.mlp` (the network), :mod:`~hb_drake.policies.
policy_checkpoint` (the loaded object), :mod:`~hb_drake.policies.checkpoint_expected` (the
runtime's expectations) and :mod:`~hb_drake.policies.checkpoint_errors`; this module reads and
writes the file and re-exports their public names.

Files are written atomically (a temporary file in the same directory, then ``os.replace``), so a
reader never sees half a checkpoint. :func:`load_policy_checkpoint` checks the file's own
consistency (shapes, finite values, ``obs_std > 0``) and, given ``expected``, refuses a
checkpoint whose kind, format version, joint order, rates, observation layout or dimensions
differ, with a :class:`CheckpointMismatch` that lists every difference.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.policies.checkpoint_errors import CheckpointError, CheckpointMismatch
from hb_drake.policies.checkpoint_expected import ExpectedCheckpoint, check_expected
from hb_drake.policies.mlp import ACTIVATIONS, MlpArch, build_torch_mlp
from hb_drake.policies.policy_checkpoint import PolicyCheckpoint

__all__ = ["ACTIVATIONS", "FORMAT_NAME", "FORMAT_VERSION", "KINDS", "METHODS", "METHOD_KINDS",
           "SUPPORTED_VERSIONS", "CheckpointError", "CheckpointMismatch", "ExpectedCheckpoint",
           "MlpArch", "PolicyCheckpoint", "build_torch_mlp", "check_expected", "file_sha256",
           "load_policy_checkpoint", "save_policy_checkpoint"]  # fmt: skip

FORMAT_NAME = "hb_drake.policy_checkpoint"
FORMAT_VERSION = 2
SUPPORTED_VERSIONS = (1, 2)  # 1: no kind "joint_policy", no top-level method
KINDS = ("low_level", "planner", "skill_encoder", "joint_policy")
# The training method that wrote a checkpoint, and the kinds that method exports.
METHOD_KINDS = {
    "stage1": ("low_level", "skill_encoder"), "planner": ("planner", "low_level"),
    "style": ("planner", "low_level"), "no-staging": ("planner", "low_level"),
    "direct-ppo": ("joint_policy",), "amp": ("joint_policy",),
}  # fmt: skip
METHODS = tuple(METHOD_KINDS)


def file_sha256(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes (how a planner names the low level it was trained over)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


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
    method = ck["method"]
    if method and method not in METHOD_KINDS:
        raise CheckpointError(f"method {method!r} is not one of {METHODS}")
    if method and ck["kind"] not in METHOD_KINDS[method]:
        raise CheckpointError(f"method {method!r} exports kinds {METHOD_KINDS[method]}, not "
                              f"{ck['kind']!r}")  # fmt: skip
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
    if ck["kind"] in ("low_level", "joint_policy") and arch.output_dim != len(ck["joint_names"]):
        raise CheckpointError(f"{ck['kind']}: output_dim {arch.output_dim} != "
                              f"{len(ck['joint_names'])} joints")  # fmt: skip
    if ck["kind"] == "joint_policy" and ck["latent_dim"] != 0:
        raise CheckpointError(f"joint_policy: latent_dim must be 0 (it reads no z), got "
                              f"{ck['latent_dim']}")  # fmt: skip


def save_policy_checkpoint(path: str | Path, *, kind: str, network, obs_names: Sequence[str],
                           obs_mean, obs_std, action_scale, action_offset,
                           joint_names: Sequence[str], policy_rate_hz: float,
                           physics_rate_hz: float, latent_dim: int, arch=None,
                           method: str = "",
                           extra: Mapping | None = None) -> Path:  # fmt: skip
    """Write a policy checkpoint atomically; returns the path.

    Args:
        path: destination file (conventionally ``*.npz``; the name is used as given).
        kind: ``"low_level"``, ``"planner"``, ``"skill_encoder"`` or ``"joint_policy"``.
        network: a mapping ``{"arch": {...}, "state_dict": {...}}``, or a torch ``nn.Module``
            (rsl_rl.modules.MLP layout) together with ``arch=``.
        obs_names: one name per network input (:mod:`hb_drake.policies.observation_terms`).
        obs_mean, obs_std: input normalization, (input_dim,) (std already includes any eps).
        action_scale, action_offset: command = offset + scale * output; scalars broadcast.
        joint_names: the joint order of every 29-vector (``hb_drake.models.JOINT_NAMES``).
        policy_rate_hz, physics_rate_hz: the rates the policy was trained at (Hz).
        latent_dim: dimension of the skill latent z (0 for a joint policy).
        arch: the architecture mapping when ``network`` is a module.
        method: the training method (a key of :data:`METHOD_KINDS`), or ``""`` (not recorded).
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
        "method": str(method),
    }  # fmt: skip
    _check_consistency(ck)
    meta = {
        "format": FORMAT_NAME, "format_version": FORMAT_VERSION, "kind": ck["kind"],
        "arch": arch.as_dict(), "obs_names": ck["obs_names"], "joint_names": ck["joint_names"],
        "policy_rate_hz": ck["policy_rate_hz"], "physics_rate_hz": ck["physics_rate_hz"],
        "latent_dim": ck["latent_dim"], "method": ck["method"], "param_names": sorted(params),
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
            # version 1 recorded the method only in extra
            "method": str(meta["method"] if version >= 2
                          else (meta.get("extra") or {}).get("method", "")),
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
        latent_dim=ck["latent_dim"], format_version=version, method=ck["method"],
        extra=meta.get("extra", {}), path=str(path))  # fmt: skip
    if expected is not None:
        diffs = check_expected(out, expected)
        if diffs:
            raise CheckpointMismatch(path, diffs)
    return out
