"""legwork.json: the legs' plans of a rally matched to their serves, written whole, counted in the
summary."""

from __future__ import annotations

import json

import pytest

from hb_drake.diagrams.legwork_log import (legwork_counts, legwork_records, load_legwork_log,
                                           write_legwork_log)  # fmt: skip


def _plan(kind, t0, dropped=False):
    d = {"kind": kind, "t_start_s": t0, "t_end_s": t0 + 1.0, "t_contact_s": t0 + 0.8,
         "shift_W_m": [0.0, 0.0, 0.0], "steps": []}  # fmt: skip
    return {**d, "dropped": 1.0} if dropped else d


def test_plans_go_to_the_serve_launched_last_before_them(tmp_path):
    refused = {**_plan("jump", 5.0, dropped=True), "refused": "stance"}
    history = [_plan("jump", 0.5), _plan("jump", 2.0, dropped=True), _plan("jump", 2.1),
               _plan("step", 4.2), refused, _plan("return", 5.5), _plan("lean", 5.6, dropped=True),
               _plan("lean", 5.7)]  # fmt: skip
    records = legwork_records(history, [1.0, 2.0, 4.0])
    assert [r["serve_index"] for r in records] == [-1, 1, 1, 2, 2, 2, 2, 2]
    assert legwork_counts(records) == {"legwork_steps": 1, "legwork_leans": 1, "legwork_jumps": 2,
                                       "legwork_returns": 1, "legwork_jumps_refused": 1}
    path = write_legwork_log(tmp_path / "legwork.json", records)
    assert load_legwork_log(path) == records


@pytest.mark.slow
def test_a_rally_with_a_jump_logs_it(tmp_path):
    """A rally of high serves (each one needs a jump) on the paper's net: the striker jumps for
    them and returns some from the air; legwork.json names each jump's serve and its timing,
    the summary counts them."""
    from hb_drake.config import load_config
    from hb_drake.diagrams.rally_log import load_rally_log
    from hb_drake.diagrams.rally_run import run_rally

    cfg = load_config(overrides={"court": {"net_height_m": 1.2}, "seed": 0,
                                 "serve": {"jump_probability": 1.0}})
    run_rally(cfg, serves=5, out_dir=tmp_path, progress=False, render=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    records = load_legwork_log(tmp_path / "legwork.json")
    log = load_rally_log(tmp_path / "rally_log.npz")
    jumps = [r for r in records if r["kind"] == "jump" and not r.get("dropped")]
    assert summary["legwork_jumps"] == len(jumps) >= 1
    assert summary["legwork_steps"] == 0  # footwork is off by default
    for r in jumps:
        j = r["serve_index"]
        assert log["serve_t"][j] <= r["t_start_s"] < r["t_takeoff_s"] < r["t_apex_s"]
        assert r["t_apex_s"] == pytest.approx(r["t_contact_s"])
    assert "J" in {str(log["stroke"][r["serve_index"]]) for r in jumps}
