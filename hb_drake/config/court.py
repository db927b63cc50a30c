"""Court geometry in the court frame C.

Frame C: origin on the floor under the net centre, +x from our side toward the opponent, +y to
our left when facing the net, +z up. The robot plays from x < 0; returns land at x > 0.
Figures: BWF Laws of Badminton, Law 1 (court 13.40 x 6.10 m, singles width 5.18 m, half-court
6.70 m, net 1.524 m at the centre, 760 mm deep, posts on the doubles sidelines).
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param

BWF_NET_HEIGHT_CENTRE_M = 1.524
REFERENCE_SIM_NET_HEIGHT_M = 1.2  # the reference design's simulation
BWF_HALF_COURT_LENGTH_M = 6.70
BWF_SINGLES_WIDTH_M = 5.18
BWF_DOUBLES_WIDTH_M = 6.10
BWF_NET_DEPTH_M = 0.76


@dataclass(frozen=True)
class CourtGeometry:
    """Floor, net and the singles landing region (all in frame C, metres)."""

    net_height_m: float = param(0.5, 2.5, unit="m", doc="height of the net tape at the centre")
    net_depth_m: float = param(0.1, 2.0, unit="m", doc="vertical extent of the net mesh")
    net_thickness_m: float = param(0.005, 0.2, unit="m", doc="collision thickness along x")
    net_half_width_m: float = param(1.0, 5.0, unit="m", doc="half the net length along y")
    singles_length_m: float = param(1.0, 13.4, unit="m", doc="landing region extent in x")
    singles_width_m: float = param(1.0, 6.1, unit="m", doc="landing region extent in y")

    def validate(self) -> None:
        if self.net_depth_m >= self.net_height_m:
            raise ValueError(f"net_depth_m ({self.net_depth_m}) must be below net_height_m "
                             f"({self.net_height_m})")  # fmt: skip

    @property
    def net_bottom_m(self) -> float:
        return self.net_height_m - self.net_depth_m

    def landing_region_C(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the opponent's singles region, metres in C."""
        h = 0.5 * self.singles_width_m
        return (0.0, self.singles_length_m, -h, h)

    def in_landing_region(self, x_m, y_m):
        """True where a landing point (x, y) in C lies in the opponent's singles region
        (vectorized, boundary lines count as in)."""
        x0, x1, y0, y1 = self.landing_region_C()
        return (x_m >= x0) & (x_m <= x1) & (y_m >= y0) & (y_m <= y1)
