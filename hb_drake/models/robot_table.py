"""The G1 + racket table (``g1_29dof_racket.yaml``) as typed, frozen dataclasses.

Everything downstream (the MJCF writer, Drake/MuJoCo loading checks, policies, training) reads the
robot through :func:`robot_table`, never by re-typing a number.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

TABLE_PATH = Path(__file__).with_name("g1_29dof_racket.yaml")

# Unitree's joint order for the 29-DoF G1 (also the actuator order of the MJCF and of every
# 29-vector in this project: joint targets, torques, policy actions).
JOINT_NAMES: tuple[str, ...] = (
    "left_hip_pitch_joint", "left_hip_roll_joint", "left_hip_yaw_joint",
    "left_knee_joint", "left_ankle_pitch_joint", "left_ankle_roll_joint",
    "right_hip_pitch_joint", "right_hip_roll_joint", "right_hip_yaw_joint",
    "right_knee_joint", "right_ankle_pitch_joint", "right_ankle_roll_joint",
    "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint",
    "left_elbow_joint", "left_wrist_roll_joint", "left_wrist_pitch_joint",
    "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_yaw_joint",
    "right_elbow_joint", "right_wrist_roll_joint", "right_wrist_pitch_joint",
    "right_wrist_yaw_joint",
)  # fmt: skip
NUM_JOINTS = len(JOINT_NAMES)

BASE_JOINT_NAME = "floating_base_joint"
BASE_BODY_NAME = "pelvis"
RACKET_BODY_NAME = "racket"
RACKET_NET_GEOM = "racket_net"
HAND_BODY_NAME = "right_wrist_yaw_link"
FOOT_BODY_NAMES = ("left_ankle_roll_link", "right_ankle_roll_link")


@dataclass(frozen=True)
class ActuatorClass:
    """One motor type: limits and reflected inertia at the joint."""

    name: str
    effort_limit_Nm: float
    velocity_limit_radps: float
    armature_kgm2: float


@dataclass(frozen=True)
class Inertial:
    """Mass properties in the body frame: CoM position (m), principal axes quaternion (wxyz),
    principal moments (kg m^2)."""

    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    mass_kg: float
    diaginertia_kgm2: tuple[float, float, float]


@dataclass(frozen=True)
class Joint:
    """A joint of the table. ``kind`` is "hinge" (actuated, axis in the child frame) or "free"."""

    name: str
    kind: str
    axis: tuple[float, float, float] = (0.0, 0.0, 0.0)
    range_rad: tuple[float, float] = (0.0, 0.0)
    actuator_class: str = ""


@dataclass(frozen=True)
class Geom:
    """A collision primitive in its body frame (MuJoCo conventions for ``size``)."""

    name: str
    kind: str  # sphere | capsule | cylinder | box
    size: tuple[float, ...]
    pos: tuple[float, float, float] | None = None
    fromto: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Body:
    """A link: pose in its parent at zero joint angles (pos m, quat wxyz), mass, joint, geoms."""

    name: str
    parent: str
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    inertial: Inertial
    joint: Joint | None
    geoms: tuple[Geom, ...]


@dataclass(frozen=True)
class RacketPart:
    """A solid primitive of the racket in the racket frame R (see the table's header)."""

    name: str
    kind: str
    radius_m: float
    mass_kg: float
    fromto: tuple[float, ...] | None = None
    pos: tuple[float, float, float] | None = None
    half_thickness_m: float | None = None


@dataclass(frozen=True)
class Racket:
    """The racket welded to ``parent``; R's origin is the string-bed centre, +z_R the forehand
    face normal."""

    parent: str
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    total_length_m: float
    parts: tuple[RacketPart, ...]

    @property
    def mass_kg(self) -> float:
        return sum(p.mass_kg for p in self.parts)

    @property
    def net(self) -> RacketPart:
        return next(p for p in self.parts if p.name == RACKET_NET_GEOM)

    def inertial(self) -> Inertial:
        """Composite inertia of the solid parts about the racket CoM, in frame R.

        Hand-written because neither engine exposes a pre-compile composite-inertia helper that
        both agree on, and Drake needs the figures explicitly in the MJCF.
        """
        masses = np.array([p.mass_kg for p in self.parts])
        centres, inertias = [], []
        for p in self.parts:
            if p.fromto is not None:  # solid cylinder along x_R
                a, b = np.array(p.fromto[:3]), np.array(p.fromto[3:])
                length = float(np.linalg.norm(b - a))
                c = 0.5 * (a + b)
                i_axis = 0.5 * p.mass_kg * p.radius_m**2
                i_perp = p.mass_kg * (3 * p.radius_m**2 + length**2) / 12.0
                inertias.append(np.diag([i_axis, i_perp, i_perp]))
            else:  # disc along z_R
                c = np.array(p.pos)
                h = 2 * p.half_thickness_m
                i_axis = 0.5 * p.mass_kg * p.radius_m**2
                i_perp = p.mass_kg * (3 * p.radius_m**2 + h**2) / 12.0
                inertias.append(np.diag([i_perp, i_perp, i_axis]))
            centres.append(c)
        centres = np.array(centres)
        com = (masses[:, None] * centres).sum(0) / masses.sum()
        total = np.zeros((3, 3))
        for m, c, inertia in zip(masses, centres, inertias):
            d = c - com
            total += inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
        assert np.allclose(total, np.diag(np.diag(total))), "racket parts must be axis-aligned"
        return Inertial(tuple(com), (1.0, 0.0, 0.0, 0.0), float(masses.sum()),
                        tuple(np.diag(total)))  # fmt: skip


@dataclass(frozen=True)
class RobotTable:
    """The whole table: bodies in tree order, actuator classes, PD rule, home posture, racket."""

    model_name: str
    bodies: tuple[Body, ...]
    actuator_classes: dict[str, ActuatorClass]
    natural_frequency_hz: float
    damping_ratio: float
    home_joint_positions_rad: dict[str, float]
    racket: Racket
    friction: float
    sha256: str
    # Contact compliance (MuJoCo solref / solimp; Drake's values derive from them, see
    # hb_drake.models.contact_params) and the string-bed impact (hb_drake.physics.impact).
    # Values only from the YAML table (its contact: and impact: blocks), no defaults here.
    solref: tuple[float, float]
    solimp: tuple[float, float, float, float, float]
    impact_restitution: float
    impact_friction: float
    friction_cone: str  # MuJoCo <option cone>; Drake's cone is always isotropic
    impratio: float     # MuJoCo <option impratio>

    def joint(self, name: str) -> Joint:
        for b in self.bodies:
            if b.joint is not None and b.joint.name == name:
                return b.joint
        raise KeyError(f"no joint {name!r} in the G1 table")

    def actuator_of(self, joint_name: str) -> ActuatorClass:
        return self.actuator_classes[self.joint(joint_name).actuator_class]

    # Vectors in JOINT_NAMES order ------------------------------------------------------------
    def _per_joint(self, fn) -> np.ndarray:
        return np.array([fn(n) for n in JOINT_NAMES], dtype=float)

    def joint_lower_rad(self) -> np.ndarray:
        return self._per_joint(lambda n: self.joint(n).range_rad[0])

    def joint_upper_rad(self) -> np.ndarray:
        return self._per_joint(lambda n: self.joint(n).range_rad[1])

    def effort_limits_Nm(self) -> np.ndarray:
        return self._per_joint(lambda n: self.actuator_of(n).effort_limit_Nm)

    def velocity_limits_radps(self) -> np.ndarray:
        return self._per_joint(lambda n: self.actuator_of(n).velocity_limit_radps)

    def armature_kgm2(self) -> np.ndarray:
        return self._per_joint(lambda n: self.actuator_of(n).armature_kgm2)

    def kp_Nm_per_rad(self) -> np.ndarray:
        """Stiffness kp = J w^2 (w = 2 pi f_n)."""
        w = 2.0 * math.pi * self.natural_frequency_hz
        return self.armature_kgm2() * w**2

    def kd_Nms_per_rad(self) -> np.ndarray:
        """Damping kd = 2 zeta J w."""
        w = 2.0 * math.pi * self.natural_frequency_hz
        return 2.0 * self.damping_ratio * self.armature_kgm2() * w

    def home_q_rad(self) -> np.ndarray:
        """The home posture's 29 joint angles (JOINT_NAMES order)."""
        return self._per_joint(lambda n: self.home_joint_positions_rad.get(n, 0.0))

    def robot_mass_kg(self) -> float:
        """Mass of the G1 links without the racket."""
        return sum(b.inertial.mass_kg for b in self.bodies)


def _t(x) -> tuple:
    return tuple(float(v) for v in x)


def _parse(raw: dict, sha: str) -> RobotTable:
    classes = {
        name: ActuatorClass(name, float(c["effort_limit_Nm"]), float(c["velocity_limit_radps"]),
                            float(c["armature_kgm2"]))
        for name, c in raw["actuator_classes"].items()
    }  # fmt: skip
    bodies = []
    for b in raw["bodies"]:
        j = b.get("joint")
        joint = None
        if j is not None:
            if j.get("type") == "free":
                joint = Joint(j["name"], "free")
            else:
                if j["actuator"] not in classes:
                    raise ValueError(f"{TABLE_PATH}: joint {j['name']}: unknown actuator class")
                joint = Joint(j["name"], "hinge", _t(j["axis"]), _t(j["range"]), j["actuator"])
        i = b["inertial"]
        geoms = tuple(
            Geom(g["name"], g["type"], _t(g["size"]),
                 _t(g["pos"]) if "pos" in g else None,
                 _t(g["fromto"]) if "fromto" in g else None)
            for g in b.get("collision", [])
        )  # fmt: skip
        bodies.append(Body(
            b["name"], b["parent"], _t(b.get("pos", (0, 0, 0))), _t(b.get("quat", (1, 0, 0, 0))),
            Inertial(_t(i["pos"]), _t(i["quat"]), float(i["mass"]), _t(i["diaginertia"])),
            joint, geoms))  # fmt: skip
    r = raw["racket"]
    parts = tuple(
        RacketPart(p["name"], p["type"], float(p["radius"]), float(p["mass"]),
                   _t(p["fromto"]) if "fromto" in p else None,
                   _t(p["pos"]) if "pos" in p else None,
                   float(p["half_thickness"]) if "half_thickness" in p else None)
        for p in r["parts"]
    )  # fmt: skip
    racket = Racket(r["parent"], _t(r["pos"]), _t(r["quat"]), float(r["total_length_m"]), parts)
    table = RobotTable(
        model_name=raw["model_name"], bodies=tuple(bodies), actuator_classes=classes,
        natural_frequency_hz=float(raw["pd"]["natural_frequency_hz"]),
        damping_ratio=float(raw["pd"]["damping_ratio"]),
        home_joint_positions_rad={k: float(v) for k, v in
                                  raw["home_posture"]["joint_positions_rad"].items()},
        racket=racket, friction=float(raw["contact"]["friction"]), sha256=sha,
        solref=_t(raw["contact"]["solref"]), solimp=_t(raw["contact"]["solimp"]),
        impact_restitution=float(raw["impact"]["restitution"]),
        impact_friction=float(raw["impact"]["friction"]),
        friction_cone=str(raw["contact"]["cone"]), impratio=float(raw["contact"]["impratio"]))
    if table.friction_cone not in ("pyramidal", "elliptic") or table.impratio < 1.0:
        raise ValueError(f"{TABLE_PATH}: contact.cone must be pyramidal|elliptic, impratio >= 1")
    if len(table.solref) != 2 or len(table.solimp) != 5:
        raise ValueError(f"{TABLE_PATH}: contact.solref needs 2 numbers, contact.solimp 5")
    if not 0.0 <= table.impact_restitution <= 1.0 or table.impact_friction < 0.0:
        raise ValueError(f"{TABLE_PATH}: impact.restitution must be in [0, 1], friction >= 0")
    hinge_names = [b.joint.name for b in bodies if b.joint is not None and b.joint.kind == "hinge"]
    if sorted(hinge_names) != sorted(JOINT_NAMES):
        raise ValueError(f"{TABLE_PATH}: hinge joints differ from Unitree's 29 names")
    unknown = set(table.home_joint_positions_rad) - set(JOINT_NAMES)
    if unknown:
        raise ValueError(f"{TABLE_PATH}: home_posture names unknown joints {sorted(unknown)}")
    return table


@functools.cache
def robot_table() -> RobotTable:
    """Load (once) and validate the G1 + racket table."""
    text = TABLE_PATH.read_bytes()
    return _parse(yaml.safe_load(text), hashlib.sha256(text).hexdigest())
