"""training.train: CLI refusals, atomic checkpoints, kill + resume, logs, export to Drake."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from hb_drake.models import JOINT_NAMES
from hb_drake.policies.checkpoint import load_policy_checkpoint
from hb_drake.policies.observation_terms import obs_names
from training.export import export_stage1
from training.tasks.stage1 import CONTEXT_GROUPS
from training.train import checkpoints, main

REPO = Path(__file__).resolve().parents[2]
TINY = """
training:
  stage1:
    task:
      clips: [forehand_clear]
    networks:
      encoder_hidden_dims: [16, 16]
      policy_hidden_dims: [16, 16]
      critic_hidden_dims: [16, 16]
    ppo:
      num_steps_per_env: 4
      num_learning_epochs: 1
      num_mini_batches: 1
    training:
      num_envs: 2
      save_interval: 1
      env_threads: 1
"""


@pytest.fixture()
def tiny(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY)
    return p


def _csv_iterations(out: Path) -> list[int]:
    with open(out / "rewards.csv") as f:
        return [int(r["iteration"]) for r in csv.DictReader(f)]


@pytest.mark.parametrize("stage, message", [(2, "no low-level policy given"), (3, "--init")])
def test_stages_2_3_refused_without_their_inputs(stage, message, tmp_path, capsys):
    assert main(["--stage", str(stage), "--out", str(tmp_path / "r")]) == 2
    assert message in capsys.readouterr().err


def test_bad_config_and_existing_run_refused(tmp_path, tiny, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("training:\n  stage1:\n    ppo:\n      gamma: 2.0\n")
    assert main(["--stage", "1", "--config", str(bad), "--out", str(tmp_path / "r")]) == 2
    assert "gamma" in capsys.readouterr().err
    # Stage 1 keys at the top level are the runtime config's, which refuses them by name.
    flat = tmp_path / "flat.yaml"
    flat.write_text("ppo:\n  gamma: 0.9\n")
    assert main(["--stage", "1", "--config", str(flat), "--out", str(tmp_path / "r")]) == 2
    assert "unknown key(s) ['ppo']" in capsys.readouterr().err
    out = tmp_path / "run"
    assert main(["--stage", "1", "--config", str(tiny), "--iterations", "1", "--out",
                 str(out)]) == 0  # fmt: skip
    assert main(["--stage", "1", "--config", str(tiny), "--iterations", "2", "--out",
                 str(out)]) == 2  # fmt: skip
    assert "--resume" in capsys.readouterr().err


@pytest.mark.slow  # training runs
def test_resume_continues_counter_and_weights(tmp_path, tiny):
    out = tmp_path / "run"
    args = ["--stage", "1", "--config", str(tiny), "--out", str(out)]
    assert main(args + ["--iterations", "2"]) == 0
    first = torch.load(checkpoints(out)[-1], weights_only=False)
    assert first["iter"] == 1
    # The resumed runner starts from exactly those weights, at the next iteration.
    from training.config import load_stage1_config
    from training.train import build_runner

    cfg = load_stage1_config(tiny)
    r = build_runner(cfg, out=None, num_envs=2, device="cpu", threads=1)
    assert r.resume_from(checkpoints(out)[-1]) == 2
    for k, v in first["actor_state_dict"].items():
        torch.testing.assert_close(r.alg.actor.state_dict()[k], v)
    r.env.close()
    assert main(args + ["--iterations", "4", "--resume"]) == 0
    last = torch.load(checkpoints(out)[-1], weights_only=False)
    assert last["iter"] == 3
    assert _csv_iterations(out) == [0, 1, 2, 3]
    assert not torch.equal(last["actor_state_dict"]["mlp.0.weight"],
                           first["actor_state_dict"]["mlp.0.weight"])  # fmt: skip
    assert list(out.glob("events.out.tfevents.*"))
    assert (out / "rewards.png").stat().st_size > 10_000
    with open(out / "rewards.csv") as f:
        header = next(csv.reader(f))
    assert {"Reward/track/joint_pos", "Reward/target/racket_pos", "Reward/reg/action_rate",
            "loss/surrogate"} <= set(header)  # fmt: skip


@pytest.mark.slow  # training runs
def test_killed_run_resumes_losing_at_most_one_interval(tmp_path, tiny):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "training.train", "--stage", "1", "--config", str(tiny),
           "--out", str(out)]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd + ["--iterations", "100000"], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        # Wait for the run's own progress (three checkpoints) while it is alive; the cap only
        # keeps a hung run from blocking the suite, far above a loaded machine's start-up.
        deadline = time.monotonic() + 900
        while (proc.poll() is None and time.monotonic() < deadline
               and len(checkpoints(out) if out.is_dir() else []) < 3):  # fmt: skip
            time.sleep(0.2)
        assert proc.poll() is None, f"training exited early (code {proc.returncode})"
        assert len(checkpoints(out)) >= 3, "training made no three checkpoints"
        proc.send_signal(signal.SIGKILL)  # no chance to clean up
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    done = _csv_iterations(out)
    newest = checkpoints(out)[-1]
    saved = torch.load(newest, weights_only=False)  # loads: never half-written
    assert done[-1] - saved["iter"] <= 1  # save_interval = 1: at most one interval lost
    target = saved["iter"] + 3
    subprocess.run(cmd + ["--iterations", str(target), "--resume"], cwd=REPO, env=env,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=180)  # fmt: skip
    assert torch.load(checkpoints(out)[-1], weights_only=False)["iter"] == target - 1
    # every iteration logged once, the redone ones included
    assert _csv_iterations(out) == list(range(target))


@pytest.mark.slow  # training runs
def test_export_loads_in_the_drake_low_level_policy(tmp_path, tiny, drake_plant):
    from hb_drake.config import load_config
    from hb_drake.models.drake_plant import set_home_state
    from hb_drake.systems.low_level_policy import LowLevelPolicy

    out = tmp_path / "run"
    assert main(["--stage", "1", "--config", str(tiny), "--iterations", "1", "--out",
                 str(out)]) == 0  # fmt: skip
    paths = export_stage1(out, out / "export")
    z_names = [f"z/{i}" for i in range(8)]
    low = load_policy_checkpoint(paths["low_level"], expected={
        "kind": "low_level", "joint_names": JOINT_NAMES, "policy_rate_hz": 50.0,
        "physics_rate_hz": 1000.0, "obs_names": z_names + obs_names(CONTEXT_GROUPS)})
    assert low.latent_dim == 8
    plant, _, handles, _ = drake_plant
    pol = LowLevelPolicy(plant, handles, paths["low_level"], load_config().sim)
    ctx = pol.CreateDefaultContext()
    pctx = plant.CreateDefaultContext()
    set_home_state(plant, pctx, handles, (-2.0, 0.0), 0.0)
    pol.GetInputPort("z").FixValue(ctx, np.zeros(8))
    pol.GetInputPort("robot_state").FixValue(
        ctx, plant.GetPositionsAndVelocities(pctx, handles.model_instance))
    ctx.SetDiscreteState(pol.EvalUniquePeriodicDiscreteUpdate(ctx))
    assert np.all(np.isfinite(pol.GetOutputPort("joint_targets").Eval(ctx)))
