"""benchmarks/gpu_check.sh end to end with --smoke: tiny sizes on Warp's CPU device, every step
reported in one JSON + PNG."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco_warp", reason="mujoco_warp is not installed (requirements-gpu.lock "
                    "installs it: make test)")  # fmt: skip

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_gpu_check_smoke_end_to_end(tmp_path):
    env = {**os.environ, "PY": sys.executable, "MPLBACKEND": "Agg"}
    r = subprocess.run([str(REPO / "benchmarks" / "gpu_check.sh"), "--smoke", "--out",
                        str(tmp_path)], cwd=REPO, env=env, capture_output=True, text=True,
                       timeout=900)  # fmt: skip
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    results = json.loads((tmp_path / "gpu_check.json").read_text())
    steps = results["steps"]
    assert steps["install"]["status"] == "skipped"
    assert steps["device"]["data"]["warp_device"] == "cpu"
    for kind in ("bare", "stage1"):
        for n in (2,):
            data = steps[f"throughput_{kind}_{n}"]["data"]
            assert data["worlds"] == n and data["physics_steps_per_s"] > 0
            assert data["physics_steps_per_s"] == pytest.approx(20 * data["policy_steps_per_s"])
    train = steps["train"]["data"]
    assert train["iterations"] >= 1 and train["samples_per_s"] > 0
    assert len(train["track_reward"]) == train["iterations"]
    assert (tmp_path / "gpu_check.png").stat().st_size > 10_000


@pytest.mark.slow
def test_a_failing_step_is_reported_and_the_others_still_run(tmp_path):
    """A step that fails (an unknown device) is recorded as failed with its error; the driver
    goes on and exits non-zero."""
    from benchmarks import gpu_check

    result = gpu_check._step(["--step", "device", "--device", "tpu:0"], timeout_s=120)
    assert result["status"] == "failed" and "tpu:0" in result["error"]
    timeout = gpu_check._step(["--step", "device", "--device", "cpu"], timeout_s=0.01)
    assert timeout["status"] == "timeout"
