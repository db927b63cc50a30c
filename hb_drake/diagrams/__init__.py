"""Drake diagrams built from the systems: the rally runtime, its replay, verification."""
