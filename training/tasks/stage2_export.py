"""Export a run on the Stage 2 task as the policy directory the Drake runtime loads.

    planner, style:  planner.npz (kind "planner": planner_obs + robot state -> z) and a copy of
                     the frozen low_level.npz it was trained over (checked by SHA-256);
    no-staging:      planner.npz from the jointly trained encoder (tanh output) and
                     low_level.npz from its low-level half;
    direct-ppo, amp: joint_policy.npz (kind "joint_policy": planner observation + robot state +
                     last action -> joint targets), which the runtime's ``JointPolicy`` runs.

``python -m training.export RUN_DIR`` calls :func:`export_stage2_run` for these runs.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import torch

from hb_drake.policies.checkpoint import save_policy_checkpoint
from hb_drake.policies.checkpoint_expected import sequence_difference
from hb_drake.policies.observation_layouts import JOINT_METHODS, joint_policy_obs_names
from training.export_common import EPS_KEY, _mlp_arch, _sub_state, file_sha256, latest_model


def _normalizer(state: dict, lay: dict, prefix: str, dim: int) -> tuple[np.ndarray, np.ndarray]:
    if f"{prefix}_mean" in state:
        mean = state[f"{prefix}_mean"].reshape(-1).cpu().numpy().astype(np.float64)
        std = state[f"{prefix}_std"].reshape(-1).cpu().numpy().astype(np.float64)
        return mean, std + float(lay[EPS_KEY])
    return np.zeros(dim), np.ones(dim)


def export_stage2_run(model_path: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """Write the runtime's checkpoint files for a Stage 2-task run; returns kind -> path."""
    model_path = latest_model(Path(model_path))
    saved = torch.load(model_path, map_location="cpu", weights_only=False)
    lay = (saved.get("infos") or {}).get("layout")
    if not lay or "method" not in lay:
        raise ValueError(f"{model_path}: not a Stage 2/3/baseline run (no method in its layout)")
    method, state = lay["method"], saved["actor_state_dict"]
    names = list(lay["actor_obs_names"])
    common = dict(joint_names=lay["joint_names"], policy_rate_hz=lay["policy_rate_hz"],
                  physics_rate_hz=lay["physics_rate_hz"], latent_dim=int(lay["latent_dim"]))
    extra = {"source": str(model_path), "iteration": int(saved.get("iter", -1)),
             "method": method, "low_level": lay.get("low_level", ""),
             "low_level_sha256": lay.get("low_level_sha256", "")}  # fmt: skip
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mean, std = _normalizer(state, lay, "obs_normalizer.", len(names))
    act = lay["activation"]
    paths: dict[str, Path] = {}
    if method in ("planner", "style"):
        sd = _sub_state(state, "mlp.")
        paths["planner"] = save_policy_checkpoint(
            out / "planner.npz", kind="planner", method=method,
            network={"arch": _mlp_arch(sd, act, "identity"), "state_dict": sd},
            obs_names=names, obs_mean=mean, obs_std=std, action_scale=1.0, action_offset=0.0,
            extra=extra, **common)  # fmt: skip
        src = Path(lay["low_level"])
        if not src.is_file():
            raise FileNotFoundError(f"{model_path}: its frozen low level {src} is gone")
        if lay.get("low_level_sha256") and file_sha256(src) != lay["low_level_sha256"]:
            raise ValueError(f"{src} changed since {model_path} was trained over it (SHA-256)")
        dst = out / "low_level.npz"
        if src.resolve() != dst.resolve():
            shutil.copyfile(src, dst)
        paths["low_level"] = dst
    elif method == "no-staging":
        ctx = state["context_index"].cpu().numpy()
        enc, pol = _sub_state(state, "encoder."), _sub_state(state, "mlp.")
        z_names = [f"z/{i}" for i in range(common["latent_dim"])]
        paths["planner"] = save_policy_checkpoint(
            out / "planner.npz", kind="planner", method=method,
            network={"arch": _mlp_arch(enc, act, "tanh"), "state_dict": enc}, obs_names=names,
            obs_mean=mean, obs_std=std, action_scale=1.0, action_offset=0.0, extra=extra,
            **common)  # fmt: skip
        paths["low_level"] = save_policy_checkpoint(
            out / "low_level.npz", kind="low_level", method=method,
            network={"arch": _mlp_arch(pol, act, "identity"), "state_dict": pol},
            obs_names=z_names + [names[i] for i in ctx],
            obs_mean=np.concatenate([np.zeros(len(z_names)), mean[ctx]]),
            obs_std=np.concatenate([np.ones(len(z_names)), std[ctx]]),
            action_scale=np.asarray(lay["action_scale"]),
            action_offset=np.asarray(lay["action_offset"]), extra=extra, **common)  # fmt: skip
    else:
        paths.update(export_joint_policy(model_path, out))
    return paths


def export_joint_policy(model_path: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """Write ``joint_policy.npz`` (kind "joint_policy") from a direct-ppo or amp run.

    The actor's input names must be the joint policy layout
    (``hb_drake.policies.observation_layouts.JOINT_POLICY_GROUPS``, what the runtime's
    ``JointPolicy`` builds); a run trained on any other is refused with the difference named.

    Returns:
        {"joint_policy": path}.
    """
    model_path = latest_model(Path(model_path))
    saved = torch.load(model_path, map_location="cpu", weights_only=False)
    lay = (saved.get("infos") or {}).get("layout") or {}
    method = lay.get("method")
    if method not in JOINT_METHODS:
        raise ValueError(f"{model_path}: method {method!r} is not a joint-space baseline "
                         f"{JOINT_METHODS}")  # fmt: skip
    names = list(lay["actor_obs_names"])
    diff = sequence_difference("observation layout", names, joint_policy_obs_names())
    if diff:
        raise ValueError(f"{model_path}: the actor's observation is not the runtime's joint "
                         f"policy layout: {diff}")  # fmt: skip
    state = saved["actor_state_dict"]
    sd = _sub_state(state, "mlp.")
    mean, std = _normalizer(state, lay, "obs_normalizer.", len(names))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = save_policy_checkpoint(
        out / "joint_policy.npz", kind="joint_policy", method=method,
        network={"arch": _mlp_arch(sd, lay["activation"], "identity"), "state_dict": sd},
        obs_names=names, obs_mean=mean, obs_std=std,
        action_scale=np.asarray(lay["action_scale"]),
        action_offset=np.asarray(lay["action_offset"]), joint_names=lay["joint_names"],
        policy_rate_hz=lay["policy_rate_hz"], physics_rate_hz=lay["physics_rate_hz"],
        latent_dim=0, extra={"source": str(model_path), "iteration": int(saved.get("iter", -1)),
                             "method": method})  # fmt: skip
    return {"joint_policy": path}
