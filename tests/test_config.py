"""Every bad-config case fails at load with a message naming the file, the key and the range."""

from __future__ import annotations

import pytest

from hb_drake.config import DEFAULT_CONFIG_PATH, ConfigError, load_config


def _write(tmp_path, text: str):
    p = tmp_path / "user.yaml"
    p.write_text(text)
    return p


def test_default_config_loads_with_reference_values():
    cfg = load_config()
    assert cfg.sim.physics_rate_hz == 1000.0 and cfg.sim.policy_rate_hz == 50.0
    assert cfg.sim.decimation == 20
    assert cfg.serve.interval_range_s == (1.5, 2.0)
    assert cfg.mocap.rate_hz == 120.0 and cfg.mocap.noise_std_m == 0.001
    assert cfg.court.net_height_m == 1.524
    assert (cfg.court.singles_length_m, cfg.court.singles_width_m) == (6.7, 5.18)


def test_user_file_overrides_only_what_it_names(tmp_path):
    cfg = load_config(_write(tmp_path, "court:\n  net_height_m: 1.2\n"))
    assert cfg.court.net_height_m == 1.2
    assert cfg.court.net_depth_m == 0.76


@pytest.mark.parametrize("text, key, fragment", [
    ("sim:\n  physics_rate_hz: 5.0\n", "sim.physics_rate_hz", "allowed in [100.0, 20000.0] Hz"),
    ("mocap:\n  noise_std_m: -0.001\n", "mocap.noise_std_m", "allowed in [0.0, 0.1] m"),
    ("sim:\n  policy_rate_hz: fast\n", "sim.policy_rate_hz", "expected a number"),
    ("seed: 1.5\n", "seed", "expected an integer"),
    ("sim:\n  warp_speed: 9\n", "", "unknown key(s) ['warp_speed']"),
    ("shuttle:\n  drag_k_range_per_m: [0.3]\n", "shuttle.drag_k_range_per_m", "expected 2 values"),
    ("shuttle:\n  drag_k_range_per_m: [0.3, 0.1]\n", "shuttle", "exceeds upper bound"),
    ("serve:\n  interval_range_s: [1.5, 99.0]\n", "serve.interval_range_s[1]", "allowed in"),
    ("sim:\n  policy_rate_hz: 70.0\n", "sim", "integer multiple"),
    ("robot:\n  base_xy_m: [1.0, 0.0]\n", "robot", "plays from x < 0"),
    ("[1, 2]\n", "", "top level must be a mapping"),
    ("sim: [\n", "", "not valid YAML"),
])  # fmt: skip
def test_bad_config_is_refused_with_clear_message(tmp_path, text, key, fragment):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        load_config(path)
    msg = str(e.value)
    assert str(path) in msg
    assert key in msg
    assert fragment in msg


def test_missing_file_is_refused(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError, match=f"{missing}: config file not found"):
        load_config(missing)


def test_missing_key_in_default_names_it(tmp_path):
    broken = tmp_path / "default.yaml"
    broken.write_text(DEFAULT_CONFIG_PATH.read_text().replace("  rate_hz: 120.0\n", ""))
    from hb_drake.config import load_dataclass
    from hb_drake.config.schema import HbConfig

    with pytest.raises(ConfigError, match=r"mocap\.rate_hz: missing"):
        load_dataclass(HbConfig, broken)


def test_configs_are_frozen():
    cfg = load_config()
    with pytest.raises(AttributeError):
        cfg.sim.physics_rate_hz = 10.0  # type: ignore[misc]


def test_one_user_file_configures_runtime_env_and_stage1(tmp_path):
    """The runtime reads the top level, training its ``training.env`` / ``training.stage1``
    sections; each loader leaves the others' keys alone."""
    from training.config import load_stage1_config
    from training.env import load_env_config

    p = _write(tmp_path, "robot:\n  fall_pelvis_height_m: 0.4\n"
                         "training:\n  env:\n    episode_length_s: 4.0\n"
                         "  stage1:\n    ppo:\n      gamma: 0.9\n")  # fmt: skip
    assert load_config(p).robot.fall_pelvis_height_m == 0.4
    assert load_env_config(p).episode_length_s == 4.0
    assert load_stage1_config(p).ppo.gamma == 0.9
    assert load_env_config().episode_length_s == 10.0 and load_stage1_config().ppo.gamma == 0.99
    with pytest.raises(ConfigError, match="episode_length_s"):
        load_env_config(_write(tmp_path, "training:\n  env:\n    episode_length_s: -1.0\n"))
    with pytest.raises(ConfigError, match="training.env must be a mapping"):
        load_env_config(_write(tmp_path, "training:\n  env: 3\n"))


def test_removed_duplicates_are_refused_by_name(tmp_path):
    """Quantities defined once: the old second copies are unknown keys now."""
    for text, key in (("mocap:\n  crossing_plane_offset_m: 0.35\n", "crossing_plane_offset_m"),
                      ("mocap:\n  history_length: 5\n", "history_length"),
                      ("verification:\n  hit_window_half_ticks: 2\n", "hit_window_half_ticks")):
        with pytest.raises(ConfigError, match=f"unknown key\\(s\\) \\['{key}'\\]"):
            load_config(_write(tmp_path, text))
