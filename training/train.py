"""Train Stage 1 (skill encoder + low-level policy) with rsl-rl-lib's PPO.

    python -m training.train --stage 1 [--config FILE.yaml] [--num-envs N] [--iterations K]
                             [--device cpu|cuda] [--backend cpu|warp] [--out DIR] [--resume]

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

Multi-GPU: launch with ``torchrun --nproc_per_node=G -m training.train --stage 1 --device cuda``
(rsl-rl's runner sees WORLD_SIZE > 1, uses torch.distributed/NCCL, each rank runs
``--num-envs`` worlds on cuda:LOCAL_RANK with its own seed; only rank 0 logs and saves).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import io
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
import yaml

from hb_drake.atomic_file import atomic_write
from hb_drake.config import ConfigError, load_config
from hb_drake.models import JOINT_NAMES
from rsl_rl.runners import OnPolicyRunner
from training.config import load_stage1_config
from training.config.stage1_schema import Stage1Config
from training.env.backend import backend_for_device
from training.export import make_layout
from training.tasks.stage1 import ACTOR_GROUPS, CRITIC_GROUPS

KEEP_CHECKPOINTS = 3
BUILT_STAGES = (1,)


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


def checkpoints(out: Path) -> list[Path]:
    """``model_<it>.pt`` files in ``out``, oldest first."""
    return sorted(out.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))


class Stage1Runner(OnPolicyRunner):
    """rsl-rl's OnPolicyRunner with atomic checkpoints, a CSV log and a progress bar.

    Custom because rsl-rl's ``save`` calls ``torch.save`` on the final path (a kill
    mid-write leaves a truncated newest checkpoint, and ``--resume`` would pick it) and its
    logger writes TensorBoard only. Everything else is rsl-rl's.
    """

    def __init__(self, env, train_cfg: dict, log_dir: str | None, device: str, *,
                 layout: dict, config_dict: dict, total_iterations: int):  # fmt: skip
        super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        self.layout = layout
        self.config_dict = config_dict
        self.total_iterations = total_iterations
        self._bar = None
        self._csv_path = Path(log_dir) / "rewards.csv" if log_dir else None
        # rsl-rl would store a git diff of the tree holding its own package (here the project
        # checkout, with everybody's uncommitted work); config.yaml records the run instead.
        self.logger.git_status_repos = []
        self._raw_log = self.logger.log
        self.logger.log = self._log  # per-iteration hook (the runner's loop has no other)

    # -- checkpoints ------------------------------------------------------------------------
    def save(self, path: str, infos: dict | None = None) -> None:
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = {"layout": self.layout, "config": self.config_dict, **(infos or {})}
        path = Path(path)
        with atomic_write(path) as f:
            torch.save(saved, f)
        for old in checkpoints(path.parent)[:-KEEP_CHECKPOINTS]:
            old.unlink()

    @property
    def next_iteration(self) -> int:
        """The iteration ``learn`` runs next (rsl-rl's counter is the last *completed* one)."""
        it = self.current_learning_iteration
        return 0 if it is None else it + 1

    def resume_from(self, path: Path) -> int:
        """Load a checkpoint; the next iteration is the one after it. Returns that iteration."""
        self.load(str(path), map_location=self.device)
        self._truncate_csv(self.next_iteration)
        return self.next_iteration

    def _truncate_csv(self, next_iteration: int) -> None:
        """Drop CSV rows of iterations a killed run logged after its newest checkpoint (they
        are redone now), so every iteration appears once."""
        path = self._csv_path
        if path is None or not path.exists():
            return
        with open(path) as f:
            reader = csv.DictReader(f)
            header, rows = reader.fieldnames or [], list(reader)
        keep = [r for r in rows if int(r["iteration"]) < next_iteration]
        if len(keep) != len(rows):
            with open(path, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=header)
                w.writeheader()
                w.writerows(keep)

    # -- logging ----------------------------------------------------------------------------
    def _log(self, it: int, start_it: int, total_it: int, collect_time: float, learn_time: float,
             loss_dict: dict, stats_dict: dict, **kw) -> None:  # fmt: skip
        row = {"iteration": it, "collect_time_s": collect_time, "learn_time_s": learn_time}
        # Episode extras are read before rsl-rl's log clears them.
        for key in dict.fromkeys(k for ep in self.logger.ep_extras for k in ep):
            vals = [float(torch.as_tensor(ep[key]).float().mean()) for ep in self.logger.ep_extras
                    if key in ep]  # fmt: skip
            row[key] = float(np.mean(vals))
        row.update({f"loss/{k}": float(v) for k, v in loss_dict.items()})
        row["action_std"] = float(stats_dict.get("Model/mean_policy_std", float("nan")))
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):  # rsl-rl prints a block per iteration
            self._raw_log(it=it, start_it=start_it, total_it=total_it, collect_time=collect_time,
                          learn_time=learn_time, loss_dict=loss_dict, stats_dict=stats_dict,
                          **kw)  # fmt: skip
        if self.logger.writer is None:
            return
        # rsl-rl's log has moved the finished episodes' sums into its 100-episode buffers.
        rewards = self.logger.step_buffers.get("Training/mean_reward")
        if rewards:
            row["mean_episode_reward"] = float(np.mean(rewards))
        if self.logger.length_buffer:
            row["mean_episode_length"] = float(np.mean(self.logger.length_buffer))
        with open(Path(self.logger.log_dir) / "rsl_rl.log", "a") as f:
            f.write(buf.getvalue())
        self._append_csv(row)
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix(reward=f"{row.get('mean_episode_reward', float('nan')):.2f}",
                                  track=f"{_track_sum(row):.2f}")  # fmt: skip

    def _append_csv(self, row: dict) -> None:
        path = self._csv_path
        if path.exists():
            with open(path) as f:
                header = next(csv.reader(f), [])
        else:
            header = []
        new = [k for k in row if k not in header]
        if new and header:  # a key appeared (e.g. the first episode ended): rewrite the file
            with open(path) as f:
                rows = list(csv.DictReader(f))
            header = header + new
            with open(path, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=header)
                w.writeheader()
                w.writerows(rows)
        elif new:
            header = list(row)
            with open(path, "w", newline="") as f:
                csv.DictWriter(f, fieldnames=header).writeheader()
        with open(path, "a", newline="") as f:
            csv.DictWriter(f, fieldnames=header).writerow(row)

    def learn_to(self, total_iterations: int, progress: bool = True) -> None:
        """Run until ``total_iterations`` iterations are done (from the current counter)."""
        remaining = total_iterations - self.next_iteration
        if remaining <= 0:
            return
        if progress and self.logger.log_dir and not self.logger.disable_logs:
            from tqdm import tqdm

            self._bar = tqdm(total=total_iterations, initial=self.next_iteration,
                             desc="stage 1 PPO", unit="it", dynamic_ncols=True)  # fmt: skip
        try:
            self.learn(remaining)
        finally:
            if self._bar is not None:
                self._bar.close()
                self._bar = None


def _track_sum(row: dict) -> float:
    return sum(v for k, v in row.items() if k.startswith("Reward/track/"))


def build_runner(cfg: Stage1Config, *, out: Path | None, num_envs: int, device: str,
                 backend: str = "cpu", threads: int = 0, clips=None, seed: int | None = None,
                 model_cfg=None, config_path=None) -> Stage1Runner:  # fmt: skip
    """Env + rsl-rl runner for Stage 1 (``out`` None: no logging or checkpoints). ``model_cfg``:
    the runtime ``HbConfig`` (default.yaml when None); ``config_path``: the user file whose
    ``training.env`` section configures the env."""
    from training.tasks.stage1_env import make_stage1_env

    seed = cfg.seed if seed is None else seed
    torch.manual_seed(seed)
    if device == "cpu":
        # The networks are small: one intra-op thread is fastest, and it leaves the cores to
        # the physics pool (measured on the 2-core dev box: a 96x348 @ 348x128 linear layer
        # took 0.25 ms with 1 thread vs 3-7 ms with 2 threads next to busy rollout threads).
        torch.set_num_threads(1)
    env = make_stage1_env(cfg, num_envs=num_envs, seed=seed, device=device, backend=backend,
                          threads=threads, clips=clips, model_cfg=model_cfg,
                          env_config_path=config_path)  # fmt: skip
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
                   help="1: skill encoder + low-level policy (2, 3: not built yet)")
    p.add_argument("--config", default=None,
                   help="YAML merged over the defaults: its top level over hb_drake's "
                        "default.yaml, its training.env / training.stage1 sections over "
                        "env.yaml / stage1.yaml")
    p.add_argument("--num-envs", type=int, default=None, help="parallel worlds (config default)")
    p.add_argument("--iterations", type=int, default=None,
                   help="total PPO iterations of the run (a resumed run continues up to it)")
    p.add_argument("--device", default="cpu", help="torch device: cpu | cuda | cuda:N")
    p.add_argument("--backend", default=None, choices=("cpu", "warp"),
                   help="physics backend (default: cpu on --device cpu, warp on cuda)")
    p.add_argument("--threads", type=int, default=None, help="CPU rollout threads (0: all)")
    p.add_argument("--out", default="runs/stage1", help="run directory")
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint")
    p.add_argument("--seed", type=int, default=None, help="override the config seed")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    if args.stage not in BUILT_STAGES:
        print(f"error: stage {args.stage} is not built yet: only Stage 1 (skill encoder + "
              f"low-level policy) is implemented; Stage 2 (planner) and Stage 3 (style) are "
              f"planned (issue 6)", file=sys.stderr)  # fmt: skip
        return 2
    overrides: dict = {"training": {}}
    if args.num_envs is not None:
        overrides["training"]["num_envs"] = args.num_envs
    if args.iterations is not None:
        overrides["training"]["iterations"] = args.iterations
    if args.threads is not None:
        overrides["training"]["env_threads"] = args.threads
    if args.seed is not None:
        overrides["seed"] = args.seed
    try:
        cfg = load_stage1_config(args.config, overrides)
        model_cfg = load_config(args.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    device = args.device
    world_size = int(os.getenv("WORLD_SIZE", "1"))
    rank = int(os.getenv("RANK", "0"))
    if world_size > 1:
        if not device.startswith("cuda"):
            print("error: multi-process training (WORLD_SIZE > 1) needs --device cuda",
                  file=sys.stderr)  # fmt: skip
            return 2
        device = f"cuda:{int(os.getenv('LOCAL_RANK', '0'))}"  # rsl-rl requires cuda:LOCAL_RANK
    if device.startswith("cuda") and not torch.cuda.is_available():
        print("error: --device cuda but torch sees no CUDA device", file=sys.stderr)
        return 2
    backend = args.backend or backend_for_device(device)
    existing = checkpoints(out) if out.is_dir() else []
    if existing and not args.resume:
        print(f"error: {out} already holds checkpoints; pass --resume to continue or choose "
              f"another --out", file=sys.stderr)  # fmt: skip
        return 2
    seed = cfg.seed + 1000 * rank
    if args.resume and existing:
        # A resumed run draws fresh episodes (the env state is not in the checkpoint).
        seed += 7919 * (int(existing[-1].stem.split("_")[1]) + 1)
    runner = build_runner(cfg, out=out, num_envs=cfg.training.num_envs, device=device,
                          backend=backend, threads=cfg.training.env_threads, seed=seed,
                          model_cfg=model_cfg, config_path=args.config)  # fmt: skip
    if args.resume and existing:
        nxt = runner.resume_from(existing[-1])
        print(f"resumed from {existing[-1]} (continuing at iteration {nxt})", file=sys.stderr)
    t0 = time.time()
    runner.learn_to(cfg.training.iterations)
    if rank == 0 and (out / "rewards.csv").exists():
        from training.run_plots import plot_rewards_csv

        plot_rewards_csv(out / "rewards.csv", out / "rewards.png")
    print(f"done: {cfg.training.iterations} iterations in {out} ({time.time() - t0:.0f} s)",
          file=sys.stderr)  # fmt: skip
    runner.env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
