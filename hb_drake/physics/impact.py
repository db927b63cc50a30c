"""Racket string bed <-> shuttle impact: swept detection and an explicit impulse, shared by
both engines.

Why explicit: on a prototype, Drake's SAP point contact made the impact fully inelastic (the
shuttle rode on the racket) while MuJoCo's soft contact behaves differently again; a real string
bed returns the shuttle faster than the racket head. So the engines do not resolve this contact
(the MJCF's collision bits exclude shuttle-racket pairs); both call these functions instead, and
both therefore produce the same post-impact velocity for the same pre-impact state. Drake applies
the impulse with ``hb_drake.systems.racket_impact.RacketImpact``; MuJoCo (and the training env)
apply the same force for one step (``impact_force_N``), see ``rigs/parity/``.

Model (frame R = racket frame: origin at the string-bed centre, z_R the forehand face normal):
  - detection: the shuttle centre's motion relative to R over one physics step, as a segment
    p0_R -> p1_R, enters the slab |z_R| <= h + r inside the disc rho <= a (h half thickness,
    r shuttle contact radius, a string-bed radius). A swept test cannot tunnel at any speed.
    The relative path is taken as straight in R over the step (racket rotation over 1 ms at
    50 rad/s is 0.05 rad); a shuttle entering through the rim (rho > a at the slab surface) is
    not hit.
  - response: the racket is treated as infinitely heavy against the 5 g shuttle, and all that
    the real (finite-mass, flexing) racket does to the exit speed is folded into one apparent
    coefficient of restitution e along the face normal n (pointing toward the shuttle's side).
    With u the shuttle velocity relative to the contact point:
        u_n' = -e u_n                                         (restitution)
        u_t' = u_t - min(mu (1 + e) |u_n|, |u_t|) u_t/|u_t|   (Coulomb, sticking allowed)
  - no prolonged contact: after a hit the shuttle separates along n at e |u_n| relative to the
    face; a hit is only reported for an approaching shuttle (u_n < 0), so a shuttle already
    leaving is never hit twice (tests check one hit per impact in both engines).

Parameter values (the robot table's ``impact:`` block, assembled with the config by
``hb_drake.models.string_bed.default_string_bed_params``; figures quoted from the literature, the
derivation is ours):
  - restitution e = 0.5. Motion-capture studies of the badminton smash report the shuttle
    leaving the strings at roughly 1.4-1.6x the racket-head speed (our summary of the figures
    in these studies, not re-measured here: Kwan, Cheng, Tang, Rasmussen,
    "Measurement of badminton racket deflection during a stroke", Sports Eng. 12:143-153, 2010;
    Kwan's PhD thesis "Designing the world's best badminton racket", Aalborg University, 2010;
    McErlain-Naylor et al., "Effect of racket-shuttlecock impact location on shot outcome for
    badminton smashes by elite players", J. Sports Sci. 38(21):2471-2478, 2020, 2386 smashes).
    In this model a shuttle at rest leaves at (1 + e) times the face speed, and one arriving at
    ~7 m/s (its terminal speed) against a 40-45 m/s head leaves at v_R (1 + e) + e 7 m/s, so a
    ratio of 1.5 gives e = 0.43-0.5. The apparent e folds in the racket's finite effective mass
    (tens of grams at the string centre) and its flex recoil, both of which the measurements
    include. We take 0.5.
  - friction mu = 0.3 between the cork's leather cap and the strings. We know of no published
    cork-on-string measurement; sliding friction of a tennis ball on a string bed was measured
    at ~0.3-0.5 (R. Cross, "Effects of friction between the ball and strings in tennis", Sports
    Eng. 3:85-97, 2000) and smooth leather sits at the low end. Friction only changes the
    tangential exit component (the racket "brushing" the shuttle), which a swing aimed along the
    face normal barely uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hb_drake.physics.drag import GRAVITY_C_MPS2

if TYPE_CHECKING:  # the parameter record, built from the robot table and the config
    from hb_drake.models.string_bed import StringBedParams


def swept_hit(p0_R_m: np.ndarray, p1_R_m: np.ndarray, params: StringBedParams):
    """Whether the shuttle centre's relative path p0 -> p1 (racket frame, (..., 3)) meets the
    string bed during the step.

    Returns:
        (hit (...,) bool, s (...,) fraction of the step at first contact in [0, 1], side (...,)
        +1 if the shuttle came from the +z_R (forehand) side, -1 from the backhand side).
    """
    p0 = np.asarray(p0_R_m, dtype=float)
    p1 = np.asarray(p1_R_m, dtype=float)
    slab = params.net_half_thickness_m + params.shuttle_radius_m
    z0, z1 = p0[..., 2], p1[..., 2]
    side = np.where(z0 >= 0.0, 1.0, -1.0)
    # First time the centre reaches the slab surface on its own side.
    dz = z1 - z0
    inside0 = np.abs(z0) <= slab
    with np.errstate(divide="ignore", invalid="ignore"):
        s_enter = np.where(inside0, 0.0, (side * slab - z0) / dz)
    approaching = side * dz < 0.0
    s_ok = inside0 | (approaching & (s_enter >= 0.0) & (s_enter <= 1.0))
    s = np.clip(np.nan_to_num(s_enter, nan=0.0, posinf=2.0, neginf=2.0), 0.0, 1.0)
    p_at = p0 + s[..., None] * (p1 - p0)
    rho = np.linalg.norm(p_at[..., :2], axis=-1)
    hit = s_ok & approaching & (rho <= params.net_radius_m)
    return hit, s, side


def impact_velocity(v_S_W_mps: np.ndarray, v_C_W_mps: np.ndarray, n_W: np.ndarray,
                    params: StringBedParams) -> np.ndarray:  # fmt: skip
    """Post-impact shuttle velocity (world frame, m/s).

    Args:
        v_S_W_mps: shuttle velocity before impact (..., 3).
        v_C_W_mps: velocity of the racket point in contact (..., 3).
        n_W: unit face normal pointing toward the side the shuttle came from (..., 3).

    Returns:
        v_out (..., 3); equal to ``v_S_W_mps`` where the shuttle is not approaching the face.
    """
    v_S = np.asarray(v_S_W_mps, dtype=float)
    v_C = np.asarray(v_C_W_mps, dtype=float)
    n = np.asarray(n_W, dtype=float)
    u = v_S - v_C
    un = np.sum(u * n, axis=-1, keepdims=True)
    ut = u - un * n
    ut_norm = np.linalg.norm(ut, axis=-1, keepdims=True)
    approaching = un < 0.0
    e, mu = params.restitution, params.friction
    dt_mag = np.minimum(mu * (1.0 + e) * np.abs(un), ut_norm)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_dir = np.where(ut_norm > 1e-12, ut / np.where(ut_norm > 0, ut_norm, 1.0), 0.0)
    u_out = -e * un * n + ut - dt_mag * t_dir
    return np.where(approaching, v_C + u_out, v_S)


@dataclass(frozen=True)
class StepHit:
    """A predicted racket-shuttle hit over one physics step (batched over leading axes ...).

    Attributes:
        hit: (...,) whether the string bed is hit during the step.
        s: (...,) fraction of the step at first contact.
        side: (...,) +1 forehand face (+z_R), -1 backhand face.
        p_WS_m: (..., 3) shuttle centre at contact (world).
        n_W: (..., 3) face normal toward the shuttle's side at contact (world).
        v_C_W_mps: (..., 3) velocity of the string-bed point under the shuttle at contact.
        v_in_W_mps: (..., 3) shuttle velocity before the impact.
        v_out_W_mps: (..., 3) shuttle velocity right after the impact (= v_in where no hit).
    """

    hit: np.ndarray
    s: np.ndarray
    side: np.ndarray
    p_WS_m: np.ndarray
    n_W: np.ndarray
    v_C_W_mps: np.ndarray
    v_in_W_mps: np.ndarray
    v_out_W_mps: np.ndarray


def rotation_step(w_W: np.ndarray, angle_dt_s) -> np.ndarray:
    """exp([w] t) (..., 3, 3) by Rodrigues' formula (batched; scipy's Rotation is per-call
    object-heavy and this runs per physics step per world)."""
    rotvec = w_W * np.asarray(angle_dt_s, dtype=float)[..., None]
    theta = np.linalg.norm(rotvec, axis=-1)[..., None, None]
    k = rotvec / np.where(theta[..., 0] > 1e-12, theta[..., 0], 1.0)
    K = np.zeros(rotvec.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    eye = np.broadcast_to(np.eye(3), K.shape)
    return eye + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K)


def predict_step_hit(R_WR: np.ndarray, p_WR_m: np.ndarray, w_WR_W: np.ndarray,
                     v_WR_W_mps: np.ndarray, p_WS_m: np.ndarray, v_WS_mps: np.ndarray,
                     dt_s: float, params: StringBedParams) -> StepHit:  # fmt: skip
    """Predict the swept hit over the NEXT physics step from the current states.

    The racket moves rigidly with its current spatial velocity (origin velocity ``v_WR_W``,
    angular velocity ``w_WR_W``, both in W); the shuttle moves with its current velocity. Both
    engines and the training env call this with their own current state.

    Args:
        R_WR: (..., 3, 3) racket orientation; p_WR_m: (..., 3) racket frame origin (string-bed
            centre) in W.
        w_WR_W, v_WR_W_mps: (..., 3) racket angular velocity and origin velocity in W.
        p_WS_m, v_WS_mps: (..., 3) shuttle centre position and velocity in W.
        dt_s: the physics step (s).
    """
    R0 = np.asarray(R_WR, dtype=float)
    p_R0 = np.asarray(p_WR_m, dtype=float)
    w = np.asarray(w_WR_W, dtype=float)
    v_R = np.asarray(v_WR_W_mps, dtype=float)
    p_S0 = np.asarray(p_WS_m, dtype=float)
    v_S = np.asarray(v_WS_mps, dtype=float)
    R1 = rotation_step(w, dt_s) @ R0
    p_R1 = p_R0 + dt_s * v_R
    p_S1 = p_S0 + dt_s * v_S
    rel0 = np.einsum("...ji,...j->...i", R0, p_S0 - p_R0)  # R0^T (p_S - p_R)
    rel1 = np.einsum("...ji,...j->...i", R1, p_S1 - p_R1)
    hit, s, side = swept_hit(rel0, rel1, params)
    # State at the contact instant.
    R_s = rotation_step(w, s * dt_s) @ R0
    p_Ss = p_S0 + (s * dt_s)[..., None] * v_S
    n_W = side[..., None] * R_s[..., :, 2]
    rel_s = rel0 + s[..., None] * (rel1 - rel0)
    p_contact_R = np.concatenate(
        [rel_s[..., :2], (side * params.net_half_thickness_m)[..., None]], axis=-1)
    r_W = np.einsum("...ij,...j->...i", R_s, p_contact_R)
    v_C = v_R + np.cross(w, r_W)
    v_out = impact_velocity(v_S, v_C, n_W, params)
    v_out = np.where(hit[..., None], v_out, v_S)
    return StepHit(hit=hit, s=s, side=side, p_WS_m=p_Ss, n_W=n_W, v_C_W_mps=v_C,
                   v_in_W_mps=v_S, v_out_W_mps=v_out)  # fmt: skip


def impact_force_N(v_in_W_mps: np.ndarray, v_out_W_mps: np.ndarray, mass_kg: float,
                   dt_s: float, drag_k_per_m=0.0,
                   gravity_W_mps2: np.ndarray = GRAVITY_C_MPS2) -> np.ndarray:  # fmt: skip
    """Force (N, world) to apply on the shuttle for ONE step so that it leaves the step with
    ``v_out`` in an engine that integrates v1 = v0 + dt (F/m + g + a_drag(v0)) (Drake's discrete
    plant and MuJoCo's Euler step both do, with the drag applied from the step-start velocity):

        F = m ((v_out - v_in)/dt - g + k |v_in| v_in)

    The gravity and drag terms cancel what the engine adds over that step (``drag_k_per_m`` =
    the k the aerodynamics applies; 0 where drag is not applied). The position after the step is
    p0 + dt v_out in both engines: a one-time offset of s dt (v_out - v_in) against the exact
    reflection at the contact instant (<= 2 cm at a 20 m/s velocity change), the same in both.
    """
    v_in = np.asarray(v_in_W_mps, dtype=float)
    v_out = np.asarray(v_out_W_mps, dtype=float)
    k = np.asarray(drag_k_per_m, dtype=float)[..., None]
    speed = np.linalg.norm(v_in, axis=-1, keepdims=True)
    return mass_kg * ((v_out - v_in) / dt_s - np.asarray(gravity_W_mps2) + k * speed * v_in)
