"""The rally command line: build the rally, run it, print the figures.

    python -m hb_drake.diagrams.rally [--config FILE.yaml] [--serves N] [--seed S]
                                      [--policy model-based|CHECKPOINT] [--out DIR] [--no-replay]

The diagram is built by :mod:`hb_drake.diagrams.rally_build`, run and logged by
:mod:`hb_drake.diagrams.rally_run` (``rally_log.npz`` and ``summary.json`` in ``--out``, then the
replay). ``--policy CHECKPOINT``: a directory holding ``low_level.npz`` (and optionally
``planner.npz``) or ``joint_policy.npz``, as ``training.export`` writes, or one ``low_level`` or
``joint_policy`` checkpoint file.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from hb_drake.config import ConfigError, load_config
from hb_drake.diagrams.rally_build import MODEL_BASED
from hb_drake.diagrams.rally_run import default_run_dir, run_rally
from hb_drake.policies.checkpoint import CheckpointError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hb_drake.diagrams.rally",
                                description="Simulate a G1 badminton rally in Drake and log it.")
    p.add_argument("--config", default=None, help="YAML merged over the default config")
    p.add_argument("--serves", type=int, default=10, help="serves to launch (default 10)")
    p.add_argument("--seed", type=int, default=None, help="seed (default: the config's)")
    p.add_argument("--policy", default=MODEL_BASED,
                   help=f"'{MODEL_BASED}' (default) or a checkpoint directory/file")
    p.add_argument("--out", default=None, help="run directory (default runs/rally-<timestamp>/)")
    p.add_argument("--no-replay", action="store_true", help="skip rendering the replay")
    args = p.parse_args(argv)
    out = Path(args.out) if args.out else default_run_dir()
    try:
        config = load_config(args.config)
        if args.seed is not None:
            config = dataclasses.replace(config, seed=int(args.seed))
        if args.serves < 1:
            raise ValueError(f"--serves must be >= 1, got {args.serves}")
        res = run_rally(config, serves=args.serves, policy=args.policy, out_dir=out,
                        render=False if args.no_replay else None)  # fmt: skip
    except (ConfigError, CheckpointError, FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted: {out / 'rally_log.npz'} holds every completed serve; render it with "
              f"python -m hb_drake.diagrams.replay {out / 'rally_log.npz'}", file=sys.stderr)
        return 130
    s = res.summary
    print(f"policy: {s['policy']}")
    print(f"{s['serves_launched']} serves launched, {s['serves']} judged, {s['hits']} hits, "
          f"{s['successes']} returned: SR {s['sr']:.2f}, "
          f"falls {s['falls']}; {s['sim_time_s']:.1f} s simulated in {s['wall_time_s']:.1f} s "
          f"(real-time factor {s['real_time_factor']:.2f})")  # fmt: skip
    print(f"log: {res.log_path}")
    if res.replay is not None:
        print(res.replay.extent)
        for name, path in res.replay.files.items():
            print(f"{name}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
