"""ShuttleAerodynamics: quadratic drag on the shuttle free body as an externally applied force.

The flight model is ``hb_drake.physics.drag`` (v' = g - k|v|v): the plant applies gravity, this
system adds only the aerodynamic force F = -m k |v| v at the shuttle's centre (no torque: the
shuttle is a sphere in the model). Frames: world W = court frame C.

Per-shuttle k: a numeric parameter ``drag_k_per_m`` in the context (set it with
``set_drag_k(context, k)`` for a randomized run), overridden while the optional input port
``drag_k_per_m`` is connected (wire ServeMachine's ``drag_k_per_m`` output to it, so each serve
flies with its own k: a LeafSystem cannot change another system's parameters mid-run).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.physics.drag import drag_force_N
from hb_drake.systems.robot_state_layout import free_body_state_indices


class ShuttleAerodynamics(LeafSystem):
    """Drag on one body from the plant's body velocities.

    Input ports:
        body_spatial_velocities (abstract, list[SpatialVelocity]):
            ``plant.get_body_spatial_velocities_output_port()`` (V_WB of every body, in W).
        drag_k_per_m (1, optional): k (1/m); when connected it replaces the parameter.
        instance_state (optional, present when built ``from_plant``): the plant's state output
            of the shuttle's model instance ``[q_i, v_i]``; when connected v_WS is read from it
            (the same numbers, ~5 us per Eval instead of ~46 us for the all-body list) and
            ``body_spatial_velocities`` may stay unconnected.

    Output ports:
        spatial_forces (abstract, list[ExternallyAppliedSpatialForce]): one force on the shuttle
            at its origin, in W (N). Combine with other force lists through
            ``ExternallyAppliedSpatialForceMultiplexer`` into
            ``plant.get_applied_spatial_force_input_port()``.

    Bad input raises (never a silent wrong force): a non-finite shuttle velocity, a negative
    or non-finite k.
    """

    def __init__(self, shuttle_body_index, mass_kg: float, k_per_m: float = 0.225, *,
                 instance_state_size: int | None = None, state_v_indices=None):
        """Args:
            shuttle_body_index: the shuttle's BodyIndex in the plant.
            mass_kg: the shuttle's mass (kg): use the plant's, so the force gives exactly
                a = -k|v|v (see ``from_plant``).
            k_per_m: default of the ``drag_k_per_m`` parameter (1/m).
            instance_state_size, state_v_indices: declare the ``instance_state`` input port of
                this size, v_WS at these 3 indices (``from_plant`` fills them in).
        """
        super().__init__()
        _check_k(k_per_m, "k_per_m")
        if not (np.isfinite(mass_kg) and mass_kg > 0.0):
            raise ValueError(f"mass_kg must be > 0, got {mass_kg}")
        self._body_index = BodyIndex(int(shuttle_body_index))
        self._mass_kg = float(mass_kg)
        self._k_param = self.DeclareNumericParameter(BasicVector([float(k_per_m)]))
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        self._k_input = self.DeclareVectorInputPort("drag_k_per_m", 1)
        self._state = None
        if instance_state_size is not None:
            self._state_v = [int(i) for i in state_v_indices]
            self._state = self.DeclareVectorInputPort("instance_state", int(instance_state_size))
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_forces)

    @classmethod
    def from_plant(cls, plant, shuttle_body, k_per_m: float = 0.225) -> ShuttleAerodynamics:
        """Build for ``shuttle_body`` of ``plant`` with the body's default mass."""
        inst = shuttle_body.model_instance()
        _, v_indices = free_body_state_indices(plant, shuttle_body)
        return cls(shuttle_body.index(), shuttle_body.default_mass(), k_per_m,
                   instance_state_size=plant.num_multibody_states(inst),
                   state_v_indices=v_indices)  # fmt: skip

    def set_drag_k(self, context, k_per_m: float) -> None:
        """Set the ``drag_k_per_m`` parameter (1/m) in ``context``."""
        _check_k(k_per_m, "drag_k_per_m")
        context.get_mutable_numeric_parameter(self._k_param).SetAtIndex(0, float(k_per_m))

    def drag_k(self, context) -> float:
        """The k (1/m) in effect: the input port's when connected, else the parameter."""
        if self._k_input.HasValue(context):
            k = float(self._k_input.Eval(context)[0])
            _check_k(k, "input port drag_k_per_m")
            return k
        k = float(context.get_numeric_parameter(self._k_param).GetAtIndex(0))
        _check_k(k, "parameter drag_k_per_m")
        return k

    def _calc_forces(self, context, output) -> None:
        if self._state is not None and self._state.HasValue(context):
            v = self._state.Eval(context)[self._state_v]
        else:
            v = np.asarray(self._velocities.Eval(context)[int(self._body_index)].translational())
        if not np.all(np.isfinite(v)):
            raise ValueError(f"ShuttleAerodynamics: non-finite shuttle velocity {v} at "
                             f"t={context.get_time():.4f} s")  # fmt: skip
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body_index
        force.p_BoBq_B = np.zeros(3)
        f_W = drag_force_N(v, self.drag_k(context), self._mass_kg)
        force.F_Bq_W = SpatialForce(np.zeros(3), f_W)
        output.set_value([force])


def _check_k(k: float, what: str) -> None:
    if not np.isfinite(k) or k < 0.0:
        raise ValueError(f"ShuttleAerodynamics: {what} must be a finite k >= 0 (1/m), got {k}")
