"""A jump return's racket aim corrected in flight (pure kinematics on a scratch context).

The arm plan of a jump return is made on the standing body before the crouch, for a pelvis
risen by the expected rise (``JumpHit.rise_m``) and turned as it stood. The body that flies is
another: its rise varies from jump to jump and the arm's swing turns it (0.05-0.1 rad of pitch
and yaw in flight on the rally's jumps). On the two missed jump returns traced (paper net, seed
0, serves 44 and 74) the racket centre passed the shuttle 0.11-0.14 m from it, just outside the
0.1 m string bed. Once both feet are off the floor the body's path to the hit is ballistic: its
CoM moves as v t + g t^2 / 2. So on each command tick of the last ``window_s`` before the
hit, the planned hit posture is placed on the measured body moved along that path, and the
racket centre's miss of the shuttle's point, with the turn from the face's normal there to the
planned one, is taken out by damped least-squares steps of the racket arm's joints on the
racket's spatial Jacobian. The correction is made again on every tick up to the hit (the body
turns under the swing: made once at the window's start and held, it missed 14 of 19 high
serves on the paper net, seed 0), weighted in before the hit and out after it, and held where
none can be made (one that dropped out in flight snapped the arm back by 0.3 rad, the body
pitched 0.65 rad, and it fell on the next serve: paper seed 4).

The normal is part of the step because the centre alone (paper net, seed 0) moved the faces
enough to put the 11 jump returns 0.63 m from their targets on average, against 0.43 m for the
8 returned without a correction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hb_drake.kinematics.racket_arm_ik import SWING_JOINT_NAMES
from hb_drake.models.robot_table import JOINT_NAMES
from hb_drake.physics.drag import GRAVITY_C_MPS2  # the court frame is the world frame

# The joints the correction moves: the racket arm's. Not the waist yaw the striker's IK may use:
# in flight a waist turn turns the legs the other way (nothing holds them), and a 0.145 rad turn
# at the hit landed the body yawed 0.26-0.43 rad on feet held straight; the feet slid and it
# fell before the next serve (bwf seed 3, serve 13).
AIM_JOINT_NAMES = tuple(n for n in SWING_JOINT_NAMES if n.startswith("right_"))


@dataclass(frozen=True)
class AerialAimParams:
    """``window_s``: the correction acts this long before the shuttle's hit time (0: off);
    ``max_miss_m``: a predicted miss is taken out up to this far (a larger one is shortened to
    it, so the step stays bounded); ``damping_m``: the least-squares damping;
    ``normal_length_m``: the racket length that weighs a radian of the face normal's error
    against a metre of the centre's;
    ``iterations``: Gauss-Newton steps; ``fade_out_s``: the correction is weighted out over this
    long after the hit (0: ``window_s``), through the landing; ``airborne_foot_z_m``: both foot
    bodies above this height (m, W) count as off the floor."""

    window_s: float = 0.0
    max_miss_m: float = 0.2
    damping_m: float = 0.05
    normal_length_m: float = 0.2
    iterations: int = 2
    fade_out_s: float = 0.0
    # Its own airborne test, not DrakeBalanceModel.planted (sole corners within the legwork's
    # 0.025 m): with that test and the CoM velocity without the shuttle (~0.2 mm at the hit) the
    # evaluator's paper seed 0 fell on serve 98, after the jump return of serve 97 (1 fall in the
    # 200 serves of seeds 0-1; this test: 0 in 1,000).
    airborne_foot_z_m: float = 0.05


class AerialAim:
    """The racket arm's correction (29,) rad for a jump return's hit (module docstring)."""

    def __init__(self, plant, handles, params: AerialAimParams):
        self._plant, self._h, self.params = plant, handles, params
        self._ctx = plant.CreateDefaultContext()  # overwritten on every use
        self._q_idx = handles.joint_position_indices(plant)
        self._cols = np.array([JOINT_NAMES.index(n) for n in AIM_JOINT_NAMES])
        v_idx = handles.joint_velocity_indices(plant)
        self._v_cols = v_idx[self._cols]

    def correction(self, x_robot, q_hit: np.ndarray, p_shuttle_W_m: np.ndarray,
                   dt_to_hit_s: float, n_hit_W=None, face: str = "forehand") -> np.ndarray | None:
        """dq (29,) rad on the racket arm's joints that moves the racket centre of the hit posture
        ``q_hit`` (29,) onto ``p_shuttle_W_m`` at the hit ``dt_to_hit_s`` from now, on the body
        of state ``x_robot`` (the instance's q, v) flying ballistically until then, and turns
        the ``face``'s normal onto ``n_hit_W`` (3,; None: the position only); None while a foot
        is on the floor."""
        plant, h, ctx, p = self._plant, self._h, self._ctx, self.params
        plant.SetPositionsAndVelocities(ctx, h.model_instance, np.asarray(x_robot, float))
        if min(plant.EvalBodyPoseInWorld(ctx, f).translation()[2] for f in h.feet) <= (
                p.airborne_foot_z_m):
            return None
        v_com = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx, [h.model_instance])
        dt = max(float(dt_to_hit_s), 0.0)
        shift = v_com * dt + 0.5 * GRAVITY_C_MPS2 * dt * dt
        q = plant.GetPositions(ctx)
        q[self._q_idx] = q_hit
        target = np.asarray(p_shuttle_W_m, float) - shift  # on the body as it is now
        n_want = None
        if n_hit_W is not None and np.all(np.isfinite(n_hit_W)):
            n_want = np.asarray(n_hit_W, float) / np.linalg.norm(n_hit_W)
        sign = 1.0 if face == "forehand" else -1.0  # z_R is the forehand face's normal
        step = np.zeros(len(self._cols))
        for i in range(p.iterations):
            q[self._q_idx[self._cols]] = q_hit[self._cols] + step
            plant.SetPositions(ctx, q)
            miss, rows = self._residual(target, n_want, sign)
            if not np.all(np.isfinite(miss)):
                return None
            d = np.linalg.norm(miss[:3])
            if i == 0 and d > p.max_miss_m:  # taken out up to max_miss_m: the step is bounded
                target = target - miss[:3] * (1.0 - p.max_miss_m / d)
                miss[:3] *= p.max_miss_m / d
            damped = rows @ rows.T + p.damping_m**2 * np.eye(len(miss))
            step = step + rows.T @ np.linalg.solve(damped, miss)
        dq = np.zeros(len(JOINT_NAMES))
        dq[self._cols] = step
        return dq

    def opens(self, t_cmd_s: float, t_shuttle_s: float) -> bool:
        """Whether the command for ``t_cmd_s`` is in the window before the hit at
        ``t_shuttle_s``, where the correction is made."""
        return 0.0 < t_shuttle_s - t_cmd_s <= self.params.window_s

    def apply(self, command, dq, t_cmd_s: float, t_shuttle_s: float, q_lo, q_hi) -> np.ndarray:
        """The striker's ``command`` (58,) for ``t_cmd_s`` with the correction ``dq`` (29,) added
        (clipped to ``q_lo`` / ``q_hi``): weighted in by a quintic over the window before the
        hit at ``t_shuttle_s`` and out by one over ``fade_out_s`` after it, so the arm's targets
        have no steps. Weighted out over the 0.12 s window, the arm moved back in the descent
        and the body touched down pitched 0.28 rad back (0.10 without the aim; paper seed 0,
        serve 23), slid and fell; held through the landing (0.4 s), the same three jumps that
        fell (paper seeds 0 and 4, bwf seed 3) land and stand."""
        window = self.params.window_s
        fade = self.params.fade_out_s if self.params.fade_out_s > 0.0 else window
        before = t_shuttle_s - t_cmd_s
        if not -fade < before < window:
            return command
        s = 1.0 - (before / window if before >= 0.0 else -before / fade)
        w = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
        n = len(JOINT_NAMES)
        out = np.array(command, float)
        out[:n] = np.clip(out[:n] + w * np.asarray(dq, float), q_lo, q_hi)
        return out

    def _residual(self, target_W_m: np.ndarray, n_want, sign: float):
        """(error, Jacobian rows) of the racket on the scratch context: the centre's miss of
        ``target_W_m`` (3 rows), then, with ``n_want``, the turn that takes the face's normal
        onto it (small angles, the spin about the normal left out: the face does not care) in
        metres at ``normal_length_m``."""
        plant, h, ctx, p = self._plant, self._h, self._ctx, self.params
        X = plant.EvalBodyPoseInWorld(ctx, h.racket)
        world = plant.world_frame()
        J6 = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, h.racket.body_frame(),
                                               np.zeros(3), world, world)[:, self._v_cols]  # [w; v]
        miss = target_W_m - X.translation()
        if n_want is None:
            return miss, J6[3:]
        n_now = sign * X.rotation().matrix()[:, 2]
        P = np.eye(3) - np.outer(n_now, n_now)
        L = p.normal_length_m
        return (np.concatenate([miss, L * np.cross(n_now, n_want)]),
                np.vstack([J6[3:], L * P @ J6[:3]]))


__all__ = ["AIM_JOINT_NAMES", "AerialAim", "AerialAimParams"]
