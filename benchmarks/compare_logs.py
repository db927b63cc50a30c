"""``python -m benchmarks.compare_logs A B``: whether two rally logs are bit-identical, array by
array (same seed -> same log: the check for a change that claims to preserve behaviour).

A and B are ``rally_log.npz`` files or the run directories holding them. Prints every array that
differs (missing, another shape or dtype, or other values: the largest absolute difference of a
numeric one) and the outcome of each serve when those differ; exits 0 when every array is
identical (NaN equal to NaN), 1 otherwise.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def _load(path: str) -> dict[str, np.ndarray]:
    p = Path(path)
    if p.is_dir():
        p = p / "rally_log.npz"
    with np.load(p, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def log_differences(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> list[str]:
    """One line per array that is not bit-identical between logs ``a`` and ``b``."""
    out = []
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            out.append(f"{name}: only in {'B' if name not in a else 'A'}")
            continue
        x, y = a[name], b[name]
        if x.shape != y.shape or x.dtype != y.dtype:
            out.append(f"{name}: {x.shape} {x.dtype} vs {y.shape} {y.dtype}")
        elif not np.array_equal(x, y, equal_nan=x.dtype.kind in "fc"):
            if x.dtype.kind in "fiub":
                d = np.nanmax(np.abs(x.astype(float) - y.astype(float)))
                out.append(f"{name}: differs, max |A - B| = {d:.3g}")
            else:
                out.append(f"{name}: differs")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.compare_logs", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", help="rally_log.npz or its run directory")
    p.add_argument("b", help="rally_log.npz or its run directory")
    args = p.parse_args(argv)
    a, b = _load(args.a), _load(args.b)
    diffs = log_differences(a, b)
    for line in diffs:
        print(line)
    if "outcome" in a and "outcome" in b and not np.array_equal(a["outcome"], b["outcome"]):
        print(f"outcomes A: {a['outcome'].tolist()}\noutcomes B: {b['outcome'].tolist()}")
    print("bit-identical" if not diffs else f"{len(diffs)} of {len(set(a) | set(b))} arrays differ")
    return 0 if not diffs else 1


if __name__ == "__main__":
    sys.exit(main())
