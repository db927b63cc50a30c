"""Whole-body pose problems for the motion synthesizer (Drake InverseKinematics + SNOPT).

One function, :func:`solve_pose`, used for keyframes and for the per-frame projection of the
interpolated motion: feet planted at exact poses (or on a swing path), airborne feet above the
floor, the centre of mass over the support polygon (or at an exact point in flight), optionally
the racket centre at a point with a chosen face normal near a direction, and a weighted
quadratic pull toward a nominal configuration.

This is deliberately local to the synthesizer: keyframes need foot placements, swing paths and
centre-of-mass constraints that the shared racket IK (``hb_drake.kinematics.racket_ik``) does
not take, and the per-frame projection has no racket target at all.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.inverse_kinematics import ComPositionConstraint, InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions
from scipy.spatial import ConvexHull

from hb_drake.models.drake_plant import foot_contact_points_F
from hb_drake.models.robot_table import FOOT_BODY_NAMES, JOINT_NAMES

from training.motions.forward_kinematics import ClipPlant, sole_half_height_m

FOOT_INDEX = {"left": 0, "right": 1}
# Face-normal axes in the racket frame R: +z_R is the forehand face, -z_R the backhand face.
FACE_AXIS_R = {"+z": np.array([0.0, 0.0, 1.0]), "-z": np.array([0.0, 0.0, -1.0])}
# Inset of the support polygon (m): the CoM stays this far inside the hull of the sole contact
# points, so a clip is statically balanced with some room to spare.
SUPPORT_MARGIN_M = 0.01


class PoseIkError(RuntimeError):
    """The pose problem had no solution (the message says which constraints were asked)."""


def foot_pose_on_floor(x_m: float, y_m: float, yaw_rad: float,
                       lift_m: float = 0.0) -> RigidTransform:
    """X_CF of a foot frame with its sole flat, ``lift_m`` above the floor, heading ``yaw_rad``."""
    return RigidTransform(RollPitchYaw(0.0, 0.0, yaw_rad),
                          [x_m, y_m, sole_half_height_m() + lift_m])  # fmt: skip


def support_polygon_halfspaces(foot_poses: list[RigidTransform],
                               margin_m: float = SUPPORT_MARGIN_M) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with A p_xy <= b inside the convex hull of the planted soles' contact points."""
    pts = []
    for X in foot_poses:
        # Contact point layout is the same for both feet up to the order of the corners.
        local = foot_contact_points_F()[FOOT_BODY_NAMES[0]]
        pts.append((X.rotation().matrix() @ local.T).T[:, :2] + X.translation()[:2])
    hull = ConvexHull(np.concatenate(pts))
    A = hull.equations[:, :2]  # outward unit normals
    b = -hull.equations[:, 2] - margin_m
    return A, b


@dataclass
class PoseSpec:
    """What one pose must satisfy (all in the court frame C = Drake's world).

    Attributes:
        foot_poses: Exact foot-frame poses, by foot index (0 left, 1 right).
        airborne_feet: Foot indices whose sole points must stay above the floor.
        com_halfspaces: (A, b): the CoM's xy satisfies A xy <= b (support polygon), or None.
        com_point_m: Exact CoM position (flight), or None.
        com_z_m: Exact CoM height only (push-off / landing), or None.
        racket_p_C_m: String-bed centre target, or None. racket_tol_m: box half-width, m.
        face: "+z" or "-z" (which face's normal is constrained), face_dir_C: unit direction it
            must be within ``face_tol_deg`` of.
        racket_keepout: (body, p_B, radius_m) spheres (``hb_drake.kinematics.racket_ik.
            body_keepout_spheres``) the racket centre stays ``racket_clearance_m`` outside.
    """

    foot_poses: dict[int, RigidTransform] = field(default_factory=dict)
    airborne_feet: tuple[int, ...] = ()
    com_halfspaces: tuple[np.ndarray, np.ndarray] | None = None
    com_point_m: np.ndarray | None = None
    com_z_m: float | None = None
    racket_p_C_m: np.ndarray | None = None
    racket_tol_m: float = 0.005
    face: str | None = None
    face_dir_C: np.ndarray | None = None
    face_tol_deg: float = 20.0
    racket_keepout: tuple = ()
    racket_clearance_m: float = 0.0


def default_weights(cp: ClipPlant, *, root_pos=10.0, root_rot=10.0, legs=1.0, waist=4.0,
                    arms=4.0) -> np.ndarray:  # fmt: skip
    """Diagonal cost weights over the plant's q (shuttle entries get 0; it is fixed)."""
    w = np.zeros(cp.plant.num_positions())
    w[cp.q_base_idx[:4]] = root_rot
    w[cp.q_base_idx[4:]] = root_pos
    for i, n in enumerate(JOINT_NAMES):
        group = legs if ("hip" in n or "knee" in n or "ankle" in n) else (
            waist if "waist" in n else arms)
        w[cp.q_joint_idx[i]] = group
    return w


def solve_pose(cp: ClipPlant, spec: PoseSpec, q_nominal: np.ndarray, q_guess: np.ndarray,
               weights: np.ndarray, *, what: str = "pose") -> np.ndarray:  # fmt: skip
    """Solve for q (the plant's positions) meeting ``spec`` closest to ``q_nominal``.

    Raises:
        PoseIkError: when SNOPT reports no feasible solution.
    """
    plant = cp.plant
    ctx = cp.new_context()
    ik = InverseKinematics(plant, ctx, with_joint_limits=True)
    q = ik.q()
    prog = ik.get_mutable_prog()
    W = plant.world_frame()
    feet = cp.handles.feet

    # The shuttle is not part of the problem: pin it where new_context parked it.
    q_sh = q_nominal[cp.q_shuttle_idx]
    prog.AddBoundingBoxConstraint(q_sh, q_sh, q[cp.q_shuttle_idx])

    for i, X_CF in spec.foot_poses.items():
        # Exactly 6 independent equalities fix the foot pose (an OrientationConstraint with a
        # zero angle bound sits where its cosine form has no gradient, which SNOPT handles badly):
        # the frame origin (3), the point 0.1 m along x_F (its y, z: 2), along y_F (its z: 1).
        inf = np.inf
        F = feet[i].body_frame()
        ik.AddPositionConstraint(F, np.zeros(3), W, X_CF, np.zeros(3), np.zeros(3))
        ik.AddPositionConstraint(F, [0.1, 0, 0], W, X_CF, [-inf, 0, 0], [inf, 0, 0])
        ik.AddPositionConstraint(F, [0, 0.1, 0], W, X_CF, [-inf, -inf, 0], [inf, inf, 0])
    for i in spec.airborne_feet:
        sole_F = foot_contact_points_F()[FOOT_BODY_NAMES[i]]
        radius = sole_half_height_m() + float(np.min(sole_F[:, 2]))  # sphere radius
        for p_F in sole_F:
            ik.AddPositionConstraint(feet[i].body_frame(), p_F, W,
                                     [-np.inf, -np.inf, radius], [np.inf, np.inf, np.inf])

    if spec.com_halfspaces is not None or spec.com_point_m is not None or spec.com_z_m is not None:
        r = prog.NewContinuousVariables(3, "p_CCm")
        prog.AddConstraint(ComPositionConstraint(plant, None, W, ik.context()),
                           np.concatenate([q, r]))  # fmt: skip
        if spec.com_halfspaces is not None:
            A, b = spec.com_halfspaces
            prog.AddLinearConstraint(A, np.full(len(b), -np.inf), b, r[:2])
        if spec.com_point_m is not None:
            prog.AddBoundingBoxConstraint(spec.com_point_m, spec.com_point_m, r)
        if spec.com_z_m is not None:
            prog.AddBoundingBoxConstraint(spec.com_z_m, spec.com_z_m, r[2])
        prog.SetInitialGuess(r, plant.CalcCenterOfMassPositionInWorld(ctx))

    racket = cp.handles.racket.body_frame()
    if spec.racket_p_C_m is not None:
        tol = spec.racket_tol_m
        ik.AddPositionConstraint(racket, np.zeros(3), W, spec.racket_p_C_m - tol,
                                 spec.racket_p_C_m + tol)  # fmt: skip
    if spec.face is not None:
        ik.AddAngleBetweenVectorsConstraint(racket, FACE_AXIS_R[spec.face], W,
                                            np.asarray(spec.face_dir_C, dtype=float), 0.0,
                                            np.radians(spec.face_tol_deg))  # fmt: skip

    for body, p_B, radius in spec.racket_keepout:
        ik.AddPointToPointDistanceConstraint(racket, np.zeros(3), body.body_frame(), p_B,
                                             radius + spec.racket_clearance_m, np.inf)  # fmt: skip
    prog.AddQuadraticErrorCost(np.diag(weights), q_nominal, q)
    prog.SetInitialGuess(q, q_guess)
    options = SolverOptions()
    options.SetOption(SnoptSolver.id(), "Major feasibility tolerance", 1e-8)
    options.SetOption(SnoptSolver.id(), "Major optimality tolerance", 1e-6)
    result = SnoptSolver().Solve(prog, None, options)
    if not result.is_success():
        # SNOPT is local: one retry from the nominal pose (deterministic, no random restarts).
        prog.SetInitialGuess(q, q_nominal)
        result = SnoptSolver().Solve(prog, None, options)
    if not result.is_success():
        raise PoseIkError(f"{what}: no solution ({result.get_solution_result()}); asked: "
                          f"feet {sorted(spec.foot_poses)}, airborne {spec.airborne_feet}, "
                          f"com_point {spec.com_point_m}, com_z {spec.com_z_m}, "
                          f"racket {spec.racket_p_C_m} face {spec.face} -> {spec.face_dir_C}")
    q_sol = result.GetSolution(q)
    q_sol[cp.q_base_idx[:4]] /= np.linalg.norm(q_sol[cp.q_base_idx[:4]])
    return q_sol
