"""The reward kernel shared by tracking and target terms."""

from __future__ import annotations

import numpy as np


def exp_kernel(err: np.ndarray, sigma: float) -> np.ndarray:
    """exp(-err / sigma): 1 at zero error, 1/e at err = sigma.

    Args:
        err: non-negative error, any shape (a squared distance, squared angle, ...).
        sigma: the error scale, in err's units (> 0).
    """
    if sigma <= 0.0:
        raise ValueError(f"sigma must be positive, got {sigma}")
    return np.exp(-np.asarray(err, dtype=float) / sigma)
