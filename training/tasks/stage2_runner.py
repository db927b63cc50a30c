"""rsl-rl runners for everything trained on the Stage 2 task: the planner (Stage 2), the planner
with the latent-style reward (Stage 3), the baselines (direct PPO, AMP) and the no-staging
ablation (planner and low-level trained jointly from scratch).

Methods and their actors (rsl-rl ``MLPModel`` unless noted):

============ ===================== ================================== ======================
method       actions               actor observation groups           algorithm
============ ===================== ================================== ======================
planner      z (8) -> frozen LL     planner, policy                    PPO
style        z (8) -> frozen LL     planner, policy                    StylePPO (D(z, s~))
direct-ppo   joint (29)            planner, policy, last_action       PPO
amp          joint (29)            planner, policy, last_action       AmpPPO (D(s, s'))
no-staging   joint (29)            planner -> z -> [z, policy]        PPO (SkillActorModel)
============ ===================== ================================== ======================

The critic reads the actor's groups plus "critic" (privileged). Joint actions use the frozen
low-level's action map when one is given, else Stage 1's (``stage1.yaml``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch
import yaml

from hb_drake.models import JOINT_NAMES
from training.config.stage2_schema import Stage2Config
from training.export import make_layout

METHODS = ("planner", "style", "direct-ppo", "amp", "no-staging")
LATENT_METHODS = ("planner", "style")
STYLE_ALGS = {"style": "training.algorithms.style_ppo:StylePPO",
              "amp": "training.algorithms.amp_ppo:AmpPPO"}  # fmt: skip


def actor_groups(method: str) -> list[str]:
    if method in ("direct-ppo", "amp"):
        return ["planner", "policy", "last_action"]
    return ["planner", "policy"]


def rsl_rl_cfg(cfg: Stage2Config, method: str, style_cfg: dict | None = None) -> dict:
    """The rsl-rl-lib runner configuration for ``method``."""
    net, ppo = cfg.networks, cfg.ppo
    groups = actor_groups(method)
    alg = {"class_name": STYLE_ALGS.get(method, "PPO"),
           "num_learning_epochs": ppo.num_learning_epochs,
           "num_mini_batches": ppo.num_mini_batches, "learning_rate": ppo.learning_rate,
           "schedule": ppo.schedule, "desired_kl": ppo.desired_kl, "clip_param": ppo.clip_param,
           "gamma": ppo.gamma, "lam": ppo.lam, "entropy_coef": ppo.entropy_coef,
           "value_loss_coef": ppo.value_loss_coef, "max_grad_norm": ppo.max_grad_norm,
           "use_clipped_value_loss": True, "rnd_cfg": None, "symmetry_cfg": None}  # fmt: skip
    if method in STYLE_ALGS:
        if style_cfg is None:
            raise ValueError(f"method {method!r} needs its discriminator configuration")
        alg["style_cfg"] = style_cfg
    dist = {"class_name": "GaussianDistribution", "init_std": net.init_noise_std,
            "std_type": "scalar"}  # fmt: skip
    actor = {"class_name": "MLPModel", "hidden_dims": list(net.planner_hidden_dims),
             "activation": net.activation, "obs_normalization": net.obs_normalization,
             "distribution_cfg": dist}  # fmt: skip
    if method == "no-staging":
        from training.config import load_stage1_config

        s1 = load_stage1_config().networks
        actor.update({"class_name": "training.networks.skill_actor:SkillActorModel",
                      "hidden_dims": list(s1.policy_hidden_dims), "encoder_groups": ["planner"],
                      "latent_dim": s1.latent_dim,
                      "encoder_hidden_dims": list(s1.encoder_hidden_dims)})  # fmt: skip
    return {
        "num_steps_per_env": ppo.num_steps_per_env, "save_interval": cfg.training.save_interval,
        "obs_groups": {"actor": groups, "critic": groups + ["critic"]},
        "check_for_nan": True, "logger": "tensorboard", "algorithm": alg, "actor": actor,
        "critic": {"class_name": "MLPModel", "hidden_dims": list(net.critic_hidden_dims),
                   "activation": net.activation, "obs_normalization": net.obs_normalization},
    }  # fmt: skip


def stage1_action_map(clips=None) -> tuple[np.ndarray, np.ndarray]:
    """Stage 1's joint action scale and offset (``stage1.yaml``), for runs without a low level."""
    from training.config import load_stage1_config
    from training.tasks.stage1 import action_offset_rad, action_scale_rad, select_clips

    c = load_stage1_config()
    clips = clips if clips is not None else select_clips(c)
    return (action_scale_rad(c.task.action_scale_factor, c.task.action_scale_min_rad),
            action_offset_rad(c.task.action_offset_pose, clips))


def amp_reference(env_model, policy_rate_hz: float, clips=None) -> torch.Tensor:
    """(M, 2 x 68) consecutive-frame AMP states of the reference clips."""
    from training.config import load_stage1_config
    from training.tasks.stage1 import select_clips
    from training.tasks.stage1_reference import build_reference
    from training.tasks.stage2_features import amp_state

    clips = clips if clips is not None else select_clips(load_stage1_config())
    ref = build_reference(env_model, clips, policy_rate_hz)
    r = ref.racket_index
    rows = []
    for c in range(ref.num_clips):
        T = int(ref.num_frames[c])
        s = amp_state(ref.joint_pos[c, :T], ref.joint_vel[c, :T], ref.root_pos[c, :T],
                      ref.root_quat[c, :T], ref.body_pos[c, :T, r], ref.body_quat[c, :T, r])
        rows.append(np.concatenate([s[:-1], s[1:]], axis=1))
    return torch.as_tensor(np.concatenate(rows), dtype=torch.float32)


def build_stage2_runner(cfg: Stage2Config, *, method: str = "planner", out: Path | None,
                        num_envs: int, device: str = "cpu", backend: str = "cpu",
                        threads: int = 0, seed: int | None = None, low_level=None,
                        style_cfg: dict | None = None, clips=None, extra_config=None,
                        model_cfg=None, env_cfg=None, config_path=None):  # fmt: skip
    """Env + rsl-rl runner (``training.runner.Stage1Runner``: atomic checkpoints, CSV, plots).

    Args:
        low_level: a ``FrozenLowLevel`` (planner and style; optional for direct-ppo/amp, whose
            joint action map it then provides).
        style_cfg: the discriminator's ``style_cfg`` (style, amp); for amp its "reference" is
            filled in from the clips when absent.
        model_cfg, env_cfg, config_path: the runtime ``HbConfig``, an ``EnvConfig``, or the user
            file whose top level / ``training.env`` section configure them (defaults when None).
    """
    from training.tasks.stage2_env import make_stage2_env
    from training.runner import Stage1Runner

    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; known: {METHODS}")
    seed = cfg.seed if seed is None else seed
    torch.manual_seed(seed)
    if device == "cpu":
        torch.set_num_threads(1)  # small networks: see training.train.build_runner
    mode = "latent" if method in LATENT_METHODS else "joint"
    scale = offset = None
    if mode == "joint" and low_level is None:
        scale, offset = stage1_action_map(clips)
    env = make_stage2_env(cfg, num_envs=num_envs, seed=seed, low_level=low_level,
                          action_mode=mode, action_scale=scale, action_offset=offset,
                          device=device, backend=backend, threads=threads, model_cfg=model_cfg,
                          env_cfg=env_cfg, env_config_path=config_path,
                          stage=method)  # fmt: skip
    task = env.task
    if method == "amp":
        style_cfg = dict(style_cfg or {})
        style_cfg.setdefault("reference", amp_reference(env.worlds.env_model, task.policy_rate_hz,
                                                        clips))  # fmt: skip
        style_cfg["input_dim"] = 2 * int(env.get_observations()["amp"].shape[1])
    if method == "style":
        style_cfg = dict(style_cfg)
        style_cfg["input_dim"] = 8 + int(env.get_observations()["style"].shape[1])
    names = task.observation_names()
    actor_names = [n for g in actor_groups(method) for n in names[g]]
    layout = make_layout(actor_obs_names=actor_names, activation=cfg.networks.activation,
                         latent_dim=8, joint_names=JOINT_NAMES,
                         policy_rate_hz=task.policy_rate_hz, physics_rate_hz=task.physics_rate_hz,
                         action_scale=task.action_scale, action_offset=task.action_offset)
    layout["method"] = method
    if low_level is not None:
        layout["low_level"] = str(low_level.source)
        layout["low_level_sha256"] = low_level.sha256
    config_dict = {"method": method, **dataclasses.asdict(cfg), **(extra_config or {})}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.yaml").write_text(yaml.safe_dump(config_dict, sort_keys=False))
    train_cfg = rsl_rl_cfg(cfg, method, _jsonable(style_cfg))
    if style_cfg is not None:  # tensors go to the algorithm, not into the logged config
        train_cfg["algorithm"]["style_cfg"] = style_cfg
    runner = Stage1Runner(env, train_cfg, str(out) if out else None, device, layout=layout,
                          config_dict=config_dict, total_iterations=cfg.training.iterations)
    runner.progress_desc = f"{method} PPO"
    return runner


def _jsonable(style_cfg):
    if style_cfg is None:
        return None
    return {k: (f"<{tuple(v.shape)} tensor>" if isinstance(v, torch.Tensor) else v)
            for k, v in style_cfg.items()}  # fmt: skip
