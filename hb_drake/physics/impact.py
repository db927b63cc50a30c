"""Racket string bed <-> shuttle impact: swept detection and an explicit impulse, shared by
both engines.

Why explicit: on a prototype, Drake's SAP point contact made the impact fully inelastic (the
shuttle rode on the racket) while MuJoCo's soft contact behaves differently again; a real string
bed returns the shuttle faster than the racket head. So the engines do not resolve this contact
(the MJCF's collision bits exclude shuttle-racket pairs); both call these functions instead, and
both therefore produce the same post-impact velocity for the same pre-impact state.

Model (frame R = racket frame: origin at the string-bed centre, z_R the forehand face normal):
  - detection: the shuttle centre's motion relative to R over one physics step, as a segment
    p0_R -> p1_R, enters the slab |z_R| <= h + r inside the disc rho <= a (h half thickness,
    r shuttle contact radius, a string-bed radius). A swept test cannot tunnel at any speed.
  - response: the racket is treated as infinitely heavy against the 5 g shuttle (the arm's
    effective mass at the head is >= 0.2 kg, so the racket's own velocity change is <= 2.5% and
    is neglected in both engines alike). With u the shuttle velocity relative to the contact
    point and n the face normal pointing toward the shuttle's side:
        u_n' = -e u_n                              (restitution e)
        u_t' = u_t - min(mu (1 + e) |u_n|, |u_t|) u_t/|u_t|   (Coulomb, sticking allowed)
  - no prolonged contact: after a hit the shuttle separates along n; a hit is only reported for
    an approaching shuttle (u_n < 0), so a shuttle already leaving is never hit twice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StringBedParams:
    """String-bed impact parameters (one set, used by the Drake and MuJoCo sides).

    Attributes:
        restitution: normal coefficient of restitution of the shuttle on the strings.
        friction: Coulomb coefficient between the cork and the strings.
        net_radius_m: string-bed disc radius (m).
        net_half_thickness_m: half the string-bed collision thickness (m).
        shuttle_radius_m: shuttle contact radius (m).
    """

    restitution: float
    friction: float
    net_radius_m: float
    net_half_thickness_m: float
    shuttle_radius_m: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.restitution <= 1.0:
            raise ValueError(f"restitution {self.restitution} must be in [0, 1]")
        if self.friction < 0.0:
            raise ValueError(f"friction {self.friction} must be >= 0")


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
