"""The whole method from one command: Stage 1 -> export -> Stage 2 -> collect -> Stage 3 -> export.

    python -m training.pipeline --preset cpu-smoke|paper [--device cpu|cuda] [--out DIR]

Steps, each in its own directory under ``--out`` (default ``runs/pipeline-<preset>``):

  stage1/        ``training.train --stage 1`` (the preset's overrides of stage1.yaml)
  stage1/export  ``training.export``: low_level.npz (+ skill_encoder.npz)
  stage2/        ``training.train --stage 2 --low-level stage1/export``
  latents.npz    ``training.collect_latents stage1`` (the Stage 3 positives)
  stage3/        ``training.train --stage 3 --init stage2 --positives latents.npz``
  policy/        planner.npz + low_level.npz: ``python -m hb_drake.diagrams.rally --policy
                 DIR/policy`` loads it (the pipeline builds that diagram as its last check)

A step whose ``<step>.done`` marker exists is skipped; an interrupted training step resumes
from its newest checkpoint (``--resume``), an interrupted collection from its chunks. The
preset configs are written to ``configs/`` (``configs/all.yaml``: every section, for the
baselines and ablations at the preset's scale); ``timings.json`` records each step's wall time.

Multi-GPU (``torchrun --nproc_per_node=G -m training.pipeline --preset paper --device cuda``):
the training steps run on every rank (rsl-rl's distributed runner); exports, collection and the
check run on rank 0 while the other ranks wait for their markers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import yaml

from hb_drake.atomic_file import atomic_write

PRESETS_PATH = Path(__file__).with_name("config") / "pipeline.yaml"
STEPS = ("stage1", "export1", "stage2", "collect", "stage3", "export", "check")


def load_preset(name: str) -> dict:
    presets = yaml.safe_load(PRESETS_PATH.read_text())
    if name not in presets:
        raise ValueError(f"unknown preset {name!r}; known: {sorted(presets)}")
    return presets[name]


def _rank() -> int:
    return int(os.getenv("RANK", "0"))


def _wait_for(marker: Path, poll_s: float = 5.0) -> None:
    while not marker.exists():
        time.sleep(poll_s)


def run_pipeline(preset: str, out: Path, device: str | None = None, progress: bool = True) -> dict:
    """Run (or finish) every step; returns {step: wall seconds of this call}."""
    from training import train
    from training.collect_latents import collect
    from training.config import load_stage3_config
    from training.export import export_stage1
    from training.tasks.stage2_export import export_stage2_run

    p = load_preset(preset)
    device = device or p.get("device", "cpu")
    out.mkdir(parents=True, exist_ok=True)
    cfg_dir = out / "configs"
    cfg_dir.mkdir(exist_ok=True)
    for k in ("stage1", "stage2", "stage3"):  # the one user-file format: training: {stageN: ...}
        user = {"training": {k: p.get(k) or {}, "env": p.get("env") or {}}}
        (cfg_dir / f"{k}.yaml").write_text(yaml.safe_dump(user, sort_keys=False))
    # Every section in one file: the baselines and ablations at the preset's scale
    # (training.train --method direct-ppo|amp / --ablation ... --config configs/all.yaml).
    user = {"training": {k: p.get(k) or {} for k in ("stage1", "stage2", "stage3", "env")}}
    (cfg_dir / "all.yaml").write_text(yaml.safe_dump(user, sort_keys=False))
    coll = load_stage3_config(None, {"collect": p.get("collect") or {}}).collect
    timings: dict[str, float] = {}
    tpath = out / "timings.json"
    if tpath.exists():
        timings.update(json.loads(tpath.read_text()))

    def train_step(stage: int, run: Path, extra: list[str]) -> None:
        argv = ["--stage", str(stage), "--config", str(cfg_dir / f"stage{stage}.yaml"),
                "--out", str(run), "--device", device, *extra]
        if run.is_dir() and any(run.glob("model_*.pt")):
            argv.append("--resume")
        rc = train.main(argv)
        if rc != 0:
            raise RuntimeError(f"training.train {' '.join(argv)} exited with {rc}")

    actions = {
        "stage1": (True, lambda: train_step(1, out / "stage1", [])),
        "export1": (False, lambda: export_stage1(out / "stage1", out / "stage1" / "export")),
        "stage2": (True, lambda: train_step(2, out / "stage2",
                                            ["--low-level", str(out / "stage1" / "export")])),
        "collect": (False, lambda: collect(out / "stage1", out / "latents.npz", pairs=coll.pairs,
                                           chunk_pairs=coll.chunk_pairs, num_envs=coll.num_envs,
                                           seed=0, stochastic=coll.policy == "sample",
                                           progress=progress, device=device)),
        "stage3": (True, lambda: train_step(3, out / "stage3",
                                            ["--init", str(out / "stage2"),
                                             "--positives", str(out / "latents.npz")])),
        "export": (False, lambda: export_stage2_run(out / "stage3", out / "policy")),
        "check": (False, lambda: _check_runtime_loads(out / "policy")),
    }  # fmt: skip
    for step in STEPS:
        marker = out / f"{step}.done"
        if marker.exists():
            continue
        everywhere, fn = actions[step]
        if not everywhere and _rank() != 0:
            _wait_for(marker)
            continue
        print(f"[pipeline] {step} ...", file=sys.stderr)
        t0 = time.time()
        fn()
        timings[step] = timings.get(step, 0.0) + time.time() - t0
        if _rank() == 0:
            with atomic_write(tpath, "w") as f:
                json.dump(timings, f, indent=1)
            marker.write_text(json.dumps({"seconds": timings[step]}))
    return timings


def _check_runtime_loads(policy_dir: Path) -> None:
    """Build the Drake rally diagram with the exported policy (refuses a misfit checkpoint)."""
    from hb_drake.config import load_config
    from hb_drake.diagrams.rally_build import build_rally_diagram

    _, handles = build_rally_diagram(load_config(), str(policy_dir))
    print(f"[pipeline] the Drake rally loads {handles.policy_name}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m training.pipeline",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--preset", required=True, choices=("cpu-smoke", "paper"))
    ap.add_argument("--device", default=None, help="torch device (default: the preset's)")
    ap.add_argument("--out", default=None, help="run directory (default runs/pipeline-<preset>)")
    args = ap.parse_args(argv)
    out = Path(args.out or f"runs/pipeline-{args.preset}")
    try:
        timings = run_pipeline(args.preset, out, args.device)
    except (FileNotFoundError, ValueError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    total = sum(timings.values())
    for k, v in timings.items():
        print(f"{k:>8s}: {v:7.1f} s")
    print(f"   total: {total:7.1f} s")
    print(f"policy: {out / 'policy'} (python -m hb_drake.diagrams.rally --policy {out / 'policy'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
