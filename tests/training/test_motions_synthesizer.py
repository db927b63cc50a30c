"""Synthesized reference strokes: planted feet still, limits, balance, flight, hits, determinism.

The checks use forward kinematics (Drake, cross-checked against MuJoCo) and their own support
polygons (scipy ConvexHull of the sole contact points), not the synthesizer's constraint code.
Fresh synthesis runs on two short scripts only; the committed dataset is checked by loading it.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from hb_drake.models.drake_plant import foot_contact_points_F
from hb_drake.models.robot_table import FOOT_BODY_NAMES, JOINT_NAMES, robot_table
from training.augmentation import nominal_pitch_rad
from training.motions.clip import DEFAULT_DATASET_DIR, STROKE_LABELS, load_dataset, save_clip
from hb_drake.kinematics.racket_ik import body_keepout_spheres
from training.motions.forward_kinematics import (
    body_poses_C, clip_plant, com_C, foot_poses_C, racket_pose_C,
)  # fmt: skip
from training.motions.strokes import FootPlacement, Key, StrokeScript, default_scripts
from training.motions.synthesizer import synthesize_clip

SOLE_RADIUS_M = 0.01
G = 9.81


def _sole_points_C(p_F, R_F, foot):
    local = foot_contact_points_F()[FOOT_BODY_NAMES[foot]]
    return (R_F @ local.T).T + p_F


def check_clip_physical(clip, *, tol_m=1e-3):
    """Every physical property a reference clip must have, checked from FK."""
    table = robot_table()
    q = clip.joint_pos_rad
    assert np.all(q >= table.joint_lower_rad() - 1e-6)
    assert np.all(q <= table.joint_upper_rad() + 1e-6)
    v = np.abs(np.diff(q, axis=0)) * clip.fps
    assert np.all(v <= table.velocity_limits_radps()), (
        f"{clip.name}: {JOINT_NAMES[np.argmax(v.max(0) / table.velocity_limits_radps())]} too fast")
    assert clip.duration_s <= 10.0 and clip.hit_frames

    p_feet, R_feet = foot_poses_C(clip)
    planted = clip.foot_planted
    for f in (0, 1):
        for i in range(clip.num_frames):
            pts = _sole_points_C(p_feet[i, f], R_feet[i, f], f)
            assert pts[:, 2].min() >= SOLE_RADIUS_M - tol_m, f"{clip.name}: foot {f} in floor, {i}"
        # Contiguous planted runs: the foot pose does not change, sole flat on the floor.
        i = 0
        while i < clip.num_frames:
            if not planted[i, f]:
                i += 1
                continue
            j = i
            while j + 1 < clip.num_frames and planted[j + 1, f]:
                j += 1
            run_p, run_R = p_feet[i:j + 1, f], R_feet[i:j + 1, f]
            slide = np.max(np.linalg.norm(run_p - run_p[0], axis=1))
            assert slide < tol_m, f"{clip.name}: foot {f} slides {slide * 1e3:.2f} mm in {i}..{j}"
            rel = np.einsum("tji,jk->tik", run_R, run_R[0])
            ang = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
            assert ang.max() < 1e-3
            sole_z = np.array([_sole_points_C(run_p[k], run_R[k], f)[:, 2]
                               for k in range(len(run_p))])
            assert np.max(np.abs(sole_z - SOLE_RADIUS_M)) < tol_m  # flat on the floor
            i = j + 1

    com = com_C(clip)
    for i in range(clip.num_frames):
        feet = [f for f in (0, 1) if planted[i, f]]
        if not feet:
            continue
        pts = np.concatenate([_sole_points_C(p_feet[i, f], R_feet[i, f], f)[:, :2] for f in feet])
        hull = ConvexHull(pts)
        depth = -np.max(hull.equations[:, :2] @ com[i, :2] + hull.equations[:, 2])
        assert depth > 0.005, f"{clip.name}: CoM {depth * 1e3:.1f} mm inside the support at {i}"

    p_R, R_R = racket_pose_C(clip)
    # The racket centre stays >= 5 cm outside the body (all collision primitives but the
    # racket arm's: the shared keep-out spheres of hb_drake.kinematics.racket_ik).
    cp = clip_plant()
    spheres = body_keepout_spheres(cp.plant, cp.handles)
    bodies = sorted({b.name() for b, _, _ in spheres})
    p_B, R_B = body_poses_C(clip, [cp.plant.GetBodyByName(n, cp.handles.model_instance)
                                   for n in bodies])  # fmt: skip
    for b, p_local, r in spheres:
        j = bodies.index(b.name())
        centre = np.einsum("tij,j->ti", R_B[:, j], p_local) + p_B[:, j]
        clearance = np.linalg.norm(p_R - centre, axis=1) - r
        assert clearance.min() > 0.05 - tol_m, f"{clip.name}: racket in {b.name()}"
    for h, face in zip(clip.hit_frames, clip.hit_face):
        n = R_R[h, :, 2] * (1.0 if face == "+z" else -1.0)
        pitch = float(nominal_pitch_rad(p_R[h, 2]))
        want = np.array([np.cos(pitch), 0.0, np.sin(pitch)])
        assert np.degrees(np.arccos(n @ want)) <= 20.5, f"{clip.name}: hit face off at {h}"
        assert n[0] > np.cos(pitch + np.radians(20.5)) - 1e-9  # faces court-forward +x

    flight = ~planted.any(axis=1)
    if flight.any():
        idx = np.nonzero(flight)[0]
        assert np.all(np.diff(idx) == 1), "one flight phase per clip"
        a, b = idx[0] - 1, idx[-1] + 1  # take-off and landing frames
        z = com[a:b + 1, 2]
        acc = np.diff(z, 2) * clip.fps**2
        np.testing.assert_allclose(acc, -G, atol=0.05)  # free fall between take-off and landing
        assert clip.root_pos_C_m[idx, 2].max() > clip.root_pos_C_m[a, 2] + 0.05  # root rises
        for f in (0, 1):
            soles = np.array([_sole_points_C(p_feet[i, f], R_feet[i, f], f)[:, 2].min()
                              for i in idx])
            assert soles.min() >= SOLE_RADIUS_M - tol_m  # never into the floor
            assert soles.max() > SOLE_RADIUS_M + 0.05  # and clearly off the ground in flight
    return p_R


def _short_forehand() -> StrokeScript:
    ready = dict(racket_p_S_m=(0.25, -0.28, 1.0), racket_tol_m=0.05)
    return StrokeScript("test_forehand", "forehand", (
        Key(0.0, **ready),
        Key(0.3, racket_p_S_m=(-0.25, -0.45, 1.25), racket_tol_m=0.04,
            posture={"waist_yaw_joint": -0.5}),
        Key(0.44, racket_p_S_m=(0.35, -0.42, 1.15), face="+z", hit=True),
        Key(0.58, racket_p_S_m=(0.35, 0.15, 1.3), racket_tol_m=0.05,
            posture={"waist_yaw_joint": 0.45}),
        Key(0.9, **ready),
    ))  # fmt: skip


def _short_step() -> StrokeScript:
    ready = dict(racket_p_S_m=(0.25, -0.28, 1.0), racket_tol_m=0.05)
    out = FootPlacement(-0.03, -0.25)
    return StrokeScript("test_step", "footwork", (
        Key(0.0, **ready), Key(0.2, **ready), Key(0.5, right=out, **ready),
        Key(0.64, right=out, racket_p_S_m=(0.35, -0.5, 1.1), face="+z", hit=True),
        Key(0.8, right=out, **ready),
    ))  # fmt: skip


@pytest.fixture(scope="module")
def short_clips():
    return synthesize_clip(_short_forehand()), synthesize_clip(_short_step())


@pytest.mark.slow  # stroke synthesis by IK
def test_fresh_forehand_is_physical_and_hits_its_target(short_clips):
    clip, _ = short_clips
    assert clip.num_frames == 46 and clip.hit_frames == (22,) and clip.hit_face == ("+z",)
    assert clip.foot_planted.all()
    p_R = check_clip_physical(clip)
    # The hit key's racket box (+-1 cm around the scripted point, stance centre (-2, 0)).
    assert np.max(np.abs(p_R[22] - np.array([-1.65, -0.42, 1.15]))) <= 0.0101
    speed = np.linalg.norm(np.gradient(p_R, clip.dt_s, axis=0), axis=1)
    assert speed[22] > 2.0  # the racket sweeps through the hit, it does not stop there


@pytest.mark.slow  # stroke synthesis by IK
def test_fresh_step_swings_one_foot(short_clips):
    _, clip = short_clips
    check_clip_physical(clip)
    assert clip.foot_planted[:, 0].all()  # the left foot never leaves the floor
    swing = ~clip.foot_planted[:, 1]
    assert swing.sum() == 14  # frames strictly between the 0.2 s and 0.5 s keys
    p_feet, _ = foot_poses_C(clip)
    np.testing.assert_allclose(p_feet[-1, 1, :2], [-2.03, -0.25], atol=1e-4)
    assert p_feet[swing, 1, 2].max() > p_feet[0, 1, 2] + 0.03  # the swing foot lifts


@pytest.mark.slow  # stroke synthesis by IK
def test_synthesis_is_deterministic(short_clips, tmp_path):
    _, first = short_clips
    again = synthesize_clip(_short_step())
    np.testing.assert_array_equal(again.joint_pos_rad, first.joint_pos_rad)
    np.testing.assert_array_equal(again.root_quat_wxyz, first.root_quat_wxyz)
    a, b = save_clip(again, tmp_path / "a"), save_clip(first, tmp_path / "b")
    assert a.read_bytes() == b.read_bytes()


@pytest.fixture(scope="module")
def dataset():
    return load_dataset(DEFAULT_DATASET_DIR)


def test_committed_dataset_contents(dataset):
    assert len(dataset) >= 8
    assert {c.label for c in dataset} == set(STROKE_LABELS)
    assert sorted(c.name for c in dataset) == sorted(s.name for s in default_scripts())
    for c in dataset:
        assert c.fps == 50.0 and c.joint_names == JOINT_NAMES and c.foot_planted is not None
        assert len(c.hit_face) == len(c.hit_frames) >= 1
        assert c.hit_face == (("-z",) * len(c.hit_frames) if "backhand" in c.name
                              else ("+z",) * len(c.hit_frames))  # fmt: skip


def test_committed_clips_end_where_they_start(dataset):
    for c in dataset:
        np.testing.assert_array_equal(c.joint_pos_rad[-1], c.joint_pos_rad[0])
        np.testing.assert_array_equal(c.root_pos_C_m[-1], c.root_pos_C_m[0])


@pytest.mark.parametrize("keys, message", [
    ((Key(0.0), Key(0.31)), "frame grid"),
    ((Key(0.1), Key(0.3)), "start at 0 s"),
    ((Key(0.0), Key(0.2, left=None)), "one foot airborne"),
    ((Key(0.0), Key(0.2, left=None, right=None)), "take-off and landing"),
    ((Key(0.0), Key(0.2, right=FootPlacement(0.0, -0.3)),
      Key(0.4, right=FootPlacement(0.0, -0.3), copy_pose_of=0)),
     "feet differ"),
])  # fmt: skip
def test_bad_scripts_are_refused(keys, message):
    from training.motions.synthesizer import SynthesisError

    with pytest.raises(SynthesisError, match=message):
        synthesize_clip(StrokeScript("bad", "footwork", keys))


def test_committed_dataset_is_physical(dataset):
    for clip in dataset:
        check_clip_physical(clip)
    jumps = [c for c in dataset if c.label == "jump_smash"]
    assert jumps and all((~c.foot_planted.any(axis=1)).any() for c in jumps)


@pytest.mark.slow  # stroke synthesis by IK
def test_committed_clip_matches_the_synthesizer():
    """The committed files are what the code produces (regenerate with
    ``python -m training.motions synthesize --out training/data/reference_strokes``)."""
    script = next(s for s in default_scripts() if s.name == "forehand_drive")
    fresh = synthesize_clip(script)
    committed = load_dataset(DEFAULT_DATASET_DIR)
    stored = next(c for c in committed if c.name == "forehand_drive")
    np.testing.assert_allclose(fresh.joint_pos_rad, stored.joint_pos_rad, atol=1e-6)
    np.testing.assert_allclose(fresh.root_pos_C_m, stored.root_pos_C_m, atol=1e-6)


def test_racket_pose_matches_mujoco(dataset, mj_model):
    """Drake FK of the racket vs MuJoCo's on the same MJCF, over a whole clip."""
    import mujoco

    clip = next(c for c in dataset if c.label == "jump_smash")
    p_R, R_R = racket_pose_C(clip)
    data = mujoco.MjData(mj_model)
    base = mj_model.joint("floating_base_joint").qposadr[0]
    adr = [mj_model.joint(n).qposadr[0] for n in JOINT_NAMES]
    racket = mj_model.body("racket").id
    for i in range(0, clip.num_frames, 5):
        data.qpos[base:base + 3] = clip.root_pos_C_m[i]
        data.qpos[base + 3:base + 7] = clip.root_quat_wxyz[i]
        data.qpos[adr] = clip.joint_pos_rad[i]
        mujoco.mj_kinematics(mj_model, data)
        np.testing.assert_allclose(data.xpos[racket], p_R[i], atol=1e-6)
        np.testing.assert_allclose(data.xmat[racket].reshape(3, 3), R_R[i], atol=1e-6)
