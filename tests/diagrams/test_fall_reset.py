"""The fall-checking advance every Drake runner uses: chunks of FALL_CHECK_S, a reset after each
fall, polls inside the chunks that leave the chunks alone."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.diagrams.fall_reset import FALL_CHECK_S, advance_with_fall_checks
from hb_drake.diagrams.rally_run import start_rally

pytestmark = pytest.mark.slow  # a simulated rally


def _chunks(rs, cfg, t_end_s, **kw):
    chunks = []
    rs.simulator.Initialize()
    advance_with_fall_checks(rs, cfg, t_end_s, lambda t, reset: chunks.append((t, reset)), **kw)
    return chunks


def test_the_advance_checks_every_chunk_resets_falls_and_polls_inside(standing_policy):
    """The standing-still policy topples the robot within ~2 s: 3 s of rally have a reset; the
    chunk ends are the FALL_CHECK_S grid; 10 ms polls come 5 per chunk and end where the chunks
    do; the same run polled resets at the same times."""
    cfg = load_config()
    t_end = 3.0
    plain = _chunks(start_rally(cfg, standing_policy), cfg, t_end)
    np.testing.assert_allclose([t for t, _ in plain],
                               FALL_CHECK_S * np.arange(1, round(t_end / FALL_CHECK_S) + 1))
    assert any(reset for _, reset in plain)
    rs = start_rally(cfg, standing_policy)
    polls = []
    polled = _chunks(rs, cfg, t_end, poll_s=0.01, on_poll=lambda: polls.append(rs.root.get_time()))
    assert len(polls) == 5 * len(plain)
    np.testing.assert_allclose([t for t, _ in polled], [t for t, _ in plain], rtol=0, atol=1e-12)
    assert [r for _, r in polled] == [r for _, r in plain]
    assert rs.root.get_time() == pytest.approx(t_end)


def test_a_poll_step_must_be_positive(standing_policy):
    cfg = load_config()
    with pytest.raises(ValueError, match="poll_s"):
        advance_with_fall_checks(start_rally(cfg, standing_policy), cfg, 0.1, poll_s=0.0)
