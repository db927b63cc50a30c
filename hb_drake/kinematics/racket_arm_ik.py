"""The racket IK with the stance held: the model-based striker's hit postures.

One IK stack for the racket: this is :mod:`hb_drake.kinematics.racket_ik` (the whole-body IK
the verification's reachability map and the reference strokes use) restricted to the waist yaw
and the right arm. The racket constraints are the same code (``racket_ik._add_common``: the
string-bed centre within ``position_tol_m`` of the target, the chosen face's normal, +z_R
forehand / -z_R backhand, within ``normal_tol_deg`` of the wanted one) and the result is a
``RacketIkResult`` checked by forward kinematics; what differs is which joints may move.

Why the stance is held: the whole-body IK may move the base and legs (feet planted, CoM over
the support polygon), and on the bench its solutions crouched, twisted the waist to its limits
and moved the pelvis; executed on the stiff stance, those posture changes tipped the robot.
Holding the legs and base makes "feet planted" exact and leaves the stance the controller is
known to hold; the posture cost keeps the waist near upright (it twists the 20 kg upper body)
and the arm near the ready posture (the smaller the swing, the smaller the reaction on the
stance). Constraints besides the racket's: joint limits; every other q held.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions, Solve

from hb_drake.kinematics.racket_ik import _FACE_NORMAL_R, RacketIkResult, _add_common
from hb_drake.models.robot_table import JOINT_NAMES

# The joints the striker's IK may move (the rest of q is held).
# Waist roll/pitch stay held: swinging the torso's mass fore-aft or sideways moves the centre of
# pressure more than the 0.17 m sole allows (measured: forward tipping on the bench).
SWING_JOINT_NAMES = ("waist_yaw_joint", "right_shoulder_pitch_joint", "right_shoulder_roll_joint",
                     "right_shoulder_yaw_joint", "right_elbow_joint", "right_wrist_roll_joint",
                     "right_wrist_pitch_joint", "right_wrist_yaw_joint")  # fmt: skip


def solve_arm_pose(plant, plant_context, handles, p_W_target, n_W_target, face: str, *,
                   q_nominal_joints: np.ndarray, joint_weights: np.ndarray,
                   position_tol_m: float = 0.01, normal_tol_deg: float = 10.0,
                   q_seed=None, max_iterations: int = 200,
                   joint_ranges_rad: dict | None = None,
                   optimality_tol: float | None = None) -> RacketIkResult:  # fmt: skip
    """Racket centre at ``p_W_target`` with the ``face`` normal near ``n_W_target``, moving only
    ``SWING_JOINT_NAMES``; everything else stays at ``plant_context``'s q.

    Args:
        q_nominal_joints: (29,) JOINT_NAMES-order posture the cost pulls toward, rad.
        joint_weights: (29,) weights of the squared deviation from it (only swing joints count).
        q_seed: plant q warm start (default ``plant_context``'s q).
        joint_ranges_rad: {swing joint name: (lo, hi)} narrower than the joint limits (rad);
            the seed is clipped into them.
        optimality_tol: SNOPT's "Major optimality tolerance" (None: SNOPT's default, 1e-6).
            The racket constraints carry their own tolerances (centimetres, degrees), so the
            posture cost needs no more than ~1e-4: on 20 planner targets that halves the solve
            time (10 -> 6 ms) with the same targets reached.
    """
    t0 = time.perf_counter()
    if face not in _FACE_NORMAL_R:
        raise ValueError(f"face must be forehand or backhand, got {face!r}")
    ik = InverseKinematics(plant, with_joint_limits=True)
    ik.get_mutable_context().SetTimeStateAndParametersFrom(plant_context)
    q = ik.q()
    prog = ik.get_mutable_prog()
    q_ref = plant.GetPositions(plant_context).copy()
    # The held floating-base quaternions must be exactly unit: InverseKinematics adds a
    # unit-norm constraint on them, which a simulated state's (1e-9-off) quaternion held by the
    # bounding box below would make infeasible.
    for body in (handles.pelvis, handles.shuttle):
        i = body.floating_positions_start()
        q_ref[i:i + 4] /= np.linalg.norm(q_ref[i:i + 4])
    q_idx = handles.joint_position_indices(plant)
    free = np.zeros(plant.num_positions(), bool)
    for name in SWING_JOINT_NAMES:
        free[q_idx[JOINT_NAMES.index(name)]] = True
    held = np.nonzero(~free)[0]
    prog.AddBoundingBoxConstraint(q_ref[held], q_ref[held], q[held])
    ranges = {}
    for name, (lo, hi) in (joint_ranges_rad or {}).items():
        if name not in SWING_JOINT_NAMES:
            raise ValueError(f"joint_ranges_rad: {name!r} is not a swing joint")
        if not lo <= hi:
            raise ValueError(f"joint_ranges_rad[{name!r}]: empty range ({lo}, {hi})")
        i = int(q_idx[JOINT_NAMES.index(name)])
        ranges[i] = (float(lo), float(hi))
        prog.AddBoundingBoxConstraint(lo, hi, q[i])
    _add_common(ik, plant, handles, p_W_target, n_W_target, face, normal_tol_deg, position_tol_m)
    fi = np.nonzero(free)[0]
    w_full = np.zeros(plant.num_positions())
    q_nom_full = q_ref.copy()
    w_full[q_idx] = joint_weights
    q_nom_full[q_idx] = q_nominal_joints
    prog.AddQuadraticErrorCost(np.diag(w_full[fi]), q_nom_full[fi], q[fi])
    q0 = np.asarray(q_seed if q_seed is not None else q_ref, float).copy()
    q0[held] = q_ref[held]
    for i, (lo, hi) in ranges.items():
        q0[i] = min(max(q0[i], lo), hi)
    opts = SolverOptions()
    opts.SetOption(SnoptSolver.id(), "Major iterations limit", int(max_iterations))
    if optimality_tol is not None:
        opts.SetOption(SnoptSolver.id(), "Major optimality tolerance", float(optimality_tol))
    result = Solve(prog, q0, opts)
    q_sol = result.GetSolution(q)
    q_sol[held] = q_ref[held]
    # Forward-kinematics check of the returned q (not the solver's word).
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q_sol)
    X_WR = plant.EvalBodyPoseInWorld(ctx, handles.racket)
    n_W = X_WR.rotation().matrix() @ _FACE_NORMAL_R[face]
    n_t = np.asarray(n_W_target, float) / np.linalg.norm(n_W_target)
    pos_err = float(np.linalg.norm(X_WR.translation() - np.asarray(p_W_target, float)))
    ang_err = float(np.rad2deg(np.arccos(np.clip(n_W @ n_t, -1.0, 1.0))))
    ok = bool(result.is_success() and pos_err <= position_tol_m + 1e-3
              and ang_err <= normal_tol_deg + 0.5)  # fmt: skip
    info = dict(face=face, position_error_m=pos_err, normal_error_deg=ang_err,
                p_W_racket_m=X_WR.translation().tolist(),
                cost=float(result.get_optimal_cost()) if result.is_success() else np.inf)
    return RacketIkResult(ok, q_sol, time.perf_counter() - t0, info)
