"""Stage 2 task: the planner returns serves through the frozen Stage 1 low-level policy.

Every 20 ms (50 Hz) the planner's action is a latent z (clipped to [-1, 1]^8) that the frozen
low-level policy (``training.networks.frozen_low_level``) turns, with the robot context
[s, a_{t-1}], into joint targets; no skill encoder, no reference motion. The baselines run the
same task with joint-space actions (``action_mode="joint"``: targets = offset + scale * a, the
low-level's own action map).

Observation groups (rsl-rl TensorDict keys):

  - "planner": the runtime's ``planner_observation`` (35) from the mocap view
    (``training.tasks.stage2_mocap``: 120 Hz frames, 1 mm noise, dropouts): the last 5 shuttle
    positions in the court frame C and in the robot's yaw frame, base position, heading;
  - "policy": the robot state s (``PLANNER_STATE_GROUPS``, with Stage 1's observation noise);
  - "last_action": the previous joint-space raw action (29);
  - "critic": privileged terms: the true shuttle state and k, racket state, the serve's aim;
  - "style": s clean (the discriminator's s~ in Stage 3); "amp": AMP's state features.

Episodes: the env's ``episode_length_s`` (10 s) with serves every 1.5-2.0 s from the serve machine's
distribution (the worlds' serve schedule, ``sample_serves``); terminated on a fall (pelvis low
(``robot.fall_pelvis_height_m``) or tilted).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hb_drake.models import JOINT_NAMES, robot_table
from hb_drake.policies.observation_terms import obs_names as vocabulary_names
from hb_drake.policies.observation_terms import planner_observation as _planner_observation
from training.config.stage2_schema import Stage2Config
from training.tasks import stage2_rewards as R
from training.tasks.stage2_features import amp_features, privileged_features
from training.tasks.stage2_mocap import MocapView, TrackedShuttleBatch
from training.tasks.stage2_terms import PLANNER_STATE_GROUPS, robot_state_groups
from training.rewards import regularization
from training.rewards.rotations import yaw_of

LATENT_DIM = 8


def planner_observation(history_C_m, base_C_m, base_yaw_rad) -> np.ndarray:
    """The runtime's planner observation (one definition, imported from the Drake side)."""
    return _planner_observation(history_C_m, base_C_m, base_yaw_rad)


class Stage2Task:
    """The Stage 2 task (``training.env.task.Task`` protocol).

    Args:
        cfg: the Stage 2 configuration.
        worlds: ``BatchedWorlds`` with serves enabled (:func:`make_stage2_env` builds them).
        low_level: a ``FrozenLowLevel`` (required for ``action_mode="latent"``).
        action_mode: "latent" (the planner: z -> frozen low level) or "joint" (baselines).
        action_scale, action_offset: the joint action map (29,) for "joint" (default: the
            low-level's).
    """

    def __init__(self, cfg: Stage2Config, worlds, low_level=None, action_mode: str = "latent",
                 action_scale=None, action_offset=None):  # fmt: skip
        if action_mode not in ("latent", "joint"):
            raise ValueError(f"action_mode must be 'latent' or 'joint', got {action_mode!r}")
        if action_mode == "latent" and low_level is None:
            raise ValueError("the planner needs a frozen low-level policy")
        if not worlds.env_cfg.serves_enabled:
            raise ValueError("Stage 2 needs serves: env config serves_enabled is false")
        self.cfg, self.mode, self.low_level = cfg, action_mode, low_level
        self.num_worlds = n = worlds.num_worlds
        self.num_actions = LATENT_DIM if action_mode == "latent" else len(JOINT_NAMES)
        self.policy_rate_hz = 1.0 / worlds.policy_dt_s
        self.physics_rate_hz = 1.0 / worlds.dt_s
        scale = (action_scale if action_scale is not None
                 else getattr(low_level, "action_scale", None))  # fmt: skip
        offset = (action_offset if action_offset is not None
                  else getattr(low_level, "action_offset", None))  # fmt: skip
        if scale is None or offset is None:
            raise ValueError("joint actions need action_scale and action_offset")
        self.action_scale = np.asarray(scale, dtype=float)
        self.action_offset = np.asarray(offset, dtype=float)
        table = robot_table()
        self.home_q = table.home_q_rad()
        self.q_lower, self.q_upper = table.joint_lower_rad(), table.joint_upper_rad()
        rw = cfg.rewards.regularization
        pairs = rw.pairs()
        self.pair_a = np.array([worlds.body_index(a) for a, _, _ in pairs], dtype=int)
        self.pair_b = np.array([worlds.body_index(b) for _, b, _ in pairs], dtype=int)
        self.pair_min_m = np.array([d for _, _, d in pairs])
        m = worlds.cfg.mocap
        p_drop = (m.dropout_probability if cfg.task.mocap_dropout_probability < 0
                  else cfg.task.mocap_dropout_probability)  # fmt: skip
        self.mocap = MocapView(n, rate_hz=m.rate_hz, noise_std_m=m.noise_std_m,
                               dropout_probability=p_drop, physics_dt_s=worlds.dt_s,
                               decimation=worlds.decimation,
                               base_marker_baseline_m=cfg.task.base_marker_baseline_m)
        worlds.shuttle = TrackedShuttleBatch.wrap(worlds.shuttle, worlds.decimation)
        noise = cfg.task.obs_noise
        widths = {"base_lin_vel_B": 3, "base_ang_vel_B": 3, "projected_gravity_B": 3,
                  "joint_pos_rel": 29, "joint_vel": 29}  # fmt: skip
        self._noise_std = np.concatenate([np.full(widths[g], getattr(noise, g))
                                          for g in PLANNER_STATE_GROUPS])  # fmt: skip
        self.court = worlds.cfg.court
        self.actions = np.zeros((n, self.num_actions))
        self.prev_actions = np.zeros((n, self.num_actions))
        self.joint_action = np.zeros((n, len(JOINT_NAMES)))  # raw joint-space action a_{t-1}
        self.air_time_s = np.zeros((n, len(worlds.env_cfg.foot_bodies)))
        self._hits_before = np.zeros(n, dtype=int)
        self._steps_before = np.zeros(n, dtype=np.int64)
        self._worlds = worlds
        self.last_raw: dict[str, np.ndarray] = {}

    # -- names (export) --------------------------------------------------------------------
    def observation_names(self) -> dict[str, list[str]]:
        return {"planner": [f"planner_obs/{i}" for i in range(35)],
                "policy": vocabulary_names(PLANNER_STATE_GROUPS),
                "last_action": vocabulary_names(("last_action",))}  # fmt: skip

    # -- the Task protocol -----------------------------------------------------------------
    def action_to_targets(self, actions: np.ndarray) -> np.ndarray:
        w = self._worlds
        actions = np.asarray(actions, dtype=float)
        self.prev_actions[:] = self.actions
        self.actions[:] = actions
        self._hits_before[:] = w.shuttle.hits_this_serve
        self._steps_before[:] = w.physics_steps
        if self.mode == "latent":
            terms = robot_state_groups(w, self.home_q)
            terms["last_action"] = self.joint_action
            raw, targets = self.low_level.act(np.clip(actions, -1.0, 1.0), terms)
        else:
            raw = actions
            targets = self.action_offset + self.action_scale * actions
        self.joint_action = np.array(raw, dtype=float)
        return targets  # unclipped, as the runtime's LowLevelPolicy commands them

    def reset(self, worlds, ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        ids = np.atleast_1d(np.asarray(ids, dtype=int))
        if ids.size == 0:
            return
        worlds.reset(ids)
        self.actions[ids] = 0.0
        self.prev_actions[ids] = 0.0
        self.joint_action[ids] = 0.0
        self.air_time_s[ids] = 0.0
        self.mocap.reset(ids)
        self.mocap.base_C_m[ids] = 0.0
        self.mocap.base_yaw_rad[ids] = 0.0

    def planner_obs(self) -> np.ndarray:
        mc = self.mocap
        obs = planner_observation(mc.history_C_m, mc.base_C_m, mc.base_yaw_rad)
        obs[~mc.filled, 15:30] = 0.0  # no shuttle frame yet: no fake relative positions
        return obs

    def observations(self, worlds) -> dict[str, np.ndarray]:
        terms = robot_state_groups(worlds, self.home_q)
        s = np.concatenate([terms[g] for g in PLANNER_STATE_GROUPS], axis=1)
        noisy = s + worlds.noise((s.shape[1],), self._noise_std)
        return {"planner": self.planner_obs(), "policy": noisy,
                "last_action": self.joint_action.copy(), "critic": privileged_features(worlds), "style": s,
                "amp": amp_features(worlds)}  # fmt: skip

    def _update_mocap(self, w) -> None:
        samples = w.physics_samples
        lay = w.layout
        after = samples[:, 1:]  # state after each physics step of the policy step
        base = after[:, :, lay.body_pos[0]]
        yaw = yaw_of(after[:, :, lay.body_quat[0]])
        self.mocap.update(self._steps_before, w.shuttle.trace_p_m, base, yaw, w.rngs)

    def rewards(self, worlds) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        w, rc, tc = worlds, self.cfg.rewards, self.cfg.task
        self._update_mocap(w)
        ev, sh = w.events, w.shuttle
        p_s, v_s = w.shuttle_pos_m, w.shuttle_vel_mps
        returned = sh.hits_this_serve > 0
        incoming = w.shuttle_in_flight & ~returned & (v_s[:, 0] < 0.0)
        first_hit = ev.hit & (self._hits_before == 0)
        high = w.serve_needs_jump & (w.shuttle_in_flight | ev.hit)
        hit_dir = R.hitting_direction(p_s, tc.opponent_target_C_m, tc.return_elevation_rad)
        hit_dir_at = R.hitting_direction(ev.hit_p_m, tc.opponent_target_C_m,
                                         tc.return_elevation_rad)  # fmt: skip
        aim_y = np.nan_to_num(w.serve_target_p_m[:, 1])
        pc, im, po, jp = rc.pre_contact, rc.impact, rc.post_contact, rc.jump
        raw = {
            "pre_contact/lateral_alignment": R.lateral_alignment(
                w.root_pos_m[:, 1], aim_y, pc.lateral_offset_m, pc.lateral_alignment.sigma,
                incoming),
            "pre_contact/racket_distance": R.racket_distance(
                w.racket_pos_m, p_s, pc.racket_distance.sigma, incoming),
            "pre_contact/racket_direction": R.racket_direction(
                w.racket_linvel_mps, w.racket_pos_m, p_s, hit_dir, pc.direction_radius_m,
                incoming),
            "impact/racket_speed": R.racket_speed(ev.hit_racket_v_mps, first_hit,
                                                  im.racket_speed.sigma),
            "impact/face_alignment": R.face_alignment(ev.hit_normal, hit_dir_at, first_hit),
            "post_contact/toward_opponent": R.toward_opponent(ev.hit_exit_v_mps, first_hit,
                                                              po.toward_opponent.sigma),
            "post_contact/clears_net": R.clears_net(ev.net_crossed, ev.net_crossing_direction,
                                                    returned),
            "post_contact/lands_in": R.lands_in(ev.landed, ev.landing_p_m, returned,
                                                self.court.singles_length_m,
                                                self.court.singles_width_m),
            "jump/elevated_contact": R.elevated_contact(ev.hit_p_m[:, 2], first_hit, high,
                                                        jp.contact_height_ref_m,
                                                        jp.elevated_contact.sigma),
            "jump/upward_motion": R.upward_motion(w.root_linvel_mps[:, 2], incoming & high,
                                                  jp.upward_motion.sigma),
            "jump/aerial_strike": R.aerial_strike(w.foot_contact, first_hit, high),
        }  # fmt: skip
        weights = {f"{g}/{k}": getattr(getattr(rc, g), k).weight for g, k in
                   (key.split("/") for key in raw)}  # fmt: skip
        reg = rc.regularization
        self.air_time_s, touchdown, landed = regularization.advance_air_time(
            self.air_time_s, w.foot_contact, w.policy_dt_s)
        terms = robot_state_groups(w, self.home_q)
        pos = w.body_pos_m
        pen = {
            "jump/needless_jump": R.needless_jump(w.foot_contact, high),
            "reg/upright": R.upright(terms["projected_gravity_B"]),
            "reg/base_height": R.base_height(w.root_pos_m[:, 2], reg.base_height_nominal_m),
            "reg/prolonged_contact": R.prolonged_contact(ev.hit, sh.hits_this_serve),
            "reg/action_rate": regularization.action_rate(self.actions, self.prev_actions),
            "reg/joint_limits": regularization.joint_limits(
                w.joint_pos_rad, self.q_lower, self.q_upper, reg.joint_limit_soft_fraction),
            "reg/self_collision": regularization.self_collision_proxy(
                pos[:, self.pair_a], pos[:, self.pair_b], self.pair_min_m),
            "reg/rapid_stepping": regularization.rapid_stepping(touchdown, landed,
                                                                reg.min_air_time_s),
        }  # fmt: skip
        pen_w = {"jump/needless_jump": jp.needless_jump.weight,
                 **{k: getattr(reg, k.split("/")[1]) for k in pen if k.startswith("reg/")}}
        parts = {k: weights[k] * v for k, v in raw.items()}
        parts.update({k: -pen_w[k] * v for k, v in pen.items()})
        parts["alive"] = np.full(self.num_worlds, rc.alive)
        total = np.sum(np.stack(list(parts.values())), axis=0)
        self.last_raw = {**raw, **pen, "incoming": incoming, "first_hit": first_hit,
                         "racket_shuttle_m": np.linalg.norm(w.racket_pos_m - p_s, axis=1)}
        return total, parts

    def terminations(self, worlds) -> tuple[np.ndarray, np.ndarray]:
        t = self.cfg.task.terminations
        g = robot_state_groups(worlds, self.home_q)["projected_gravity_B"]
        tilt = np.arccos(np.clip(-g[:, 2], -1.0, 1.0))
        fell = ((worlds.root_pos_m[:, 2] < worlds.cfg.robot.fall_pelvis_height_m)
                | (tilt > t.max_tilt_rad))  # fmt: skip
        return fell, np.zeros(self.num_worlds, dtype=bool)
