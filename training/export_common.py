"""What the export commands share: the layout a training checkpoint stores for export, the
rsl-rl MLP state-dict helpers, the newest checkpoint of a run, file digests (the runtime's
``file_sha256``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hb_drake.policies.checkpoint import file_sha256  # noqa: F401  (the exporters' name)

EPS_KEY = "normalizer_eps"


def make_layout(*, actor_obs_names, activation: str, latent_dim: int, joint_names,
                policy_rate_hz: float, physics_rate_hz: float, action_scale, action_offset,
                normalizer_eps: float = 1e-2) -> dict:  # fmt: skip
    """What ``training.train`` stores in a checkpoint's ``infos["layout"]`` for export.

    ``normalizer_eps`` is rsl-rl's ``EmpiricalNormalization`` eps (its default, 1e-2).
    """
    return {"actor_obs_names": list(actor_obs_names), "activation": str(activation),
            "latent_dim": int(latent_dim), "joint_names": list(joint_names),
            "policy_rate_hz": float(policy_rate_hz), "physics_rate_hz": float(physics_rate_hz),
            "action_scale": [float(x) for x in np.asarray(action_scale).reshape(-1)],
            "action_offset": [float(x) for x in np.asarray(action_offset).reshape(-1)],
            EPS_KEY: float(normalizer_eps)}  # fmt: skip


def _sub_state(state: dict, prefix: str) -> dict:
    return {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}


def _mlp_arch(sub: dict, activation: str, output_activation: str) -> dict:
    """The MlpArch dict of an rsl_rl.modules.MLP state_dict (Linear layers at even indices)."""
    idx = sorted(int(k.split(".")[0]) for k in sub if k.endswith(".weight"))
    dims = [int(sub[f"{idx[0]}.weight"].shape[1])] + [int(sub[f"{i}.weight"].shape[0]) for i in idx]
    return {"input_dim": dims[0], "output_dim": dims[-1], "hidden_dims": dims[1:-1],
            "activation": activation, "output_activation": output_activation}  # fmt: skip


def latest_model(path: Path) -> Path:
    """``path`` itself if a file, else the newest ``model_*.pt`` in the run directory."""
    if path.is_file():
        return path
    models = sorted(path.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    if not models:
        raise FileNotFoundError(f"{path}: no model_*.pt checkpoints in this directory")
    return models[-1]
