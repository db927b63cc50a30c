"""Per-world domain randomization of the MuJoCo model (friction, PD gains, masses).

Drawn at every reset of a world from that world's own generator, so a world's draws do not
depend on how many worlds run or when the others reset. Shuttle drag k and the serve are drawn
by the serve sampler (hb_drake.physics.serves.sample_serve) from the same generator.
"""

from __future__ import annotations

import mujoco
import numpy as np

from training.env.config import RandomizationConfig


def draw_model_params(rng: np.random.Generator, base: mujoco.MjModel,
                      cfg: RandomizationConfig) -> dict[str, np.ndarray]:  # fmt: skip
    """Randomized copies of the model fields of one world.

    Returns:
        field name -> value for that world: geom_friction (sliding coefficient of every geom
        scaled by one factor; MuJoCo takes the larger of two geoms' coefficients, so scaling all
        scales every contact), actuator gainprm/biasprm (kp and kd of each position actuator
        scaled per joint), body_mass and body_inertia (per body, one factor for both).
    """
    friction = base.geom_friction.copy()
    friction[:, 0] *= rng.uniform(*cfg.friction_scale_range)
    nu = base.nu
    kp = base.actuator_gainprm[:, 0] * rng.uniform(*cfg.kp_scale_range, size=nu)
    kd = -base.actuator_biasprm[:, 2] * rng.uniform(*cfg.kd_scale_range, size=nu)
    gain = base.actuator_gainprm.copy()
    bias = base.actuator_biasprm.copy()
    gain[:, 0] = kp
    bias[:, 1] = -kp
    bias[:, 2] = -kd
    scale = rng.uniform(*cfg.mass_scale_range, size=base.nbody)
    scale[0] = 1.0  # the world body
    return {
        "geom_friction": friction,
        "actuator_gainprm": gain,
        "actuator_biasprm": bias,
        "body_mass": base.body_mass * scale,
        "body_inertia": base.body_inertia * scale[:, None],
    }
