"""Balance bench: the G1 standing on the runtime plant while a hand-built arm swing disturbs it,
at a chosen stance-gain scale, with or without the BalanceController; and the QP's cost.

    python -m benchmarks.run balance

The swing (:func:`arm_disturbance`) throws the right arm and the waist through a fast
forehand-like arc and back (the striker's racket speeds, ~3-4 m/s), the legs held at home.
Outcome per run: fell (pelvis below 0.5 m), the worst centre of pressure margin inside the
support polygon (from the plant's contact results, m; negative = outside), the largest sole
corner lift (m), the pelvis height range (m) and the pelvis's largest tilt from upright (rad).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from benchmarks.registry import Figure, benchmark

FALL_PELVIS_Z_M = 0.5


def arm_disturbance(q_home: np.ndarray, t0_s: float = 0.5, amplitude: float = 1.0):
    """(PiecewisePolynomial q_d(t) (29,)): rest at home, a 0.35 s throw of the right shoulder
    pitch / roll, elbow and waist yaw, a 0.35 s return, rest again (``amplitude`` scales it)."""
    from pydrake.trajectories import PiecewisePolynomial

    from hb_drake.models.robot_table import JOINT_NAMES

    delta = np.zeros(len(q_home))
    for name, d in (("right_shoulder_pitch_joint", -1.6), ("right_shoulder_roll_joint", -0.6),
                    ("right_elbow_joint", -0.8), ("waist_yaw_joint", 0.6)):  # fmt: skip
        delta[JOINT_NAMES.index(name)] = amplitude * d
    ts = [0.0, t0_s, t0_s + 0.35, t0_s + 0.7, t0_s + 2.0]
    Q = np.column_stack([q_home, q_home, q_home + delta, q_home, q_home])
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(ts, Q, np.zeros(len(q_home)),
                                                                     np.zeros(len(q_home)))


@dataclass
class StanceBench:
    diagram: object
    plant: object
    robot: object
    balance: object | None
    duration_s: float


def build_stance_bench(config, gain_scale: float, balance_on: bool, amplitude: float = 1.0):
    """The runtime plant with the stance gains of ``config.striker`` times ``gain_scale`` /
    100 on the legs and waist (so 100 = the striker's 100x table gains, 1 = the table's),
    arms ``gain_scale`` / 100 x the striker's; desired state from :func:`arm_disturbance`."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource

    from hb_drake.control.stance_gains import apply_stance_gains
    from hb_drake.models.drake_plant import add_runtime_plant
    from hb_drake.models.robot_table import robot_table
    from hb_drake.systems.balance_controller import BalanceController

    s = config.striker
    f = gain_scale / 100.0
    scaled = dataclasses.replace(
        s, leg_kp_scale=max(1.0, s.leg_kp_scale * f), leg_kd_scale=max(1.0, s.leg_kd_scale * np.sqrt(f)),
        waist_kp_scale=max(1.0, s.waist_kp_scale * f),
        waist_kd_scale=max(1.0, s.waist_kd_scale * np.sqrt(f)),
        arm_kp_scale=max(1.0, s.arm_kp_scale * f), arm_kd_scale=max(1.0, s.arm_kd_scale * np.sqrt(f)))
    builder = DiagramBuilder()
    plant, _, robot = add_runtime_plant(builder, config)
    apply_stance_gains(plant, robot, scaled)
    plant.Finalize()
    traj = arm_disturbance(robot_table().home_q_rad().astype(float), amplitude=amplitude)
    src = builder.AddSystem(TrajectorySource(traj, output_derivative_order=1))
    inst = robot.model_instance
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(inst))
    balance = None
    if balance_on:
        balance = builder.AddSystem(BalanceController(plant, robot, config.balance))
        builder.Connect(plant.get_state_output_port(inst), balance.GetInputPort("robot_state"))
        builder.Connect(src.get_output_port(), balance.GetInputPort("desired_state"))
        builder.Connect(balance.GetOutputPort("actuation"), plant.get_actuation_input_port(inst))
    return StanceBench(builder.Build(), plant, robot, balance, traj.end_time())


def run_stance(bench: StanceBench, config, dt_s: float = 0.005) -> dict:
    """Simulate the bench; the CoP is read from the plant's contact results every ``dt_s``."""
    from pydrake.systems.analysis import Simulator

    from hb_drake.control.balance_model import DrakeBalanceModel
    from hb_drake.models.drake_plant import set_home_state

    sim = Simulator(bench.diagram)
    root = sim.get_mutable_context()
    plant, robot = bench.plant, bench.robot
    pctx = plant.GetMyMutableContextFromRoot(root)
    set_home_state(plant, pctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    model = DrakeBalanceModel(plant, robot)
    sim.Initialize()
    worst_margin, max_lift, max_tilt, zs, fell = np.inf, 0.0, 0.0, [], False
    wall0 = time.perf_counter()
    t = 0.0
    while t < bench.duration_s - 1e-9:
        t = min(bench.duration_s, t + dt_s)
        sim.AdvanceTo(t)
        X_WP = plant.EvalBodyPoseInWorld(pctx, robot.pelvis)
        z = X_WP.translation()[2]
        zs.append(z)
        # Tilt: the angle between the pelvis z axis and the world's.
        max_tilt = max(max_tilt, float(np.arccos(np.clip(X_WP.rotation().matrix()[2, 2], -1, 1))))
        if z < FALL_PELVIS_Z_M:
            fell = True
            break
        corners = np.vstack(model.corners_W(pctx))
        max_lift = max(max_lift, float(corners[:, 2].max()))
        cop = contact_cop_W(plant, pctx, robot.feet)
        if cop is None:
            worst_margin = -np.inf
            continue
        margin = polygon_margin(cop[:2], corners[:, :2])
        worst_margin = min(worst_margin, margin)
    return {"fell": fell, "worst_cop_margin_m": float(worst_margin),
            "max_corner_lift_m": max_lift, "pelvis_z_range_m": float(np.ptp(zs)),
            "max_pelvis_tilt_rad": max_tilt,
            "wall_s": time.perf_counter() - wall0, "sim_s": float(root.get_time())}  # fmt: skip


def contact_cop_W(plant, plant_context, feet) -> np.ndarray | None:
    """The centre of pressure (3,) of the ``feet`` bodies' point contacts, None if unloaded."""
    cr = plant.get_contact_results_output_port().Eval(plant_context)
    foot_idx = {b.index() for b in feet}
    num, den = np.zeros(3), 0.0
    for i in range(cr.num_point_pair_contacts()):
        info = cr.point_pair_contact_info(i)
        if not ({info.bodyA_index(), info.bodyB_index()} & foot_idx):
            continue
        f = info.contact_force()
        fz = abs(f[2])
        num += fz * info.contact_point()
        den += fz
    return num / den if den > 1e-6 else None


def polygon_margin(p_xy: np.ndarray, vertices_xy: np.ndarray) -> float:
    """Signed distance (m) of ``p_xy`` inside the convex hull of ``vertices_xy`` (> 0 inside)."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(np.asarray(vertices_xy, float)).equations
    return float(-np.max(eq[:, :2] @ p_xy + eq[:, 2]))


def qp_tick_us(config, n: int = 200) -> dict[str, float]:
    """Microseconds per BalanceController tick parts on the standing robot (inputs, QP cold and
    warm-started)."""
    from pydrake.multibody.plant import MultibodyPlant

    from hb_drake.control.balance_model import DrakeBalanceModel
    from hb_drake.control.balance_qp import BalanceQp
    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.models.robot_table import robot_table
    from hb_drake.systems.balance_controller import qp_params

    plant = MultibodyPlant(config.sim.time_step_s)
    robot = add_g1_racket(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, robot)
    model = DrakeBalanceModel(plant, robot)
    qp = BalanceQp(len(model.v_idx), qp_params(config.balance))
    q = robot_table().home_q_rad().astype(float)
    z = np.zeros(len(q))
    c_z = model.com_state(ctx)[0][2]
    d = model.inputs(ctx, q, z, z, c_z)
    qp.solve(d)
    t0 = time.perf_counter()
    for _ in range(n):
        d = model.inputs(ctx, q, z, z, c_z)
    t1 = time.perf_counter()
    for _ in range(n):
        qp.solve(d)
    t2 = time.perf_counter()
    f = qp.solve(d).f_W_N.ravel()
    t3 = time.perf_counter()
    for _ in range(n):  # as the controller runs it: started at the last tick's forces
        f = qp.solve(d, f).f_W_N.ravel()
    t4 = time.perf_counter()
    return {"inputs": 1e6 * (t1 - t0) / n, "qp (cold: OSQP)": 1e6 * (t2 - t1) / n,
            "qp (warm: last tick's forces)": 1e6 * (t4 - t3) / n}


@benchmark("balance")
def run(config_path: str | None = None) -> list[Figure]:
    from hb_drake.config import load_config

    config = load_config(config_path)
    figs = []
    for name, us in qp_tick_us(config).items():
        figs.append(Figure(f"balance tick: {name}", us, "us/tick",
                           f"x {config.balance.rate_hz:.0f} Hz = "
                           f"{us * config.balance.rate_hz / 1e3:.0f} ms/sim s"))  # fmt: skip
    for scale in (100.0, 10.0, 1.0):
        for on in (False, True):
            r = run_stance(build_stance_bench(config, scale, on), config)
            label = f"stance {scale:g}x, balance {'on' if on else 'off'}"
            figs.append(Figure(f"{label}: fell", float(r["fell"]), "bool",
                               f"worst CoP margin {r['worst_cop_margin_m']:.3f} m, corner lift "
                               f"{r['max_corner_lift_m']:.3f} m, pelvis z range "
                               f"{r['pelvis_z_range_m']:.3f} m, pelvis tilt "
                               f"{r['max_pelvis_tilt_rad']:.3f} rad, "
                               f"{r['sim_s'] / r['wall_s']:.2f}x real time"))  # fmt: skip
    return figs
