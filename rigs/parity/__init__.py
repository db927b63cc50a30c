"""Sim-to-sim parity: the same initial state and joint targets in Drake and MuJoCo, compared.

``engines`` sets up both engines from one model and one parameter set; ``scenarios`` runs the
four comparisons (free flight, impacts, stance + forehand swing, foot sliding) and
returns their figures; ``tests/parity`` asserts the bounds and ``python -m benchmarks.run
parity`` prints them.
"""
