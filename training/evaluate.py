"""Evaluate a player on the reference design's protocol in Drake or MuJoCo.

    python -m training.evaluate --player model-based|CKPT_DIR [--engine drake|mujoco]
        [--serves 1000] [--seed S] [--protocol paper|bwf] [--workers N] [--out DIR]
        [--block-serves 10] [--stage1-run DIR] [--config FILE.yaml] [--no-progress]

Outputs in DIR (default ``runs/eval-<engine>-<protocol>-<UTC time>/``): ``serves/`` (one record
and one joint-sample file per finished serve), ``serves.csv`` and ``metrics.json`` (SR, SR-F/B/J,
AC, joint acceleration / jerk / torque at the stated sample rate, JFID and its reference set,
serves, hits, falls, protocol, engine, player, seed, config, code version), rewritten after every
block and on Ctrl-C, SIGTERM or a crash. Protocol and metric definitions: docs/evaluation.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from hb_drake.evaluation.protocol import (
    DEFAULT_BLOCK_SERVES, PROTOCOL_NAMES, apply_protocol, blocks, get_protocol,
)  # fmt: skip

MODEL_BASED = "model-based"


def check_player(player: str) -> None:
    """``model-based`` or an existing checkpoint directory (clear error otherwise)."""
    if player == MODEL_BASED:
        return
    if not Path(player).is_dir():
        raise FileNotFoundError(f"--player {player}: neither '{MODEL_BASED}' nor a checkpoint "
                                f"directory")  # fmt: skip


_RESUME_KEYS = ("protocol", "engine", "player", "seed", "block_serves")


def _config_differences(a, b, prefix: str = "") -> list[str]:
    """The dotted keys where two configuration documents (``rally_run.config_dict`` form, or
    the same read back from JSON) differ."""
    import json

    from hb_drake.diagrams.rally_run import json_default

    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b))
                for d in _config_differences(a.get(k), b.get(k), f"{prefix}{k}.")]  # fmt: skip
    # Compared as JSON text: NaN equals NaN there, and a tuple its list.
    # (json_default: as metrics.json writes them).
    same = (json.dumps(a, sort_keys=True, default=json_default)
            == json.dumps(b, sort_keys=True, default=json_default))  # fmt: skip
    return [] if same else [prefix.rstrip(".")]


def _check_resume(out: Path, info: dict) -> float:
    """A run directory that already holds serves must be the same evaluation (protocol, engine,
    player, seed, blocks, configuration); returns its wall time so far (0 for a new run). Serves
    recorded by another code version are kept, with a warning (their outcomes may differ from
    what this code would give), and that version is listed in ``info["earlier_code_versions"]``
    (so in metrics.json) from then on."""
    import json
    import warnings

    path = out / "metrics.json"
    if not path.is_file():
        if any((out / "serves").glob("serve_*.json")):
            raise ValueError(f"{out}: serve records without metrics.json; use a new --out")
        return 0.0
    prior = json.loads(path.read_text())
    diff = [k for k in _RESUME_KEYS if prior.get(k) != info[k]]
    if "config" in prior:
        keys = _config_differences(prior["config"], info["config"])
        if keys:
            diff.append("config: " + ", ".join(keys[:3]) + (" ..." if len(keys) > 3 else ""))
    if diff:
        raise ValueError(f"{out} holds another evaluation (differs in {', '.join(diff)}); "
                         f"use a new --out")  # fmt: skip
    # Every other code version that recorded serves here stays in the run's metrics.json.
    earlier = set(prior.get("earlier_code_versions", ()))
    earlier.add(prior.get("code_version", info["code_version"]))
    earlier.discard(info["code_version"])
    if earlier:
        info["earlier_code_versions"] = sorted(earlier)
        warnings.warn(f"{out}: resuming serves recorded by code {', '.join(sorted(earlier))} "
                      f"with code {info['code_version']}; use a new --out for one code version",
                      stacklevel=2)  # fmt: skip
    return float(prior.get("wall_time_s") or 0.0)


def evaluate(*, player: str, engine: str = "drake", serves: int = 1000, seed: int | None = None,
             protocol: str = "paper", workers: int = 1, out: str | Path | None = None,
             block_serves: int = DEFAULT_BLOCK_SERVES, stage1_run: str | None = None,
             config_path: str | None = None, progress: bool = True) -> dict:  # fmt: skip
    """Run the evaluation (module docstring); returns the metrics.json document."""
    from tqdm import tqdm

    from hb_drake.config import load_config
    from training.evaluation.reference import load_reference
    from training.evaluation.runner import (
        BlockTask, make_engine, pending_blocks, run_blocks, sigterm_stops,
    )  # fmt: skip
    from hb_drake.diagrams.rally_run import config_dict
    from training.evaluation.summary import code_version, write_outputs

    proto = get_protocol(protocol)
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    blocks(serves, block_serves)  # validates the counts
    check_player(player)
    base = load_config(config_path)
    config = apply_protocol(base, proto, seed=base.seed if seed is None else seed)
    eng = make_engine(engine, config, player)
    eng.check_player()  # a checkpoint the runtime refuses is refused before anything runs
    reference = load_reference(stage1_run)
    out = Path(out) if out is not None else Path("runs") / (
        f"eval-{engine}-{protocol}-" + datetime.now(UTC).strftime("%Y%m%d-%H%M%S"))
    out.mkdir(parents=True, exist_ok=True)
    info = {"protocol": proto.name, "protocol_params": proto.as_dict(), "engine": engine,
            "player": player, "seed": int(config.seed), "serves_planned": int(serves),
            "block_serves": int(block_serves), "workers": int(workers),
            "config": config_dict(config), "complete": False, "stopped_by": "running",
            "wall_time_s": 0.0, "code_version": code_version()}  # fmt: skip
    prior_wall_s = _check_resume(out, info)
    todo = pending_blocks(out, serves, block_serves)
    tasks = [BlockTask(engine, config, player, str(out), b, a, z) for b, a, z in todo]
    from hb_drake.evaluation.records import load_rows

    done_rows = load_rows(out)
    tally = {"n": len(done_rows), "ok": sum(r["outcome"] == "success" for r in done_rows)}
    bar = tqdm(total=serves, initial=tally["n"], desc=f"{engine}/{protocol}", unit="serve",
               disable=not progress)  # fmt: skip
    t0 = time.perf_counter()

    def on_progress(item):
        tally["n"] += 1
        tally["ok"] += item[1] == "success"
        bar.update(1)
        bar.set_postfix_str(f"SR {tally['ok'] / tally['n']:.3f}")

    def on_block_done():
        info["wall_time_s"] = prior_wall_s + time.perf_counter() - t0
        write_outputs(out, info, reference, eng.sample_rate_hz)

    try:
        with sigterm_stops():
            run_blocks(tasks, workers, on_progress, on_block_done)
        info["complete"], info["stopped_by"] = True, "finished"
    except BaseException as e:
        info["stopped_by"] = ("KeyboardInterrupt" if isinstance(e, KeyboardInterrupt)
                              else f"{type(e).__name__}: {e}")  # fmt: skip
        raise
    finally:
        bar.close()
        info["wall_time_s"] = prior_wall_s + time.perf_counter() - t0
        doc = write_outputs(out, info, reference, eng.sample_rate_hz)
        doc["out_dir"] = str(out)
    return doc


def main(argv: list[str] | None = None) -> int:
    from hb_drake.config import ConfigError
    from hb_drake.policies.checkpoint import CheckpointError
    from training.evaluation.runner import Terminated

    p = argparse.ArgumentParser(prog="python -m training.evaluate", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--player", required=True, help=f"'{MODEL_BASED}' or a checkpoint directory")
    p.add_argument("--engine", default="drake", choices=("drake", "mujoco"))
    p.add_argument("--serves", type=int, default=1000)
    p.add_argument("--seed", type=int, default=None, help="default: the config's seed")
    p.add_argument("--protocol", default="paper", choices=PROTOCOL_NAMES)
    p.add_argument("--workers", type=int, default=1, help="processes (results do not depend on it)")
    p.add_argument("--out", default=None)
    p.add_argument("--block-serves", type=int, default=DEFAULT_BLOCK_SERVES,
                   help="serves per block (each block starts from the home stance)")
    p.add_argument("--stage1-run", default=None,
                   help="Stage 1 run directory: its positive rollouts are the JFID reference")
    p.add_argument("--config", default=None, help="YAML merged over the default config")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    try:
        doc = evaluate(player=a.player, engine=a.engine, serves=a.serves, seed=a.seed,
                       protocol=a.protocol, workers=a.workers, out=a.out,
                       block_serves=a.block_serves, stage1_run=a.stage1_run,
                       config_path=a.config, progress=not a.no_progress)  # fmt: skip
    except (ConfigError, CheckpointError, FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: every finished serve is kept (serves.csv, metrics.json)",
              file=sys.stderr)
        return 130
    except Terminated:
        print("terminated (SIGTERM): every finished serve is kept (serves.csv, metrics.json)",
              file=sys.stderr)
        return 143
    print(f"{doc['engine']} / {doc['protocol']} / {doc['player']}: {doc['serves']} serves "
          f"(of {doc['serves_planned']}), SR {doc['sr']:.3f} (F {doc['sr_f']:.3f} B "
          f"{doc['sr_b']:.3f} J {doc['sr_j']:.3f}), AC {doc['ac']:.2f}, falls {doc['falls']}, "
          f"JFID {doc['jfid']:.2f}, wall {doc['wall_time_s']:.0f} s -> {doc['out_dir']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
