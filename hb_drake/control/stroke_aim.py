"""A stroke's aim closed on the string-bed model: the hit posture whose own stroke is predicted
to cross the net and land nearest the return target.

The racket IK leaves the face normal anywhere inside its ``ik_normal_tol_deg`` cone (its posture
cost pulls it to the cone's edge nearest the ready posture, the same side for every stroke of a
face), and the return follows the normal the racket has, not the one wanted. So each posture's
stroke is flown forward (:func:`hb_drake.control.strike_planning.predicted_landing`: the
string-bed model, then the flight) and scored (:func:`~hb_drake.control.strike_planning.
aim_score_m`: its landing miss, or more than any landing miss when it is predicted lower over
the net top than ``striker.net_accept_margin_m``), and the aim is re-solved while the score
stays above ``aim_tolerance_m``:

  1. the aim point moved by the predicted miss, up to ``aim_iterations`` times, a re-solve kept
     only when it scores better (:meth:`StrokeAim._close`);
  2. the other return flight times ``return_flight_time_alt_s`` (a flatter or a higher return
     wants another face normal, which the held stance may reach inside its cone).
"""

from __future__ import annotations

import numpy as np

from hb_drake.control import strike_planning as sp
from hb_drake.control.racket_inversion import racket_for_exit, speed_along
from hb_drake.kinematics.racket_arm_ik import solve_arm_pose


def face_normal_W(plant, ctx, handles, q, face: str):
    """The chosen face's unit normal in W at plant q (sets q in ``ctx``)."""
    plant.SetPositions(ctx, q)
    z_R = plant.EvalBodyPoseInWorld(ctx, handles.racket).rotation().matrix()[:, 2]
    return z_R * (1.0 if face == "forehand" else -1.0)


class StrokeAim:
    """The aim loop of the stroke planner (see the module docstring), on the planner's plant and
    scratch context ``ctx``; ``params`` the string-bed model, ``striker_cfg`` the ``striker``
    config section."""

    def __init__(self, plant, ctx, handles, params, striker_cfg, net_height_m: float):
        self._plant, self._ctx, self._h = plant, ctx, handles
        self._params, self._cfg = params, striker_cfg
        self._net_height_m = float(net_height_m)

    def achieved(self, q_full, face: str, v_in, v_out):
        """(face normal n_W, racket speed along it) of a hit posture for the exit ``v_out``.

        The racket moves along its achieved normal (a swing "through" the face). A velocity with
        a large tangential part can fit a poor normal's exit better (sticking contact), but on
        the bench those sideways swings missed more and tipped the stance."""
        n_ik = face_normal_W(self._plant, self._ctx, self._h, q_full, face)
        return n_ik, speed_along(n_ik, v_in, v_out, self._params, self._cfg.max_racket_speed_mps)

    def predict(self, p_C, v_in, n_W, speed, k, target):
        """(landing point (3,), height over the net tape m, aim score m) of the stroke of a
        racket at ``p_C`` moving at ``speed`` along ``n_W`` against the incoming ``v_in``."""
        land, z_net = sp.predicted_landing(p_C, v_in, n_W, speed, self._params, k)
        margin_m = float(z_net - self._net_height_m)
        score = sp.aim_score_m(land[:2] - target[:2], margin_m - self._cfg.net_accept_margin_m)
        return land, margin_m, score

    def best(self, best, face, tol_deg, tol_m, kw, p_C, v_in, v_out, target, k):
        """The aimed posture from the IK result ``best`` of ``face`` (``kw``: the IK's keyword
        arguments): :meth:`_close` at ``return_flight_time_s``, then, while the score stays
        above ``aim_tolerance_m``, at each ``return_flight_time_alt_s``; the best-scoring
        posture. Returns (IK result, n_W, racket speed, exit velocity, aim score m)."""
        c = self._cfg
        out = self._close(best, face, tol_deg, tol_m, kw, p_C, v_in, v_out, target, k,
                          c.return_flight_time_s)  # fmt: skip
        for T in c.return_flight_time_alt_s:
            if out[-1] <= c.aim_tolerance_m:
                break
            v_T = sp.return_velocity(p_C, target[:2], T, k, self._net_height_m,
                                     c.net_clearance_m).v_out_C_mps  # fmt: skip
            n_want = racket_for_exit(v_in, v_T, self._params, c.max_racket_speed_mps).n_W
            r = solve_arm_pose(self._plant, self._ctx, self._h, p_C, n_want, face,
                               normal_tol_deg=tol_deg, position_tol_m=tol_m,
                               max_iterations=c.ik_max_iterations,
                               **dict(kw, q_seed=best.q))  # fmt: skip
            if r.success:
                alt = self._close(r, face, tol_deg, tol_m, kw, p_C, v_in, v_T, target, k, T)
                out = alt if alt[-1] < out[-1] else out
        return out

    def _close(self, best, face, tol_deg, tol_m, kw, p_C, v_in, v_out, target, k,
               flight_time_s: float):  # fmt: skip
        """Up to ``aim_iterations`` times: move the aim point by the predicted miss, re-solve
        the exit and the IK (same face and tolerances, seeded from the posture); a re-solve is
        kept only when it scores better. Returns (IK result, n_W, racket speed, exit velocity,
        aim score m) of the posture kept."""
        c = self._cfg
        n_ik, speed = self.achieved(best.q, face, v_in, v_out)
        land, _, score = self.predict(p_C, v_in, n_ik, speed, k, target)
        aim = target[:2].copy()
        for _ in range(c.aim_iterations):
            if score <= c.aim_tolerance_m or not np.all(np.isfinite(land[:2])):
                break  # on target, or no landing to correct the aim by
            aim = aim - (land[:2] - target[:2])
            v_aim = sp.return_velocity(p_C, aim, flight_time_s, k, self._net_height_m,
                                       c.net_clearance_m).v_out_C_mps  # fmt: skip
            n_want = racket_for_exit(v_in, v_aim, self._params, c.max_racket_speed_mps).n_W
            r = solve_arm_pose(self._plant, self._ctx, self._h, p_C, n_want, face,
                               normal_tol_deg=tol_deg, position_tol_m=tol_m,
                               max_iterations=c.ik_max_iterations,
                               **dict(kw, q_seed=best.q))  # fmt: skip
            if not r.success:
                break
            n2, s2 = self.achieved(r.q, face, v_in, v_aim)
            land2, _, score2 = self.predict(p_C, v_in, n2, s2, k, target)
            if score2 >= score:
                break
            best, n_ik, speed, v_out, land, score = r, n2, s2, v_aim, land2, score2
        return best, n_ik, speed, v_out, score
