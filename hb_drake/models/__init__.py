"""The one source of truth for the G1 + racket, the shuttle and the court.

``g1_racket_mjcf()`` returns the MJCF file that both Drake's ``Parser`` and ``mujoco.MjModel``
load; its contents are generated from the robot table (``g1_29dof_racket.yaml``) and the
configuration (court geometry, shuttle mass/radius, physics time step).
"""

from __future__ import annotations

from pathlib import Path

from hb_drake.config.court import (
    BWF_NET_HEIGHT_CENTRE_M, REFERENCE_SIM_NET_HEIGHT_M, CourtGeometry,
)  # fmt: skip
from hb_drake.models.mjcf_writer import (
    FLOOR_GEOM_NAME, NET_GEOM_NAME, SHUTTLE_BODY_NAME, SHUTTLE_GEOM_NAME, SHUTTLE_JOINT_NAME,
    build_mjcf_string, kinematic_fingerprint, model_fingerprint, write_cached,
)  # fmt: skip
from hb_drake.models.robot_table import (
    BASE_BODY_NAME, BASE_JOINT_NAME, FOOT_BODY_NAMES, HAND_BODY_NAME, JOINT_NAMES, NUM_JOINTS,
    RACKET_BODY_NAME, RACKET_NET_GEOM, RobotTable, robot_table,
)  # fmt: skip


def g1_racket_mjcf_text(config=None) -> str:
    """The MJCF document for ``config`` (an ``HbConfig``; the default config when None)."""
    from hb_drake.config import load_config

    cfg = config if config is not None else load_config()
    table = robot_table()
    return build_mjcf_string(
        table, cfg.court, shuttle_mass_kg=cfg.shuttle.mass_kg,
        shuttle_radius_m=cfg.shuttle.contact_radius_m, time_step_s=cfg.sim.time_step_s,
        friction=table.friction)  # fmt: skip


def g1_racket_mjcf(config=None) -> Path:
    """Path of the G1 + racket + shuttle + court MJCF for ``config`` (default config if None).

    The file is generated on first use into a content-addressed cache (``$HB_DRAKE_CACHE`` or
    ``~/.cache/hb_drake``), so the same inputs always give the same path and bytes.
    """
    return write_cached(g1_racket_mjcf_text(config), "g1_racket")


def g1_racket_fingerprint(config=None) -> str:
    """Short hash of the generated model (key for caches of results computed on it)."""
    return model_fingerprint(g1_racket_mjcf_text(config))


def g1_racket_kinematic_fingerprint(config=None) -> str:
    """Short hash of the generated model's kinematics and mass properties (key for caches of
    results that do not depend on contact, actuation or solver settings: the reachability
    maps)."""
    return kinematic_fingerprint(g1_racket_mjcf_text(config))


__all__ = [
    "BASE_BODY_NAME", "BASE_JOINT_NAME", "BWF_NET_HEIGHT_CENTRE_M", "CourtGeometry",
    "FLOOR_GEOM_NAME", "FOOT_BODY_NAMES", "HAND_BODY_NAME", "JOINT_NAMES", "NET_GEOM_NAME",
    "NUM_JOINTS", "RACKET_BODY_NAME", "RACKET_NET_GEOM", "REFERENCE_SIM_NET_HEIGHT_M",
    "RobotTable", "SHUTTLE_BODY_NAME", "SHUTTLE_GEOM_NAME", "SHUTTLE_JOINT_NAME",
    "g1_racket_fingerprint", "g1_racket_kinematic_fingerprint", "g1_racket_mjcf",
    "g1_racket_mjcf_text", "robot_table",
]  # fmt: skip
