"""The rally keeps all its state in the Context: a clone stepped alone leaves the original as it
was (no value shared between them is mutated), and the original stepped the same way afterwards
reaches bit for bit the clone's state (no state hidden outside the Context)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.trajectories import PiecewisePolynomial

from hb_drake.config import load_config
from hb_drake.diagrams.rally_run import launch_serve, start_rally


def _frozen(value):
    """A deep, independent copy of an abstract-state value as plain data (arrays copied)."""
    if isinstance(value, PiecewisePolynomial):
        breaks = np.array(value.get_segment_times())
        return ("pp", breaks, np.array(value.vector_values(breaks.tolist())))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__,
                {f.name: _frozen(getattr(value, f.name)) for f in dataclasses.fields(value)})
    if isinstance(value, Mapping):  # dicts and read-only views (MappingProxyType)
        return {k: _frozen(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_frozen(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.copy()
    return value


def _state(diagram, root) -> dict:
    out = {}
    for system in diagram.GetSystems():
        ctx = system.GetMyContextFromRoot(root)
        name = system.get_name()
        out[name, "x"] = ctx.get_continuous_state_vector().CopyToVector()
        for i in range(ctx.num_discrete_state_groups()):
            out[name, "xd", i] = ctx.get_discrete_state(i).get_value().copy()
        if isinstance(system, MultibodyPlant):
            continue  # its abstract state is C++ step memory, copied by value on Clone
        for i in range(ctx.num_abstract_states()):
            out[name, "xa", i] = _frozen(ctx.get_abstract_state(i).get_value())
    return out


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return (isinstance(b, list | tuple) and len(a) == len(b)
                and all(_same(x, y) for x, y in zip(a, b)))  # fmt: skip
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    return a == b


def _differences(a: dict, b: dict) -> list:
    assert a.keys() == b.keys()
    return [k for k in a if not _same(a[k], b[k])]


@pytest.fixture(scope="module")
def clone_run():
    """The rally 0.3 s into a serve's flight (the striker planning), its state then, a clone
    stepped 0.3 s alone, and the original stepped the same 0.3 s afterwards."""
    cfg = load_config(overrides={"serve": {"interval_range_s": [0.2, 0.2]}, "seed": 5})
    rs = start_rally(cfg)
    rs.simulator.Initialize()
    rs.simulator.AdvanceTo(rs.handles.serve_machine.next_serve_time_s(rs.machine_context))
    launch_serve(rs)
    t0 = rs.root.get_time() + 0.3
    rs.simulator.AdvanceTo(t0)
    before = _state(rs.diagram, rs.root)

    clone = rs.root.Clone()
    sim_clone = Simulator(rs.diagram, clone)
    sim_clone.Initialize(InitializeParams(suppress_initialization_events=True))
    sim_clone.AdvanceTo(t0 + 0.3)
    stepped_clone = _state(rs.diagram, sim_clone.get_context())
    original_after_clone = _state(rs.diagram, rs.root)

    rs.simulator.AdvanceTo(t0 + 0.3)
    return before, stepped_clone, original_after_clone, _state(rs.diagram, rs.root)


def test_a_cloned_context_stepped_alone_leaves_the_original_unchanged(clone_run):
    before, stepped_clone, original_after_clone, _ = clone_run
    assert _differences(before, stepped_clone), "the clone did not move: the test proves nothing"
    assert _differences(before, original_after_clone) == []


def _fields_that_differ(a, b) -> set[str]:
    """Names of the dataclass fields (of abstract-state values) that differ."""
    if isinstance(a, tuple) and len(a) == 2 and isinstance(a[1], dict):
        return {k for k in a[1] if not _same(a[1][k], b[1][k])}
    return {"<value>"}


def test_the_original_stepped_the_same_reaches_the_clones_state(clone_run):
    _, stepped_clone, _, original_stepped = clone_run
    diffs = _differences(original_stepped, stepped_clone)
    fields = set().union(*(_fields_that_differ(original_stepped[k], stepped_clone[k])
                           for k in diffs if k[1] == "xa"))  # fmt: skip
    if diffs and fields == {"plan_wall_s"} and all(k[1] == "xa" for k in diffs):
        pytest.xfail("the striker's plan holds its planning wall time (plan_wall_s) in the "
                     "Context: the only difference")  # fmt: skip
    assert diffs == []
