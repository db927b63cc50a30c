"""One contact compliance for both engines: MuJoCo's solref/solimp and the Drake point contact
derived from them.

The robot table holds MuJoCo's (solref, solimp) (MuJoCo's own defaults, written out). MuJoCo's
soft constraint is not a force spring: at rest under gravity a contact settles where its
impedance-weighted reference acceleration balances the unconstrained one,

    d(r) k(r) r = (1 - d(r)) g,   k(r) = d(r) / (d_width^2 tau^2 zeta^2)

(MuJoCo documentation, "Computation -> Soft constraints"; d(r) the solimp sigmoid, tau, zeta the
solref time constant and damping ratio), i.e. a static penetration r* of ~0.4 mm whatever the
load. Drake's point contact is a force spring f = k x with dissipation. So we give Drake the
stiffness that produces the same static penetration under the standing load, k = m_ref g / r*,
with m_ref the robot's mass shared by its 8 sole spheres, and the damping ratio zeta of solref
about that operating point:
  - Hunt-Crossley dissipation (Drake's TAMSI/lagged/similar approximations): c = k x d at
    x = r*, so d = 2 zeta sqrt(k m_ref) / (k r*);
  - relaxation time (SAP's linear model): c = k tau_d, so tau_d = 2 zeta sqrt(m_ref / k).
This is a calibration at one operating point, not an identity: MuJoCo's contact stiffness
scales with the supported mass, Drake's does not (the shuttle on the floor gets the stiffness
of a quarter-foot). tests/parity measure how far the standing robots then agree.

Drake combines the properties of a pair: stiffness in series (k1 k2 / (k1 + k2)), Hunt-Crossley
dissipation as the stiffness-weighted mean, relaxation times summed; every geometry gets the
same values, so each geometry carries 2 k, d and tau_d / 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hb_drake.models.robot_table import FOOT_BODY_NAMES, RobotTable

GRAVITY_MPS2 = 9.81


def solimp_impedance(r_m: float, solimp) -> float:
    """MuJoCo's impedance d(r) for penetration ``r_m`` (solimp = d0, dwidth, width, midpoint,
    power)."""
    d0, dwidth, width, mid, power = (float(v) for v in solimp)
    x = min(max(r_m / width, 0.0), 1.0)
    if x >= 1.0:
        y = 1.0
    elif x <= mid:
        y = x**power / mid ** (power - 1.0)
    else:
        y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1.0)
    return d0 + y * (dwidth - d0)


def mujoco_static_penetration_m(solref, solimp, gravity_mps2: float = GRAVITY_MPS2) -> float:
    """Penetration (m) at which MuJoCo's soft contact balances gravity at rest (fixed point of
    r = (1 - d) g d_width^2 tau^2 zeta^2 / d^2, d = d(r))."""
    tau, zeta = (float(v) for v in solref)
    if tau <= 0.0 or zeta <= 0.0:
        raise ValueError(f"solref {solref}: only the (time constant, damping ratio) form is used")
    dwidth = float(solimp[1])
    r = 1e-4
    for _ in range(200):
        d = solimp_impedance(r, solimp)
        r_new = (1.0 - d) * gravity_mps2 * dwidth**2 * tau**2 * zeta**2 / d**2
        if abs(r_new - r) < 1e-12:
            break
        r = 0.5 * (r + r_new)  # damped iteration: d(r) is steep inside the solimp width
    return r_new


@dataclass(frozen=True)
class DrakePointContact:
    """Drake point-contact material for every geometry (values per geometry, see the module
    docstring for the pair combination).

    Attributes:
        stiffness_N_per_m: ``material/point_contact_stiffness`` per geometry (2x the pair's).
        hunt_crossley_dissipation_s_per_m: ``material/hunt_crossley_dissipation``.
        relaxation_time_s: ``material/relaxation_time`` per geometry (half the pair's).
        pair_stiffness_N_per_m: the effective stiffness of a contact pair.
        static_penetration_m: MuJoCo's (and so Drake's intended) static penetration.
        reference_mass_kg: the load per sole sphere used for the calibration.
    """

    stiffness_N_per_m: float
    hunt_crossley_dissipation_s_per_m: float
    relaxation_time_s: float
    pair_stiffness_N_per_m: float
    static_penetration_m: float
    reference_mass_kg: float


def drake_point_contact(table: RobotTable) -> DrakePointContact:
    """The Drake point-contact material derived from the table's solref/solimp."""
    n_sole = sum(1 for b in table.bodies if b.name in FOOT_BODY_NAMES
                 for g in b.geoms if g.kind == "sphere")  # fmt: skip
    m_ref = (table.robot_mass_kg() + table.racket.mass_kg) / n_sole
    r_star = mujoco_static_penetration_m(table.solref, table.solimp)
    zeta = float(table.solref[1])
    k_pair = m_ref * GRAVITY_MPS2 / r_star
    c_pair = 2.0 * zeta * np.sqrt(k_pair * m_ref)
    return DrakePointContact(
        stiffness_N_per_m=2.0 * k_pair,
        hunt_crossley_dissipation_s_per_m=c_pair / (k_pair * r_star),
        relaxation_time_s=0.5 * c_pair / k_pair,
        pair_stiffness_N_per_m=k_pair, static_penetration_m=r_star,
        reference_mass_kg=m_ref)  # fmt: skip
