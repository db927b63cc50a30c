"""``python -m training.train --stage 3 --init STAGE2_RUN --positives PAIRS.npz``: the planner
with the latent-style reward (``training.algorithms.style_ppo.StylePPO``).

The task, reward, networks and PPO settings are the Stage 2 run's (its config.yaml), the
discriminator's and the run length ``stage3.yaml``'s. The run starts from the Stage 2 run's
newest checkpoint (actor and critic; a fresh optimizer and iteration counter) over the same
frozen low level (checked by SHA-256); ``--resume`` continues a Stage 3 run.
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch
import yaml

from hb_drake.config import ConfigError, load_config
from training.run_args import resume, run_overrides, run_seed
from training.tasks.stage2_train import finish, style_cfg_from


def load_run_config(run: Path):
    """The Stage2Config a Stage 2 run was trained with (its config.yaml)."""
    from training.config import load_stage2_config

    data = yaml.safe_load((run / "config.yaml").read_text())
    data = {k: v for k, v in data.items() if k in {"seed", "task", "rewards", "networks", "ppo",
                                                   "training"}}  # fmt: skip
    return load_stage2_config(None, data)


def run_stage3(args, device: str, backend: str, out: Path, existing: list[Path]) -> int:
    import dataclasses

    from training.config import load_stage3_config
    from training.export import latest_model
    from training.networks.frozen_low_level import FrozenLowLevel
    from training.tasks.stage2_runner import build_stage2_runner

    if not args.init:
        print("error: --stage 3 needs --init STAGE2_RUN (the planner run it continues)",
              file=sys.stderr)  # fmt: skip
        return 2
    if not args.positives or not Path(args.positives).is_file():
        print(f"error: --stage 3 needs --positives FILE, the Stage 1 (z, s~) pairs of "
              f"python -m training.collect_latents (got {args.positives!r})", file=sys.stderr)
        return 2
    init = Path(args.init)
    try:
        init_model = latest_model(init)
        cfg2 = load_run_config(init if init.is_dir() else init.parent)
        cfg3 = load_stage3_config(args.config, run_overrides(args, threads=False))
        model_cfg = load_config(args.config)
    except (ConfigError, FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    saved = torch.load(init_model, map_location="cpu", weights_only=False)
    lay = saved["infos"]["layout"]
    if lay.get("method") not in ("planner", "style"):
        print(f"error: {init_model} is a {lay.get('method')!r} run, Stage 3 continues a planner",
              file=sys.stderr)  # fmt: skip
        return 2
    cfg = dataclasses.replace(cfg2, seed=cfg3.seed, training=cfg3.training)
    low_level = FrozenLowLevel(lay["low_level"])
    if lay.get("low_level_sha256") and low_level.sha256 != lay["low_level_sha256"]:
        print(f"error: {lay['low_level']} changed since {init_model} (SHA-256)", file=sys.stderr)
        return 2
    style = style_cfg_from(cfg3.style, args.positives, seed=cfg3.seed)
    runner = build_stage2_runner(cfg, method="style", out=out, num_envs=cfg.training.num_envs,
                                 device=device, backend=backend, threads=cfg.training.env_threads,
                                 seed=run_seed(cfg.seed, existing), low_level=low_level,
                                 style_cfg=style,
                                 extra_config={"init": str(init_model),
                                               "positives": str(args.positives),
                                               "stage3": dataclasses.asdict(cfg3)},
                                 model_cfg=model_cfg, config_path=args.config)
    if existing:
        resume(runner, existing)
    else:
        runner.alg.load(saved, {"actor": True, "critic": True}, strict=True)
    finish(runner, out, cfg.training.iterations, f"stage 3 ({out.name})")
    return 0
