"""The evaluator end to end: a refused checkpoint, fall -> reset -> next serve, worker-count
invariance, the same seed twice, Ctrl-C and SIGTERM keeping the finished serves, workers ending
with their evaluation."""

from __future__ import annotations

import json

import pytest

from hb_drake.config import load_config
from hb_drake.evaluation.protocol import apply_protocol, get_protocol
from hb_drake.evaluation.records import read_csv
from hb_drake.policies.checkpoint import CheckpointError
from training.evaluate import evaluate, main
from training.report import report

_SAME = ("sr", "sr_f", "sr_b", "sr_j", "ac", "joint_acc_radps2", "jerk_radps3", "torque_Nm",
         "jfid", "serves", "hits", "falls", "jfid_windows")  # fmt: skip


def test_refused_checkpoint_is_refused_before_anything_runs(refused_policy, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(CheckpointError):
        evaluate(player=refused_policy, engine="mujoco", serves=1, out=out, progress=False)
    assert not out.exists()
    assert main(["--player", refused_policy, "--serves", "1", "--out", str(out)]) == 2
    assert main(["--player", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert not out.exists()


@pytest.mark.parametrize("engine", ["mujoco", pytest.param("drake", marks=pytest.mark.slow)])
def test_fall_resets_and_the_next_serve_is_played(engine, standing_policy):
    from training.evaluation.runner import make_engine

    cfg = apply_protocol(load_config(), get_protocol("paper"), seed=0)
    rows = []
    make_engine(engine, cfg, standing_policy).play_block(0, 0, 2, lambda r: rows.append(r))
    assert [r.row["serve_index"] for r in rows] == [0, 1]
    segments = {int(s) for r in rows for s in r.motion["segment"]}
    assert len(segments) >= 2, "the fallen robot was never reset"
    # after the reset the robot stands again: the second serve has samples from a new segment
    assert rows[1].row["outcome"] in ("fall", "miss")
    assert any(r.row["outcome"] == "fall" or r.row["fell"] for r in rows)


@pytest.mark.slow
def test_worker_count_invariance_and_same_seed(tmp_path):
    kw = dict(player="model-based", engine="mujoco", serves=2, block_serves=1, seed=4,
              progress=False)  # fmt: skip
    one = evaluate(workers=1, out=tmp_path / "w1", **kw)
    two = evaluate(workers=2, out=tmp_path / "w2", **kw)
    again = evaluate(workers=1, out=tmp_path / "w1b", **kw)
    for d in (two, again):
        assert {k: d[k] for k in _SAME} == {k: one[k] for k in _SAME}
    rows = [read_csv(tmp_path / n / "serves.csv") for n in ("w1", "w2", "w1b")]
    assert rows[0] == rows[1] == rows[2]
    # The striker's plan per serve reaches the MuJoCo engine's records too.
    assert any(r["striker_plan"] == "swing" and r["hit_t_s"] not in ("", "nan") for r in rows[0])
    # And the leg plans each serve played (the player's legwork: jumps on by default).
    kinds = {"none", "step", "lean", "jump", "return"}
    assert all(set(r["legwork_plan"].split("+")) <= kinds for r in rows[0])
    files = report([tmp_path / "w1", tmp_path / "w2"], tmp_path / "rep")
    text = files["md"].read_text()
    assert "PUBLISHED (reference design): Ours" in text and "mujoco" in text
    assert files["png"].stat().st_size > 1000


@pytest.mark.slow
def test_interrupt_keeps_finished_serves(tmp_path, monkeypatch):
    import training.evaluation.runner as runner

    real = runner.write_serve
    calls = []

    def write_then_stop(out_dir, result):
        real(out_dir, result)
        calls.append(result.row["serve_index"])
        if len(calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner, "write_serve", write_then_stop)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        evaluate(player="model-based", engine="mujoco", serves=5, block_serves=5, out=out,
                 progress=False)  # fmt: skip
    m = json.loads((out / "metrics.json").read_text())
    assert m["serves"] == 2 and m["serves_planned"] == 5 and not m["complete"]
    assert m["stopped_by"] == "KeyboardInterrupt"
    assert len(read_csv(out / "serves.csv")) == 2
    text = report([out], tmp_path / "rep")["md"].read_text()
    assert "2 of 5 planned serves finished" in text


def test_resume_refuses_another_evaluation(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.json").write_text(json.dumps(
        {"protocol": "bwf", "engine": "mujoco", "player": "model-based", "seed": 0,
         "block_serves": 10, "wall_time_s": 5.0}))  # fmt: skip
    with pytest.raises(ValueError, match="differs in protocol"):
        evaluate(player="model-based", engine="mujoco", serves=1, seed=0, protocol="paper",
                 out=out, progress=False)  # fmt: skip


def test_resume_refuses_another_configuration_and_warns_of_another_code_version(tmp_path):
    """A run directory made with another configuration is refused, naming the keys that differ;
    one recorded by another code version is resumed with a warning (its serves were judged by
    that code)."""
    from training.evaluate import _check_resume

    out = tmp_path / "run"
    out.mkdir()
    config = {"striker": {"net_accept_margin_m": 0.15, "hit_search_s": [-0.1, 0.3]},
              "shuttle": {"mass_kg": float("nan")}}
    info = {"protocol": "paper", "engine": "drake", "player": "model-based", "seed": 0,
            "block_serves": 10, "config": config, "code_version": "abc"}

    def prior(**changes):
        doc = dict(info, wall_time_s=7.0, **changes)
        (out / "metrics.json").write_text(json.dumps(doc))

    prior()
    assert _check_resume(out, info) == 7.0  # the same evaluation, NaN and lists read back
    other = {"striker": dict(config["striker"], net_accept_margin_m=0.3),
             "shuttle": config["shuttle"]}
    prior(config=other)
    with pytest.raises(ValueError, match=r"differs in config: striker\.net_accept_margin_m"):
        _check_resume(out, info)
    prior(code_version="old")
    resumed = dict(info)
    with pytest.warns(UserWarning, match="recorded by code old with code abc"):
        assert _check_resume(out, resumed) == 7.0
    assert resumed["earlier_code_versions"] == ["old"]
    # Resumed again by this code: the earlier version is still named.
    prior(earlier_code_versions=["old"])
    with pytest.warns(UserWarning, match="recorded by code old with code abc"):
        _check_resume(out, dict(info))
    assert "earlier_code_versions" not in info


_ORPHAN_SCRIPT = '''
import os, signal, sys, time
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor

from training.evaluation.runner import _exit_with_parent


def work(path):
    with open(path + ".tmp", "w") as f:
        f.write(str(os.getpid()))
    os.replace(path + ".tmp", path)
    time.sleep(60)


if __name__ == "__main__":
    pool = ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"),
                               initializer=_exit_with_parent, initargs=(os.getpid(),))
    pool.submit(work, sys.argv[1])
    while not os.path.exists(sys.argv[1]):
        time.sleep(0.05)
    os.kill(os.getpid(), signal.SIGKILL)  # no clean-up of any kind runs
'''


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and has not exited (a zombie has)."""
    import os

    try:
        with open(f"/proc/{pid}/status") as f:
            state = next(line for line in f if line.startswith("State:"))
    except (FileNotFoundError, ProcessLookupError):
        return False
    return "Z" not in state.split()[1] and os.path.exists(f"/proc/{pid}")


@pytest.mark.skipif(not __import__("os").path.isdir("/proc"), reason="reads /proc")
def test_a_worker_ends_when_the_evaluation_is_killed_outright(tmp_path):
    """A pool worker of an evaluation killed with SIGKILL (no clean-up runs) stops within a few
    seconds instead of playing on into the run directory."""
    import subprocess
    import sys
    import time

    script = tmp_path / "orphan.py"
    script.write_text(_ORPHAN_SCRIPT)
    pid_file = tmp_path / "worker.pid"
    proc = subprocess.run([sys.executable, str(script), str(pid_file)], timeout=120)
    assert proc.returncode == -9
    pid = int(pid_file.read_text())
    deadline = time.monotonic() + 10.0
    while _running(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _running(pid), "the orphaned worker is still running"


@pytest.mark.slow
def test_sigterm_stops_the_workers_and_keeps_the_finished_serves(tmp_path):
    """SIGTERM to a pooled evaluation: exit code 143, metrics.json says how it stopped and
    counts what finished, and no worker writes a serve after the exit."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "training.evaluate", "--player", "model-based",
                             "--engine", "mujoco", "--serves", "40", "--block-serves", "2",
                             "--workers", "2", "--out", str(out), "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))))
    deadline = time.monotonic() + 300.0
    while time.monotonic() < deadline and not list((out / "serves").glob("serve_*.json")):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err.decode()[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["stopped_by"] == "Terminated: SIGTERM" and not m["complete"]
    n = len(list((out / "serves").glob("serve_*.json")))
    assert 1 <= m["serves"] == n < 40
    time.sleep(3.0)
    assert len(list((out / "serves").glob("serve_*.json"))) == n
