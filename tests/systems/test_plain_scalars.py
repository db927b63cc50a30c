"""plain_scalars: a namedview's fields as plain floats, packed back in the same layout."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.containers import namedview

from hb_drake.systems.plain_scalars import plain_scalars

View = namedview("View", ["a", "b", "c"])


def test_round_trip_keeps_the_layout_and_the_bits():
    Scalars = plain_scalars(View)
    x = np.array([0.1, -2.0, np.nextafter(1.0, 2.0)])
    s = Scalars(x)
    assert (s.a, s.b, s.c) == tuple(x.tolist())
    assert type(s.a) is float
    s.b += 1.0
    out = s.array()
    assert out.dtype == np.float64
    assert out.tobytes() == np.array([0.1, -1.0, np.nextafter(1.0, 2.0)]).tobytes()
    assert View(out).b == -1.0


def test_wrong_length_is_refused():
    with pytest.raises(ValueError, match="2 values for 3 fields"):
        plain_scalars(View)([1.0, 2.0])
