"""JFID: identical sets give 0, a shifted set the analytic Fréchet distance."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.evaluation.jfid import (
    DCT_COEFFS, WINDOW_FRAMES, WindowStats, frame_features, frechet_distance, jfid, window_vectors,
)  # fmt: skip


def test_identical_sets_give_zero():
    x = np.random.default_rng(0).normal(size=(500, 12))
    s = WindowStats.of(x)
    assert jfid(s, s) == pytest.approx(0.0, abs=1e-6)


def test_shifted_set_gives_the_squared_standardized_shift():
    rng = np.random.default_rng(1)
    x = rng.normal(scale=[1.0, 2.0, 0.5, 3.0], size=(4000, 4))
    delta = np.array([0.5, -1.0, 0.25, 0.0])
    ref, ev = WindowStats.of(x), WindowStats.of(x + delta)
    s = np.sqrt(np.diag(ref.mean_cov()[1]))
    # same covariance, mean moved by delta: JFID = |delta / s|^2 exactly
    assert jfid(ev, ref) == pytest.approx(np.sum((delta / s) ** 2), rel=1e-6)
    assert jfid(ev, ref) == pytest.approx(0.25 + 0.25 + 0.25, rel=0.1)


def test_frechet_distance_of_diagonal_gaussians():
    s1, s2 = np.array([1.0, 2.0, 0.5]), np.array([1.5, 1.0, 0.5])
    mu1, mu2 = np.zeros(3), np.array([1.0, 0.0, -2.0])
    d = frechet_distance(mu1, np.diag(s1**2), mu2, np.diag(s2**2))
    assert d == pytest.approx(5.0 + np.sum((s1 - s2) ** 2), rel=1e-9)


def test_singular_covariance_stays_finite():
    x = np.random.default_rng(2).normal(size=(5, 40))  # 5 windows in 40 dimensions
    y = x[:, ::-1].copy()
    d = jfid(WindowStats.of(x), WindowStats.of(y))
    assert np.isfinite(d) and d > 0.0


def test_windows_dct_and_segments():
    T = 60
    q = np.full((T, 29), 0.1)
    v = np.zeros((T, 29))
    f = frame_features(q, v, np.zeros(29))
    w = window_vectors(f)
    assert w.shape == (T - WINDOW_FRAMES + 1, 58 * DCT_COEFFS)
    coeffs = w[0].reshape(58, DCT_COEFFS)
    # a constant feature has only the DC term, c * sqrt(L) under the orthonormal DCT
    assert coeffs[0, 0] == pytest.approx(0.1 * np.sqrt(WINDOW_FRAMES))
    assert np.allclose(coeffs[:, 1:], 0.0, atol=1e-12)
    seg = np.r_[np.zeros(30, int), np.ones(30, int)]
    assert len(window_vectors(f, seg)) == 2 * (30 - WINDOW_FRAMES + 1)
