"""Field helpers for config dataclasses: each tunable carries its allowed range and unit."""

from __future__ import annotations

from dataclasses import field
from typing import Any


def param(lo: float | None = None, hi: float | None = None, *, unit: str = "",
          choices: tuple[Any, ...] | None = None, doc: str = ""):  # fmt: skip
    """A required config field with an allowed closed range [lo, hi] (or a set of choices).

    Values come from YAML only (no Python default), so the YAML file is the one place a tunable
    is written down.
    """
    return field(metadata={"range": (lo, hi), "unit": unit, "choices": choices, "doc": doc})
