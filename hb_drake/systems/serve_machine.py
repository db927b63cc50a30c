"""The serve machine: a LeafSystem holding the seeded serve schedule; each serve is drawn by
``hb_drake.physics.serves.sample_serve`` (target crossing point + flight time, launch velocity
solved under drag) and launched into the plant by the runner (:func:`launch_shuttle`).

Launches happen on a physics step boundary: a serve scheduled at t launches at the first step
boundary at or after it (``hb_drake.physics.flight.launch_time_s``, what the training env does)
and is stamped with that boundary, so the logged flight is the step law counted from the stamp
(launched between two steps, the shuttle would fly from the next boundary while stamped
earlier). The schedule itself (scheduled time + wait) does not accumulate the rounding.

Frames: court frame C = the plant's world frame W (origin on the floor under the net centre, +x
toward the opponent, z up). Units in names (m, s, m/s, 1/m).

Randomness: see ``hb_drake.physics.serves`` (the serve sequence depends only on the seed).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.physics.flight import launch_time_s
from hb_drake.physics.serves import (
    SERVE_RECORD_SIZE, ServeRecord, ServeRecordView, sample_serve, serve_rng, serve_wait_s,
)  # fmt: skip

# The machine's discrete state: the time of the next serve, then the current serve's record.
_ServeMachineStateView = namedview(
    "ServeMachineStateView", ["next_serve_t_s"] + list(ServeRecordView.get_fields()))


def launch_shuttle(plant, plant_context, shuttle_body, record: ServeRecord) -> None:
    """Put the shuttle free body at the serve's launch state (pose p0, no rotation; velocity v0,
    no spin) in the plant's context. Called by the runner between ``Simulator.AdvanceTo`` calls
    (a LeafSystem cannot write another system's state)."""
    plant.SetFreeBodyPose(plant_context, shuttle_body, RigidTransform(np.asarray(record.p0_C_m)))
    plant.SetFreeBodySpatialVelocity(plant_context, shuttle_body,
                                     SpatialVelocity(np.zeros(3), np.asarray(record.v0_C_mps)))


class ServeMachine(LeafSystem):
    """Schedules and draws serves; the rally runner launches them.

    Output ports:
        serve_record (14): the current serve (``ServeRecordView`` layout: serve_index, t_s,
            p0 (3, m), v0 (3, m/s), k_per_m, target (3, m), flight_time_s, needs_jump);
            serve_index = -1 before the first serve.
        drag_k_per_m (1): the current shuttle's k (1/m); before the first serve the middle of
            ``shuttle.drag_k_range_per_m``. Connect it to ShuttleAerodynamics' ``drag_k_per_m``.

    State (discrete, in the Context): the next serve's scheduled time and the current record.
    There is no event: a LeafSystem cannot write the plant's shuttle state, so the runner drives
    serves, at ``next_serve_time_s`` (a physics step boundary).

    Launch pattern (what the rally runner does)::

        machine_ctx = machine.GetMyContextFromRoot(root_ctx)
        plant_ctx = plant.GetMyContextFromRoot(root_ctx)
        while True:
            t_serve = machine.next_serve_time_s(machine_ctx)
            if t_serve > t_end:
                simulator.AdvanceTo(t_end); break
            simulator.AdvanceTo(t_serve)
            record = machine.serve(machine_ctx)          # draws serve j, writes the state
            launch_shuttle(plant, plant_ctx, handles.shuttle, record)
            log.append(record.as_log_dict())

    ``serve(ctx, base_xy_m=...)`` aims at the given base position (e.g. the pelvis's current xy);
    by default at the placement passed to the constructor (``config.robot.base_xy_m``).
    """

    def __init__(self, config, seed: int | None = None, base_xy_m=None):
        """Args:
            config: ``HbConfig`` (sections serve, shuttle, robot, seed used).
            seed: serve seed; default ``config.seed``.
            base_xy_m: default aim (m, C); default ``config.robot.base_xy_m``.
        """
        super().__init__()
        self._serve_cfg = config.serve
        self._shuttle_cfg = config.shuttle
        self._seed = int(config.seed if seed is None else seed)
        self._h = float(config.sim.time_step_s)  # launches on the plant's step boundaries
        self._base_xy_m = np.asarray(config.robot.base_xy_m if base_xy_m is None else base_xy_m,
                                     dtype=float)  # fmt: skip
        x0 = _ServeMachineStateView(np.zeros(len(_ServeMachineStateView.get_fields())))
        x0.next_serve_t_s = serve_wait_s(self._seed, 0, self._serve_cfg)
        x0.serve_index = -1
        x0.k_per_m = 0.5 * sum(self._shuttle_cfg.drag_k_range_per_m)
        self._state = self.DeclareDiscreteState(x0[:])
        self._record_port = self.DeclareVectorOutputPort(
            "serve_record", BasicVector(SERVE_RECORD_SIZE), self._calc_record,
            prerequisites_of_calc={self.xd_ticket()})  # fmt: skip
        self._k_port = self.DeclareVectorOutputPort(
            "drag_k_per_m", BasicVector(1), self._calc_k, prerequisites_of_calc={self.xd_ticket()})

    @property
    def seed(self) -> int:
        return self._seed

    def _view(self, context) -> _ServeMachineStateView:
        return _ServeMachineStateView(context.get_discrete_state(self._state).get_value())

    def _calc_record(self, context, output) -> None:
        output.SetFromVector(self._view(context)[1:])

    def _calc_k(self, context, output) -> None:
        output.SetAtIndex(0, self._view(context).k_per_m)

    def next_serve_time_s(self, context) -> float:
        """Simulation time (s) of the next launch: the first physics step boundary at or after
        the next serve's scheduled time."""
        return launch_time_s(float(self._view(context).next_serve_t_s), self._h)

    def current_record(self, context) -> ServeRecord | None:
        """The last serve drawn, or None before the first."""
        v = self._view(context)
        return None if v.serve_index < 0 else ServeRecord.from_vector(v[1:])

    def serve(self, context, base_xy_m=None) -> ServeRecord:
        """Draw the next serve at the context's time, store it and schedule the one after.

        Call it when the simulation reaches ``next_serve_time_s`` (see the class docstring),
        then put the shuttle at the record's launch state with ``launch_shuttle``. The record is
        stamped with the context time, which must be a physics step boundary (n h).

        Raises:
            ValueError: the context time is not on a step boundary.
        """
        t = float(context.get_time())
        n = round(t / self._h)
        if abs(t - n * self._h) > 1e-9:
            raise ValueError(f"ServeMachine.serve at t={t!r} s: launches happen on physics "
                             f"step boundaries (h={self._h} s); advance to "
                             "next_serve_time_s")  # fmt: skip
        view = self._view(context)
        j = round(view.serve_index) + 1
        aim = self._base_xy_m if base_xy_m is None else np.asarray(base_xy_m, dtype=float)
        record = sample_serve(serve_rng(self._seed, j), self._serve_cfg, self._shuttle_cfg, aim,
                              t, serve_index=j)  # fmt: skip
        # The schedule runs on from this serve's scheduled time when this is its launch (so the
        # rounding to the step grid does not accumulate), else from the launch itself.
        scheduled = float(view.next_serve_t_s)
        on_schedule = abs(launch_time_s(scheduled, self._h) - t) < 0.5 * self._h
        x = _ServeMachineStateView(np.zeros(len(_ServeMachineStateView.get_fields())))
        x[1:] = record.to_vector()
        x.next_serve_t_s = ((scheduled if on_schedule else t)
                            + serve_wait_s(self._seed, j + 1, self._serve_cfg))  # fmt: skip
        context.SetDiscreteState(self._state, x[:])
        return record
