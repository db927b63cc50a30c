"""Serves launch on a physics step boundary: the logged flight of every serve equals the step law
(hb_drake.physics.flight) counted from the serve's stamp, in a discrete Drake plant driven by
the ServeMachine's launch pattern and in the rally runtime's log."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from hb_drake.config import load_config
from hb_drake.physics.flight import law_flight
from hb_drake.systems.serve_machine import ServeMachine, launch_shuttle
from hb_drake.systems.shuttle_aerodynamics import make_shuttle_aerodynamics

LOGGED_IS_THE_LAW_M = 1e-12


def _worst_gap_from_stamp(t_log, p_log, records, h, t_end_s):
    """max |logged p - law counted from the stamp| over every serve's samples after its stamp
    and before the next stamp (or ``t_end_s``); also the same counted one step earlier."""
    worst = worst_shifted = 0.0
    count = 0
    for j, rec in enumerate(records):
        t_next = records[j + 1].t_s if j + 1 < len(records) else t_end_s
        sel = np.flatnonzero((t_log > rec.t_s + 1e-9) & (t_log < t_next - 1e-9))
        n = np.round((t_log[sel] - rec.t_s) / h).astype(int)
        p, _ = law_flight(rec.p0_C_m, rec.v0_C_mps, rec.k_per_m, int(n.max()) + 1, h)
        worst = max(worst, float(np.abs(p_log[sel] - p[n]).max()))
        worst_shifted = max(worst_shifted, float(np.abs(p_log[sel] - p[n + 1]).max()))
        count += len(sel)
    return worst, worst_shifted, count


def test_launch_pattern_flies_the_law_from_the_stamp():
    # Serves scheduled off the step grid (waits of 0.3007 s): each launches on the boundary
    # after its scheduled time and the plant's logged flight is the law from that stamp.
    cfg = load_config(overrides={"serve": {"interval_range_s": [0.3007, 0.3007]}})
    h = cfg.sim.time_step_s
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=h,
                                                      discrete_contact_approximation="sap"),
                                 builder)  # fmt: skip
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(0.005, 0.014))
    plant.Finalize()
    machine = builder.AddSystem(ServeMachine(cfg, seed=4))
    aero = builder.AddSystem(make_shuttle_aerodynamics(plant, body))
    builder.Connect(plant.get_state_output_port(body.model_instance()),
                    aero.GetInputPort("instance_state"))  # fmt: skip
    builder.Connect(machine.GetOutputPort("drag_k_per_m"), aero.GetInputPort("drag_k_per_m"))
    builder.Connect(aero.GetOutputPort("generalized_force"),
                    plant.get_applied_generalized_force_input_port())  # fmt: skip
    log = builder.AddSystem(VectorLogSink(plant.num_multibody_states(), 0.02))  # 50 Hz
    builder.Connect(plant.get_state_output_port(), log.get_input_port())
    sim = Simulator(builder.Build())
    root = sim.get_mutable_context()
    pc, mc = plant.GetMyMutableContextFromRoot(root), machine.GetMyMutableContextFromRoot(root)
    records, t_end = [], 1.3
    while machine.next_serve_time_s(mc) < t_end:
        sim.AdvanceTo(machine.next_serve_time_s(mc))
        records.append(machine.serve(mc))
        launch_shuttle(plant, pc, body, records[-1])
    sim.AdvanceTo(t_end)
    assert len(records) == 4
    stamps_ms = [r.t_s * 1e3 for r in records]
    assert stamps_ms == pytest.approx([301.0, 602.0, 903.0, 1203.0], abs=1e-9)  # 300.7 -> 301
    data = log.FindLog(root)
    t_log, p_log = data.sample_times(), data.data()[4:7].T  # [q_wxyz, p_W, ...]
    worst, worst_shifted, count = _worst_gap_from_stamp(t_log, p_log, records, h, t_end)
    assert count >= 40
    assert worst < LOGGED_IS_THE_LAW_M
    assert worst_shifted > 1e-3  # one step off is millimetres: the test tells them apart


@pytest.mark.slow
def test_rally_log_flies_the_law_from_each_stamp(tmp_path):
    from hb_drake.diagrams.rally import run_rally
    from hb_drake.diagrams.rally_log import load_rally_log
    from hb_drake.physics.serves import ServeRecord

    # Two serves scheduled off the step grid; the flight is checked for the first 0.3 s after
    # each launch (far from the robot, before any racket contact).
    cfg = load_config(overrides={"serve": {"interval_range_s": [1.0137, 1.0137]},
                                 "rally": {"tail_s": 0.4}, "seed": 5})  # fmt: skip
    res = run_rally(cfg, serves=2, out_dir=tmp_path, progress=False, render=False)
    lg = load_rally_log(res.log_path)
    h = cfg.sim.time_step_s
    assert lg["serve_t"] * 1e3 == pytest.approx([1014.0, 2028.0], abs=1e-9)
    records = [ServeRecord(t_s=float(lg["serve_t"][j]), p0_C_m=lg["serve_p0"][j],
                           v0_C_mps=lg["serve_v0"][j], k_per_m=float(lg["serve_k"][j]),
                           target_p_C_m=np.zeros(3), flight_time_s=1.0, needs_jump=False)
               for j in range(2)]  # fmt: skip
    early = np.zeros(len(lg["t"]), dtype=bool)
    for r in records:
        early |= (lg["t"] > r.t_s) & (lg["t"] <= r.t_s + 0.3)
    worst, _, count = _worst_gap_from_stamp(lg["t"][early], lg["shuttle_p"][early], records, h,
                                            float(lg["t"][-1]) + 1.0)  # fmt: skip
    assert count >= 20
    assert worst < LOGGED_IS_THE_LAW_M
