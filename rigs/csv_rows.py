"""Rows (dicts with the same keys) as a CSV file: the rigs' per-serve and per-hit tables."""

from __future__ import annotations

import csv
from pathlib import Path


def write_rows(path: Path, rows: list[dict]) -> None:
    """``rows`` to ``path`` with a header of the first row's keys; nothing is written for none."""
    if not rows:
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
