"""Stage 1 task: track reference strokes, and hit a randomized target inside each hit window.

One world plays one clip from a (seeded) random start frame; the reference frame advances one
per policy tick (clips are at the policy rate). At reference frame f of clip c:

  - outside the hit windows W = [t* - h, t* + h] the reward is the tracking reward, inside it
    the target reward (racket position, velocity, face direction against the hit target), plus
    the regularization penalties always (``training.rewards.composition``);
  - the hit target of the next hit t* is drawn by ``training.augmentation.sample_hit_targets``
    around the reference racket position at t*, afresh for every hit window (at reset, and as
    soon as the previous window has passed);
  - the episode terminates when the robot falls (pelvis low, tilted away from the reference)
    or leaves the reference (pelvis height or a body's anchor-relative position off by more
    than the configured bound), and times out where its clip ends.

Observation groups (rsl-rl TensorDict keys; rsl-rl's names "policy" and "critic"):

  - "policy": the robot context [s, a_{t-1}] (with seeded observation noise on s), in the
    vocabulary of
    ``hb_drake.policies.observation_terms`` (:data:`CONTEXT_GROUPS`), so the exported
    low-level policy's inputs are exactly what the Drake ``LowLevelPolicy`` assembles;
  - "skill": what only the skill encoder sees: upcoming reference frames (joint angles, root
    position and orientation relative to the robot's heading frame) and the hit target
    (position, velocity, face normal relative to the robot, face sign, time-to-hit);
  - "critic": privileged extras for the critic (pelvis height, heading-frame velocity, each
    tracked body's anchor-relative position error, hit-window flag, clip phase).

The actor is ``training.networks.SkillActorModel`` on ["skill", "policy"] with the encoder
reading "skill" (+ context); the critic reads ["skill", "policy", "critic"].
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hb_drake.models import JOINT_NAMES, robot_table
from hb_drake.policies.observation_terms import obs_names as vocabulary_names
from training.augmentation import sample_hit_targets
from training.config.stage1_schema import TARGET_TERMS, TRACKING_TERMS, Stage1Config
from training.motions.clip import DEFAULT_DATASET_DIR, MotionClip, load_dataset
from training.rewards import composition, regularization, target, tracking
from training.rewards.rotations import (
    gravity_in_frame,
    quat_conjugate,
    quat_multiply,
    quat_rotate,
    quat_rotate_inverse,
)
from training.tasks.stage1_reference import NO_HIT, ReferenceMotions, build_reference

CONTEXT_GROUPS = ("base_lin_vel_B", "base_ang_vel_B", "projected_gravity_B", "joint_pos_rel",
                  "joint_vel", "last_action")  # fmt: skip
ACTOR_GROUPS = ("skill", "policy")
CRITIC_GROUPS = ("skill", "policy", "critic")
# Frames an episode must still have ahead of its start (a start at the very end would time
# out at once and teach nothing).
MIN_FRAMES_AHEAD = 10


def select_clips(cfg: Stage1Config) -> list[MotionClip]:
    """The clips named in ``cfg.task.clips`` (all of the dataset when empty), in that order."""
    directory = Path(cfg.task.dataset_dir) if cfg.task.dataset_dir else DEFAULT_DATASET_DIR
    clips = load_dataset(directory)
    if not cfg.task.clips:
        return clips
    by_name = {c.name: c for c in clips}
    missing = [n for n in cfg.task.clips if n not in by_name]
    if missing:
        raise ValueError(f"clips {missing} are not in {directory}; available: {sorted(by_name)}")
    return [by_name[n] for n in cfg.task.clips]


def action_scale_rad(factor: float, min_rad: float = 0.0) -> np.ndarray:
    """Per-joint action scale (rad per unit action): factor * effort / kp (mjlab convention),
    at least ``min_rad``."""
    t = robot_table()
    return np.maximum(factor * t.effort_limits_Nm() / t.kp_Nm_per_rad(), min_rad)


def action_offset_rad(pose: str, clips: Sequence[MotionClip]) -> np.ndarray:
    """The joint targets of action 0: the home posture or the clips' mean pose (all frames)."""
    if pose == "home":
        return robot_table().home_q_rad()
    if pose == "clip_mean":
        return np.concatenate([c.joint_pos_rad for c in clips]).mean(axis=0)
    raise ValueError(f"unknown action_offset_pose {pose!r}")


def _heading_quat(q_W: np.ndarray) -> np.ndarray:
    return tracking.heading_frame(q_W)


def _rot6(q: np.ndarray) -> np.ndarray:
    """First two columns of R(q), (N, 6): a continuous orientation encoding."""
    n = q.shape[0]
    ex = quat_rotate(q, np.tile([1.0, 0.0, 0.0], (n, 1)))
    ey = quat_rotate(q, np.tile([0.0, 1.0, 0.0], (n, 1)))
    return np.concatenate([ex, ey], axis=1)


class Stage1Task:
    """The Stage 1 task (``training.env.task.Task`` protocol) on ``BatchedWorlds``.

    Args:
        cfg: the Stage 1 configuration.
        worlds: the batched worlds; the task tracks their sensed bodies (the env config's
            ``tracked_bodies``), ends episodes at its ``episode_length_s`` and takes the fall
            height (``robot.fall_pelvis_height_m``) and the hit window
            (``skill.hit_window_half_ticks``) from their runtime config.
        clips: the reference clips (``select_clips(cfg)`` when None).
    """

    def __init__(self, cfg: Stage1Config, worlds, clips: list[MotionClip] | None = None):
        self.cfg = cfg
        tcfg = cfg.task
        self.num_worlds = n = worlds.num_worlds
        self.num_actions = len(JOINT_NAMES)
        self.policy_rate_hz = 1.0 / worlds.policy_dt_s
        self.physics_rate_hz = 1.0 / worlds.dt_s
        clips = clips if clips is not None else select_clips(cfg)
        self.ref: ReferenceMotions = build_reference(worlds.env_model, clips,
                                                     self.policy_rate_hz)  # fmt: skip
        self.body_names = tuple(worlds.body_names)
        if tcfg.anchor_body not in self.body_names:
            raise ValueError(f"task.anchor_body {tcfg.anchor_body!r} is not a tracked body "
                             f"({self.body_names})")  # fmt: skip
        self.anchor = self.body_names.index(tcfg.anchor_body)
        self.racket = self.ref.racket_index
        pairs = cfg.rewards.regularization.pairs()
        unknown = sorted({b for a, b2, _ in pairs for b in (a, b2)} - set(self.body_names))
        if unknown:
            raise ValueError(f"self_collision_pairs name bodies {unknown} that are not tracked "
                             f"({self.body_names})")  # fmt: skip
        self.pair_a = np.array([self.body_names.index(a) for a, _, _ in pairs], dtype=int)
        self.pair_b = np.array([self.body_names.index(b) for _, b, _ in pairs], dtype=int)
        self.pair_min_m = np.array([d for _, _, d in pairs])
        table = robot_table()
        self.home_q = table.home_q_rad()
        self.q_lower = table.joint_lower_rad()
        self.q_upper = table.joint_upper_rad()
        self.action_scale = action_scale_rad(tcfg.action_scale_factor, tcfg.action_scale_min_rad)
        # Action 0 <-> this pose; exported as the checkpoint's action_offset.
        self.action_offset = action_offset_rad(tcfg.action_offset_pose, clips)
        self.lookahead = np.asarray(tcfg.reference_lookahead_ticks, dtype=int)
        self.half_width = worlds.cfg.skill.hit_window_half_ticks
        self.fall_height_m = worlds.cfg.robot.fall_pelvis_height_m
        rw = cfg.rewards
        self.track_weights = {k: getattr(rw.tracking, k).weight for k in TRACKING_TERMS}
        self.track_sigmas = {k: getattr(rw.tracking, k).sigma for k in TRACKING_TERMS}
        self.target_weights = {k: getattr(rw.target, k).weight for k in TARGET_TERMS}
        self.target_sigmas = {k: getattr(rw.target, k).sigma for k in TARGET_TERMS}
        reg = rw.regularization
        self.reg_weights = {"action_rate": reg.action_rate, "joint_limits": reg.joint_limits,
                            "self_collision": reg.self_collision,
                            "rapid_stepping": reg.rapid_stepping}  # fmt: skip
        # Per-world buffers.
        self.clip = np.zeros(n, dtype=int)
        self.frame = np.zeros(n, dtype=int)
        self.actions = np.zeros((n, self.num_actions))
        self.prev_actions = np.zeros((n, self.num_actions))
        self.air_time_s = np.zeros((n, len(worlds.env_cfg.foot_bodies)))
        self.target_hit = np.full(n, -2, dtype=int)  # which hit slot the target belongs to
        self.target_p = np.zeros((n, 3))
        self.target_v = np.zeros((n, 3))
        self.target_n = np.tile([0.0, 0.0, 1.0], (n, 1))
        noise = tcfg.obs_noise
        widths = {"base_lin_vel_B": 3, "base_ang_vel_B": 3, "projected_gravity_B": 3,
                  "joint_pos_rel": 29, "joint_vel": 29, "last_action": 29}  # fmt: skip
        self._noise_std = np.concatenate([np.full(widths[g], getattr(noise, g, 0.0))
                                          for g in CONTEXT_GROUPS])  # fmt: skip
        self.last_raw: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------------------------------
    # names (for export: the exact layout of every group)
    def observation_names(self) -> dict[str, list[str]]:
        """Element names of the "skill" and "policy" groups (in column order)."""
        skill = []
        for k in self.lookahead:
            skill += [f"ref_joint_pos_t+{k}/{j}" for j in JOINT_NAMES]
            skill += [f"ref_root_pos_H_t+{k}/{e}" for e in "xyz"]
            skill += [f"ref_root_rot6_H_t+{k}/{i}" for i in range(6)]
        skill += [f"target_pos_H/{e}" for e in "xyz"] + [f"target_vel_H/{e}" for e in "xyz"]
        skill += [f"target_normal_H/{e}" for e in "xyz"]
        skill += ["target_face_sign/0", "time_to_hit_s/0"]
        return {"skill": skill, "policy": vocabulary_names(CONTEXT_GROUPS)}

    # ------------------------------------------------------------------------------------------
    # the Task protocol
    def action_to_targets(self, actions: np.ndarray) -> np.ndarray:
        actions = np.asarray(actions, dtype=float)
        self.prev_actions[:] = self.actions
        self.actions[:] = actions
        self.frame += 1  # the state after this step is the next reference frame's
        return self.action_offset + self.action_scale * actions

    def reset(self, worlds, ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        ids = np.atleast_1d(np.asarray(ids, dtype=int))
        if ids.size == 0:
            return
        ref = self.ref
        for i in ids:
            rng = rngs[i]
            c = int(rng.integers(ref.num_clips))
            last_start = max(int(ref.num_frames[c]) - 1 - MIN_FRAMES_AHEAD, 0)
            f = int(rng.integers(last_start + 1)) if self.cfg.task.random_start_phase else 0
            self.clip[i], self.frame[i] = c, f
        worlds.reset(ids, ref.qpos[self.clip[ids], self.frame[ids]],
                     ref.qvel[self.clip[ids], self.frame[ids]])  # fmt: skip
        self.actions[ids] = 0.0
        self.prev_actions[ids] = 0.0
        self.air_time_s[ids] = 0.0
        self.target_hit[ids] = -2
        self._refresh_targets(ids, rngs)

    def observations(self, worlds) -> dict[str, np.ndarray]:
        self._refresh_targets(np.arange(self.num_worlds), worlds.rngs)
        context = self._context_obs(worlds)
        if np.any(self._noise_std > 0.0):
            context = context + worlds.noise((context.shape[1],), self._noise_std)
        return {"skill": self._skill_obs(worlds), "policy": context,
                "critic": self._privileged_obs(worlds)}  # fmt: skip

    def rewards(self, worlds) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        w = worlds
        ref, c, f = self.ref, self.clip, self._ref_frame()
        sig = self.track_sigmas
        a = self.anchor
        q_a, p_a = w.body_quat_wxyz[:, a], w.body_pos_m[:, a]
        rq_a, rp_a = ref.body_quat[c, f, a], ref.body_pos[c, f, a]
        track = {
            "root_pos": tracking.root_position(p_a, rp_a, sig["root_pos"]),
            "root_ori": tracking.root_orientation(q_a, rq_a, sig["root_ori"]),
            "root_lin_vel": tracking.root_linear_velocity(w.body_linvel_mps[:, a],
                                                          ref.body_lin_vel[c, f, a],
                                                          sig["root_lin_vel"]),
            "joint_pos": tracking.joint_position(w.joint_pos_rad, ref.joint_pos[c, f],
                                                 sig["joint_pos"]),
            "body_pos": tracking.body_relative_position(w.body_pos_m, p_a, q_a,
                                                        ref.body_pos[c, f], rp_a, rq_a,
                                                        sig["body_pos"]),
            "body_ori": tracking.body_relative_orientation(w.body_quat_wxyz, q_a,
                                                           ref.body_quat[c, f], rq_a,
                                                           sig["body_ori"]),
            "body_lin_vel": tracking.body_linear_velocity(w.body_linvel_mps, q_a,
                                                          ref.body_lin_vel[c, f], rq_a,
                                                          sig["body_lin_vel"]),
            "body_ang_vel": tracking.body_angular_velocity(w.body_angvel_radps, q_a,
                                                           ref.body_ang_vel[c, f], rq_a,
                                                           sig["body_ang_vel"]),
        }  # fmt: skip
        ts = self.target_sigmas
        sign = self._target_face_sign()
        tgt = {
            "racket_pos": target.racket_position(w.racket_pos_m, self.target_p, ts["racket_pos"]),
            "racket_vel": target.racket_velocity(w.racket_linvel_mps, self.target_v,
                                                 ts["racket_vel"]),
            "racket_face": target.racket_face(w.racket_quat_wxyz, sign, self.target_n,
                                              ts["racket_face"]),
        }  # fmt: skip
        rcfg = self.cfg.rewards.regularization
        self.air_time_s, touchdown, landed = regularization.advance_air_time(
            self.air_time_s, w.foot_contact, w.policy_dt_s)
        pos = w.body_pos_m
        reg = {
            "action_rate": regularization.action_rate(self.actions, self.prev_actions),
            "joint_limits": regularization.joint_limits(w.joint_pos_rad, self.q_lower,
                                                        self.q_upper,
                                                        rcfg.joint_limit_soft_fraction),
            "self_collision": regularization.self_collision_proxy(
                pos[:, self.pair_a], pos[:, self.pair_b], self.pair_min_m),
            "rapid_stepping": regularization.rapid_stepping(touchdown, landed,
                                                            rcfg.min_air_time_s),
        }  # fmt: skip
        in_w = self.in_hit_window()
        total, parts = composition.compose_reward(track, tgt, reg, in_w, self.track_weights,
                                                  self.target_weights, self.reg_weights,
                                                  rcfg.scale)  # fmt: skip
        # Unweighted, ungated values (tracking quality everywhere), for evaluation and tests.
        self.last_raw = {**{f"track/{k}": v for k, v in track.items()},
                         **{f"target/{k}": v for k, v in tgt.items()},
                         **{f"reg/{k}": v for k, v in reg.items()}, "in_window": in_w}
        self.last_raw["r_track"] = composition.weighted_sum(track, self.track_weights)
        return total, parts

    def terminations(self, worlds) -> tuple[np.ndarray, np.ndarray]:
        w, ref, c, f = worlds, self.ref, self.clip, self._ref_frame()
        term = self.cfg.task.terminations
        a = self.anchor
        z = w.body_pos_m[:, a, 2]
        fell = z < self.fall_height_m
        height_off = np.abs(z - ref.body_pos[c, f, a, 2]) > term.max_anchor_height_error_m
        up = quat_rotate(w.body_quat_wxyz[:, a], np.tile([0.0, 0.0, 1.0], (self.num_worlds, 1)))
        up_ref = quat_rotate(ref.body_quat[c, f, a], np.tile([0.0, 0.0, 1.0],
                                                             (self.num_worlds, 1)))  # fmt: skip
        tilt = np.arccos(np.clip(np.sum(up * up_ref, axis=1), -1.0, 1.0)) > term.max_tilt_rad
        rel = tracking.in_heading_frame(w.body_pos_m - w.body_pos_m[:, a:a + 1],
                                        w.body_quat_wxyz[:, a])  # fmt: skip
        rel_ref = tracking.in_heading_frame(ref.body_pos[c, f] - ref.body_pos[c, f, a][:, None],
                                            ref.body_quat[c, f, a])  # fmt: skip
        body_err = np.max(np.linalg.norm(rel - rel_ref, axis=-1), axis=1)
        body_off = body_err > term.max_body_pos_error_m
        terminated = fell | height_off | tilt | body_off
        time_out = self.frame >= ref.num_frames[c] - 1
        return terminated, time_out & ~terminated

    # ------------------------------------------------------------------------------------------
    # pieces
    def _ref_frame(self) -> np.ndarray:
        """(N,) the current reference frame (held at the clip's last frame)."""
        return np.minimum(self.frame, self.ref.num_frames[self.clip] - 1)

    def _lookahead_frames(self) -> np.ndarray:
        """(N, L) the upcoming reference frames the encoder sees (held at the last frame)."""
        last = self.ref.num_frames[self.clip] - 1
        return np.minimum(self.frame[:, None] + self.lookahead[None, :], last[:, None])

    def in_hit_window(self) -> np.ndarray:
        """(N,) whether each world's current reference frame lies in a hit window."""
        return composition.hit_window_mask(self.frame, self.ref.hit_frames[self.clip],
                                           self.half_width)  # fmt: skip

    def _next_hit_slot(self) -> np.ndarray:
        """Index (N,) of the first hit whose window has not passed yet (-1: none left)."""
        hits = self.ref.hit_frames[self.clip]
        open_ = (hits != NO_HIT) & (hits + self.half_width >= self.frame[:, None])
        return np.where(open_.any(axis=1), np.argmax(open_, axis=1), -1)

    def _target_face_sign(self) -> np.ndarray:
        slot = np.maximum(self.target_hit, 0)
        return self.ref.hit_face_sign[self.clip, slot]

    def _refresh_targets(self, ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Draw a fresh target for worlds whose next hit changed (a new hit window ahead)."""
        slot = self._next_hit_slot()[ids]
        stale = ids[slot != self.target_hit[ids]]
        if stale.size == 0:
            return
        slot = self._next_hit_slot()[stale]
        self.target_hit[stale] = slot
        has = stale[slot >= 0]
        none = stale[slot < 0]
        if has.size:
            s = self.target_hit[has]
            t_star = self.ref.hit_frames[self.clip[has], s]
            p_ref = self.ref.body_pos[self.clip[has], t_star, self.racket]
            # One world's draw from its own generator: results do not depend on N.
            for row, i in enumerate(has):
                ht = sample_hit_targets(rngs[i], p_ref[row:row + 1], self.cfg.task.target_scale)
                self.target_p[i] = ht.position_C_m[0]
                self.target_v[i] = ht.velocity_C_mps[0]
                self.target_n[i] = ht.face_normal_C[0]
        if none.size:
            self.target_p[none] = 0.0
            self.target_v[none] = 0.0
            self.target_n[none] = (0.0, 0.0, 1.0)

    def time_to_hit_s(self) -> np.ndarray:
        """(N,) time to the current target's hit frame, saturated at the horizon."""
        horizon = self.cfg.task.time_to_hit_horizon_s
        slot = self.target_hit
        t_star = self.ref.hit_frames[self.clip, np.maximum(slot, 0)]
        tth = (t_star - self.frame) / self.ref.fps
        return np.where(slot >= 0, np.minimum(tth, horizon), horizon)

    def _skill_obs(self, w) -> np.ndarray:
        ref, c = self.ref, self.clip
        q_a, p_a = w.body_quat_wxyz[:, self.anchor], w.body_pos_m[:, self.anchor]
        q_H = _heading_quat(q_a)
        q_H_inv = quat_conjugate(q_H)
        parts = []
        frames = self._lookahead_frames()
        for j in range(self.lookahead.size):
            f = frames[:, j]
            parts.append(ref.joint_pos[c, f])
            parts.append(quat_rotate_inverse(q_H, ref.body_pos[c, f, self.anchor] - p_a))
            parts.append(_rot6(quat_multiply(q_H_inv, ref.body_quat[c, f, self.anchor])))
        has = (self.target_hit >= 0)[:, None]
        parts.append(np.where(has, quat_rotate_inverse(q_H, self.target_p - p_a), 0.0))
        parts.append(np.where(has, quat_rotate_inverse(q_H, self.target_v), 0.0))
        parts.append(np.where(has, quat_rotate_inverse(q_H, self.target_n), 0.0))
        parts.append(np.where(has, self._target_face_sign()[:, None], 0.0))
        parts.append(self.time_to_hit_s()[:, None])
        return np.concatenate(parts, axis=1)

    def _context_obs(self, w) -> np.ndarray:
        q = w.root_quat_wxyz
        return np.concatenate([
            quat_rotate_inverse(q, w.root_linvel_mps), quat_rotate_inverse(q, w.root_angvel_radps),
            gravity_in_frame(q), w.joint_pos_rad - self.home_q, w.joint_vel_radps, self.actions,
        ], axis=1)  # fmt: skip

    def _privileged_obs(self, w) -> np.ndarray:
        ref, c, f, a = self.ref, self.clip, self._ref_frame(), self.anchor
        q_a = w.body_quat_wxyz[:, a]
        rel = tracking.in_heading_frame(w.body_pos_m - w.body_pos_m[:, a:a + 1], q_a)
        rel_ref = tracking.in_heading_frame(ref.body_pos[c, f] - ref.body_pos[c, f, a][:, None],
                                            ref.body_quat[c, f, a])  # fmt: skip
        v_H = quat_rotate_inverse(_heading_quat(q_a), w.root_linvel_mps)
        phase = self.frame / np.maximum(ref.num_frames[c] - 1, 1)
        return np.concatenate([w.body_pos_m[:, a, 2:3], v_H,
                               (rel - rel_ref).reshape(self.num_worlds, -1),
                               self.in_hit_window()[:, None].astype(float), phase[:, None]],
                              axis=1)  # fmt: skip


