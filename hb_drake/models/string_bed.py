"""The string-bed impact parameters: one record for the Drake and MuJoCo sides, assembled from
the robot table (restitution and friction of its ``impact:`` block, the string-bed disc of its
``racket_net`` part) and the configuration (the shuttle's contact radius). The impact model that
uses them is ``hb_drake.physics.impact`` (its docstring gives the figures' sources).
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config import load_config
from hb_drake.models.robot_table import robot_table


@dataclass(frozen=True)
class StringBedParams:
    """String-bed impact parameters (one set, used by the Drake and MuJoCo sides).

    Build it with :func:`default_string_bed_params` (robot table + config), not by hand.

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
        for name in ("net_radius_m", "net_half_thickness_m", "shuttle_radius_m"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} {getattr(self, name)} must be > 0")


def default_string_bed_params(config=None) -> StringBedParams:
    """The one parameter set: e and mu from the robot table's ``impact:`` block, the string-bed
    disc from the table's ``racket_net`` part, the shuttle radius from ``config.shuttle``
    (``HbConfig``; the default config when None)."""
    cfg = config if config is not None else load_config()
    table = robot_table()
    net = table.racket.net
    return StringBedParams(
        restitution=table.impact_restitution, friction=table.impact_friction,
        net_radius_m=net.radius_m, net_half_thickness_m=float(net.half_thickness_m),
        shuttle_radius_m=cfg.shuttle.contact_radius_m)  # fmt: skip
