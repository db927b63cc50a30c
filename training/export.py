"""Export a Stage 1 training checkpoint as hb_drake policy checkpoints (``save_policy_checkpoint``).

    python -m training.export RUN_DIR_OR_MODEL.pt [--out DIR]

writes ``low_level.npz`` (kind "low_level": input [z, robot context], output 29 raw actions,
joint targets = home + scale * raw) and ``skill_encoder.npz`` (kind "skill_encoder": input the
actor's full observation, output z = tanh(...)). The Drake ``LowLevelPolicy`` loads the first;
the planner of Stage 2 replaces the second (it outputs z from the shuttle observation).

Runs of the Stage 2 task are exported by method: the planner, Stage 3 and no-staging runs by
``training.tasks.stage2_export.export_stage2_run`` (planner.npz + low_level.npz); the joint-space
baselines (direct-ppo, amp) by ``export_joint_policy`` there (joint_policy.npz, kind
"joint_policy", which the Drake ``JointPolicy`` runs). This command picks the right one from the
checkpoint. Every file records its ``method``.

Only the training checkpoint is read (rsl-rl's ``actor_state_dict`` plus the layout our
``training.train`` stores in its ``infos``): no environment is built.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from hb_drake.policies.checkpoint import save_policy_checkpoint
from hb_drake.policies.observation_layouts import JOINT_METHODS

from training.export_common import (  # noqa: F401  (re-exported names)
    EPS_KEY, _mlp_arch, _sub_state, latest_model, make_layout,
)
from training.tasks.stage2_export import _normalizer, export_joint_policy  # noqa: F401


def export_stage1(model_path: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """Write ``low_level.npz`` and ``skill_encoder.npz`` from a training checkpoint.

    Returns:
        {"low_level": path, "skill_encoder": path}.
    """
    model_path = latest_model(Path(model_path))
    saved = torch.load(model_path, map_location="cpu", weights_only=False)
    infos = saved.get("infos") or {}
    if "layout" not in infos:
        raise ValueError(f"{model_path}: not a training.train Stage 1 checkpoint (no layout "
                         f"in its infos)")  # fmt: skip
    lay = infos["layout"]
    state = saved["actor_state_dict"]
    act = lay["activation"]
    latent_dim = int(lay["latent_dim"])
    ctx_idx = state["context_index"].cpu().numpy()
    enc_sd = _sub_state(state, "encoder.")
    pol_sd = _sub_state(state, "mlp.")
    enc_arch = _mlp_arch(enc_sd, act, "tanh")
    pol_arch = _mlp_arch(pol_sd, act, "identity")
    obs_dim = enc_arch["input_dim"]
    # rsl-rl's EmpiricalNormalization divides by (std + eps): exported as the std.
    mean, std = _normalizer(state, lay, "obs_normalizer.", obs_dim)
    actor_names = list(lay["actor_obs_names"])
    if len(actor_names) != obs_dim:
        raise ValueError(f"{model_path}: {len(actor_names)} observation names for an encoder "
                         f"input of {obs_dim}")  # fmt: skip
    common = dict(joint_names=lay["joint_names"], policy_rate_hz=lay["policy_rate_hz"],
                  physics_rate_hz=lay["physics_rate_hz"], latent_dim=latent_dim,
                  method="stage1")  # fmt: skip
    extra = {"source": str(model_path), "iteration": int(saved.get("iter", -1)),
             "stage": 1, "config": infos.get("config", {})}  # fmt: skip
    out_dir = Path(out_dir)
    z_names = [f"z/{i}" for i in range(latent_dim)]
    low = save_policy_checkpoint(
        out_dir / "low_level.npz", kind="low_level",
        network={"arch": pol_arch, "state_dict": pol_sd},
        obs_names=z_names + [actor_names[i] for i in ctx_idx],
        obs_mean=np.concatenate([np.zeros(latent_dim), mean[ctx_idx]]),
        obs_std=np.concatenate([np.ones(latent_dim), std[ctx_idx]]),
        action_scale=np.asarray(lay["action_scale"]),
        action_offset=np.asarray(lay["action_offset"]),
        extra=extra, **common)  # fmt: skip
    enc = save_policy_checkpoint(
        out_dir / "skill_encoder.npz", kind="skill_encoder",
        network={"arch": enc_arch, "state_dict": enc_sd}, obs_names=actor_names,
        obs_mean=mean, obs_std=std, action_scale=1.0, action_offset=0.0, extra=extra,
        **common)  # fmt: skip
    return {"low_level": low, "skill_encoder": enc}


def export_run(model_path: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """Export any training run (Stage 1, the Stage 2 task's methods) by the method it records."""
    saved = torch.load(latest_model(Path(model_path)), map_location="cpu", weights_only=False)
    method = ((saved.get("infos") or {}).get("layout") or {}).get("method")
    if method is None:
        return export_stage1(model_path, out_dir)
    if method in JOINT_METHODS:
        return export_joint_policy(model_path, out_dir)
    from training.tasks.stage2_export import export_stage2_run

    return export_stage2_run(model_path, out_dir)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.export",
                                description=__doc__.split("\n")[0])
    p.add_argument("model", help="a model_*.pt file or a training run directory (newest model)")
    p.add_argument("--out", default=None, help="output directory (default: <run>/export)")
    args = p.parse_args(argv)
    src = Path(args.model)
    out = Path(args.out) if args.out else (src if src.is_dir() else src.parent) / "export"
    try:
        paths = export_run(src, out)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for kind, path in paths.items():
        print(f"{kind}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
