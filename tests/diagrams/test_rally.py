"""The rally runtime: builds and runs headless, logs every documented key with consistent
shapes, is deterministic per seed, keeps completed serves on a crash, refuses bad checkpoints."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.diagrams.rally import main
from hb_drake.diagrams.rally_build import build_rally_diagram
from hb_drake.diagrams.rally_log import (SERIES_KEYS, SERVE_KEYS, STRIKER_SERVE_KEYS,
                                         load_rally_log)  # fmt: skip
from hb_drake.diagrams.rally_run import run_rally
from hb_drake.models import JOINT_NAMES
from hb_drake.policies.checkpoint import CheckpointMismatch, save_policy_checkpoint
from hb_drake.policies.observation_terms import obs_names

pytestmark = pytest.mark.slow  # end-to-end rally runs

# One serve 1.0 s in, 1.0 s of its flight after it: a 2 s rally.
SHORT = {"serve": {"interval_range_s": [1.0, 1.0]}, "rally": {"tail_s": 1.0}}
SUMMARY_KEYS = ("serves", "hits", "successes", "sr", "sr_f", "sr_b", "sr_j", "ac", "falls",
                "sim_time_s", "wall_time_s", "real_time_factor", "seed", "config")  # fmt: skip


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    cfg = load_config(overrides={**SHORT, "seed": 3})
    a = run_rally(cfg, serves=1, out_dir=tmp_path_factory.mktemp("a"), progress=False,
                  render=False)  # fmt: skip
    b = run_rally(cfg, serves=1, out_dir=tmp_path_factory.mktemp("b"), progress=False,
                  render=False)  # fmt: skip
    return a, b


def test_runs_two_seconds_headless_and_summarizes(two_runs):
    a, _ = two_runs
    s = json.loads((a.out_dir / "summary.json").read_text())
    assert s["sim_time_s"] >= 2.0 - 1e-9
    assert s["complete"] is True and s["seed"] == 3 and s["serves_launched"] == 1
    for k in SUMMARY_KEYS:
        assert k in s, k
    assert s["config"]["serve"]["interval_range_s"] == [1.0, 1.0]
    assert s["real_time_factor"] > 0


def test_log_has_every_key_with_consistent_shapes(two_runs):
    log = load_rally_log(two_runs[0].log_path)  # load_rally_log checks shapes itself
    assert set(log) == (set(SERIES_KEYS) | set(SERVE_KEYS) | set(STRIKER_SERVE_KEYS)
                        | {"q_names"})  # model-based: no z  # fmt: skip
    T = len(log["t"])
    np.testing.assert_allclose(np.diff(log["t"]), 1.0 / 50.0, atol=1e-9)
    assert log["t"][0] == 0.0 and log["t"][-1] == pytest.approx(2.0, abs=0.021)
    assert log["q"].shape == (T, 36) and log["v"].shape == (T, 35)
    assert log["racket_R"].shape == (T, 3, 3) and log["tau"].shape == (T, 29)
    assert list(log["q_names"][7:]) == [f"{n}_q" for n in JOINT_NAMES]
    assert log["serve_t"].shape == (1,) and log["serve_t"][0] == pytest.approx(1.0)
    assert log["outcome"].dtype.kind == "U" and log["stroke"][0] in ("F", "B", "J", "none")
    # Independent checks of two derived series: racket_R is a rotation; the shuttle's logged
    # launch state equals the serve record's.
    R = log["racket_R"]
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-9)  # fmt: skip
    # The sample at a launch time holds the state just before the launch; the next one the
    # shuttle one log period into its flight.
    i = int(np.searchsorted(log["t"], log["serve_t"][0])) + 1
    dt = log["t"][i] - log["serve_t"][0]
    p_expected = log["serve_p0"][0] + log["serve_v0"][0] * dt
    assert np.linalg.norm(log["shuttle_p"][i] - p_expected) < 0.01
    # torques respect the effort limits
    from hb_drake.models.robot_table import robot_table

    assert np.all(np.abs(log["tau"]) <= robot_table().effort_limits_Nm() + 1e-6)


def test_same_seed_gives_identical_log(two_runs):
    a, b = (load_rally_log(r.log_path) for r in two_runs)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_crash_mid_rally_keeps_completed_serves(tmp_path):
    cfg = load_config(overrides={"serve": {"interval_range_s": [0.4, 0.4]}})

    def boom(j):
        if j == 2:
            raise RuntimeError("injected failure")

    with pytest.raises(RuntimeError, match="injected failure"):
        run_rally(cfg, serves=4, out_dir=tmp_path, progress=False, render=False, on_serve=boom)
    log = load_rally_log(tmp_path / "rally_log.npz")
    assert len(log["serve_t"]) == 2
    np.testing.assert_allclose(log["serve_t"], [0.4, 0.8])
    assert log["t"][-1] == pytest.approx(1.2, abs=1e-9)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["complete"] is False and "injected failure" in s["stopped_by"]
    assert s["serves_launched"] == 2 and s["serves_planned"] == 4


def test_a_fall_resets_the_robot_and_the_rally_goes_on(tmp_path, standing_policy):
    """The standing-still policy topples the robot within ~2 s; each fall puts it back in the
    home posture (the pelvis at its standing height on the next sample) and the referee counts
    one fall per reset."""
    from hb_drake.models.drake_plant import set_home_state
    from hb_drake.models.robot_table import robot_table

    cfg = load_config(overrides={"serve": {"interval_range_s": [3.0, 3.0]},
                                 "rally": {"tail_s": 3.0}})  # fmt: skip
    res = run_rally(cfg, serves=2, policy=standing_policy, out_dir=tmp_path, progress=False,
                    render=False)  # fmt: skip
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["resets"] >= 2 and s["resets"] == len(s["reset_t_s"]) == s["falls"]
    log = load_rally_log(res.log_path)
    _, h = build_rally_diagram(cfg, policy=standing_policy)
    ctx = h.plant.CreateDefaultContext()
    set_home_state(h.plant, ctx, h.robot, cfg.robot.base_xy_m, cfg.robot.base_yaw_rad)
    z_home = h.plant.EvalBodyPoseInWorld(ctx, h.robot.pelvis).translation()[2]
    for t_reset in s["reset_t_s"]:
        before = np.searchsorted(log["t"], t_reset - 1e-9) - 1  # the last sample before it
        assert log["q"][before, 6] < z_home - 0.1  # down (or going down)
        after = np.searchsorted(log["t"], t_reset + 1e-9)  # the first one after: at home
        assert abs(log["q"][after, 6] - z_home) < 0.01
        np.testing.assert_allclose(log["q"][after, 7:], robot_table().home_q_rad(), atol=0.02)
    assert len(s["reset_t_s"]) == len(set(s["reset_t_s"]))


def _checkpoint_dir(path, rate=50.0, with_planner=True, nz=8):
    rng = np.random.default_rng(0)
    names = obs_names(("z", "joint_pos_rel", "joint_vel", "projected_gravity_B", "last_action"),
                      nz)  # fmt: skip
    from hb_drake.models.robot_table import robot_table

    def net(n_in, n_out):
        return {"arch": {"input_dim": n_in, "output_dim": n_out, "hidden_dims": [16],
                         "activation": "elu", "output_activation": "identity"},
                "state_dict": {"0.weight": rng.normal(size=(16, n_in)) * 0.1,
                               "0.bias": np.zeros(16),
                               "2.weight": rng.normal(size=(n_out, 16)) * 0.1,
                               "2.bias": np.zeros(n_out)}}  # fmt: skip

    common = dict(joint_names=JOINT_NAMES, policy_rate_hz=rate, physics_rate_hz=1000.0,
                  latent_dim=nz)  # fmt: skip
    save_policy_checkpoint(path / "low_level.npz", kind="low_level", network=net(len(names), 29),
                           obs_names=names, obs_mean=0.0, obs_std=1.0, action_scale=0.05,
                           action_offset=robot_table().home_q_rad(), **common)  # fmt: skip
    if with_planner:
        pn = obs_names(("planner_obs", "base_heading_C"))
        save_policy_checkpoint(path / "planner.npz", kind="planner", network=net(len(pn), nz),
                               obs_names=pn, obs_mean=0.0, obs_std=1.0, action_scale=1.0,
                               action_offset=0.0, **common)  # fmt: skip
    return path


def test_learned_policy_stack_runs_and_logs_z(tmp_path):
    ck = _checkpoint_dir(tmp_path / "ck")
    cfg = load_config(overrides={"serve": {"interval_range_s": [0.3, 0.3]},
                                 "rally": {"tail_s": 0.2}})  # fmt: skip
    res = run_rally(cfg, serves=1, policy=str(ck), out_dir=tmp_path / "run", progress=False,
                    render=False)  # fmt: skip
    log = load_rally_log(res.log_path)
    assert log["z"].shape == (len(log["t"]), 8) and np.all(np.abs(log["z"]) <= 1.0)
    assert np.any(log["z"] != 0.0)
    assert res.summary["policy"] == str(ck)
    # without a planner checkpoint z is held at 0 and the summary says so
    (ck / "planner.npz").unlink()
    _, h = build_rally_diagram(cfg, policy=str(ck))
    assert h.planner is None and "z held at 0" in h.policy_name


def test_bad_checkpoint_is_refused_clearly(tmp_path, capsys):
    ck = _checkpoint_dir(tmp_path / "ck", rate=100.0, with_planner=False)
    with pytest.raises(CheckpointMismatch,
                       match=r"policy_rate_hz: checkpoint 100.0 Hz, runtime 50.0 Hz"):
        build_rally_diagram(load_config(), policy=str(ck))
    assert main(["--policy", str(ck), "--serves", "1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "checkpoint refused" in err and "policy_rate_hz" in err
    assert main(["--policy", str(tmp_path / "nowhere")]) == 2
    assert "neither 'model-based' nor an existing checkpoint" in capsys.readouterr().err


def test_every_subsystem_is_named():
    config = load_config()
    diagram, h = build_rally_diagram(config)
    names = {s.get_name() for s in diagram.GetSystems()}
    assert names == {"plant", "scene_graph", "serve_machine", "shuttle_aerodynamics",
                     "racket_impact", "impact_gate", "mocap_estimator", "rally_referee",
                     "shuttle_forces",
                     "model_based_striker", "log_state", "log_estimate", "log_crossing",
                     "log_desired", "log_tau"} | ({"balance_controller"} if config.balance.enabled
                                                  else set()) | (
        {"legwork", "legwork_desired", "stance_drive"} if config.legwork.moves_feet
        else set())  # fmt: skip
    assert h.plant.time_step() == pytest.approx(1e-3)
    assert h.plant.get_discrete_contact_approximation().name == "kSap"
