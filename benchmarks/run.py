"""``python -m benchmarks.run [NAME ...]`` prints each benchmark's figures (all when no NAME)."""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import platform
import sys
import time

import benchmarks
from benchmarks.registry import BENCHMARKS


def _load_all() -> None:
    for mod in pkgutil.iter_modules(benchmarks.__path__):
        if mod.name not in ("run", "registry"):
            importlib.import_module(f"benchmarks.{mod.name}")


def main(argv: list[str] | None = None) -> int:
    _load_all()
    parser = argparse.ArgumentParser(prog="python -m benchmarks.run", description=__doc__)
    parser.add_argument("names", nargs="*", help=f"benchmarks to run: {sorted(BENCHMARKS)}")
    parser.add_argument("--backend", choices=("cpu", "warp"), default=None,
                        help="physics backend, for the benchmarks that take one (env_throughput)")
    parser.add_argument("--config", default=None,
                        help="YAML merged over hb_drake's default.yaml, for the benchmarks of the "
                             "runtime (balance, legwork, parity, rally_rtf, striker, systems, "
                             "verification); the others measure the defaults")  # fmt: skip
    args = parser.parse_args(argv)
    if args.config is not None:
        from hb_drake.config import ConfigError, load_config

        try:
            load_config(args.config)  # refuse a bad file before anything runs
        except ConfigError as e:
            parser.error(str(e))
    names = args.names or sorted(BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark(s) {unknown}; available: {sorted(BENCHMARKS)}")
    print(f"# hb_drake benchmarks, {time.strftime('%Y-%m-%d %H:%M')}, {platform.machine()}, "
          f"{platform.processor() or 'cpu'}, python {platform.python_version()}")  # fmt: skip
    for name in names:
        t0 = time.perf_counter()
        fn = BENCHMARKS[name]
        kwargs = {}
        if args.backend is not None:
            if "backend" not in inspect.signature(fn).parameters:
                parser.error(f"benchmark {name!r} takes no --backend")
            kwargs["backend"] = args.backend
        if args.config is not None:
            if "config_path" not in inspect.signature(fn).parameters:
                parser.error(f"benchmark {name!r} measures the default configuration and takes "
                             "no --config")  # fmt: skip
            kwargs["config_path"] = args.config
        figures = fn(**kwargs)
        print(f"[{name}] ({time.perf_counter() - t0:.1f} s)")
        for f in figures:
            print(f.line())
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
