"""Collect Stage 3's positives: (z, s~) pairs of the Stage 1 skill encoder + low-level policy.

    python -m training.collect_latents STAGE1_RUN [--pairs N] --out FILE.npz
                                       [--num-envs M] [--chunk-pairs C] [--seed S]

The Stage 1 policy (its newest checkpoint) plays the Stage 1 task with task-randomized hit
targets; at every policy step each world contributes one pair: z = tanh(encoder(obs)) in
[-1, 1]^8 and s~ = the clean robot state (``PLANNER_STATE_GROUPS``: pelvis velocities in B,
gravity in B, joint positions relative to home, joint velocities), the layout of the planner's
"style" observation group. ``--pairs`` defaults to ``collect.pairs`` of ``stage3.yaml``.

Chunked and resumable: chunk k (``collect.chunk_pairs`` pairs) is written atomically to
``FILE.parts/chunk_<k>.npz``; a rerun skips the chunks that exist. One env plays all chunks of
a session, seeded seed + k at its first chunk k (so an uninterrupted run is one seeded
rollout; a resumed one continues from a fresh seeded env). The final FILE (arrays ``x``
(N, 8 + 67) and ``names``) is written once every chunk is there.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
import yaml

from hb_drake.atomic_file import atomic_write
from hb_drake.policies.observation_terms import obs_names
from training.tasks.stage2_terms import PLANNER_STATE_GROUPS, robot_state_groups

LATENT_DIM = 8


def pair_names() -> list[str]:
    return [f"z/{i}" for i in range(LATENT_DIM)] + obs_names(PLANNER_STATE_GROUPS)


def load_stage1_policy(run: Path, num_envs: int, seed: int, threads: int = 0,
                       device: str = "cpu"):  # fmt: skip
    """(runner, cfg) of a Stage 1 run's newest checkpoint on a fresh Stage 1 env (``device``
    cuda: the warp physics backend, as training.train picks it)."""
    from training.env.backend import backend_for_device
    from training.config import load_stage1_config
    from training.export import latest_model
    from training.train import build_runner

    model = latest_model(run)
    run_dir = run if run.is_dir() else run.parent
    data = yaml.safe_load((run_dir / "config.yaml").read_text())
    cfg = load_stage1_config(None, data)
    runner = build_runner(cfg, out=None, num_envs=num_envs, device=device,
                          backend=backend_for_device(device), threads=threads,
                          seed=seed)  # fmt: skip
    runner.load(str(model), map_location=device)
    return runner, cfg


def collect_chunk(runner, pairs: int, stochastic: bool) -> np.ndarray:
    """``pairs`` (z, s~) rows from the runner's env (steps until enough are collected)."""
    env, actor = runner.env, runner.alg.get_policy()
    actor.eval()
    home = env.task.home_q
    rows, have = [], 0
    obs = env.get_observations()
    with torch.no_grad():
        while have < pairs:
            z = actor.skill_latent(obs).cpu().numpy()  # (the worlds' arrays are NumPy)
            terms = robot_state_groups(env.worlds, home)
            s = np.concatenate([terms[g] for g in PLANNER_STATE_GROUPS], axis=1)
            rows.append(np.concatenate([z, s], axis=1).astype(np.float32))
            have += z.shape[0]
            obs, _, _, _ = env.step(actor(obs, stochastic_output=stochastic))
    return np.concatenate(rows)[:pairs]


def collect(run: str | Path, out: str | Path, *, pairs: int, chunk_pairs: int, num_envs: int,
            seed: int = 0, stochastic: bool = False, progress: bool = True,
            threads: int = 0, device: str = "cpu") -> Path:  # fmt: skip
    """Collect ``pairs`` pairs into ``out`` (chunked, resumable); returns ``out``."""
    run, out = Path(run), Path(out)
    if pairs < 1 or chunk_pairs < 1:
        raise ValueError(f"pairs and chunk_pairs must be >= 1, got {pairs}, {chunk_pairs}")
    parts = out.with_name(out.name + ".parts")
    parts.mkdir(parents=True, exist_ok=True)
    n_chunks = -(-pairs // chunk_pairs)
    sizes = [min(chunk_pairs, pairs - k * chunk_pairs) for k in range(n_chunks)]
    bar, runner = None, None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=pairs, desc="collect (z, s~)", unit="pair", dynamic_ncols=True)
    try:
        for k, size in enumerate(sizes):
            path = parts / f"chunk_{k:05d}.npz"
            if path.exists():
                with np.load(path) as f:
                    if f["x"].shape[0] == size:
                        if bar:
                            bar.update(size)
                        continue
            if runner is None:
                runner, _ = load_stage1_policy(run, num_envs, seed + k, threads, device)
            x = collect_chunk(runner, size, stochastic)
            with atomic_write(path) as f:
                np.savez(f, x=x)
            if bar:
                bar.update(size)
    finally:
        if bar:
            bar.close()
        if runner is not None:
            runner.env.close()
    x = np.concatenate([np.load(parts / f"chunk_{k:05d}.npz")["x"] for k in range(n_chunks)])
    with atomic_write(out) as f:
        np.savez(f, x=x, names=np.array(pair_names()), source=np.array(str(run)))
    return out


def main(argv: list[str] | None = None) -> int:
    from training.config import load_stage3_config

    c = load_stage3_config().collect
    p = argparse.ArgumentParser(prog="python -m training.collect_latents",
                                description=__doc__.split("\n")[0])
    p.add_argument("run", help="Stage 1 run directory or model_*.pt")
    p.add_argument("--pairs", type=int, default=c.pairs, help=f"pairs (default {c.pairs})")
    p.add_argument("--out", required=True, help="output .npz")
    p.add_argument("--num-envs", type=int, default=c.num_envs)
    p.add_argument("--chunk-pairs", type=int, default=c.chunk_pairs)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--sample", action="store_true", help="PPO's Gaussian instead of the mean")
    p.add_argument("--device", default="cpu", help="torch device: cpu | cuda (warp physics)")
    args = p.parse_args(argv)
    try:
        out = collect(args.run, args.out, pairs=args.pairs, chunk_pairs=args.chunk_pairs,
                      num_envs=args.num_envs, seed=args.seed,
                      stochastic=args.sample or c.policy == "sample", threads=args.threads,
                      device=args.device)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
