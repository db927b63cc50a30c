"""``python -m training.train --stage 2|3`` and the baselines: from arguments to a finished run.

    --stage 2 --low-level RUN_OR_CKPT           the planner over a frozen Stage 1 low level
    --stage 2 --method direct-ppo|amp           the baselines (joint actions, no motion prior /
                                                the AMP prior on the reference clips)
    --stage 2 --ablation no-staging             planner + low level jointly, from scratch
    --stage 2 --ablation stage2-only            the planner as its own result (no Stage 3)

Stage 3 (``--stage 3 --init STAGE2_RUN --positives F``): ``training.tasks.stage3_train``.
A run directory is resumable (``--resume``) like Stage 1's.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

from hb_drake.config import ConfigError, load_config
from training.run_args import resume, run_overrides, run_seed


def _stage2_overrides(args) -> dict:
    o = run_overrides(args)
    o["task"] = {"low_level": args.low_level} if args.low_level else {}
    return o


def style_cfg_from(st, positives: str | None = None, seed: int = 0) -> dict:
    """The StylePPO/AmpPPO ``style_cfg`` from stage3.yaml's style or amp section (every field
    of the section, the positives file and the discriminator's sampling seed)."""
    d = dataclasses.asdict(st)
    d["hidden_dims"] = list(st.hidden_dims)
    d["seed"] = seed
    if positives is not None:
        d["reference"] = str(positives)
    return d


def method_of(args) -> str:
    if args.ablation == "no-staging":
        if args.method not in (None, "planner"):
            raise ValueError("--ablation no-staging trains the planner and low level jointly; "
                             "it does not combine with --method")  # fmt: skip
        return "no-staging"
    return args.method or "planner"


def finish(runner, out: Path, iterations: int, title: str) -> None:
    t0 = time.time()
    runner.learn_to(iterations)
    if (out / "rewards.csv").exists():
        from training.tasks.stage2_plots import plot_stage2_csv

        plot_stage2_csv(out / "rewards.csv", out / "rewards.png", title)
    print(f"done: {iterations} iterations in {out} ({time.time() - t0:.0f} s)", file=sys.stderr)
    runner.env.close()


def run_stage2(args, device: str, backend: str, out: Path, existing: list[Path]) -> int:
    from training.config import load_stage2_config, load_stage3_config
    from training.networks.frozen_low_level import FrozenLowLevel, resolve_low_level
    from training.tasks.stage2_runner import build_stage2_runner

    try:
        method = method_of(args)
        cfg = load_stage2_config(args.config, _stage2_overrides(args))
        model_cfg = load_config(args.config)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    low_level = None
    if method in ("planner", "style") or cfg.task.low_level:
        try:
            low_level = FrozenLowLevel(resolve_low_level(cfg.task.low_level))
        except (FileNotFoundError, ValueError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    style = None
    if method == "amp":
        s3 = load_stage3_config(args.config)
        style = style_cfg_from(s3.amp, seed=cfg.seed)
    runner = build_stage2_runner(cfg, method=method, out=out, num_envs=cfg.training.num_envs,
                                 device=device, backend=backend, threads=cfg.training.env_threads,
                                 seed=run_seed(cfg.seed, existing), low_level=low_level,
                                 style_cfg=style,
                                 extra_config={"ablation": args.ablation or "none"},
                                 model_cfg=model_cfg, config_path=args.config)
    resume(runner, existing)
    finish(runner, out, cfg.training.iterations, f"{method} ({out.name})")
    return 0
