"""Train the policies with rsl-rl-lib's PPO: Stage 1 (skill encoder + low-level policy), Stage 2
(planner over the frozen low level), Stage 3 (planner + latent-style reward), the baselines.

    python -m training.train --stage 1 [--config FILE.yaml] [--num-envs N] [--iterations K]
                             [--device cpu|cuda] [--backend cpu|warp] [--out DIR] [--resume]
                             [--ablation no-augmentation]
    python -m training.train --stage 2 --low-level RUN_OR_CKPT [--ablation stage2-only] ...
    python -m training.train --stage 2 --method direct-ppo|amp ...
    python -m training.train --stage 2 --ablation no-staging ...
    python -m training.train --stage 3 --init STAGE2_RUN --positives PAIRS.npz ...

Stages 2 and 3 and the baselines: ``training.tasks.stage2_train`` (configs ``stage2.yaml``,
``stage3.yaml``); ``--config`` merges over the stage's own file.

``--iterations K`` is the run's total: a resumed run continues from its newest checkpoint up to
iteration K. The run directory holds:

  - ``model_<it>.pt``: rsl-rl checkpoints (actor, critic, optimizer, iteration), written
    atomically every ``training.save_interval`` iterations and at the end (the newest three
    are kept), so a killed run loses at most one interval: ``--resume`` picks up the newest;
  - ``events.out.tfevents.*``: TensorBoard (rsl-rl's logger: losses, ``Reward/<term>`` per-term
    means, ``Episode_Reward/<term>`` episode sums, performance);
  - ``rewards.csv``: one row per iteration with the same per-term rewards, mean episode reward
    and length, losses and timings;
  - ``rewards.png``: those curves plotted at the end of the run;
  - ``config.yaml``: the resolved configuration; ``rsl_rl.log``: rsl-rl's per-iteration print.

Multi-process: ``torchrun --nproc_per_node=P -m training.train --stage 1 --device cuda`` (one GPU
per rank, NCCL) or ``--device cpu`` (P ranks on one machine's cores, gloo); see
:mod:`training.distributed`. Each rank runs ``--num-envs`` worlds with its own seed (seed +
1000 rank) on cuda:LOCAL_RANK or the CPU; only rank 0 logs and saves.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import torch
import yaml

from hb_drake.config import ConfigError, load_config
from hb_drake.models import JOINT_NAMES
from training.config import load_stage1_config
from training.config.stage1_schema import Stage1Config
from training.distributed import shutdown
from training.export import make_layout
from training.run_args import (ArgumentError, existing_checkpoints, resolve_device, resume,
                               run_overrides, run_seed)  # fmt: skip
from training.runner import KEEP_CHECKPOINTS, Stage1Runner, checkpoints  # noqa: F401
from training.tasks.stage1 import ACTOR_GROUPS, CRITIC_GROUPS

BUILT_STAGES = (1, 2, 3)
ABLATIONS = ("no-augmentation", "stage2-only", "no-staging")
ABLATION_STAGE = {"no-augmentation": 1, "stage2-only": 2, "no-staging": 2}


def rsl_rl_train_cfg(cfg: Stage1Config) -> dict:
    """The rsl-rl-lib runner configuration (keys of ``training.RSL_RL_VERSION``) from our typed config."""
    net, ppo = cfg.networks, cfg.ppo
    return {
        "num_steps_per_env": ppo.num_steps_per_env,
        "save_interval": cfg.training.save_interval,
        "obs_groups": {"actor": list(ACTOR_GROUPS), "critic": list(CRITIC_GROUPS)},
        "check_for_nan": True,
        "logger": "tensorboard",
        "algorithm": {
            "class_name": "PPO", "num_learning_epochs": ppo.num_learning_epochs,
            "num_mini_batches": ppo.num_mini_batches, "learning_rate": ppo.learning_rate,
            "schedule": ppo.schedule, "desired_kl": ppo.desired_kl,
            "clip_param": ppo.clip_param, "gamma": ppo.gamma, "lam": ppo.lam,
            "entropy_coef": ppo.entropy_coef, "value_loss_coef": ppo.value_loss_coef,
            "max_grad_norm": ppo.max_grad_norm, "use_clipped_value_loss": True,
            "rnd_cfg": None, "symmetry_cfg": None,
        },
        "actor": {
            "class_name": "training.networks.skill_actor:SkillActorModel",
            "hidden_dims": list(net.policy_hidden_dims), "activation": net.activation,
            "obs_normalization": net.obs_normalization,
            "distribution_cfg": {"class_name": "GaussianDistribution",
                                 "init_std": net.init_noise_std, "std_type": "scalar"},
            "encoder_groups": ["skill"], "latent_dim": net.latent_dim,
            "encoder_hidden_dims": list(net.encoder_hidden_dims),
        },
        "critic": {
            "class_name": "MLPModel", "hidden_dims": list(net.critic_hidden_dims),
            "activation": net.activation, "obs_normalization": net.obs_normalization,
        },
    }  # fmt: skip


def build_runner(cfg: Stage1Config, *, out: Path | None, num_envs: int, device: str,
                 backend: str = "cpu", threads: int = 0, clips=None, seed: int | None = None,
                 model_cfg=None, config_path=None, physics_device: str | None = None
                 ) -> Stage1Runner:  # fmt: skip
    """Env + rsl-rl runner for Stage 1 (``out`` None: no logging or checkpoints). ``model_cfg``:
    the runtime ``HbConfig`` (default.yaml when None); ``config_path``: the user file whose
    ``training.env`` section configures the env; ``physics_device``: the warp backend's device
    when not ``device``."""
    from training.tasks.stage1_env import make_stage1_env

    seed = cfg.seed if seed is None else seed
    torch.manual_seed(seed)
    if device == "cpu":
        # The networks are small: one intra-op thread is fastest, and it leaves the cores to
        # the physics pool (measured on a 2-core x86_64 machine: a 96x348 @ 348x128 linear layer
        # took 0.25 ms with 1 thread vs 3-7 ms with 2 threads next to busy rollout threads).
        torch.set_num_threads(1)
    env = make_stage1_env(cfg, num_envs=num_envs, seed=seed, device=device, backend=backend,
                          threads=threads, clips=clips, model_cfg=model_cfg,
                          env_config_path=config_path, physics_device=physics_device)  # fmt: skip
    task = env.task
    names = task.observation_names()
    layout = make_layout(actor_obs_names=names["skill"] + names["policy"],
                         activation=cfg.networks.activation, latent_dim=cfg.networks.latent_dim,
                         joint_names=JOINT_NAMES,
                         policy_rate_hz=task.policy_rate_hz,
                         physics_rate_hz=task.physics_rate_hz,
                         action_scale=task.action_scale,
                         action_offset=task.action_offset)  # fmt: skip
    config_dict = dataclasses.asdict(cfg)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.yaml").write_text(yaml.safe_dump(config_dict, sort_keys=False))
    return Stage1Runner(env, rsl_rl_train_cfg(cfg), str(out) if out else None, device,
                        layout=layout, config_dict=config_dict,
                        total_iterations=cfg.training.iterations)  # fmt: skip


def _parse(argv):
    p = argparse.ArgumentParser(prog="python -m training.train",
                                description="Train the badminton G1's policies with PPO.")
    p.add_argument("--stage", type=int, required=True, choices=(1, 2, 3),
                   help="1: skill encoder + low-level policy, 2: planner, 3: planner + style")
    p.add_argument("--config", default=None,
                   help="YAML merged over the defaults: its top level over hb_drake's "
                        "default.yaml, its training.env / training.stage<N> sections over "
                        "env.yaml / stage<N>.yaml")
    p.add_argument("--method", default=None, choices=("planner", "direct-ppo", "amp"),
                   help="stage 2: the planner (default) or a baseline on the same task")
    p.add_argument("--ablation", default=None, choices=ABLATIONS,
                   help="no-augmentation (stage 1: reference hit targets only), stage2-only "
                        "(stage 2, no Stage 3), no-staging (stage 2: planner + low level "
                        "jointly from scratch)")
    p.add_argument("--low-level", default=None,
                   help="stage 2: Stage 1 run dir, model_*.pt or export dir (low_level.npz)")
    p.add_argument("--init", default=None, help="stage 3: the Stage 2 run it continues")
    p.add_argument("--positives", default=None,
                   help="stage 3: (z, s~) pairs from python -m training.collect_latents")
    p.add_argument("--num-envs", type=int, default=None, help="parallel worlds (config default)")
    p.add_argument("--iterations", type=int, default=None,
                   help="total PPO iterations of the run (a resumed run continues up to it)")
    p.add_argument("--device", default="cpu", help="torch device: cpu | cuda | cuda:N")
    p.add_argument("--backend", default=None, choices=("cpu", "warp"),
                   help="physics backend (default: cpu on --device cpu, warp on cuda)")
    p.add_argument("--threads", type=int, default=None, help="CPU rollout threads (0: all)")
    p.add_argument("--out", default=None, help="run directory (default runs/stage<N>)")
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint")
    p.add_argument("--seed", type=int, default=None, help="override the config seed")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    if args.ablation and ABLATION_STAGE[args.ablation] != args.stage:
        print(f"error: --ablation {args.ablation} is a stage {ABLATION_STAGE[args.ablation]} "
              f"run", file=sys.stderr)  # fmt: skip
        return 2
    if args.stage != 2 and args.method not in (None, "planner"):
        print("error: --method picks a baseline of the stage 2 task (--stage 2)", file=sys.stderr)
        return 2
    if args.stage == 1 and (args.low_level or args.init or args.positives):
        print("error: --low-level/--init/--positives are stage 2/3 options", file=sys.stderr)
        return 2
    args.out = args.out or f"runs/stage{args.stage}"
    if args.stage in (2, 3):
        return _main_planner_stages(args)
    overrides = run_overrides(args)
    if args.ablation == "no-augmentation":
        overrides["task"] = {"target_scale": 0.0}  # the reference racket state as the target
    out = Path(args.out)
    try:
        cfg = load_stage1_config(args.config, overrides)
        model_cfg = load_config(args.config)
        device, backend = resolve_device(args.device, args.backend, multi_process_cpu=True)
        existing = existing_checkpoints(out, args.resume)
    except (ConfigError, ArgumentError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    rank = int(os.getenv("RANK", "0"))
    # Only rank 0 writes the run directory (config, logs, checkpoints); every rank reads it.
    runner = build_runner(cfg, out=out if rank == 0 else None, num_envs=cfg.training.num_envs,
                          device=device, backend=backend, threads=cfg.training.env_threads,
                          seed=run_seed(cfg.seed, existing), model_cfg=model_cfg,
                          config_path=args.config)  # fmt: skip
    resume(runner, existing)
    t0 = time.time()
    runner.learn_to(cfg.training.iterations)
    if rank == 0 and (out / "rewards.csv").exists():
        from training.run_plots import plot_rewards_csv

        plot_rewards_csv(out / "rewards.csv", out / "rewards.png")
    print(f"done: {cfg.training.iterations} iterations in {out} ({time.time() - t0:.0f} s)",
          file=sys.stderr)  # fmt: skip
    runner.env.close()
    shutdown()
    return 0


def _main_planner_stages(args) -> int:
    """Stages 2 and 3 and the baselines (``training.tasks.stage2_train``), on one process."""
    from training.tasks.stage2_train import run_stage2
    from training.tasks.stage3_train import run_stage3

    out = Path(args.out)
    try:
        device, backend = resolve_device(args.device, args.backend, multi_process_cpu=False)
        existing = existing_checkpoints(out, args.resume)
    except ArgumentError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    run = run_stage2 if args.stage == 2 else run_stage3
    return run(args, device, backend, out, existing)


if __name__ == "__main__":
    sys.exit(main())
