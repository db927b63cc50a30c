"""The racket/shuttle contact cannot tunnel: the swept string-bed test (the one both engines use,
``hb_drake.physics.impact.swept_hit``) detects every pass of a shuttle through the string bed at
relative speeds up to 40 m/s at the 1 kHz physics step, for random incidences, offsets and step
phases, while a test of the step's end positions alone (what a discrete contact query sees)
misses passes once the shuttle moves more than the slab's thickness in one step."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.models import robot_table
from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.impact import swept_hit

DT_S = 1e-3  # the rally's physics step


@pytest.fixture(scope="module")
def params():
    net = robot_table().racket.net
    return StringBedParams(restitution=0.5, friction=0.3, net_radius_m=net.radius_m,
                           net_half_thickness_m=net.half_thickness_m,
                           shuttle_radius_m=0.014)  # fmt: skip


def _passes(rng, n, speed_lo, speed_hi, params, max_incidence_deg=80.0):
    """n straight relative paths over one step that enter the slab inside the disc."""
    slab = params.net_half_thickness_m + params.shuttle_radius_m
    side = rng.choice([-1.0, 1.0], n)
    rho = params.net_radius_m * np.sqrt(rng.uniform(0.0, 0.98, n))
    phi = rng.uniform(0, 2 * np.pi, n)
    entry = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), side * slab])
    inc = np.deg2rad(rng.uniform(0.0, max_incidence_deg, n))  # angle from the face normal
    az = rng.uniform(0, 2 * np.pi, n)
    d = np.column_stack([np.sin(inc) * np.cos(az), np.sin(inc) * np.sin(az), -side * np.cos(inc)])
    u = d * rng.uniform(speed_lo, speed_hi, n)[:, None]  # relative velocity, racket frame
    s = rng.uniform(0.0, 1.0, n)  # where in the step the slab is entered
    p0 = entry - s[:, None] * u * DT_S
    return p0, p0 + u * DT_S, side


def test_swept_test_detects_every_pass_up_to_40_mps(params):
    rng = np.random.default_rng(2026)
    p0, p1, side = _passes(rng, 20000, 0.5, 40.0, params)
    hit, s, detected_side = swept_hit(p0, p1, params)
    assert hit.all()
    np.testing.assert_array_equal(detected_side, side)
    assert ((s >= 0) & (s <= 1)).all()


def test_swept_test_detects_passes_far_beyond_40_mps(params):
    rng = np.random.default_rng(7)
    p0, p1, _ = _passes(rng, 5000, 40.0, 150.0, params)
    assert swept_hit(p0, p1, params)[0].all()


def test_end_positions_alone_would_tunnel(params):
    """The reference point: checking only where the shuttle is at the step ends (a discrete
    overlap query) misses passes once |u_n| dt exceeds the slab's 2 (h + r) thickness."""
    slab = params.net_half_thickness_m + params.shuttle_radius_m
    rng = np.random.default_rng(3)
    p0, p1, _ = _passes(rng, 5000, 2 * slab / DT_S * 1.2, 150.0, params, max_incidence_deg=10.0)

    def overlapping(p):
        return (np.abs(p[:, 2]) <= slab) & (np.linalg.norm(p[:, :2], axis=1) <= params.net_radius_m)

    missed = ~(overlapping(p0) | overlapping(p1))
    assert missed.mean() > 0.3
    assert swept_hit(p0, p1, params)[0].all()


def test_paths_outside_the_disc_or_receding_are_not_hits(params):
    slab = params.net_half_thickness_m + params.shuttle_radius_m
    outside = params.net_radius_m + 0.02
    p0 = np.array([[outside, 0.0, 0.03], [0.0, 0.0, 0.03], [0.0, 0.0, 0.03]])
    p1 = np.array([[outside, 0.0, -0.03], [0.0, 0.0, 0.06], [0.0, 0.0, 0.025]])
    hit, _, _ = swept_hit(p0, p1, params)
    # outside the rim; moving away from the face; approaching but still above the slab
    assert not hit.any() and 0.025 > slab
