"""The model-based striker's per-serve decisions matched to the serves of a rally.

``ModelBasedStriker.decisions`` holds one row per serve the striker planned for, counted by the
striker itself (it never sees the serve machine); the rally log and the evaluator's records
are per launched serve. A decision belongs to the last serve launched at or before the time it
was planned: a serve's plans are made between its launch and the next launch.
"""

from __future__ import annotations

import numpy as np


def serve_index_at(t_launch_s, t_s: float) -> int:
    """The serve launched last at or before ``t_s`` (launch times ``t_launch_s`` ascending; -1
    before the first): the serve a decision made at ``t_s`` belongs to."""
    return int(np.searchsorted(np.asarray(t_launch_s, dtype=float), float(t_s), side="right")) - 1


def decision_for_serves(t_launch_s, decision_rows) -> list[dict]:
    """Per launched serve (launch times ``t_launch_s`` ascending), the fields of its latest
    decision: hit_t_s, hit_p_C_m (3), return_target_xy_m (2), predicted_landing_xy_m (2;
    NaN without a swing), predicted_net_margin_m (the stroke's predicted height over the net
    tape, m; NaN without a swing), swing_zmp_out_m and swing_yaw_moment_Nm (the swing's support
    check; NaN without one), planned_speed_mps (the racket speed the swing commands at the hit, m/s;
    NaN without a swing), plan ("swing", or the gate that stopped it: "reach", "face_normal",
    "prep_speed", "balance"); {} for a serve without one."""
    t = np.asarray(t_launch_s, dtype=float)
    out: list[dict] = [{} for _ in range(len(t))]
    for row in decision_rows:
        j = serve_index_at(t, row["t_planned_s"])
        if 0 <= j < len(t):
            out[j] = dict(hit_t_s=float(row["t_hit_s"]),
                          hit_p_C_m=[float(x) for x in row["p_hit_C_m"]],
                          return_target_xy_m=[float(x) for x in row["p_target_C_m"][:2]],
                          predicted_landing_xy_m=[float(x) for x in row.get(
                              "predicted_landing_xy_m", (np.nan, np.nan))],
                          predicted_net_margin_m=float(row.get("predicted_net_margin_m",
                                                               np.nan)),
                          swing_zmp_out_m=float(row.get("swing_zmp_out_m", np.nan)),
                          swing_yaw_moment_Nm=float(row.get("swing_yaw_moment_Nm", np.nan)),
                          planned_speed_mps=float(row.get("planned_speed_mps", np.nan)),
                          plan=("swing" if row.get("swing") else
                                row.get("no_swing_reason", "") or "rest"))  # fmt: skip
    return out


def assign_decisions(serves: list[dict], decision_rows) -> None:
    """Copy :func:`decision_for_serves` into the rally log's serve records (``t_s`` each)."""
    for rec, fields in zip(serves, decision_for_serves([r["t_s"] for r in serves],
                                                        decision_rows)):  # fmt: skip
        rec.update(fields)


def striker_decision(striker, root_context, t0_s: float, t1_s: float) -> dict:
    """The striker's latest decision planned in a serve's window [t0_s, t1_s) of the diagram
    whose root context is ``root_context`` (:func:`decision_for_serves`' fields; {} without a
    striker or a plan in the window)."""
    if striker is None:
        return {}
    rows = striker.decisions(striker.GetMyContextFromRoot(root_context))
    return decision_for_serves([t0_s, t1_s], rows)[0]


def legwork_plans(legwork, root_context, t0_s: float, t1_s: float) -> str:
    """The kinds ("step", "lean", "jump", "return"; ``hb_drake.diagrams.legwork_log``) of the
    leg plans ``legwork`` started in a serve's window [t0_s, t1_s) and played (not dropped or
    refused), joined by "+" in planning order; "none" without any (or without legwork)."""
    if legwork is None:
        return "none"
    kinds = [str(r["kind"]) for r in legwork.history(legwork.GetMyContextFromRoot(root_context))
             if t0_s <= float(r["t_start_s"]) < t1_s and not r.get("dropped")
             and not r.get("refused")]  # fmt: skip
    return "+".join(kinds) or "none"
