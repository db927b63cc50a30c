"""Analytic feasibility checks on the shared plant: reachability, jump apex, contact windows."""
