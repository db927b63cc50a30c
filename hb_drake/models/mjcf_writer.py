"""Emit the one MJCF file (G1 + racket + shuttle + court) that Drake and MuJoCo both load.

Only MJCF features both engines parse identically are used: hinge/free joints, capsule, box,
sphere, cylinder and plane geoms, explicit <inertial>, contype/conaffinity, and <position>
actuators with kp/kv and forcerange (no ctrlrange: Drake's parser would read it as the effort
limit). No sites, meshes or keyframes (Drake ignores them and warns).
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import quoteattr

from hb_drake.atomic_file import atomic_write
from hb_drake.config.court import CourtGeometry
from hb_drake.models.robot_table import JOINT_NAMES, RobotTable

# Bumped whenever the emitted XML changes for the same inputs (part of the cache key).
WRITER_VERSION = 2

SHUTTLE_BODY_NAME = "shuttle"
SHUTTLE_JOINT_NAME = "shuttle_joint"
SHUTTLE_GEOM_NAME = "shuttle_collision"
FLOOR_GEOM_NAME = "floor"
NET_GEOM_NAME = "net"
# Where the shuttle rests until the first serve: beyond the opponent's baseline, off court.
SHUTTLE_PARK_POSITION_C_M = (8.0, 0.0, 1.0)

# Collision bitmasks. Two geoms collide when (contype_a & conaffinity_b) | (contype_b &
# conaffinity_a) is non-zero; drake_plant.apply_mujoco_collision_filters applies the same rule.
#   static world (floor, net): type 1, affinity 0
#   robot links:               type 2, affinity 1  -> floor/net only (no self-collision)
#   racket:                    type 8, affinity 1  -> floor/net only
#   shuttle:                   type 4, affinity 1  -> floor, net only. The racket-shuttle impact
#   is not left to either engine: both apply hb_drake.physics.impact (see its docstring).
BITS_STATIC = (1, 0)
BITS_ROBOT = (2, 1)
BITS_RACKET = (8, 1)
BITS_SHUTTLE = (4, 1)


def _f(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _attrs(**kw) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in kw.items())


def _geom(name: str, kind: str, bits: tuple[int, int], friction: float, **kw) -> str:
    attrs = _attrs(name=name, type=kind, contype=bits[0], conaffinity=bits[1],
                   friction=repr(float(friction)), **kw)  # fmt: skip
    return f"<geom {attrs}/>"


def _sphere_inertia(mass_kg: float, radius_m: float) -> float:
    return 0.4 * mass_kg * radius_m**2


def build_mjcf_string(table: RobotTable, court: CourtGeometry, *, shuttle_mass_kg: float,
                      shuttle_radius_m: float, time_step_s: float, friction: float) -> str:  # fmt: skip
    """The MJCF document as a string (pure; see :func:`g1_racket_mjcf` for the cached file)."""
    lines = [
        f'<mujoco model="{table.model_name}">',
        '  <compiler angle="radian"/>',
        f'  <option timestep="{time_step_s!r}" gravity="0 0 -9.81" cone="{table.friction_cone}" '
        f'impratio="{table.impratio!r}"/>',
        # Contact compliance from the table (MuJoCo reads it; Drake's parser does not, and
        # drake_plant.apply_contact_material sets the point contact derived from it).
        f'  <default><geom solref="{_f(table.solref)}" solimp="{_f(table.solimp)}"/></default>',
        "  <worldbody>",
        "    " + _geom(FLOOR_GEOM_NAME, "plane", BITS_STATIC, friction, size="0 0 0.05"),
        "    " + _geom(NET_GEOM_NAME, "box", BITS_STATIC, friction,
                       pos=_f([0.0, 0.0, court.net_bottom_m + 0.5 * court.net_depth_m]),
                       size=_f([0.5 * court.net_thickness_m, court.net_half_width_m,
                                0.5 * court.net_depth_m])),
    ]  # fmt: skip
    children: dict[str, list] = {}
    for b in table.bodies:
        children.setdefault(b.parent, []).append(b)

    def emit(body, depth: int) -> None:
        ind = "  " * depth
        lines.append(f"{ind}<body {_attrs(name=body.name, pos=_f(body.pos), quat=_f(body.quat))}>")
        i = body.inertial
        lines.append(f"{ind}  <inertial {_attrs(pos=_f(i.pos), quat=_f(i.quat), mass=repr(float(i.mass_kg)), diaginertia=_f(i.diaginertia_kgm2))}/>")  # noqa: E501
        j = body.joint
        if j is not None and j.kind == "free":
            lines.append(f"{ind}  <freejoint name={quoteattr(j.name)}/>")
        elif j is not None:
            arm = table.actuator_classes[j.actuator_class].armature_kgm2
            lines.append(f"{ind}  <joint {_attrs(name=j.name, type='hinge', axis=_f(j.axis), limited='true', range=_f(j.range_rad), armature=repr(float(arm)))}/>")  # noqa: E501
        for g in body.geoms:
            kw = {"size": _f(g.size)}
            if g.pos is not None:
                kw["pos"] = _f(g.pos)
            if g.fromto is not None:
                kw["fromto"] = _f(g.fromto)
            lines.append(ind + "  " + _geom(g.name, g.kind, BITS_ROBOT, friction, **kw))
        if body.name == table.racket.parent:
            emit_racket(depth + 1)
        for c in children.get(body.name, []):
            emit(c, depth + 1)
        lines.append(f"{ind}</body>")

    def emit_racket(depth: int) -> None:
        r = table.racket
        ind = "  " * depth
        lines.append(f"{ind}<body {_attrs(name='racket', pos=_f(r.pos), quat=_f(r.quat))}>")
        i = r.inertial()
        lines.append(f"{ind}  <inertial {_attrs(pos=_f(i.pos), mass=repr(float(i.mass_kg)), diaginertia=_f(i.diaginertia_kgm2))}/>")  # noqa: E501
        for p in r.parts:
            if p.fromto is not None:
                kw = {"size": _f([p.radius_m]), "fromto": _f(p.fromto)}
            else:
                kw = {"size": _f([p.radius_m, p.half_thickness_m]), "pos": _f(p.pos)}
            lines.append(ind + "  " + _geom(p.name, p.kind, BITS_RACKET, friction, **kw))
        lines.append(f"{ind}</body>")

    for root in children["world"]:
        emit(root, 2)

    inertia = _sphere_inertia(shuttle_mass_kg, shuttle_radius_m)
    lines += [
        f"    <body {_attrs(name=SHUTTLE_BODY_NAME, pos=_f(SHUTTLE_PARK_POSITION_C_M))}>",
        f"      <freejoint name={quoteattr(SHUTTLE_JOINT_NAME)}/>",
        f"      <inertial {_attrs(pos='0 0 0', mass=repr(float(shuttle_mass_kg)), diaginertia=_f([inertia] * 3))}/>",  # noqa: E501
        "      " + _geom(SHUTTLE_GEOM_NAME, "sphere", BITS_SHUTTLE, friction,
                         size=_f([shuttle_radius_m])),
        "    </body>",
        "  </worldbody>",
        "  <actuator>",
    ]  # fmt: skip
    kp, kd, effort = table.kp_Nm_per_rad(), table.kd_Nms_per_rad(), table.effort_limits_Nm()
    for n, p, d, e in zip(JOINT_NAMES, kp, kd, effort):
        lines.append(f"    <position {_attrs(name=n, joint=n, kp=repr(float(p)), kv=repr(float(d)), forcelimited='true', forcerange=_f([-e, e]))}/>")  # noqa: E501
    lines += ["  </actuator>", "</mujoco>", ""]
    return "\n".join(lines)


def cache_dir() -> Path:
    """Where generated model files live: $HB_DRAKE_CACHE, else ~/.cache/hb_drake/models."""
    root = os.environ.get("HB_DRAKE_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "hb_drake"
    return base / "models"


def write_cached(text: str, stem: str) -> Path:
    """Write ``text`` to a content-addressed file (atomically) and return its path."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = cache_dir() / f"{stem}-{digest}.xml"
    if not path.exists():
        with atomic_write(path, "w") as f:
            f.write(text)
    return path


def model_fingerprint(text: str) -> str:
    """A short hash identifying a generated model (for caches keyed by model)."""
    return hashlib.sha256(f"{WRITER_VERSION}\n{text}".encode()).hexdigest()[:16]


# Attributes that carry only contact, actuation or solver settings. Results that depend on the
# kinematics and mass properties alone (the reachability maps) are keyed without them, so a
# friction or solver change keeps those caches. Anything not listed counts as kinematic (an
# attribute added to the writer later included): at worst an unneeded recompute, never a stale
# result.
DYNAMICS_ONLY_ATTRIBUTES = frozenset({
    "friction", "solref", "solimp", "contype", "conaffinity", "armature", "kp", "kv",
    "forcelimited", "forcerange", "timestep", "gravity", "cone", "impratio",
})  # fmt: skip
DYNAMICS_ONLY_ELEMENTS = frozenset({"actuator"})


def kinematic_fingerprint(text: str) -> str:
    """:func:`model_fingerprint` of the model's kinematics and mass properties only: the MJCF
    without its ``DYNAMICS_ONLY_ELEMENTS`` and ``DYNAMICS_ONLY_ATTRIBUTES``."""
    root = ET.fromstring(text)
    for parent in list(root.iter()):
        for child in [c for c in parent if c.tag in DYNAMICS_ONLY_ELEMENTS]:
            parent.remove(child)
    for element in root.iter():
        for name in DYNAMICS_ONLY_ATTRIBUTES.intersection(element.attrib):
            del element.attrib[name]
        element.text = element.tail = None  # layout only: the writer emits no text content
    return model_fingerprint(ET.tostring(root, encoding="unicode"))
