"""The leg plans played for each serve, as the evaluator's ``legwork_plan`` column reads them."""

from __future__ import annotations

from hb_drake.diagrams.serve_decisions import legwork_plans


class _Legwork:
    """A stand-in for ``Legwork``: its context is the root's, its history the given records."""

    def __init__(self, records):
        self.records = records

    def GetMyContextFromRoot(self, root):
        return root

    def history(self, context):
        return self.records


def test_plans_started_in_the_window_and_played():
    lw = _Legwork([
        {"kind": "step", "t_start_s": 1.2},
        {"kind": "jump", "t_start_s": 1.5, "dropped": 1.0},  # dropped: not played
        {"kind": "jump", "t_start_s": 1.6, "refused": "stance"},  # refused: not played
        {"kind": "return", "t_start_s": 2.4},
        {"kind": "lean", "t_start_s": 3.0},  # the next serve's
    ])  # fmt: skip
    assert legwork_plans(lw, None, 1.0, 3.0) == "step+return"
    assert legwork_plans(lw, None, 3.0, 4.5) == "lean"
    assert legwork_plans(lw, None, 0.0, 1.0) == "none"
    assert legwork_plans(None, None, 0.0, 9.0) == "none"

