"""Task-randomized hit targets: where, how fast and in which direction to hit.

A hit target is drawn around the reference stroke's racket position at its hit frame t*:

  - position  p = p_racket(t*) + U([-0.10, -0.10, -0.05], [0.10, 0.10, 0.05]) m   (court frame C)
  - speed     |v| ~ U[3, 6] m/s
  - direction yaw   psi ~ U[-30 deg, 30 deg] about court-forward: the heading of v in the
              horizontal plane measured from +x_C (rotation about +z_C, positive toward +y_C);
              pitch theta = theta_nom(p_z) + U[-30 deg, 30 deg], with the nominal pitch linear
              from 45 deg at a 1.0 m hit height to 0 deg at 2.2 m, clamped outside [1.0, 2.2] m
              (p_z is the drawn target height). v = |v| (cos th cos psi, cos th sin psi, sin th).
  - face normal n: uniform over the spherical cap of half-angle 30 deg around v / |v|
              (cos of the angle ~ U[cos 30 deg, 1], azimuth ~ U[0, 2 pi), i.e. uniform in solid
              angle). n is the outward normal of the face that must meet the shuttle (+z_R for a
              forehand clip, -z_R for a backhand one; see ``MotionClip.hit_face``).

``scale`` (target-range study, 0.5x / 1x / 2x) multiplies the half-widths of the position box and
of the yaw and pitch perturbations. The speed range and the 30 deg face-normal cone are not
scaled: the cone is the allowed face error, not a spread of targets. With scale > 1 the pitch
can pass +-90 deg (45 deg nominal + 60 deg); it is clipped to [-90, 90] deg there, so the
velocity never points back over the robot.

Targets are resampled online at every hit window: the task calls :func:`sample_hit_targets`
for the worlds entering a window (or :func:`resample_rows` to refresh rows of a batch). All draws
go through the caller's ``np.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POSITION_HALF_RANGE_M = np.array([0.10, 0.10, 0.05])
SPEED_RANGE_MPS = (3.0, 6.0)
NOMINAL_SPEED_MPS = 4.5
YAW_HALF_RANGE_RAD = np.radians(30.0)
PITCH_HALF_RANGE_RAD = np.radians(30.0)
FACE_CONE_HALF_ANGLE_RAD = np.radians(30.0)
# Nominal pitch law: (height m, pitch rad) end points, linear in between, clamped outside.
PITCH_LAW_LOW = (1.0, np.radians(45.0))
PITCH_LAW_HIGH = (2.2, 0.0)


@dataclass(frozen=True)
class HitTargets:
    """A batch of N hit targets in the court frame C.

    Attributes:
        position_C_m: (N, 3) string-bed centre at contact, m.
        velocity_C_mps: (N, 3) racket centre velocity at contact, m/s.
        face_normal_C: (N, 3) unit outward normal of the hitting face at contact.
        speed_mps, yaw_rad, pitch_rad: (N,) the drawn speed and direction angles.
    """

    position_C_m: np.ndarray
    velocity_C_mps: np.ndarray
    face_normal_C: np.ndarray
    speed_mps: np.ndarray
    yaw_rad: np.ndarray
    pitch_rad: np.ndarray

    def __len__(self) -> int:
        return int(self.position_C_m.shape[0])

    @property
    def direction_C(self) -> np.ndarray:
        """(N, 3) unit velocity direction."""
        return self.velocity_C_mps / self.speed_mps[:, None]


# The singular name for the same class (one instance holds the whole batch).
HitTarget = HitTargets


def nominal_pitch_rad(height_m) -> np.ndarray:
    """Nominal upward pitch of the hit velocity for a hit at ``height_m`` (array-like), rad."""
    (h0, a0), (h1, a1) = PITCH_LAW_LOW, PITCH_LAW_HIGH
    return np.interp(np.asarray(height_m, dtype=float), [h0, h1], [a0, a1])  # clamps outside


def direction_from_angles(yaw_rad, pitch_rad) -> np.ndarray:
    """(N, 3) unit vectors with heading ``yaw`` from +x_C and elevation ``pitch``."""
    yaw, pitch = np.asarray(yaw_rad, dtype=float), np.asarray(pitch_rad, dtype=float)
    return np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)],
                    axis=-1)  # fmt: skip


def _orthonormal_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (N, 3) completing the unit vectors ``d`` (N, 3) to right-handed bases."""
    helper = np.where(np.abs(d[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(helper, d)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(d, e1)


def sample_cone(rng: np.random.Generator, axis: np.ndarray, half_angle_rad: float) -> np.ndarray:
    """(N, 3) unit vectors, uniform in solid angle, within ``half_angle_rad`` of each unit
    ``axis`` row."""
    axis = np.atleast_2d(axis)
    n = axis.shape[0]
    cos_a = rng.uniform(np.cos(half_angle_rad), 1.0, size=n)
    sin_a = np.sqrt(np.clip(1.0 - cos_a**2, 0.0, None))
    phi = rng.uniform(0.0, 2.0 * np.pi, size=n)
    e1, e2 = _orthonormal_basis(axis)
    return (cos_a[:, None] * axis + (sin_a * np.cos(phi))[:, None] * e1
            + (sin_a * np.sin(phi))[:, None] * e2)  # fmt: skip


def _check(p_racket_ref_C: np.ndarray, scale: float) -> np.ndarray:
    p = np.asarray(p_racket_ref_C, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"p_racket_ref_C must be (N, 3), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("p_racket_ref_C has non-finite values")
    if not (np.isfinite(scale) and scale >= 0.0):
        raise ValueError(f"scale must be a finite number >= 0, got {scale}")
    return p


def sample_hit_targets(rng: np.random.Generator, p_racket_ref_C, scale: float = 1.0) -> HitTargets:
    """Draw one hit target per row of ``p_racket_ref_C`` ((N, 3) reference racket centres at t*).

    Args:
        rng: The caller's seeded generator (all draws come from it, in a fixed order).
        p_racket_ref_C: (N, 3) reference string-bed centres at the hit frame, court frame, m.
        scale: Target-range factor on the position box and the yaw/pitch perturbations.
    """
    p_ref = _check(p_racket_ref_C, scale)
    n = p_ref.shape[0]
    half = scale * POSITION_HALF_RANGE_M
    position = p_ref + rng.uniform(-half, half, size=(n, 3))
    speed = rng.uniform(*SPEED_RANGE_MPS, size=n)
    yaw = rng.uniform(-scale * YAW_HALF_RANGE_RAD, scale * YAW_HALF_RANGE_RAD, size=n)
    pitch = nominal_pitch_rad(position[:, 2]) + rng.uniform(
        -scale * PITCH_HALF_RANGE_RAD, scale * PITCH_HALF_RANGE_RAD, size=n)
    # Beyond +-90 deg the "pitch" would turn the heading around; only reachable when scale > 1.
    pitch = np.clip(pitch, -0.5 * np.pi, 0.5 * np.pi)
    direction = direction_from_angles(yaw, pitch)
    normal = sample_cone(rng, direction, FACE_CONE_HALF_ANGLE_RAD)
    return HitTargets(position_C_m=position, velocity_C_mps=speed[:, None] * direction,
                      face_normal_C=normal, speed_mps=speed, yaw_rad=yaw, pitch_rad=pitch)


def nominal_hit_target(p_racket_ref_C) -> HitTargets:
    """The unperturbed targets for visualization: the reference position, 4.5 m/s, yaw 0, the
    nominal pitch at the reference height, face normal along the velocity."""
    p_ref = _check(p_racket_ref_C, 1.0)
    n = p_ref.shape[0]
    yaw = np.zeros(n)
    pitch = nominal_pitch_rad(p_ref[:, 2])
    direction = direction_from_angles(yaw, pitch)
    speed = np.full(n, NOMINAL_SPEED_MPS)
    return HitTargets(position_C_m=p_ref.copy(), velocity_C_mps=speed[:, None] * direction,
                      face_normal_C=direction.copy(), speed_mps=speed, yaw_rad=yaw,
                      pitch_rad=pitch)  # fmt: skip


def resample_rows(targets: HitTargets, rows, rng: np.random.Generator, p_racket_ref_C,
                  scale: float = 1.0) -> HitTargets:  # fmt: skip
    """A copy of ``targets`` with ``rows`` (indices or a bool mask) redrawn around
    ``p_racket_ref_C`` (one (3,) row per redrawn row), e.g. for the worlds entering a hit window."""
    idx = np.arange(len(targets))[rows] if np.asarray(rows).dtype == bool else np.asarray(rows)
    fresh = sample_hit_targets(rng, np.asarray(p_racket_ref_C, dtype=float).reshape(-1, 3), scale)
    if len(fresh) != len(idx):
        raise ValueError(f"{len(idx)} rows to redraw but {len(fresh)} reference positions")
    out = {}
    for key in ("position_C_m", "velocity_C_mps", "face_normal_C", "speed_mps", "yaw_rad",
                "pitch_rad"):  # fmt: skip
        arr = getattr(targets, key).copy()
        arr[idx] = getattr(fresh, key)
        out[key] = arr
    return HitTargets(**out)
