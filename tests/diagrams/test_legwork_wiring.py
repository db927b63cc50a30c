"""The legwork flags wire Legwork and the stance drive into the rally: the striker's crossing,
shuttle estimate and legs' free time come from Legwork, the plant's actuation from the stance
drive; off, neither is built."""

from __future__ import annotations

import pytest

from hb_drake.config import ConfigError, load_config
from hb_drake.diagrams.rally_build import build_rally_diagram


def _source_of(diagram, system, port_name):
    port = system.GetInputPort(port_name)
    for (sys_in, i_in), (sys_out, i_out) in diagram.connection_map().items():
        if sys_in is system and i_in == port.get_index():
            return sys_out, sys_out.get_output_port(i_out).get_name()
    return None


def test_jump_flag_wires_legwork_between_estimator_striker_balance_and_plant():
    config = load_config(overrides={"legwork": {"jump_enabled": True}})
    diagram, h = build_rally_diagram(config)
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"legwork", "legwork_desired", "stance_drive", "balance_controller"} <= names
    assert h.legwork is not None
    sys_out, port = _source_of(diagram, h.striker, "predicted_crossing")
    assert sys_out.get_name() == "legwork" and port == "crossing_for_striker"
    sys_out, port = _source_of(diagram, h.striker, "shuttle_estimate")
    assert sys_out.get_name() == "legwork" and port == "estimate_for_striker"
    sys_out, port = _source_of(diagram, h.legwork, "shuttle_estimate")
    assert port == "shuttle_estimate" and sys_out is not h.legwork
    sys_out, port = _source_of(diagram, h.striker, "legs_free_s")
    assert sys_out.get_name() == "legwork" and port == "legs_free_s"
    sys_out, port = _source_of(diagram, h.balance, "support")
    assert sys_out.get_name() == "legwork"
    sys_out, port = _source_of(diagram, h.balance, "momentum_gains")
    assert sys_out.get_name() == "legwork" and port == "momentum_gains"
    sys_out, _ = _source_of(diagram, h.balance, "desired_state")
    assert sys_out.get_name() == "legwork_desired"
    actuation = h.plant.get_actuation_input_port(h.robot.model_instance).get_name()
    sys_out, _ = _source_of(diagram, h.plant, actuation)
    assert sys_out.get_name() == "stance_drive"


def test_flags_off_build_no_legwork():
    off = {"legwork": {"jump_enabled": False, "footwork_enabled": False, "lean_enabled": False}}
    diagram, h = build_rally_diagram(load_config(overrides=off))
    names = {s.get_name() for s in diagram.GetSystems()}
    assert not names & {"legwork", "legwork_desired", "stance_drive"} and h.legwork is None


def test_legwork_without_balance_is_refused():
    config = load_config(overrides={"legwork": {"footwork_enabled": True},
                                    "balance": {"enabled": False}})
    with pytest.raises(ConfigError, match="balance.enabled"):
        build_rally_diagram(config)


def test_the_evaluators_player_diagram_wires_legwork_as_the_rally_does():
    """The evaluator's plant-less player (MuJoCo in lockstep) builds the same legwork systems,
    and its actuation output comes from the stance drive."""
    from hb_drake.evaluation.player_diagram import build_player_diagram

    diagram, h = build_player_diagram(load_config(overrides={"legwork": {"jump_enabled": True}}))
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"legwork", "legwork_desired", "stance_drive", "balance_controller"} <= names
    assert h.legwork is not None and h.stance_drive is not None
    sys_out, port = _source_of(diagram, h.striker, "predicted_crossing")
    assert sys_out.get_name() == "legwork" and port == "crossing_for_striker"
    out = diagram.GetOutputPort("actuation")
    ctx = diagram.CreateDefaultContext()
    diagram.get_input_port(0).FixValue(ctx, _home_state(h))
    assert out.Eval(ctx).shape == (29,)


def _home_state(h):
    from hb_drake.evaluation.player_diagram import home_instance_state

    return home_instance_state(h, load_config())


def test_legwork_yaml_sections_reach_the_systems():
    config = load_config(overrides={"legwork": {"jump_enabled": True,
                                                "jump": {"band_m": [2.0, 2.2]},
                                                "drive": {"push_by_drive": True}}})
    diagram, h = build_rally_diagram(config)
    drive = next(s for s in diagram.GetSystems() if s.get_name() == "stance_drive")
    assert h.legwork._jp.band_m == (2.0, 2.2) and drive._gains.push_by_drive


def test_bad_jump_rise_is_refused():
    with pytest.raises(ConfigError, match="min_rise_m"):
        load_config(overrides={"legwork": {"jump": {"min_rise_m": 0.1, "max_rise_m": 0.05}}})
