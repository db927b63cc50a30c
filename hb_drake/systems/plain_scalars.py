"""A discrete-state vector's named fields as plain Python floats, for update handlers.

A ``namedview`` attribute is a property over a NumPy element (~0.5 us a read, ~2 us a write); an
update that touches a hundred fields spends most of its time there. :func:`plain_scalars` makes,
from a namedview class, a class whose instances hold the same fields as plain attributes (~30 ns
each): build one from the state vector at the start of the update, work on its attributes, and
write :meth:`array` back (the namedview's layout, float64). The Context still holds the state;
the instance lives only for the one update.
"""

from __future__ import annotations

import numpy as np


class PlainScalars:
    """Base of the classes :func:`plain_scalars` makes; ``FIELDS`` is the namedview's layout."""

    FIELDS: tuple[str, ...] = ()

    def __init__(self, values) -> None:
        values = np.asarray(values, dtype=float).tolist()
        if len(values) != len(self.FIELDS):
            raise ValueError(f"{type(self).__name__}: {len(values)} values for "
                             f"{len(self.FIELDS)} fields")  # fmt: skip
        self.__dict__.update(zip(self.FIELDS, values))

    def array(self) -> np.ndarray:
        """The fields packed back into a vector in ``FIELDS`` order."""
        d = self.__dict__
        return np.array([d[f] for f in self.FIELDS], dtype=float)


def plain_scalars(view_class) -> type[PlainScalars]:
    """A :class:`PlainScalars` subclass with the fields of ``view_class`` (a ``namedview``)."""
    name = view_class.__name__ + "Scalars"
    return type(name, (PlainScalars,), {"FIELDS": tuple(view_class.get_fields()),
                                        "__doc__": f"{view_class.__name__} as plain floats."})
