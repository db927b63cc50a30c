"""The fit's flights on plain floats (``_fly_nodes``, one flight at a time) are the fast model's
batched steps (``fast_step_rows``) to the bit, over the node plans the fit uses."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.physics import trajectory_fit as tf
from hb_drake.physics.flight import fast_step_rows, fast_weights


def _rows_reference(theta_batch, steps, h):
    p, v = theta_batch[:, 0:3].copy(), theta_batch[:, 3:6].copy()
    k_col = theta_batch[:, 6:7]
    w = fast_weights(k_col, h)
    out = []
    for _, n, dt in steps:
        for _ in range(n):
            p, v = fast_step_rows(p, v, k_col, dt / n, h, w)
        out.append(np.concatenate([p, v], axis=1))
    return np.stack(out, axis=1)  # (B, nodes, 6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_float_flights_equal_the_batched_fast_model_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    theta = np.concatenate([rng.uniform(-3, 3, 3), rng.uniform(-25, 25, 3), [rng.uniform(0, 0.4)]])
    batch = theta + tf._FD_BATCH_OFFSETS
    h = 1e-3
    # Frames at 120 Hz stamped on the step grid, a gap of dropped frames, and both node spacings.
    t = np.ceil(np.arange(0.0, 0.5, 1 / 120.0) / h - 1e-9) * h
    t = np.delete(t, np.arange(20, 27))
    for spacing in (tf._MAX_STEP_S, tf._MAX_NODE_S):
        steps = tf._node_plan(t, spacing)[0]
        ref = _rows_reference(batch, steps, h)
        for i, row in enumerate(batch.tolist()):
            got = tf._fly_nodes(row, steps, h)
            assert np.array_equal(got, ref[i]), (spacing, i, np.abs(got - ref[i]).max())
