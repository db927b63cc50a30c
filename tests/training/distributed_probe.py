"""``torchrun ... tests/training/distributed_probe.py PROBE_DIR <training.train args>``: the real
training CLI with a probe on each rank that records what the distributed test checks: the
rank's first observations (its worlds), its policy weights after every update, and whether its
logger writes. Files go to PROBE_DIR (outside the run directory)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import torch

import training.train as train


def main() -> int:
    probe = Path(sys.argv[1])
    probe.mkdir(parents=True, exist_ok=True)
    rank = int(os.environ.get("RANK", "0"))
    build = train.build_runner

    def build_and_probe(*args, **kwargs):
        runner = build(*args, **kwargs)
        obs = runner.env.get_observations()
        torch.save({k: v.clone() for k, v in obs.items()}, probe / f"obs_rank{rank}.pt")

        def after_update(r, it, loss, stats):
            weights = {k: v.detach().clone() for k, v in r.alg.actor.state_dict().items()}
            torch.save({"weights": weights, "writes": r.logger.writer is not None},
                       probe / f"it{it}_rank{rank}.pt")

        runner.iteration_callbacks.append(after_update)
        return runner

    train.build_runner = build_and_probe
    return train.main(sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
