"""The MuJoCo engine of the evaluation: the same player systems as the Drake runtime (mocap
estimator + model-based striker or learned policies, ``hb_drake.evaluation.player_diagram``),
driven in lockstep by MuJoCo physics of the same MJCF at the same 1 kHz step.

Physics per step (as ``hb_drake.diagrams`` wires Drake, from the step-start state): the joint PD
of the MJCF's position actuators with the player's gains (the striker's stance gains for the
model-based player, set in the model as the parity rig sets them; the table's for policies), the
target ``ctrl = q_d + (kd / kp) v_d + τ / kp`` so that the actuator force kp (ctrl - q) - kd q̇
equals Drake's PD kp (q_d - q) + kd (v_d - q̇) plus the player's actuation torques τ (the balance
controller's or the striker's feedforward, which the rally adds to the PD), clipped at the same
effort limit; the shuttle's drag
(``drag_force_N``, k of the current serve) and the string-bed impact (``predict_step_hit`` /
``impact_force_N``) applied on the shuttle body for that step.

Serves: serve j is the serve machine's draw (``sample_serve(serve_rng(seed, j))``), launched on
the first physics step boundary at or after its scheduled time in the block
(``hb_drake.physics.flight.launch_time_s``, as the serve machine launches) and stamped with it. Judging:
:class:`hb_drake.evaluation.judge.ServeJudge` (the rally referee's definitions) every
``rally.referee_period_s``; a fall resets the robot to its ready stance (home posture at rest at
``config.robot``'s placement, the shuttle kept) and the player to start-up. Joint samples
(q, q̇, actuator torque) every 1 / ``rally.log_rate_hz``.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from hb_drake.diagrams.fall_reset import reset_player
from hb_drake.diagrams.serve_decisions import legwork_plans, striker_decision
from hb_drake.evaluation.judge import ServeJudge
from hb_drake.evaluation.metrics import motion_sums
from hb_drake.evaluation.player_diagram import build_player_diagram, home_instance_state
from hb_drake.evaluation.protocol import block_launch_times_s, mocap_seed
from hb_drake.evaluation.records import ServeResult, serve_row
from hb_drake.models import FOOT_BODY_NAMES, JOINT_NAMES, g1_racket_mjcf
from hb_drake.models.mjcf_writer import FLOOR_GEOM_NAME, SHUTTLE_BODY_NAME, SHUTTLE_JOINT_NAME
from hb_drake.models.robot_table import RACKET_BODY_NAME
from hb_drake.models.state_mapping import StateMap
from hb_drake.physics.drag import drag_force_N
from hb_drake.physics.flight import launch_time_s
from hb_drake.models.string_bed import default_string_bed_params
from hb_drake.physics.impact import impact_force_N, predict_step_hit
from hb_drake.physics.serves import sample_serve, serve_rng

_FALL_CHECK_STEPS = 50
_BROAD_PHASE_M = 0.6  # racket-shuttle distance beyond which no hit is possible within a step


class MujocoEngine:
    """Plays evaluation blocks in MuJoCo (module docstring)."""

    name = "mujoco"

    def __init__(self, config, player: str):
        self.config = config
        self.player = player
        self.sample_rate_hz = float(config.rally.log_rate_hz)

    def check_player(self) -> None:
        build_player_diagram(self.config, self.player)

    # ---- set-up -----------------------------------------------------------------------------
    def _model(self, h):
        m = mujoco.MjModel.from_xml_path(str(g1_racket_mjcf(self.config)))
        if abs(m.opt.timestep - self.config.sim.time_step_s) > 1e-15:
            raise ValueError("MJCF timestep differs from config.sim.time_step_s")
        act = np.array([m.actuator(n).id for n in JOINT_NAMES])
        if h.striker is not None:
            from hb_drake.control.stance_gains import stance_gains

            kp, kd = stance_gains(h.config.striker)
            m.actuator_gainprm[act, 0] = kp
            m.actuator_biasprm[act, 1] = -kp
            m.actuator_biasprm[act, 2] = -kd
        kp = m.actuator_gainprm[act, 0].copy()
        kd = -m.actuator_biasprm[act, 2].copy()
        return m, act, kd / kp, 1.0 / kp

    def play_block(self, block_index: int, first: int, stop: int,
                   on_serve: Callable[[ServeResult], None]) -> None:  # fmt: skip
        from pydrake.systems.analysis import Simulator

        cfg = self.config
        diagram, h = build_player_diagram(cfg, self.player,
                                          mocap_seed=mocap_seed(cfg.seed, block_index,
                                                               cfg.mocap.noise_stream))
        sim = Simulator(diagram)
        root = sim.get_mutable_context()
        in_port = diagram.GetInputPort("instance_state")
        out_port = diagram.GetOutputPort("desired_state")
        m, act, kd_over_kp, inv_kp = self._model(h)
        tau_port = diagram.GetOutputPort("actuation")
        d = mujoco.MjData(m)
        smap = StateMap.build(m, h.plant, h.robot.model_instance)
        inst = h.robot.model_instance
        nq_i = h.plant.num_positions(inst)
        q_sel = h.plant.GetPositionsFromArray(inst, np.arange(h.plant.num_positions(), dtype=float))
        v_sel = h.plant.GetVelocitiesFromArray(inst,
                                               np.arange(h.plant.num_velocities(), dtype=float))
        q_sel, v_sel = q_sel.astype(int), v_sel.astype(int)
        x_home = home_instance_state(h, cfg)
        q_full = np.zeros(h.plant.num_positions())
        q_full[q_sel] = x_home[:nq_i]
        qpos_home = smap.qpos_from_drake(q_full, m.nq)
        d.qpos[:] = qpos_home
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)

        sj = m.joint(SHUTTLE_JOINT_NAME)
        s_qa, s_da = int(sj.qposadr[0]), int(sj.dofadr[0])
        shuttle_body, racket_body = m.body(SHUTTLE_BODY_NAME).id, m.body(RACKET_BODY_NAME).id
        mass = float(m.body_mass[shuttle_body])
        robot_qpos = np.array([i for i in range(m.nq) if not s_qa <= i < s_qa + 7])
        robot_dof = np.array([i for i in range(m.nv) if not s_da <= i < s_da + 6])
        hinge_q = np.array([m.joint(n).qposadr[0] for n in JOINT_NAMES])
        hinge_v = np.array([m.joint(n).dofadr[0] for n in JOINT_NAMES])
        pelvis = m.body("pelvis").id
        floor = m.geom(FLOOR_GEOM_NAME).id
        feet = [m.body(n).id for n in FOOT_BODY_NAMES]
        not_robot = {0, shuttle_body, racket_body}
        params = default_string_bed_params(cfg)
        reach = float(params.net_radius_m) + float(params.shuttle_radius_m) + _BROAD_PHASE_M

        judge = ServeJudge(cfg.court, cfg.shuttle.contact_radius_m,
                           pelvis_min_height_m=cfg.robot.fall_pelvis_height_m)
        dt = float(m.opt.timestep)
        ref_steps = round(cfg.rally.referee_period_s / dt)
        log_steps = round(1.0 / (self.sample_rate_hz * dt))
        times = block_launch_times_s(cfg.seed, first, stop, cfg.serve)
        launch_steps = [round(launch_time_s(float(t), dt) / dt) for t in times]
        n_steps = launch_steps[-1] + 2 * ref_steps + 1
        vel6 = np.zeros(6)
        k_drag = 0.5 * sum(cfg.shuttle.drag_k_range_per_m)
        hits = {"count": 0, "t_s": -1.0, "side": 0.0, "racket_mps": -1.0, "exit_mps": -1.0}
        samples = {k: [] for k in ("t_s", "q_rad", "v_radps", "tau_Nm", "segment")}
        segment = 0
        records, windows, emitted = {}, {}, set()
        next_launch = 0

        def instance_state():
            q = smap.q_from_mujoco(d.qpos)
            v = smap.velocity_map(d.qpos, m.nv) @ d.qvel
            return np.concatenate([q[q_sel], v[v_sel]])

        def floor_contacts():
            on_feet, other = [False, False], False
            for c in d.contact[:d.ncon]:
                g1, g2 = int(c.geom1), int(c.geom2)
                if floor not in (g1, g2):
                    continue
                b = int(m.geom_bodyid[g2 if g1 == floor else g1])
                if b in feet:
                    on_feet[feet.index(b)] = True
                elif b not in not_robot:
                    other = True
            return on_feet, other

        def decision(t0_s, t1_s):
            return striker_decision(h.striker, root, t0_s, t1_s), legwork_plans(h.legwork, root,
                                                                                t0_s, t1_s)

        for k in range(n_steps):
            t = k * dt
            if next_launch < len(launch_steps) and k == launch_steps[next_launch]:
                j = first + next_launch
                rec = sample_serve(serve_rng(cfg.seed, j), cfg.serve, cfg.shuttle,
                                   cfg.robot.base_xy_m, t, serve_index=j)  # stamped at launch
                d.qpos[s_qa:s_qa + 3] = rec.p0_C_m
                d.qpos[s_qa + 3:s_qa + 7] = (1.0, 0.0, 0.0, 0.0)
                d.qvel[s_da:s_da + 3] = rec.v0_C_mps
                d.qvel[s_da + 3:s_da + 6] = 0.0
                mujoco.mj_forward(m, d)
                k_drag = rec.k_per_m
                judge.new_serve(j, rec.k_per_m)
                if j - 1 in windows:
                    windows[j - 1] = (windows[j - 1][0], t)
                if j < stop:
                    records[j], windows[j] = rec, (t, None)
                next_launch += 1
            # Player: the command from the events before t, then the events at t on this state.
            desired = out_port.Eval(root)
            tau_ff = tau_port.Eval(root)
            in_port.FixValue(root, instance_state())
            sim.AdvanceTo(t + dt)
            if k % log_steps == 0:
                samples["t_s"].append(t)
                samples["q_rad"].append(d.qpos[hinge_q].copy())
                samples["v_radps"].append(d.qvel[hinge_v].copy())
                samples["segment"].append(segment)
            # Physics step with the forces from the step-start state.
            mujoco.mj_step1(m, d)
            d.ctrl[act] = desired[:29] + kd_over_kp * desired[29:] + inv_kp * tau_ff
            p_S, v_S = d.qpos[s_qa:s_qa + 3].copy(), d.qvel[s_da:s_da + 3].copy()
            f = drag_force_N(v_S, k_drag, mass)
            if np.linalg.norm(p_S - d.xpos[racket_body]) < reach:
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, racket_body, vel6, 0)
                hit = predict_step_hit(d.xmat[racket_body].reshape(3, 3).copy(),
                                       d.xpos[racket_body].copy(), vel6[:3].copy(),
                                       vel6[3:].copy(), p_S, v_S, dt, params)  # fmt: skip
                if bool(hit.hit):
                    f = f + impact_force_N(v_S, hit.v_out_W_mps, mass, dt, k_drag,
                                           m.opt.gravity)  # fmt: skip
                    hits["count"] += 1
                    hits["t_s"], hits["side"] = t + float(hit.s) * dt, float(hit.side)
                    hits["racket_mps"] = float(np.linalg.norm(hit.v_C_W_mps))
                    hits["exit_mps"] = float(np.linalg.norm(hit.v_out_W_mps))
            d.xfrc_applied[shuttle_body, :3] = f
            mujoco.mj_step2(m, d)
            if k % log_steps == 0:
                samples["tau_Nm"].append(d.actuator_force[act].copy())
            if (k + 1) % ref_steps == 0:
                on_feet, other = floor_contacts()
                judge.update(d.qpos[s_qa:s_qa + 3], d.qvel[s_da:s_da + 3], on_feet, other,
                             float(d.xpos[pelvis][2]), hits["count"], hits["t_s"],
                             hits["side"], hits["racket_mps"], hits["exit_mps"])  # fmt: skip
                self._emit(judge, records, windows, emitted, samples, block_index, on_serve,
                           decision)
            if (k + 1) % _FALL_CHECK_STEPS == 0 and judge.fallen:
                d.qpos[robot_qpos] = qpos_home[robot_qpos]
                d.qvel[robot_dof] = 0.0
                mujoco.mj_forward(m, d)
                reset_player(h, root)
                segment += 1
        missing = [j for j in range(first, stop) if j not in emitted]
        if missing:
            raise RuntimeError(f"serves {missing} were not judged by the end of block "
                               f"{block_index}")  # fmt: skip

    def _emit(self, judge, records, windows, emitted, samples, block_index, on_serve,
              decision) -> None:  # fmt: skip
        """Write every newly judged serve; ``decision(t0, t1)``: the striker's plan for the
        serve's window and the leg plans played in it (``hb_drake.diagrams.serve_decisions``
        ``striker_decision`` and ``legwork_plans``)."""
        for j, judged in judge.outcomes.items():
            if j in emitted or j not in records or windows[j][1] is None:
                continue
            t0, t1 = windows[j]
            n = min(len(samples["t_s"]), len(samples["tau_Nm"]))
            t_s = np.asarray(samples["t_s"][:n])
            sel = (t_s >= t0 - 1e-9) & (t_s < t1 - 1e-9)
            motion = {"t_s": t_s[sel],
                      "q_rad": np.asarray(samples["q_rad"][:n]).reshape(n, -1)[sel],
                      "v_radps": np.asarray(samples["v_radps"][:n]).reshape(n, -1)[sel],
                      "tau_Nm": np.asarray(samples["tau_Nm"][:n]).reshape(n, -1)[sel],
                      "segment": np.asarray(samples["segment"][:n], dtype=int)[sel]}  # fmt: skip
            sums = motion_sums(motion["v_radps"], motion["tau_Nm"], 1.0 / self.sample_rate_hz,
                               motion["segment"])  # fmt: skip
            emitted.add(j)
            plan, legs = decision(t0, t1)
            on_serve(ServeResult(serve_row(records[j], block_index, self.config.robot.base_xy_m,
                                           judged, sums, plan, legs), motion))  # fmt: skip
