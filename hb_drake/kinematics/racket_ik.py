"""Whole-body inverse kinematics for a racket pose: "can the G1 put the string-bed centre here,
with the face pointing there, without moving its feet (or while jumping)?"

One function, :func:`solve_racket_pose`, built on Drake's ``InverseKinematics`` (a nonlinear
program solved with SNOPT, which the pip wheel ships; IPOPT as a fallback). The same plant the
runtime uses (``hb_drake.models.drake_plant.add_g1_racket``) is passed in, so reachability,
the reference strokes' keyframes and the striker's hit postures all see one kinematic model.

Constraints (all in the world frame W of ``plant``):
  * racket centre: the origin of body ``racket``'s frame R (the string-bed centre) within
    ``position_tol_m`` (Euclidean) of ``p_W_target``;
  * face normal: the chosen face's normal (+z_R forehand, -z_R backhand) within
    ``normal_tol_deg`` of ``n_W_target``;
  * the plant's joint limits (and unit quaternions on the floating bodies);
  * feet ``"planted"``: both ankle-roll frames exactly at their reference poses (position and
    orientation), and the whole-robot CoM over the support polygon of the sole contact spheres
    (shrunk by ``com_margin_m``) — static balance;
  * feet ``"free"``: each ankle-roll frame within ``foot_free_xy_m`` horizontally of its
    reference, lifted by 0..``max_foot_lift_m``, soles within ``foot_tilt_tol_deg`` of their
    reference orientation; the CoM over the reference support polygon (a vertical jump lands
    where it took off) and, with ``max_com_height_m``, below the jump's apex;
  * optional body keep-out (``body_clearance_m`` not None): the racket centre stays at least
    ``body_clearance_m`` outside every collision primitive of the robot except the right arm's
    (capsules as chains of spheres), so "reachable" never means "through the torso". Link-link
    collisions of the arms are not checked (the MJCF excludes robot self-contact too).
  * the shuttle's free body is held where it is (it is part of the same model instance).

Cost: ``posture_weight * |q_joints - q_home|^2`` plus a small term on the base pose, so among the
many solutions the one nearest the balanced home posture is chosen.

The returned result is checked by forward kinematics, not taken from the solver's word: success
requires the solver to report success AND the racket pose, joint limits and foot constraints to
hold on the returned q (tolerances plus ``check_slack``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import ComInPolyhedronConstraint, InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from hb_drake.models.drake_plant import G1PlantHandles, foot_contact_points_F
from hb_drake.models.robot_table import robot_table

FEET_MODES = ("planted", "free")
FACES = ("forehand", "backhand", "either")
# Face normals in the racket frame R (robot table convention: +z_R is the forehand face).
_FACE_NORMAL_R = {"forehand": np.array([0.0, 0.0, 1.0]), "backhand": np.array([0.0, 0.0, -1.0])}


@dataclass(frozen=True)
class RacketIkResult:
    """Outcome of one racket-pose IK query.

    Attributes:
        success: the solver converged AND the pose passed the forward-kinematics check.
        q: plant generalized positions (``plant.num_positions()``), the solver's last iterate
            even when ``success`` is False.
        solve_time_s: wall time of the query (program build + solve + check), s.
        info: diagnostics — ``solver``, ``solution_result``, ``face`` (the face used),
            ``position_error_m``, ``normal_error_deg``, ``joint_limit_violation_rad``,
            ``foot_position_error_m``, ``body_clearance_m`` (racket centre to the nearest
            keep-out sphere, m), ``com_margin_m`` (signed distance of the CoM inside the
            support polygon, m; negative = outside), ``feet``.
    """

    success: bool
    q: np.ndarray
    solve_time_s: float
    info: dict = field(default_factory=dict)


def _solver():
    snopt = SnoptSolver()
    if snopt.available() and snopt.enabled():
        return snopt
    ipopt = IpoptSolver()
    if ipopt.available() and ipopt.enabled():
        return ipopt
    raise RuntimeError("racket IK needs SNOPT or IPOPT; neither is available in this pydrake")


def _solver_options(solver, max_iterations: int, optimality_tol: float) -> SolverOptions:
    opts = SolverOptions()
    if solver.solver_id() == SnoptSolver.id():
        # Feasibility matters more than a tight optimum of the posture cost: 1e-4 relative
        # optimality is plenty, and the iteration cap bounds the time spent on unreachable poses.
        opts.SetOption(solver.solver_id(), "Major optimality tolerance", float(optimality_tol))
        opts.SetOption(solver.solver_id(), "Major feasibility tolerance", 1e-6)
        opts.SetOption(solver.solver_id(), "Major iterations limit", int(max_iterations))
    else:
        opts.SetOption(solver.solver_id(), "max_iter", int(max_iterations))
        opts.SetOption(solver.solver_id(), "tol", float(optimality_tol))
    return opts


def support_polygon_W(plant: MultibodyPlant, plant_context, handles: G1PlantHandles,
                      margin_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Support polygon of the feet at their poses in ``plant_context``, as ``A p_xy <= b``.

    The polygon is the convex hull (world xy) of the sole contact-sphere centres of both feet,
    shrunk inward by ``margin_m``.

    Returns:
        (A (m, 2), b (m,)) with unit-norm rows of A.
    """
    from scipy.spatial import ConvexHull

    pts = []
    for body in handles.feet:
        X_WF = plant.EvalBodyPoseInWorld(plant_context, body)
        p_F = foot_contact_points_F()[body.name()]
        pts.append((X_WF.rotation().matrix() @ p_F.T).T + X_WF.translation())
    xy = np.vstack(pts)[:, :2]
    hull = ConvexHull(xy)
    A = hull.equations[:, :2]  # outward unit normals
    b = -hull.equations[:, 2] - margin_m
    return A, b


# Bodies whose geometry the racket centre may approach (the arm holding the racket).
_RACKET_ARM_PREFIX = "right_"
_RACKET_ARM_PARTS = ("shoulder", "elbow", "wrist")


def body_keepout_spheres(plant: MultibodyPlant, handles: G1PlantHandles):
    """Keep-out spheres for the racket centre: (body, p_B (3,), radius_m) for every robot
    collision primitive outside the racket arm; capsules become spheres spaced <= one radius
    apart along their segment (sphere chain covers the capsule to within ~13% of the radius)."""
    out = []
    for b in robot_table().bodies:
        if b.name.startswith(_RACKET_ARM_PREFIX) and any(k in b.name for k in _RACKET_ARM_PARTS):
            continue
        body = plant.GetBodyByName(b.name, handles.model_instance)
        for g in b.geoms:
            r = float(g.size[0])
            if g.kind == "sphere" and r < 0.02:  # sole contact points: the feet are not a target
                continue
            if g.kind == "capsule" and g.fromto is not None:
                a, c = np.array(g.fromto[:3]), np.array(g.fromto[3:])
                n = int(np.ceil(np.linalg.norm(c - a) / r)) + 1
                out += [(body, a + (c - a) * t, r) for t in np.linspace(0.0, 1.0, n)]
            elif g.kind == "sphere":
                out.append((body, np.array(g.pos if g.pos is not None else (0.0, 0.0, 0.0)), r))
            else:  # boxes/cylinders: bounding sphere of the primitive
                out.append((body, np.array(g.pos if g.pos is not None else (0.0, 0.0, 0.0)),
                            float(np.linalg.norm(g.size))))  # fmt: skip
    return out


def home_posture_q(plant: MultibodyPlant, plant_context, handles: G1PlantHandles) -> np.ndarray:
    """``plant_context``'s q with the 29 joints replaced by the table's home posture."""
    q = plant.GetPositions(plant_context).copy()
    q[handles.joint_position_indices(plant)] = robot_table().home_q_rad()
    return q


def _add_common(ik: InverseKinematics, plant, handles, p_W_target, n_W_target, face,
                normal_tol_deg, position_tol_m):  # fmt: skip
    W = plant.world_frame()
    R = handles.racket.body_frame()
    ik.AddPointToPointDistanceConstraint(R, np.zeros(3), W, np.asarray(p_W_target, float),
                                         0.0, float(position_tol_m))  # fmt: skip
    ik.AddAngleBetweenVectorsConstraint(W, np.asarray(n_W_target, float), R, _FACE_NORMAL_R[face],
                                        0.0, np.deg2rad(normal_tol_deg))  # fmt: skip


def _solve_one(plant, plant_context, handles, p_W_target, n_W_target, face, *, feet,
               normal_tol_deg, position_tol_m, posture_weight, base_weight, q_seed, q_posture,
               foot_poses_W, max_foot_lift_m, foot_free_xy_m, foot_tilt_tol_deg, com_margin_m,
               max_iterations, check_slack, body_clearance_m, keepout_in_program,
               optimality_tol, max_com_height_m):  # fmt: skip
    t0 = time.perf_counter()
    W = plant.world_frame()
    ik = InverseKinematics(plant, with_joint_limits=True)
    ctx = ik.get_mutable_context()
    ctx.SetTimeStateAndParametersFrom(plant_context)
    q = ik.q()
    prog = ik.get_mutable_prog()
    q_ref = plant.GetPositions(plant_context)

    _add_common(ik, plant, handles, p_W_target, n_W_target, face, normal_tol_deg, position_tol_m)

    # Hold the shuttle free body (7 q) where it is: it is not part of the robot.
    s0 = handles.shuttle.floating_positions_start()
    prog.AddBoundingBoxConstraint(q_ref[s0:s0 + 7], q_ref[s0:s0 + 7], q[s0:s0 + 7])

    # Feet.
    if foot_poses_W is None:
        foot_poses_W = [plant.EvalBodyPoseInWorld(plant_context, b) for b in handles.feet]
    A_xy, b_xy = support_polygon_W(plant, plant_context, handles, com_margin_m)
    for body, X_WF in zip(handles.feet, foot_poses_W):
        F = body.body_frame()
        p = X_WF.translation()
        if feet == "planted":
            ik.AddPositionConstraint(F, np.zeros(3), W, p, p)
            ik.AddOrientationConstraint(W, X_WF.rotation(), F, RotationMatrix(), 0.0)
        else:
            lo = p + np.array([-foot_free_xy_m, -foot_free_xy_m, 0.0])
            hi = p + np.array([foot_free_xy_m, foot_free_xy_m, max_foot_lift_m])
            ik.AddPositionConstraint(F, np.zeros(3), W, lo, hi)
            ik.AddOrientationConstraint(W, X_WF.rotation(), F, RotationMatrix(),
                                        np.deg2rad(foot_tilt_tol_deg))  # fmt: skip
    if body_clearance_m is not None and keepout_in_program:
        R = handles.racket.body_frame()
        for body, p_B, r in body_keepout_spheres(plant, handles):
            ik.AddPointToPointDistanceConstraint(R, np.zeros(3), body.body_frame(), p_B,
                                                 r + body_clearance_m, np.inf)  # fmt: skip
    A3 = np.hstack([A_xy, np.zeros((A_xy.shape[0], 1))])
    b3 = b_xy
    if max_com_height_m is not None:  # airborne: the CoM cannot rise above the jump apex
        A3 = np.vstack([A3, [0.0, 0.0, 1.0]])
        b3 = np.append(b_xy, max_com_height_m)
    com = ComInPolyhedronConstraint(plant, [handles.model_instance], W, A3,
                                    np.full(len(b3), -np.inf), b3, ctx)  # fmt: skip
    prog.AddConstraint(com, q)

    # Posture cost: joints toward the home posture, base weakly toward its reference.
    q_nom = q_posture if q_posture is not None else home_posture_q(plant, plant_context, handles)
    w = np.full(plant.num_positions(), base_weight)
    w[handles.joint_position_indices(plant)] = posture_weight
    w[s0:s0 + 7] = 0.0
    prog.AddQuadraticErrorCost(np.diag(w), q_nom, q)

    q0 = np.asarray(q_seed, float).copy() if q_seed is not None else q_ref.copy()
    q0[s0:s0 + 7] = q_ref[s0:s0 + 7]
    solver = _solver()
    result = solver.Solve(prog, q0, _solver_options(solver, max_iterations, optimality_tol))
    q_sol = result.GetSolution(q)
    # Normalize quaternions (the solver meets the unit-norm constraint to its tolerance only).
    for body in (handles.pelvis, handles.shuttle):
        i = body.floating_positions_start()
        q_sol[i:i + 4] /= np.linalg.norm(q_sol[i:i + 4])

    info = check_racket_pose(plant, plant_context, handles, q_sol, p_W_target, n_W_target, face,
                             foot_poses_W=foot_poses_W, feet=feet, A_xy=A_xy,
                             b_xy=b_xy + com_margin_m)  # fmt: skip
    ok_fk = (info["position_error_m"] <= position_tol_m + check_slack
             and info["normal_error_deg"] <= normal_tol_deg + np.rad2deg(check_slack) * 10
             and info["joint_limit_violation_rad"] <= check_slack
             and (feet == "free" or info["foot_position_error_m"] <= check_slack)
             and info["foot_height_above_reference_m"] >= -check_slack
             and (max_com_height_m is None
                  or info["p_W_com_m"][2] <= max_com_height_m + check_slack)
             and (body_clearance_m is None
                  or info["body_clearance_m"] >= body_clearance_m - check_slack))  # fmt: skip
    info.update(solver=solver.solver_id().name(), solution_result=str(result.get_solution_result()),
                solver_success=bool(result.is_success()), fk_check=bool(ok_fk), feet=feet,
                cost=float(result.get_optimal_cost()))  # fmt: skip
    ok = bool(result.is_success() and ok_fk)
    return RacketIkResult(ok, q_sol, time.perf_counter() - t0, info)


def check_racket_pose(plant: MultibodyPlant, plant_context, handles: G1PlantHandles, q: np.ndarray,
                      p_W_target, n_W_target, face: str = "forehand", *, foot_poses_W=None,
                      feet: str = "planted", A_xy=None, b_xy=None) -> dict:  # fmt: skip
    """Forward-kinematics check of ``q``: errors of the racket pose, joint limits, feet and CoM.

    Uses a scratch context (``plant_context`` is not modified).
    """
    ctx = plant.CreateDefaultContext()
    ctx.SetTimeStateAndParametersFrom(plant_context)
    if foot_poses_W is None:
        foot_poses_W = [plant.EvalBodyPoseInWorld(plant_context, b) for b in handles.feet]
    if A_xy is None:
        A_xy, b_xy = support_polygon_W(plant, plant_context, handles)
    plant.SetPositions(ctx, q)
    X_WR = plant.EvalBodyPoseInWorld(ctx, handles.racket)
    n_W = X_WR.rotation().matrix() @ _FACE_NORMAL_R[face]
    n_t = np.asarray(n_W_target, float) / np.linalg.norm(n_W_target)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    viol = float(np.max(np.concatenate([[0.0], lo - q, q - hi])))
    foot_err = max(float(np.linalg.norm(plant.EvalBodyPoseInWorld(ctx, b).translation()
                                        - X.translation()))
                   for b, X in zip(handles.feet, foot_poses_W))  # fmt: skip
    # Lowest foot origin relative to its reference height (< 0: a foot sank into the floor).
    foot_drop = min(float(plant.EvalBodyPoseInWorld(ctx, b).translation()[2] - X.translation()[2])
                    for b, X in zip(handles.feet, foot_poses_W))  # fmt: skip
    p_com = plant.CalcCenterOfMassPositionInWorld(ctx, [handles.model_instance])
    p_WR = X_WR.translation()
    clearance = min(float(np.linalg.norm(plant.EvalBodyPoseInWorld(ctx, b).multiply(p_B) - p_WR))
                    - r for b, p_B, r in body_keepout_spheres(plant, handles))  # fmt: skip
    return dict(
        face=face,
        p_W_racket_m=X_WR.translation().tolist(),
        position_error_m=float(np.linalg.norm(X_WR.translation() - np.asarray(p_W_target))),
        normal_error_deg=float(np.rad2deg(np.arccos(np.clip(n_W @ n_t, -1.0, 1.0)))),
        joint_limit_violation_rad=viol,
        foot_position_error_m=foot_err,
        foot_height_above_reference_m=foot_drop,
        com_margin_m=float(np.min(b_xy - A_xy @ p_com[:2])),
        p_W_com_m=p_com.tolist(),
        body_clearance_m=clearance,
    )


def solve_racket_pose(plant: MultibodyPlant, plant_context, handles: G1PlantHandles,
                      p_W_target, n_W_target, *, normal_tol_deg: float = 30.0,
                      feet: str = "planted", face: str = "forehand", q_seed=None,
                      position_tol_m: float = 0.01, posture_weight: float = 1.0,
                      base_weight: float = 0.01, q_posture=None, foot_poses_W=None,
                      max_foot_lift_m: float = 0.0, foot_free_xy_m: float = 0.05,
                      foot_tilt_tol_deg: float = 10.0, com_margin_m: float = 0.01,
                      max_iterations: int = 300, check_slack: float = 1e-4,
                      body_clearance_m: float | None = 0.03,
                      either_best: bool = False,
                      optimality_tol: float = 1e-4,
                      max_com_height_m: float | None = None) -> RacketIkResult:
    """Find a whole-body posture putting the racket centre at ``p_W_target`` with its face
    normal near ``n_W_target``.

    Args:
        plant: finalized plant containing the G1 + racket (``add_g1_racket``).
        plant_context: the plant's context; its q is the reference for the feet (their current
            poses), the base and the shuttle, and the default warm start. Not modified.
        handles: from ``add_g1_racket``.
        p_W_target: racket-centre target in W, m (3,).
        n_W_target: desired face normal in W (3,), any length > 0.
        normal_tol_deg: cone half-angle allowed around ``n_W_target``, degrees.
        feet: ``"planted"`` (both feet fixed at their poses, static balance) or ``"free"``
            (feet may lift by up to ``max_foot_lift_m`` and slide ``foot_free_xy_m``).
        face: ``"forehand"`` (+z_R), ``"backhand"`` (-z_R) or ``"either"`` (forehand tried
            first, then backhand if it failed; with ``either_best`` both are solved and the
            successful one with the lower cost is returned).
        q_seed: warm start (plant q); default the q in ``plant_context``.
        position_tol_m: allowed Euclidean racket-centre error, m.
        posture_weight: weight of the squared joint deviation from the home posture (rad^-2).
        base_weight: weight of the squared base-pose deviation from ``plant_context``'s.
        q_posture: nominal posture for the cost (plant q); default the home posture.
        foot_poses_W: reference foot poses (two ``RigidTransform``); default those in
            ``plant_context``.
        max_foot_lift_m, foot_free_xy_m, foot_tilt_tol_deg: the ``"free"`` feet box, m / m / deg.
        com_margin_m: how far inside the support polygon the CoM must stay, m.
        max_iterations: SNOPT major-iteration cap (bounds time on unreachable targets).
        check_slack: slack on the forward-kinematics check (m, rad).
        body_clearance_m: racket-centre clearance from the robot's collision primitives
            (except the racket arm), m; None disables the keep-out.
        either_best: with ``face="either"``, solve both faces and return the cheaper success.
        optimality_tol: SNOPT major optimality tolerance (IPOPT ``tol``); larger is faster,
            the posture less optimal; feasibility is unaffected (checked by FK).
        max_com_height_m: upper bound on the CoM height in W, m (the apex of a jump; see
            ``hb_drake.verification.jump_apex``); None: no bound.

    Returns:
        RacketIkResult; ``info["face"]`` says which face was used.
    """
    if feet not in FEET_MODES:
        raise ValueError(f"feet must be one of {FEET_MODES}, got {feet!r}")
    if face not in FACES:
        raise ValueError(f"face must be one of {FACES}, got {face!r}")
    p_W_target = np.asarray(p_W_target, float).reshape(3)
    n_W_target = np.asarray(n_W_target, float).reshape(3)
    if not np.all(np.isfinite(p_W_target)) or not np.all(np.isfinite(n_W_target)):
        raise ValueError("p_W_target and n_W_target must be finite")
    if np.linalg.norm(n_W_target) < 1e-9:
        raise ValueError("n_W_target must be a nonzero vector")
    if not 0.0 <= normal_tol_deg <= 180.0:
        raise ValueError(f"normal_tol_deg must be in [0, 180], got {normal_tol_deg}")
    if position_tol_m <= 0.0:
        raise ValueError(f"position_tol_m must be > 0, got {position_tol_m}")
    if foot_poses_W is not None:
        foot_poses_W = [X if isinstance(X, RigidTransform) else RigidTransform(X)
                        for X in foot_poses_W]  # fmt: skip
    kw = dict(feet=feet, normal_tol_deg=normal_tol_deg, position_tol_m=position_tol_m,
              posture_weight=posture_weight, base_weight=base_weight, q_seed=q_seed,
              q_posture=q_posture, foot_poses_W=foot_poses_W, max_foot_lift_m=max_foot_lift_m,
              foot_free_xy_m=foot_free_xy_m, foot_tilt_tol_deg=foot_tilt_tol_deg,
              com_margin_m=com_margin_m, max_iterations=max_iterations, check_slack=check_slack,
              body_clearance_m=body_clearance_m, optimality_tol=optimality_tol,
              max_com_height_m=max_com_height_m)
    faces = ("forehand", "backhand") if face == "either" else (face,)
    results, total = [], 0.0
    for f in faces:
        r = _solve_face(plant, plant_context, handles, p_W_target, n_W_target, f, kw)
        total += r.solve_time_s
        results.append(r)
        if r.success and not either_best:
            break
    ok = [r for r in results if r.success]
    best = min(ok, key=lambda r: r.info["cost"]) if ok else min(
        results, key=lambda r: r.info["position_error_m"])
    return RacketIkResult(best.success, best.q, total, best.info)


def _solve_face(plant, plant_context, handles, p_W_target, n_W_target, face, kw):
    """One face; the body keep-out is added lazily (a constraint generation step): most
    solutions keep the racket far from the body, and the 50-odd keep-out distance constraints
    triple the solve time, so they enter the program only when the first solution violates
    them (re-solved from that solution)."""
    r = _solve_one(plant, plant_context, handles, p_W_target, n_W_target, face,
                   keepout_in_program=False, **kw)  # fmt: skip
    clr = kw["body_clearance_m"]
    if clr is None or r.success or not r.info["solver_success"]:
        return r
    if r.info["body_clearance_m"] >= clr - kw["check_slack"]:
        return r  # failed for another reason than the keep-out
    kw2 = dict(kw, q_seed=r.q)
    r2 = _solve_one(plant, plant_context, handles, p_W_target, n_W_target, face,
                    keepout_in_program=True, **kw2)  # fmt: skip
    r2.info["keepout_resolve"] = True
    return RacketIkResult(r2.success, r2.q, r.solve_time_s + r2.solve_time_s, r2.info)


__all__ = ["FACES", "FEET_MODES", "RacketIkResult", "body_keepout_spheres", "check_racket_pose",
           "home_posture_q",
           "solve_racket_pose", "support_polygon_W"]  # fmt: skip
