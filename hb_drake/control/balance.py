"""Ankle-strategy balance: keep the capture point over the middle of the feet by leaning the
whole body with the ankle pitch joints.

Why on top of the stiff stance (``stance_gains``): stiff joints make the robot one rigid body on
its soles, and the sole is only 0.17 m long; a fast arm swing (the wind-up and follow-through
accelerate ~2.5 kg of arm and racket) pushes the centre of pressure to the toe edge, a heel lifts,
and the rigid robot then tips about its toes (measured on the bench: CoM drifting 11 cm forward
over 1 s and a fall). Leaning back by the right ankle angle keeps the capture point
xi = c + c_dot / omega (omega = sqrt(g / z_c), the linear inverted pendulum) inside the foot.

The law is a leaky integral on the ankle pitch offset, run at ``striker.command_rate_hz``:
    delta <- clip(delta + gain * (xi_x - s_x) / z_c, +-max)      (s = centre of the sole points)
because leaning the whole body by delta about the ankles moves the CoM by about -z_c delta
(positive G1 ankle pitch leans the body back), one tick corrects the fraction ``gain`` of the
error (0 < gain < 1: a stable first-order loop against the stiff, quasi-static stance).
Only the sagittal (x) axis is corrected: laterally the two feet give a 0.29 m wide base.

Measured on the striker bench (``rigs.striker_harness``, 2026-12-14, an earlier
striker version with a 0.3 s follow-through): with the loop off (gain 0) a 15-serve run of
seed 1 fell twice, with gain 0.2 it did not, and seeds 2 and 3 (20 serves each) had no fall
either; a weaker loop (gain 0.05, 0.1 rad) fell more often than either. The loop cannot save a
robot whose heels have lifted (ankle torque then only turns the foot), which is why the
striker also keeps the swing decelerations small. It runs only when ``balance_gain > 0``.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from hb_drake.models.drake_plant import G1PlantHandles, foot_contact_points_F

GRAVITY_MPS2 = 9.81


@functools.cache
def _sole_centroids_F() -> tuple[dict[str, np.ndarray], int]:
    """Each foot's mean sole-sphere centre (m, foot frame F) and the spheres per foot."""
    points = foot_contact_points_F()
    counts = {len(p) for p in points.values()}
    if len(counts) != 1:
        raise ValueError(f"feet with different sphere counts {counts}: the sole centre below "
                         "weights each foot's centroid equally")  # fmt: skip
    return {name: p.mean(axis=0) for name, p in points.items()}, counts.pop()


def sole_centre_W(plant: MultibodyPlant, plant_context, handles: G1PlantHandles) -> np.ndarray:
    """Mean (m, W) of both feet's sole contact-sphere centres: the mean of each foot's centroid
    placed by its pose (the mean is affine and every foot has the same number of spheres), two
    transforms instead of one per sphere (this runs in the 200 Hz command update)."""
    centroids, _ = _sole_centroids_F()
    total = np.zeros(3)
    for body in handles.feet:
        total += plant.EvalBodyPoseInWorld(plant_context, body) @ centroids[body.name()]
    return total / len(handles.feet)


def capture_point_error_W(plant: MultibodyPlant, plant_context,
                          handles: G1PlantHandles) -> tuple[np.ndarray, float]:  # fmt: skip
    """(xi_xy - s_xy (2,) m, CoM height z_c m): the capture point's offset from the sole centre."""
    mi = [handles.model_instance]
    # The shuttle shares the robot's model instance: its 5 g, up to ~8 m away, shifts the
    # 33 kg robot's CoM by ~1 mm, well below what this law acts on.
    c = plant.CalcCenterOfMassPositionInWorld(plant_context, mi)
    c_dot = plant.CalcCenterOfMassTranslationalVelocityInWorld(plant_context, mi)
    z_c = max(float(c[2]), 0.1)
    omega = np.sqrt(GRAVITY_MPS2 / z_c)
    xi = c[:2] + c_dot[:2] / omega
    return xi - sole_centre_W(plant, plant_context, handles)[:2], z_c


def ankle_pitch_update(delta_rad: float, error_x_m: float, z_c_m: float, gain: float,
                       max_rad: float) -> float:  # fmt: skip
    """One tick of the leaky-integral ankle law (see the module docstring)."""
    return float(np.clip(delta_rad + gain * error_x_m / z_c_m, -max_rad, max_rad))
