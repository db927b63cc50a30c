"""The GPU check: one command on a CUDA machine measures the mujoco_warp training path.

    benchmarks/gpu_check.sh            (= python -m benchmarks.gpu_check)
    benchmarks/gpu_check.sh --smoke    (tiny sizes on Warp's CPU device, no install: the test)

Steps, each in its own subprocess with its own timeout, so a failure or a hang in one still
reports the others:

  1. install: the locked GPU extra (``pip install -r requirements-gpu.lock`` and the project);
  2. device: what Warp and torch see (and ``nvidia-smi``);
  3. throughput at 1024, 4096 and 8192 worlds: physics steps/s and policy steps/s of the bare
     G1 (``WarpBackend.advance``, home targets) and of the full Stage 1 env (``TaskVecEnv.step``
     with zero actions: physics + shuttle + task + observations);
  4. train: Stage 1 PPO at 4096 worlds for a fixed 3 minutes: iterations, samples/s and the
     reward curve (the run's rewards.csv).

Everything goes to ``$OUT/gpu_check.json`` and ``gpu_check.png`` (``runs/gpu_check/`` when OUT
is unset). The locked torch is the CPU build: the policy then runs on the CPU and only the
physics on the GPU (the JSON records torch's device).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
# Per-step timeouts (s) and a total budget: a step never gets more than what is left of it, and
# steps past it are skipped, so the whole check ends within the budget (under 8 minutes).
FULL = {"sizes": (1024, 4096, 8192), "train_worlds": 4096, "train_s": 180.0, "rounds": 10,
        "budget_s": 470, "timeouts": {"install": 150, "device": 60, "throughput": 90,
                                      "train": 240}}
SMOKE = {"sizes": (2,), "train_worlds": 2, "train_s": 5.0, "rounds": 2, "budget_s": 1500,
         "timeouts": {"install": 1, "device": 120, "throughput": 300, "train": 400}}


def _step(args: list[str], timeout_s: float) -> dict:
    """Run ``python -m benchmarks.gpu_check --step ...``; its last stdout line is JSON."""
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "benchmarks.gpu_check", *args]
    try:
        r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as e:
        tail = (e.stderr or b"")[-2000:]
        tail = tail.decode(errors="replace") if isinstance(tail, bytes) else tail
        return {"status": "timeout", "seconds": time.perf_counter() - t0, "error": tail}
    out = {"seconds": time.perf_counter() - t0}
    lines = r.stdout.strip().splitlines()
    if r.returncode == 0 and lines:
        try:
            return {**out, "status": "ok", "data": json.loads(lines[-1])}
        except json.JSONDecodeError:
            pass
    return {**out, "status": "failed", "error": (r.stdout + r.stderr)[-3000:]}


# -- the steps (each runs in its own process) --------------------------------------------------
def step_device(device: str) -> dict:
    import torch

    from training.env.warp_runtime import import_warp, kernel_cache_dir, resolve_device

    _, wp = import_warp()
    info = {"warp_version": wp.config.version, "warp_devices": [str(d) for d in wp.get_devices()],
            "warp_device": resolve_device(wp, device), "torch": torch.__version__,
            "torch_cuda": torch.cuda.is_available(), "kernel_cache": str(kernel_cache_dir())}
    try:
        smi = subprocess.run(["nvidia-smi", "--query-gpu=name,memory.total,driver_version",
                              "--format=csv,noheader"], capture_output=True, text=True, timeout=20)
        info["nvidia_smi"] = smi.stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        info["nvidia_smi"] = None
    return info


def _torch_device(device: str) -> str:
    import torch

    return device if device.startswith("cuda") and torch.cuda.is_available() else "cpu"


def step_throughput(kind: str, worlds: int, device: str, rounds: int) -> dict:
    import numpy as np

    from hb_drake.config import load_config

    nstep = load_config().sim.decimation
    t0 = time.perf_counter()
    if kind == "bare":
        from training.env import load_env_config
        from training.env.mj_model import EnvModel
        from training.env.warp_backend import WarpBackend

        env_cfg = load_env_config()
        env_model = EnvModel(load_config(), env_cfg.tracked_bodies, env_cfg.foot_bodies)
        home = env_model.home_qpos(-2.5, 0.0, 0.0)
        backend = WarpBackend(env_model.model, worlds, device=device)
        backend.set_states(np.arange(worlds), np.tile(
            np.concatenate([[0.0], home, np.zeros(env_model.model.nv)]), (worlds, 1)))
        ctrl = np.tile(home[7:], (worlds, 1))

        def call():
            backend.advance(ctrl, nstep)
    else:
        import torch

        from training.config import load_stage1_config
        from training.tasks.stage1_env import make_stage1_env

        env = make_stage1_env(load_stage1_config(), num_envs=worlds, seed=0,
                              device=_torch_device(device), backend="warp",
                              physics_device=device)  # fmt: skip
        zeros = torch.zeros(worlds, env.num_actions)

        def call():
            env.step(zeros)
    call()  # compile / load the kernels, capture the graph
    setup_s = time.perf_counter() - t0
    times = []
    for _ in range(rounds):
        t1 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t1)
    policy_rate = worlds / float(np.median(times))
    result = {"kind": kind, "worlds": worlds, "setup_s": setup_s,
              "median_call_s": float(np.median(times)), "policy_steps_per_s": policy_rate,
              "physics_steps_per_s": policy_rate * nstep}
    if kind == "bare":  # the per-policy-step device->host copy of the sensor samples
        copies = []
        for _ in range(rounds):
            t1 = time.perf_counter()
            backend._samples[nstep].numpy()
            copies.append(time.perf_counter() - t1)
        result["samples_copy_s"] = float(np.median(copies))
    return result


def step_train(worlds: int, device: str, seconds: float, out: Path) -> dict:
    import csv

    from training.config import load_stage1_config
    from training.train import build_runner

    cfg = load_stage1_config(overrides={"training": {"num_envs": worlds, "save_interval": 100000}})
    t0 = time.perf_counter()
    runner = build_runner(cfg, out=out, num_envs=worlds, device=_torch_device(device),
                          backend="warp", physics_device=device)  # fmt: skip
    if runner.device == "cpu":
        import torch

        # build_runner keeps torch to one thread next to the CPU physics pool; with the
        # physics on the GPU the PPO update may use every core.
        torch.set_num_threads(max(1, len(os.sched_getaffinity(0))))
    setup_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    while time.perf_counter() - t1 < seconds:
        runner.learn_to(runner.next_iteration + 1, progress=False)
    elapsed = time.perf_counter() - t1
    iterations = runner.next_iteration
    runner.env.close()
    with open(out / "rewards.csv") as f:
        rows = list(csv.DictReader(f))
    curve = [float(r.get("mean_episode_reward") or "nan") for r in rows]
    return {"worlds": worlds, "setup_s": setup_s, "train_s": elapsed, "iterations": iterations,
            "samples_per_s": iterations * cfg.ppo.num_steps_per_env * worlds / elapsed,
            "mean_episode_reward": curve,
            "track_reward": [sum(float(v) for k, v in r.items() if k.startswith("Reward/track/")
                                 and v) for r in rows]}  # fmt: skip


# -- the driver ---------------------------------------------------------------------------------
def _plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4))
    for kind in ("bare", "stage1"):
        pts = [(r["data"]["worlds"], r["data"]["physics_steps_per_s"])
               for k, r in results["steps"].items() if k.startswith(f"throughput_{kind}_")
               and r["status"] == "ok"]  # fmt: skip
        if pts:
            ax0.plot(*zip(*sorted(pts)), "o-", label=kind)
    ax0.set(xscale="log", yscale="log", xlabel="worlds", ylabel="physics steps/s",
            title="env throughput")  # fmt: skip
    ax0.legend()
    train = results["steps"].get("train", {})
    if train.get("status") == "ok":
        ax1.plot(train["data"]["mean_episode_reward"], label="mean episode reward")
        ax1.plot(train["data"]["track_reward"], label="tracking reward (per step)")
        ax1.legend()
    ax1.set(xlabel="iteration", title="Stage 1, fixed wall time")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_all(smoke: bool, device: str, out: Path, install: bool) -> dict:
    p = SMOKE if smoke else FULL
    out.mkdir(parents=True, exist_ok=True)
    results: dict = {"smoke": smoke, "device": device, "started": time.strftime("%F %T %Z"),
                     "steps": {}}  # fmt: skip
    steps = results["steps"]
    deadline = time.perf_counter() + p["budget_s"]

    def run_step(name: str, args: list[str], timeout_s: float, reserve_s: float = 0.0) -> None:
        left = deadline - reserve_s - time.perf_counter()
        if left < 5.0:
            record(name, {"status": "skipped", "seconds": 0.0, "error": "total budget spent"})
        else:
            record(name, _step(args, min(timeout_s, left)))

    def record(name: str, result: dict) -> None:
        steps[name] = result
        print(f"[gpu_check] {name}: {result['status']} ({result['seconds']:.0f} s)"
              + (f" {result.get('data')}" if result["status"] == "ok" else
                 f"\n{result.get('error', '')[-800:]}"), flush=True)  # fmt: skip
        (out / "gpu_check.json").write_text(json.dumps(results, indent=1))

    if install and not smoke:
        t0 = time.perf_counter()
        try:
            for cmd in ([sys.executable, "-m", "pip", "install", "-q", "-r",
                         "requirements-gpu.lock"],
                        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "-e", "."]):
                subprocess.run(cmd, cwd=REPO, check=True, timeout=p["timeouts"]["install"])
            record("install", {"status": "ok", "seconds": time.perf_counter() - t0, "data": {}})
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as e:
            record("install", {"status": "failed", "seconds": time.perf_counter() - t0,
                               "error": str(e)})  # fmt: skip
    else:
        steps["install"] = {"status": "skipped", "seconds": 0.0}
    run_step("device", ["--step", "device", "--device", device], p["timeouts"]["device"])
    for kind in ("bare", "stage1"):
        for n in p["sizes"]:
            run_step(f"throughput_{kind}_{n}",
                     ["--step", "throughput", "--kind", kind, "--worlds", str(n), "--device",
                      device, "--rounds", str(p["rounds"])], p["timeouts"]["throughput"],
                     reserve_s=p["timeouts"]["train"])
    # The training step keeps its own time: the steps before it leave it in the budget.
    run_step("train", ["--step", "train", "--worlds", str(p["train_worlds"]), "--device", device,
                       "--seconds", str(p["train_s"]), "--out", str(out / "stage1_run")],
             p["timeouts"]["train"])  # fmt: skip
    _plot(results, out / "gpu_check.png")
    results["finished"] = time.strftime("%F %T %Z")
    (out / "gpu_check.json").write_text(json.dumps(results, indent=1))
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks/gpu_check.sh", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes on Warp's CPU device")
    ap.add_argument("--device", default=None, help="Warp device (default cuda:0; cpu in --smoke)")
    ap.add_argument("--no-install", action="store_true", help="skip installing the GPU lock")
    ap.add_argument("--out", default=None, help="output folder (default $OUT or runs/gpu_check)")
    ap.add_argument("--step", choices=("device", "throughput", "train"), help=argparse.SUPPRESS)
    ap.add_argument("--kind", choices=("bare", "stage1"), help=argparse.SUPPRESS)
    ap.add_argument("--worlds", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--rounds", type=int, default=10, help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    device = a.device or ("cpu" if a.smoke else "cuda:0")
    if a.step is not None:  # one step, in its own process: JSON on the last stdout line
        if a.step == "device":
            data = step_device(device)
        elif a.step == "throughput":
            data = step_throughput(a.kind, a.worlds, device, a.rounds)
        else:
            data = step_train(a.worlds, device, a.seconds, Path(a.out))
        print(json.dumps(data))
        return 0
    out = Path(a.out or os.environ.get("OUT") or REPO / "runs" / "gpu_check")
    results = run_all(a.smoke, device, out, install=not a.no_install)
    failed = [k for k, r in results["steps"].items()
              if r["status"] not in ("ok", "skipped") or r.get("error") == "total budget spent"]
    print(f"[gpu_check] wrote {out / 'gpu_check.json'} and {out / 'gpu_check.png'}; "
          f"failed: {failed or 'none'}")  # fmt: skip
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
