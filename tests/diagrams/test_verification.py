"""Verification pipeline: analytic contact windows, a tiny end-to-end run, the cache."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hb_drake.verification.contact_windows import crossing_windows, window_report
from hb_drake.verification.reachability import ReachabilityMap

GRAVITY = 9.81


def _box_map():
    """A map whose reachable nodes form the box x in [0.2, 0.6], y in [-0.3, 0.3],
    z in [0.8, 1.4] (0.1 m grid). Trilinear interpolation puts the 0.5 level half-way to the
    first outside node, so the indicator's set is x in [0.15, 0.65], |y| <= 0.35,
    z in [0.75, 1.45]."""
    x = np.round(np.arange(-0.5, 1.21, 0.1), 10)
    y = np.round(np.arange(-1.0, 1.01, 0.1), 10)
    z = np.round(np.arange(0.3, 2.61, 0.1), 10)
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    box = ((X >= 0.2 - 1e-9) & (X <= 0.6 + 1e-9) & (np.abs(Y) <= 0.3 + 1e-9)
           & (Z >= 0.8 - 1e-9) & (Z <= 1.4 + 1e-9))  # fmt: skip
    zeros = np.zeros(box.shape)
    return ReachabilityMap(x, y, z, {"standing": box}, {"standing": box.astype(np.int8)},
                           {"standing": zeros}, key="box")  # fmt: skip


def test_straight_flight_through_box_matches_analytic_crossings():
    ind = _box_map().indicator("standing")
    t = np.arange(0.0, 1.0, 1e-3)
    vx = 3.7
    p = np.stack([-0.5 + vx * t, 0.05 + 0 * t, 1.02 + 0 * t], axis=1)
    (w,) = crossing_windows(t, ind(p))
    assert w[0] == pytest.approx((0.15 + 0.5) / vx, abs=1e-3)
    assert w[1] == pytest.approx((0.65 + 0.5) / vx, abs=1e-3)


def test_ballistic_flight_through_box_top_matches_analytic_crossings():
    """Drag-free parabola entering through the top face (z = 1.45) and leaving through the
    front face (x = 0.15) of the indicator's box; crossing times solved by hand."""
    ind = _box_map().indicator("standing")
    p0 = np.array([2.0, 0.1, 2.2])
    v0 = np.array([-4.0, 0.0, 0.5])
    t = np.arange(0.0, 1.2, 1e-3)
    p = p0 + np.outer(t, v0) + np.outer(0.5 * t**2, [0.0, 0.0, -GRAVITY])
    wins = crossing_windows(t, ind(p))
    assert len(wins) == 1
    # z(t) = 1.45: 2.2 + 0.5 t - 4.905 t^2 = 1.45 -> positive root
    a, b, c = -0.5 * GRAVITY, 0.5, 2.2 - 1.45
    t_top = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    x_top = p0[0] + v0[0] * t_top
    assert 0.15 < x_top < 0.65  # enters through the top face
    t_front = (0.15 - p0[0]) / v0[0]
    z_front = p0[2] + v0[2] * t_front - 0.5 * GRAVITY * t_front**2
    assert 0.75 < z_front < 1.45  # leaves through the front face
    assert wins[0][0] == pytest.approx(t_top, abs=1e-3)
    assert wins[0][1] == pytest.approx(t_front, abs=1e-3)


def test_window_ticks_and_hit_window():
    t = np.arange(0.0, 1.0, 1e-3)
    value = ((t >= 0.325) & (t <= 0.575)).astype(float)
    w = window_report(t, value, period_s=0.02, half_ticks=2)
    assert w.ticks == 12  # ticks 17 .. 28 (0.34 .. 0.56 s)
    assert w.t_star_s == pytest.approx(0.44) or w.t_star_s == pytest.approx(0.46)
    assert w.hit_window_fits and w.ticks_worst_phase == 12
    short = ((t >= 0.301) & (t <= 0.379)).astype(float)  # 78 ms: ticks 16..18 only
    w2 = window_report(t, short, period_s=0.02, half_ticks=2)
    assert w2.ticks == 3 and not w2.hit_window_fits and not w2.hit_window_fits_any_phase
    none = window_report(t, np.zeros_like(t), 0.02, 2)
    assert none.duration_s == 0.0 and none.ticks == 0 and not none.hit_window_fits


@pytest.mark.slow  # the verification pipeline end to end, twice
def test_tiny_grid_end_to_end_and_cache_hit(tmp_path, monkeypatch):
    from hb_drake.config import load_config
    from hb_drake.diagrams.verification import run_verification

    monkeypatch.setenv("HB_DRAKE_CACHE", str(tmp_path / "cache"))
    cfg = load_config(overrides={"verification": {
        "grid_x_range_m": [0.2, 0.5], "grid_y_range_m": [-0.5, -0.2],
        "grid_z_range_m": [1.0, 1.3], "grid_step_m": 0.3, "num_serves": 3, "workers": 1,
        "sensitivity_target_scales": [0.5, 2.0]}})  # fmt: skip
    # Work is counted, not timed: the IK solves of the map and the serve draws (workers = 1
    # runs both in this process).
    import hb_drake.kinematics.racket_ik as racket_ik
    import hb_drake.verification.contact_windows as contact_windows

    calls = {"ik": 0, "serves": 0}

    def counted(module, name, key):
        fn = getattr(module, name)

        def wrapper(*a, **k):
            calls[key] += 1
            return fn(*a, **k)

        monkeypatch.setattr(module, name, wrapper)

    counted(racket_ik, "solve_racket_pose", "ik")
    counted(contact_windows, "draw_serves_range", "serves")
    s1 = run_verification(cfg, tmp_path / "run1", progress=False)
    first = dict(calls)
    assert first["ik"] > 0 and first["serves"] > 0
    assert not s1["cache_hit"]["reachability"] and not s1["cache_hit"]["serves"]
    out = tmp_path / "run1"
    for name in ("reachability.npz", "reachability_standing.png", "reachability_jump.png",
                 "contact_windows.json", "contact_windows.png", "sensitivity.png",
                 "summary.json"):  # fmt: skip
        assert (out / name).is_file(), name
    rmap = ReachabilityMap.load_npz(out / "reachability.npz")
    assert rmap.reachable["standing"].shape == (2, 2, 2)
    # Jump mode relaxes standing: everything reachable standing is reachable jumping.
    assert np.all(rmap.reachable["jump"] >= rmap.reachable["standing"])
    # These targets (right of the body, chest height, 0.2-0.5 m ahead) are reachable standing.
    assert rmap.reachable["standing"].mean() >= 0.5
    cw = json.loads((out / "contact_windows.json").read_text())
    assert cw["num_serves"] == 3 and len(cw["per_serve"]) == 3
    assert sum(cw["fractions"].values()) == pytest.approx(1.0)
    assert len(cw["sensitivity"]) == 4  # two target scales + the two k ends
    ap = s1["jump_apex"]
    assert ap["apex_rise_m"] == pytest.approx(ap["takeoff_speed_mps"] ** 2 / (2 * GRAVITY))
    assert ap["takeoff_speed_mps"] <= ap["takeoff_speed_work_mps"] + 1e-12
    assert ap["apex_com_height_m"] == pytest.approx(ap["takeoff_com_height_m"] + ap["apex_rise_m"])

    s2 = run_verification(cfg, tmp_path / "run2", progress=False)
    assert s2["cache_hit"] == {"reachability": True, "serves": True}
    assert s2["map_key"] == s1["map_key"]
    r2 = ReachabilityMap.load_npz(tmp_path / "run2" / "reachability.npz")
    np.testing.assert_array_equal(r2.reachable["jump"], rmap.reachable["jump"])
    assert s2["contact_windows"]["fractions"] == s1["contact_windows"]["fractions"]
    assert calls == first  # the second run solved no IK and drew no serve: all from the cache
    # A different IK setting is a different key (no stale hit).
    cfg3 = load_config(overrides={"verification": {
        "grid_x_range_m": [0.2, 0.5], "grid_y_range_m": [-0.5, -0.2],
        "grid_z_range_m": [1.0, 1.3], "grid_step_m": 0.3, "normal_tol_deg": 20.0}})  # fmt: skip
    from hb_drake.models import g1_racket_kinematic_fingerprint as fingerprint
    from hb_drake.verification.reachability import grid_axes, map_key

    k1 = map_key(fingerprint(cfg), grid_axes(cfg.verification), cfg.verification, 1.0)
    k3 = map_key(fingerprint(cfg3), grid_axes(cfg3.verification), cfg3.verification, 1.0)
    assert k1 != k3


def test_crossing_windows_open_ends_and_several_runs():
    t = np.arange(0.0, 1.0, 0.1)
    v = np.array([1, 1, 0, 0, 1, 1, 0, 1, 1, 1], float)
    wins = crossing_windows(t, v)
    assert len(wins) == 3
    assert wins[0] == pytest.approx((0.0, 0.15))  # open at the first sample
    assert wins[1] == pytest.approx((0.35, 0.55))
    assert wins[2] == pytest.approx((0.65, 0.9))  # open at the last sample
    assert crossing_windows(t, np.zeros_like(t)) == []


def test_the_shipped_striker_map_is_current(tmp_path, monkeypatch):
    """The striker's standing map ships with the package under its cache key: with an empty user
    cache, the default robot, grid and IK settings read it without solving any IK. A change to
    the robot, the grid or the IK changes the key, and this test fails until the shipped map is
    recomputed (``python -m hb_drake.diagrams.verification`` writes it to the cache; copy it to
    ``hb_drake/verification/maps/``)."""
    from hb_drake.config import load_config
    from hb_drake.verification import reachability as rch
    from hb_drake.verification.jump_apex import estimate_jump_apex

    monkeypatch.setenv("HB_DRAKE_CACHE", str(tmp_path))
    monkeypatch.setattr(rch, "_solve_column", None)  # any IK solve would fail
    config = rch.striker_map_config(load_config())
    v = config.verification
    world = rch._standing_plant(config)
    apex = estimate_jump_apex(world["plant"], world["handles"], v.jump_crouch_knee_rad,
                              v.jump_takeoff_knee_rad)  # fmt: skip
    rmap, hit = rch.compute_reachability(config, apex_com_height_m=apex.apex_com_height_m,
                                         modes=("standing",), progress=False)  # fmt: skip
    assert hit and (rch.SHIPPED_MAPS_DIR / f"reachability-{rmap.key}.npz").is_file()
    assert rmap.reachable["standing"].any() and not rmap.reachable["standing"].all()
    assert not list(tmp_path.rglob("*.npz"))  # read from the package, nothing computed
