"""Stance PD gains: why the model-based striker stiffens the robot's joint PD, and how.

Why: with the robot table's gains (kp = J w^2 at w = 2 pi 10 Hz, J the reflected rotor inertia)
the ankle pitch kp is ~28.5 N·m/rad, far below the gravity stiffness of the inverted pendulum it
holds, m g h ~ 33 kg * 9.81 m/s^2 * 0.7 m ~ 230 N·m/rad, so a PD-only stance topples (in Drake, SAP
at 1 kHz, it is on the floor after ~1.5 s). Raising kp 100x (kd 10x, i.e. the same damping ratio
against the rotor inertia) puts every leg joint well above m g h; Drake's SAP solver treats the
actuator PD implicitly, so such gains stay stable at the 1 kHz step. Effort limits still clip the
torque (u = clamp(-kp (q - qd) - kd (v - vd), -e, e)). We chose stiff gains over an active
balance layer (CoM/ankle strategy or a whole-body QP) because the striker keeps both feet planted
and swings only the arm and waist: with feet fixed, a stiff stance is a passive, zero-cost
balance controller (no per-tick Python), which the 1x real-time goal of the rally diagram needs;
``tests/systems/test_model_based_striker.py`` and ``benchmarks/striker.py`` measure that the
stance stands and survives repeated swings.
The rally's default now runs the whole-body balance system instead
(``hb_drake.systems.balance_controller``): it holds the stance at the gains of
``balance.*_scale`` (the table's own by default; ``balance_model.balanced_striker_config``); these
stiff gains remain the stance of the striker alone (``balance.enabled: false``) and its benches.

How: Drake 1.51's pydrake sets PD gains only on the model (``JointActuator.set_controller_gains
(gains)``, before ``plant.Finalize()``); there is no per-context setter in the bindings. So the
diagram builder calls :func:`apply_stance_gains` after ``add_g1_racket`` and before Finalize.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PdControllerGains

from hb_drake.models.drake_plant import G1PlantHandles
from hb_drake.models.robot_table import JOINT_NAMES, robot_table

# Joint groups by JOINT_NAMES position (Unitree order: 12 legs, 3 waist, 14 arms).
LEG_SLICE = slice(0, 12)
WAIST_SLICE = slice(12, 15)
ARM_SLICE = slice(15, 29)


def stance_gains(striker_cfg) -> tuple[np.ndarray, np.ndarray]:
    """(kp (29,) N·m/rad, kd (29,) N·m·s/rad) in JOINT_NAMES order for the given striker config."""
    table = robot_table()
    kp = table.kp_Nm_per_rad().astype(float).copy()
    kd = table.kd_Nms_per_rad().astype(float).copy()
    for sl, sp, sd in ((LEG_SLICE, striker_cfg.leg_kp_scale, striker_cfg.leg_kd_scale),
                       (WAIST_SLICE, striker_cfg.waist_kp_scale, striker_cfg.waist_kd_scale),
                       (ARM_SLICE, striker_cfg.arm_kp_scale, striker_cfg.arm_kd_scale)):  # fmt: skip
        kp[sl] *= sp
        kd[sl] *= sd
    return kp, kd


def apply_stance_gains(plant: MultibodyPlant, handles: G1PlantHandles, striker_cfg) -> None:
    """Set the stance PD gains on the robot's 29 actuators. Call before ``plant.Finalize()``.

    Args:
        plant: the (not yet finalized) plant holding the robot.
        handles: from ``add_g1_racket``.
        striker_cfg: ``HbConfig.striker`` (the gain multipliers per joint group).

    Raises:
        RuntimeError: if the plant is already finalized (pydrake cannot change gains then).
    """
    if plant.is_finalized():
        raise RuntimeError("apply_stance_gains: call it before plant.Finalize() (pydrake sets PD "
                           "gains only on the model, not per context)")  # fmt: skip
    kp, kd = stance_gains(striker_cfg)
    for i, (name, act) in enumerate(zip(JOINT_NAMES, handles.actuators)):
        if act.joint().name() != name:
            raise RuntimeError(f"actuator {i} drives {act.joint().name()}, expected {name}")
        act.set_controller_gains(PdControllerGains(p=float(kp[i]), d=float(kd[i])))
