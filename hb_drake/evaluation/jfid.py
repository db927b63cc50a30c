"""JFID: a Fréchet distance between the joint-motion windows of a player and a reference set.

The reference design cites JFID (Zhang et al. 2025) without a formula; this is the definition
used here:

1. Per-frame features at 50 Hz: f_t = [q_t - q_home (29, rad), q̇_t (29, rad/s)] (58).
2. Windows of L = 25 frames (0.5 s), stride 1, never spanning a reset; each window (25, 58) is
   reduced along time by the orthonormal DCT-II (``scipy.fft.dct(..., norm="ortho")``) to its
   first K = 5 coefficients per feature: a vector x in R^290 (coefficient-major per feature).
3. Standardization by the reference windows' per-dimension mean m and standard deviation s,
   the latter floored at ``STD_FLOOR`` (a dimension the reference never moves would otherwise
   divide by 0): x' = (x - m) / max(s, STD_FLOOR).
4. Gaussians (μ_e, Σ_e) and (μ_r, Σ_r) fitted to the standardized evaluated and reference
   windows (sample covariance, ddof = 1), and
       JFID = |μ_e - μ_r|² + Tr(Σ_e + Σ_r - 2 (Σ_e Σ_r)^{1/2}),
   the matrix square root by ``scipy.linalg.sqrtm``. Regularization: when the product's root
   is not finite or has an imaginary part above ``IMAG_TOL`` (a singular covariance: fewer
   windows than dimensions, or a joint that never moves), ``EPS`` I is added to both
   covariances and the root taken again; the real part is used.

Both sets are summarized by :class:`WindowStats` (count, sum, sum of outer products of the
unstandardized x), so windows from any number of serves or processes merge exactly; the
standardization is affine and is applied to the merged moments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.fft import dct
from scipy.linalg import sqrtm

WINDOW_FRAMES = 25
DCT_COEFFS = 5
STD_FLOOR = 1e-3
EPS = 1e-6
IMAG_TOL = 1e-3


def frame_features(q_rad: np.ndarray, v_radps: np.ndarray,
                   q_home_rad: np.ndarray) -> np.ndarray:  # fmt: skip
    """(T, 58) features [q - q_home, q̇] of (T, 29) joint positions and velocities."""
    q = np.asarray(q_rad, dtype=float)
    v = np.asarray(v_radps, dtype=float)
    if q.ndim != 2 or q.shape != v.shape:
        raise ValueError(f"q {q.shape} and v {v.shape} must both be (T, joints)")
    return np.concatenate([q - np.asarray(q_home_rad, dtype=float), v], axis=1)


def window_vectors(features: np.ndarray, segment_id: np.ndarray | None = None,
                   length: int = WINDOW_FRAMES, coeffs: int = DCT_COEFFS) -> np.ndarray:  # fmt: skip
    """(W, F * coeffs) DCT-reduced windows (stride 1) of (T, F) features; no window crosses a
    change of ``segment_id``."""
    f = np.asarray(features, dtype=float)
    seg = np.zeros(len(f), dtype=int) if segment_id is None else np.asarray(segment_id)
    out = []
    edges = [0, *(np.flatnonzero(np.diff(seg) != 0) + 1).tolist(), len(f)]
    for a, b in zip(edges[:-1], edges[1:]):
        if b - a < length:
            continue
        w = np.lib.stride_tricks.sliding_window_view(f[a:b], length, axis=0)  # (W, F, L)
        c = dct(w, type=2, norm="ortho", axis=-1)[..., :coeffs]  # (W, F, K)
        out.append(c.reshape(len(c), -1))
    if not out:
        return np.zeros((0, f.shape[1] * coeffs))
    return np.concatenate(out)


@dataclass
class WindowStats:
    """Moments of a window set: n, Σx (D,), Σxxᵀ (D, D) of the unstandardized vectors."""

    n: int
    sum: np.ndarray
    outer: np.ndarray

    @classmethod
    def empty(cls, dim: int) -> WindowStats:
        return cls(0, np.zeros(dim), np.zeros((dim, dim)))

    @classmethod
    def of(cls, x: np.ndarray) -> WindowStats:
        x = np.asarray(x, dtype=float)
        return cls(len(x), x.sum(axis=0), x.T @ x)

    def __add__(self, other: WindowStats) -> WindowStats:
        return WindowStats(self.n + other.n, self.sum + other.sum, self.outer + other.outer)

    def mean_cov(self) -> tuple[np.ndarray, np.ndarray]:
        """(mean, sample covariance with ddof = 1); needs n >= 2."""
        if self.n < 2:
            raise ValueError(f"a Gaussian needs at least 2 windows, got {self.n}")
        mu = self.sum / self.n
        cov = (self.outer - self.n * np.outer(mu, mu)) / (self.n - 1)
        return mu, 0.5 * (cov + cov.T)


def frechet_distance(mu1: np.ndarray, cov1: np.ndarray, mu2: np.ndarray, cov2: np.ndarray,
                     eps: float = EPS) -> float:  # fmt: skip
    """|μ1 - μ2|² + Tr(Σ1 + Σ2 - 2 (Σ1 Σ2)^{1/2}) with the module's regularization."""
    diff = np.asarray(mu1, float) - np.asarray(mu2, float)
    root = sqrtm(cov1 @ cov2)
    if not np.all(np.isfinite(root)) or np.max(np.abs(np.imag(root))) > IMAG_TOL:
        off = eps * np.eye(len(cov1))
        root = sqrtm((cov1 + off) @ (cov2 + off))
    root = np.real(root)
    return float(diff @ diff + np.trace(cov1) + np.trace(cov2) - 2.0 * np.trace(root))


def jfid(evaluated: WindowStats, reference: WindowStats) -> float:
    """JFID of the evaluated windows against the reference windows (module docstring)."""
    mu_r, cov_r = reference.mean_cov()
    mu_e, cov_e = evaluated.mean_cov()
    s = np.maximum(np.sqrt(np.clip(np.diag(cov_r), 0.0, None)), STD_FLOOR)
    inv = 1.0 / s
    std_r = (mu_r - mu_r) * inv, cov_r * np.outer(inv, inv)
    std_e = (mu_e - mu_r) * inv, cov_e * np.outer(inv, inv)
    return frechet_distance(std_e[0], std_e[1], std_r[0], std_r[1])
