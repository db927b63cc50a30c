"""The checkpoint format: round trip, NumPy inference against torch/rsl-rl, refusals."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch

from hb_drake.models import JOINT_NAMES
from hb_drake.policies.checkpoint import (
    CheckpointError, CheckpointMismatch, ExpectedCheckpoint, build_torch_mlp,
    load_policy_checkpoint, save_policy_checkpoint,
)  # fmt: skip
from hb_drake.policies.observation_terms import ObservationAssembler, obs_names


def _save(path, *, kind="low_level", in_groups=("z", "joint_pos_rel", "joint_vel", "last_action"),
          out_dim=29, activation="elu", out_act="identity", seed=0, **kw):  # fmt: skip
    names = obs_names(in_groups, 8)
    torch.manual_seed(seed)
    arch = {"input_dim": len(names), "output_dim": out_dim, "hidden_dims": [32, 16],
            "activation": activation, "output_activation": out_act}  # fmt: skip
    net = build_torch_mlp(arch)
    rng = np.random.default_rng(seed)
    args = dict(kind=kind, network=net, arch=arch, obs_names=names,
                obs_mean=rng.normal(size=len(names)), obs_std=rng.uniform(0.5, 2, len(names)),
                action_scale=0.25, action_offset=np.zeros(out_dim), joint_names=JOINT_NAMES,
                policy_rate_hz=50.0, physics_rate_hz=1000.0, latent_dim=8,
                extra={"note": "test"})  # fmt: skip
    args.update(kw)
    save_policy_checkpoint(path, **args)
    return net, args


def test_round_trip_and_inference_matches_torch(tmp_path):
    p = tmp_path / "ll.npz"
    net, args = _save(p)
    ck = load_policy_checkpoint(p, expected=ExpectedCheckpoint(kind="low_level",
                                                               joint_names=JOINT_NAMES))
    assert ck.kind == "low_level" and ck.joint_names == JOINT_NAMES and ck.latent_dim == 8
    assert ck.extra == {"note": "test"} and ck.policy_rate_hz == 50.0
    obs = np.random.default_rng(1).normal(size=(4, ck.arch.input_dim))
    with torch.no_grad():
        x = (torch.as_tensor(obs) - torch.as_tensor(args["obs_mean"])) / torch.as_tensor(
            args["obs_std"])
        ref = net.double()(x).numpy()
    a, cmd = ck.act(obs)
    np.testing.assert_allclose(a, ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(cmd, 0.25 * ref, rtol=1e-10, atol=1e-12)
    # no temporary file left behind by the atomic write
    assert [f.name for f in tmp_path.iterdir()] == ["ll.npz"]


@pytest.mark.parametrize("act", ["elu", "relu", "tanh", "selu", "gelu", "swish", "mish",
                                 "softplus", "sigmoid", "lrelu"])
def test_activations_match_rsl_rl_mlp(tmp_path, act):
    from rsl_rl.modules import MLP

    torch.manual_seed(3)
    mlp = MLP(12, 8, [16, 16], activation=act, last_activation="tanh").double()
    names = [f"planner_obs/{i}" for i in range(12)]
    p = tmp_path / "pl.npz"
    save_policy_checkpoint(p, kind="planner", network=mlp, arch={
        "input_dim": 12, "output_dim": 8, "hidden_dims": [16, 16], "activation": act,
        "output_activation": "tanh"}, obs_names=names, obs_mean=0.0, obs_std=1.0,
        action_scale=1.0, action_offset=0.0, joint_names=JOINT_NAMES, policy_rate_hz=50,
        physics_rate_hz=1000, latent_dim=8)  # fmt: skip
    ck = load_policy_checkpoint(p)
    x = np.random.default_rng(0).normal(size=(5, 12)) * 3
    with torch.no_grad():
        ref = mlp(torch.as_tensor(x)).numpy()
    np.testing.assert_allclose(ck.raw_action(x), ref, rtol=1e-9, atol=1e-10)


def test_mismatch_lists_every_difference(tmp_path):
    p = tmp_path / "ll.npz"
    _save(p, policy_rate_hz=100.0)
    swapped = list(JOINT_NAMES)
    swapped[3], swapped[4] = swapped[4], swapped[3]
    with pytest.raises(CheckpointMismatch) as e:
        load_policy_checkpoint(p, expected={"kind": "planner", "joint_names": swapped,
                                            "policy_rate_hz": 50.0, "physics_rate_hz": 1000.0,
                                            "input_dim": 10})  # fmt: skip
    msg = str(e.value)
    assert "kind: checkpoint is 'low_level', runtime needs 'planner'" in msg
    assert "policy_rate_hz: checkpoint 100.0 Hz, runtime 50.0 Hz" in msg
    assert "joint order differs" in msg and "first difference at index 3" in msg
    assert "input_dim" in msg and "physics_rate_hz" not in msg
    assert len(e.value.differences) == 4


def test_obs_layout_mismatch_names_missing_terms(tmp_path):
    p = tmp_path / "ll.npz"
    _save(p, in_groups=("z", "joint_pos", "joint_vel", "last_action"))
    want = obs_names(("z", "joint_pos_rel", "joint_vel", "last_action"), 8)
    with pytest.raises(CheckpointMismatch, match="observation layout differs.*joint_pos_rel/"):
        load_policy_checkpoint(p, expected={"obs_names": want})


def test_bad_files_are_refused(tmp_path):
    with pytest.raises(CheckpointError, match="not found"):
        load_policy_checkpoint(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(CheckpointError, match="not an hb_drake policy checkpoint"):
        load_policy_checkpoint(junk)
    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(CheckpointError, match="no meta.json"):
        load_policy_checkpoint(other)


def test_future_version_refused(tmp_path):
    import json
    import zipfile

    p = tmp_path / "ll.npz"
    _save(p)
    with np.load(p) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(str(data["meta.json"]))
    meta["format_version"] = 99
    data["meta.json"] = np.array(json.dumps(meta))
    np.savez(p, **data)
    assert zipfile.is_zipfile(p)
    with pytest.raises(CheckpointMismatch, match="format_version: checkpoint 99"):
        load_policy_checkpoint(p)


def test_inconsistent_checkpoints_refused_at_save(tmp_path):
    with pytest.raises(CheckpointError, match="obs_std must be > 0"):
        _save(tmp_path / "a.npz", obs_std=np.zeros(8 + 29 * 3))
    with pytest.raises(CheckpointError, match="obs_names has"):
        _save(tmp_path / "b.npz", obs_names=["z/0"])
    with pytest.raises(CheckpointError, match="output_dim 29 != latent_dim"):
        _save(tmp_path / "c.npz", kind="planner")
    with pytest.raises(CheckpointError, match="shape"):
        _save(tmp_path / "d.npz", arch={"input_dim": 8 + 87, "output_dim": 29,
                                        "hidden_dims": [32, 17]})  # fmt: skip
    assert not any(tmp_path.iterdir())


def test_failed_write_keeps_old_file(tmp_path, monkeypatch):
    p = tmp_path / "ll.npz"
    _save(p, seed=0)
    before = p.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        _save(p, seed=1)
    assert p.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["ll.npz"]


def test_assembler_orders_by_name_and_refuses_unknown():
    names = ["joint_vel/left_knee_joint", "z/2", "projected_gravity_B/z"]
    asm = ObservationAssembler(names, 8)
    jv = np.arange(29.0)
    out = asm.assemble({"joint_vel": jv, "z": np.array([0, 1, 2, 3, 4, 5, 6, 7.0]),
                        "projected_gravity_B": np.array([0.1, 0.2, -0.9])})  # fmt: skip
    np.testing.assert_array_equal(out, [JOINT_NAMES.index("left_knee_joint"), 2.0, -0.9])
    with pytest.raises(ValueError, match="not in the vocabulary"):
        ObservationAssembler(["joint_vel/no_such_joint"])


def _rewrite_meta(p, **changes):
    import json

    with np.load(p) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(str(data["meta.json"]))
    for k, v in changes.items():
        if v is None:
            meta.pop(k, None)
        else:
            meta[k] = v
    data["meta.json"] = np.array(json.dumps(meta))
    np.savez(p, **data)


def test_method_is_recorded_and_must_fit_the_kind(tmp_path):
    p = tmp_path / "jp.npz"
    _save(p, kind="joint_policy", in_groups=("planner_obs", "joint_vel", "last_action"),
          latent_dim=0, method="amp")  # fmt: skip
    ck = load_policy_checkpoint(p)
    assert ck.kind == "joint_policy" and ck.method == "amp" and ck.format_version == 2
    _save(tmp_path / "ll.npz")
    assert load_policy_checkpoint(tmp_path / "ll.npz").method == ""
    with pytest.raises(CheckpointError, match=r"method 'amp' exports kinds \('joint_policy',\), "
                                              r"not 'low_level'"):
        _save(tmp_path / "bad.npz", method="amp")
    with pytest.raises(CheckpointError, match="method 'ppo' is not one of"):
        _save(tmp_path / "bad.npz", method="ppo")
    with pytest.raises(CheckpointError, match="joint_policy: latent_dim must be 0"):
        _save(tmp_path / "bad.npz", kind="joint_policy", in_groups=("joint_vel",))
    # a corrupted method in the file is refused on load, naming it
    _rewrite_meta(p, method="direct-ppo", kind="low_level")
    with pytest.raises(CheckpointError, match="method 'direct-ppo' exports kinds"):
        load_policy_checkpoint(p)


def test_version_1_files_read_their_method_from_extra(tmp_path):
    p = tmp_path / "ll.npz"
    _save(p, extra={"method": "planner"})
    _rewrite_meta(p, format_version=1, method=None)
    ck = load_policy_checkpoint(p)
    assert ck.format_version == 1 and ck.method == "planner"
    _save(p)
    _rewrite_meta(p, method=None)  # version 2 must say its method
    with pytest.raises(CheckpointError, match="lacks entry 'method'"):
        load_policy_checkpoint(p)
