"""What a runtime needs from a policy checkpoint (:class:`ExpectedCheckpoint`) and every way a
loaded checkpoint differs from it (:func:`check_expected`), named so a refusal says what to fix."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from hb_drake.policies.policy_checkpoint import PolicyCheckpoint


@dataclass(frozen=True)
class ExpectedCheckpoint:
    """What a runtime needs from a checkpoint; ``None`` fields are not checked."""

    kind: str | None = None
    joint_names: Sequence[str] | None = None
    policy_rate_hz: float | None = None
    physics_rate_hz: float | None = None
    obs_names: Sequence[str] | None = None
    input_dim: int | None = None
    output_dim: int | None = None
    latent_dim: int | None = None


def sequence_difference(what: str, got: Sequence[str], want: Sequence[str]) -> str | None:
    """How two name lists differ (count, missing, extra, first reordering), or None if equal."""
    got, want = list(got), list(want)
    if got == want:
        return None
    missing = [n for n in want if n not in got]
    extra = [n for n in got if n not in want]
    parts = [f"{what} differs: checkpoint has {len(got)} entries, runtime expects {len(want)}"]
    if missing:
        parts.append(f"missing from checkpoint {missing[:6]}{' ...' if len(missing) > 6 else ''}")
    if extra:
        parts.append(f"not in runtime {extra[:6]}{' ...' if len(extra) > 6 else ''}")
    if not missing and not extra:
        i = next(i for i, (a, b) in enumerate(zip(got, want)) if a != b)
        parts.append(f"same names, different order: first difference at index {i} "
                     f"(checkpoint {got[i]!r}, runtime {want[i]!r})")  # fmt: skip
    return "; ".join(parts)


def check_expected(ck: PolicyCheckpoint, expected: ExpectedCheckpoint | Mapping) -> list[str]:
    """Every way ``ck`` differs from ``expected`` (empty list when it fits)."""
    if isinstance(expected, Mapping):
        expected = ExpectedCheckpoint(**expected)
    diffs = []
    if expected.kind is not None and ck.kind != expected.kind:
        diffs.append(f"kind: checkpoint is {ck.kind!r}, runtime needs {expected.kind!r}")
    for name in ("policy_rate_hz", "physics_rate_hz"):
        want = getattr(expected, name)
        if want is not None and not math.isclose(getattr(ck, name), want, rel_tol=1e-9):
            diffs.append(f"{name}: checkpoint {getattr(ck, name)} Hz, runtime {want} Hz")
    for name, got in (("input_dim", ck.arch.input_dim), ("output_dim", ck.arch.output_dim),
                      ("latent_dim", ck.latent_dim)):  # fmt: skip
        want = getattr(expected, name)
        if want is not None and got != want:
            diffs.append(f"{name}: checkpoint {got}, runtime {want}")
    if expected.joint_names is not None:
        d = sequence_difference("joint order", ck.joint_names, expected.joint_names)
        if d:
            diffs.append(d)
    if expected.obs_names is not None:
        d = sequence_difference("observation layout", ck.obs_names, expected.obs_names)
        if d:
            diffs.append(d)
    return diffs
