"""Task-randomized hit targets: the specified distributions, checked statistically (seeded).

Each distribution is checked with a Kolmogorov-Smirnov test against the exact law (scipy.stats),
plus bounds and means; ``test_the_checks_have_power`` shows the same checks reject slightly wrong
laws, so a wrong range or a missing clamp would fail here.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from training.augmentation import (
    HitTargets, nominal_hit_target, nominal_pitch_rad, resample_rows, sample_cone,
    sample_hit_targets,
)  # fmt: skip

N = 40_000
ALPHA = 1e-3  # KS rejection level; each test's seed is fixed, so the outcome is reproducible


def _ref(rng, n=N):
    """Reference racket centres spread over hit heights 0.6 .. 2.6 m (both clamps in play)."""
    return np.column_stack([rng.uniform(-2.0, -1.5, n), rng.uniform(-0.6, 0.4, n),
                            rng.uniform(0.6, 2.6, n)])  # fmt: skip


def _uniform_ok(x, lo, hi) -> bool:
    return stats.kstest(x, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue > ALPHA


def _angles(t: HitTargets):
    d = t.velocity_C_mps / np.linalg.norm(t.velocity_C_mps, axis=1, keepdims=True)
    return np.arctan2(d[:, 1], d[:, 0]), np.arcsin(d[:, 2])


@pytest.mark.parametrize("scale", [0.5, 1.0, 2.0])
def test_distributions(scale):
    rng = np.random.default_rng(11)
    p_ref = _ref(np.random.default_rng(5))
    t = sample_hit_targets(rng, p_ref, scale=scale)
    assert len(t) == N
    off = t.position_C_m - p_ref
    half = scale * np.array([0.10, 0.10, 0.05])
    assert np.all(np.abs(off) <= half + 1e-12)
    for k in range(3):
        assert _uniform_ok(off[:, k], -half[k], half[k])
        assert abs(off[:, k].mean()) < 4 * half[k] / np.sqrt(3 * N)  # 4 sigma of the mean

    speed = np.linalg.norm(t.velocity_C_mps, axis=1)
    np.testing.assert_allclose(speed, t.speed_mps)
    assert speed.min() >= 3.0 and speed.max() <= 6.0  # speed range is not scaled
    assert _uniform_ok(speed, 3.0, 6.0)

    yaw, pitch = _angles(t)
    np.testing.assert_allclose(yaw, t.yaw_rad, atol=1e-12)
    a = scale * np.radians(30.0)
    assert _uniform_ok(yaw, -a, a)
    nominal = nominal_pitch_rad(t.position_C_m[:, 2])  # nominal at the drawn height
    dpitch = pitch - nominal
    assert np.all(np.abs(dpitch) <= a + 1e-9) and np.all(np.abs(pitch) <= np.pi / 2 + 1e-12)
    free = np.abs(nominal) + a <= np.pi / 2  # rows the +-90 deg clip cannot touch
    assert free.sum() > N / 4
    assert _uniform_ok(dpitch[free], -a, a)
    if scale > 1:  # the clip is active for the low hits: some pitches sit exactly at 90 deg
        assert np.any(np.isclose(pitch[~free], np.pi / 2))

    # Face normal: unit, within 30 deg of the velocity (cone not scaled), uniform in solid angle:
    # cos(angle) ~ U[cos 30, 1] and the azimuth around the axis ~ U[-pi, pi].
    n = t.face_normal_C
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    d = t.direction_C
    cos_a = np.sum(n * d, axis=1)
    assert cos_a.min() >= np.cos(np.radians(30.0)) - 1e-12
    assert _uniform_ok(cos_a, np.cos(np.radians(30.0)), 1.0)
    e1 = np.cross([0.0, 0.0, 1.0], d)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(d, e1)
    az = np.arctan2(np.sum(n * e2, axis=1), np.sum(n * e1, axis=1))
    assert _uniform_ok(az, -np.pi, np.pi)


def test_nominal_pitch_law():
    deg = np.degrees(nominal_pitch_rad([0.3, 1.0, 1.3, 1.6, 2.2, 3.0]))
    np.testing.assert_allclose(deg, [45.0, 45.0, 33.75, 22.5, 0.0, 0.0], atol=1e-12)


def test_nominal_target():
    p_ref = np.array([[-1.6, -0.4, 1.0], [-1.8, -0.2, 2.2], [-1.7, 0.1, 1.6]])
    t = nominal_hit_target(p_ref)
    np.testing.assert_array_equal(t.position_C_m, p_ref)
    np.testing.assert_allclose(np.linalg.norm(t.velocity_C_mps, axis=1), 4.5)
    s45 = np.sqrt(0.5)
    c225, s225 = np.cos(np.radians(22.5)), np.sin(np.radians(22.5))
    np.testing.assert_allclose(t.face_normal_C, [[s45, 0, s45], [1, 0, 0], [c225, 0, s225]],
                               atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(t.velocity_C_mps, 4.5 * t.face_normal_C)


def test_seeded_and_resampling_rows():
    p_ref = _ref(np.random.default_rng(1), 100)
    a = sample_hit_targets(np.random.default_rng(7), p_ref)
    b = sample_hit_targets(np.random.default_rng(7), p_ref)
    c = sample_hit_targets(np.random.default_rng(8), p_ref)
    np.testing.assert_array_equal(a.velocity_C_mps, b.velocity_C_mps)
    assert not np.allclose(a.velocity_C_mps, c.velocity_C_mps)
    mask = np.zeros(100, dtype=bool)
    mask[[3, 50, 99]] = True
    r = resample_rows(a, mask, np.random.default_rng(9), p_ref[mask])
    np.testing.assert_array_equal(r.position_C_m[~mask], a.position_C_m[~mask])
    assert np.all(np.any(r.position_C_m[mask] != a.position_C_m[mask], axis=1))
    assert np.all(np.abs(r.position_C_m[mask] - p_ref[mask]) <= [0.1, 0.1, 0.05])
    with pytest.raises(ValueError, match="rows to redraw"):
        resample_rows(a, mask, np.random.default_rng(9), p_ref[:2])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        sample_hit_targets(np.random.default_rng(0), np.zeros(3))
    with pytest.raises(ValueError, match="scale"):
        sample_hit_targets(np.random.default_rng(0), p_ref, scale=-1.0)


def test_cone_sampler_near_vertical_axis():
    rng = np.random.default_rng(2)
    axis = np.tile([0.0, 0.0, 1.0], (5000, 1))
    v = sample_cone(rng, axis, np.radians(10.0))
    assert np.all(v[:, 2] >= np.cos(np.radians(10.0)) - 1e-12)
    assert _uniform_ok(v[:, 2], np.cos(np.radians(10.0)), 1.0)


def test_the_checks_have_power():
    """The same checks reject laws that are slightly off (25 deg instead of 30, a pitch law
    without the clamp, a cone sampled uniform in angle instead of solid angle)."""
    rng = np.random.default_rng(3)
    assert not _uniform_ok(rng.uniform(-np.radians(25), np.radians(25), N),
                           -np.radians(30), np.radians(30))  # fmt: skip
    h = rng.uniform(0.6, 2.6, N)
    unclamped = np.radians(45.0) * (2.2 - h) / 1.2
    noise = rng.uniform(-np.radians(30), np.radians(30), N)
    dpitch = unclamped + noise - nominal_pitch_rad(h)
    assert not _uniform_ok(dpitch, -np.radians(30), np.radians(30))
    angle = rng.uniform(0, np.radians(30), N)
    assert not _uniform_ok(np.cos(angle), np.cos(np.radians(30)), 1.0)
