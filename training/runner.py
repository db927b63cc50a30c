"""rsl-rl's OnPolicyRunner with atomic checkpoints, a CSV log and a progress bar: the runner of
every training run (Stage 1, Stage 2/3, the baselines)."""

from __future__ import annotations

import contextlib
import csv
import io
from pathlib import Path

import numpy as np
import torch

from hb_drake.atomic_file import atomic_write
from training.distributed import DistributedOnPolicyRunner

KEEP_CHECKPOINTS = 3


def checkpoints(out: Path) -> list[Path]:
    """``model_<it>.pt`` files in ``out``, oldest first."""
    return sorted(out.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))


class Stage1Runner(DistributedOnPolicyRunner):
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
        self.progress_desc = "stage 1 PPO"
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
        row.update({k: float(v) for k, v in stats_dict.items() if k.startswith("Style/")})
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
            post = {"reward": f"{row.get('mean_episode_reward', float('nan')):.2f}"}
            if any(k.startswith("Reward/track/") for k in row):
                post["track"] = f"{_track_sum(row):.2f}"
            if "Style/mean_r_style" in row:
                post["r_style"] = f"{row['Style/mean_r_style']:.3f}"
            self._bar.set_postfix(**post)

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
                             desc=self.progress_desc, unit="it", dynamic_ncols=True)  # fmt: skip
        try:
            self.learn(remaining)
        finally:
            if self._bar is not None:
                self._bar.close()
                self._bar = None


def _track_sum(row: dict) -> float:
    return sum(v for k, v in row.items() if k.startswith("Reward/track/"))
