"""The benchmark registry: ``@benchmark("name")`` registers a function returning its figures.

A benchmark returns a list of ``Figure`` rows; the runner prints them. Figures are measured in
the run that prints them (ratios within one run, so machine speed cancels out).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

BENCHMARKS: dict[str, Callable[[], list["Figure"]]] = {}


@dataclass(frozen=True)
class Figure:
    """One measured figure."""

    name: str
    value: float
    unit: str
    note: str = ""

    def line(self) -> str:
        return f"  {self.name:<58s} {self.value:>14.4g} {self.unit:<12s} {self.note}"


def benchmark(name: str):
    def deco(fn):
        BENCHMARKS[name] = fn
        return fn

    return deco
