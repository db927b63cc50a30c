"""The legs' plans of a rally (``legwork.json`` in the run directory): every side step and jump
``Legwork`` planned, matched to the serve it was planned for.

One record per plan, in planning order (``hb_drake.systems.legwork.Legwork.history``):

  serve_index      the serve launched last at or before the plan's start (-1: before the first;
                   the rule of the striker's decisions, ``serve_decisions.serve_index_at``)
  kind             "step" (footwork), "lean" (the body over one foot, ``hb_drake.control.lean``),
                   "jump" or "return" (the feet stepped back to their home poses,
                   ``hb_drake.control.stance_return``)
  t_start_s, t_end_s, t_contact_s   the plan's span and the hit time it was planned for (s)
  shift_W_m        the body's planned displacement at the hit (3, m, W)
  steps            footwork's foot moves: foot ("left" / "right"), t_lift_s, t_land_s,
                   from_W_m, to_W_m (3, m, W: the foot body's origin)
  dropped          1.0 when the plan was dropped before its crouch (the estimate left the jump
                   band, or the striker replanned) or before a lean began (the estimate moved
                   its wanted offset), or refused
  refused          a jump the gate refused: "stance" (a foot off its home pose by more than
                   ``legwork.stance_return.jump_pos_tol_m`` / ``jump_yaw_tol_rad``) or "ik" (its
                   leg plan missed its IK targets by more than ``max_jump_ik_residual_m``); such a
                   record has no plan numbers and t_start_s = t_end_s (when it was refused)
  and the plan's named numbers: a jump's rise_m, takeoff_speed_mps, push_accel_mps2,
  t_takeoff_s, t_apex_s, t_land_s (planned), apex_com_z_m; a step's t_back_s (the return to
  the ready stance starts); a lean's offset_m (the body's wanted move, + left of the robot) and
  t_back_s (its shift back starts); every plan's ik_residual (m + rad, the worst leg IK residual).

The file is rewritten whole and atomically with the rally log, so it always matches a whole
serve table.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.diagrams.serve_decisions import serve_index_at


def legwork_records(history, t_launch_s) -> list[dict]:
    """The plans of ``history`` (Legwork's dicts) with their ``serve_index`` (launch times
    ``t_launch_s`` ascending)."""
    t = np.asarray(t_launch_s, dtype=float)
    return [{"serve_index": serve_index_at(t, plan["t_start_s"]), **plan} for plan in history]


def legwork_counts(records) -> dict:
    """Plans kept (not dropped) by kind and the jumps refused: {"legwork_steps": n,
    "legwork_leans": n, "legwork_jumps": n, "legwork_returns": n, "legwork_jumps_refused": n}."""
    kept = [r for r in records if not r.get("dropped")]
    return {"legwork_steps": sum(r["kind"] == "step" for r in kept),
            "legwork_leans": sum(r["kind"] == "lean" for r in kept),
            "legwork_jumps": sum(r["kind"] == "jump" for r in kept),
            "legwork_returns": sum(r["kind"] == "return" for r in kept),
            "legwork_jumps_refused": sum(bool(r.get("refused")) for r in records)}  # fmt: skip


def write_legwork_log(path: str | Path, records) -> Path:
    """Write ``records`` (:func:`legwork_records`) to ``path`` atomically, as JSON."""
    path = Path(path)
    with atomic_write(path, "w") as f:
        f.write(json.dumps(records, indent=1, default=float))
    return path


def load_legwork_log(path: str | Path) -> list[dict]:
    """The records of a ``legwork.json``."""
    return json.loads(Path(path).read_text())
