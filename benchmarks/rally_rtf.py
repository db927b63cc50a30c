"""Real-time factor of the full rally diagram vs the bare plant, and where the time goes.

In one run (so machine speed and load cancel in the ratios):

Runs 1, 2 and 4 are repeated twice, interleaved, and the best of each is reported.

1. bare plant: the same MultibodyPlant (G1 + racket + shuttle + court, 1 kHz, SAP, the striker's
   stance gains) with its desired-state input fed by a C++ ConstantVectorSource (home posture):
   no Python system at all; standing from the home state.
2. full rally diagram (model-based striker, default config and serves, loggers included),
   simulated with the rally runner's serve loop; only ``Simulator.AdvanceTo`` is timed.
3. the same rally again with every Python system's methods wrapped by a timer (exclusive time:
   a call's time minus the wrapped calls it makes into other systems), giving the cost split
   between the plant step (everything not in a Python system: Drake's C++ step, contact, the
   framework) and each Python system, in CPU ms per simulated second and as a share of the run's
   CPU time; the balance controller's line is split into its model inputs (the plant's
   kinematics and dynamics) and its QP, the estimator's into its port reads and its frame
   logic with the drag fit (``MocapTracker``).
4. the same rally with every Python system's update handler replaced by a no-op (the robot
   stands, the shuttles fly and are not hit): the framework floor, what the diagram costs with
   its Python systems doing no work at all (their event dispatch, the C++ drag and gate, the
   loggers remain). The gap between it and the full run is the Python systems' work together
   with what it costs the C++ step around it (caches).
5. the learned policies' per-tick cost in isolation (``LowLevelPolicy`` with the rsl-rl-sized
   [512, 256, 128] MLP, ``PlannerPolicy`` [256, 128]): NumPy inference, one tick = one discrete
   update / output calc with fresh inputs.
"""

from __future__ import annotations

import functools
import time
from collections import defaultdict

import numpy as np

from benchmarks.registry import Figure, benchmark

# CPU time of this process, not wall time: on a shared machine the other jobs' load inflates
# wall time, while the CPU seconds a simulated second costs are what the rally's real-time
# factor is made of on a machine of its own.
_cpu_s = time.process_time


class _Timers:
    """Exclusive CPU time per class of wrapped methods (a stack subtracts nested calls)."""

    def __init__(self):
        self.total_s = defaultdict(float)
        self.calls = defaultdict(int)
        self._stack: list[list[float]] = []
        self._saved: list[tuple[type, str, object]] = []

    def wrap(self, cls, label: str) -> None:
        for name, fn in list(vars(cls).items()):
            if name.startswith("__") or not callable(fn) or isinstance(fn, (staticmethod,
                                                                            classmethod, type)):
                continue
            self._saved.append((cls, name, fn))
            setattr(cls, name, self._timed(fn, label))

    def _timed(self, fn, label):
        timers = self

        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            timers._stack.append([0.0])
            t0 = _cpu_s()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = _cpu_s() - t0
                child = timers._stack.pop()[0]
                timers.total_s[label] += dt - child
                timers.calls[label] += 1
                if timers._stack:
                    timers._stack[-1][0] += dt

        return wrapper

    def restore(self) -> None:
        for cls, name, fn in reversed(self._saved):
            setattr(cls, name, fn)
        self._saved.clear()


def _python_system_classes():
    from hb_drake.control.balance_model import DrakeBalanceModel
    from hb_drake.control.balance_qp import BalanceQp
    from hb_drake.systems.balance_controller import BalanceController
    from hb_drake.systems.low_level_policy import LowLevelPolicy
    from hb_drake.systems.mocap_estimator import MocapEstimator
    from hb_drake.systems.mocap_tracking import MocapTracker
    from hb_drake.systems.model_based_striker import ModelBasedStriker
    from hb_drake.systems.planner_policy import PlannerPolicy
    from hb_drake.systems.racket_impact import RacketImpact
    from hb_drake.systems.rally_referee import RallyReferee

    # ShuttleAerodynamics and the impact gate are C++ (SymbolicVectorSystem): their cost is in
    # the plant's line. ServeMachine.serve() runs between AdvanceTo calls, outside the timed
    # span (as in run_rally), so it is not in the split either.
    return {"racket_impact": RacketImpact,
            "mocap_estimator": MocapEstimator,
            "mocap_estimator: frame logic and fit": MocapTracker, "rally_referee": RallyReferee,
            "model_based_striker": ModelBasedStriker, "balance_controller": BalanceController,
            "balance_controller: model inputs": DrakeBalanceModel,
            "balance_controller: qp": BalanceQp,
            "planner_policy": PlannerPolicy, "low_level_policy": LowLevelPolicy}  # fmt: skip


def bare_plant_rate(config, duration_s: float) -> float:
    """Simulated seconds per CPU second of the plant alone (no Python systems)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from hb_drake.control.stance_gains import apply_stance_gains
    from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
    from hb_drake.models.robot_table import robot_table

    builder = DiagramBuilder()
    plant, sg, robot = add_runtime_plant(builder, config)
    apply_stance_gains(plant, robot, config.striker)
    plant.Finalize()
    home = robot_table().home_q_rad()
    src = builder.AddSystem(ConstantVectorSource(np.concatenate([home, np.zeros(len(home))])))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(robot.model_instance))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    set_home_state(plant, ctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    sim.Initialize()
    t0 = _cpu_s()
    sim.AdvanceTo(duration_s)
    return duration_s / (_cpu_s() - t0)


def rally_rate(config, duration_s: float, policy: str = "model-based") -> tuple[float, float]:
    """(sim s per CPU s, CPU s) of the full rally diagram with the runner's serve loop."""

    from hb_drake.diagrams.rally_run import launch_serve, start_rally

    rs = start_rally(config, policy)
    h, sim, machine_ctx = rs.handles, rs.simulator, rs.machine_context
    sim.Initialize()
    wall = 0.0
    while True:
        t_next = min(h.serve_machine.next_serve_time_s(machine_ctx), duration_s)
        t0 = _cpu_s()
        sim.AdvanceTo(t_next)
        wall += _cpu_s() - t0
        if t_next >= duration_s:
            break
        launch_serve(rs)
    return duration_s / wall, wall


def noop_rally_rate(config, duration_s: float) -> float:
    """Sim s per CPU s of the rally with every Python update handler a no-op (see module doc)."""
    from hb_drake.systems.balance_controller import BalanceController
    from hb_drake.systems.mocap_estimator import MocapEstimator
    from hb_drake.systems.model_based_striker import ModelBasedStriker
    from hb_drake.systems.racket_impact import RacketImpact
    from hb_drake.systems.rally_referee import RallyReferee

    def noop(self, context, state):
        return None

    handlers = [(RacketImpact, "_update"), (MocapEstimator, "_update"), (RallyReferee, "_update"),
                (BalanceController, "_update"),
                (ModelBasedStriker, "_update_command"), (ModelBasedStriker, "_update_plan")]
    saved = [(cls, name, getattr(cls, name)) for cls, name in handlers]
    try:
        for cls, name in handlers:  # before the systems are built: they bind these methods
            setattr(cls, name, noop)
        rate, _ = rally_rate(config, duration_s)
    finally:
        for cls, name, fn in saved:
            setattr(cls, name, fn)
    return rate


def policy_tick_us(config, n: int = 300) -> dict[str, float]:
    """Per-tick CPU time (us) of LowLevelPolicy and PlannerPolicy with production-size MLPs."""
    import tempfile
    from pathlib import Path

    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models import JOINT_NAMES
    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.policies.checkpoint import save_policy_checkpoint
    from hb_drake.policies.observation_terms import obs_names
    from hb_drake.systems.low_level_policy import LowLevelPolicy
    from hb_drake.systems.planner_policy import PlannerPolicy
    from training.config import load_stage1_config

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=config.sim.time_step_s), builder)
    robot = add_g1_racket(plant, sg, config)
    plant.Finalize()
    rng = np.random.default_rng(0)

    def net(n_in, n_out, hidden):
        dims = [n_in, *hidden, n_out]
        sd = {}
        for i in range(len(dims) - 1):
            sd[f"{2 * i}.weight"] = rng.normal(size=(dims[i + 1], dims[i])) / np.sqrt(dims[i])
            sd[f"{2 * i}.bias"] = np.zeros(dims[i + 1])
        return {"arch": {"input_dim": n_in, "output_dim": n_out, "hidden_dims": list(hidden),
                         "activation": "elu", "output_activation": "identity"}, "state_dict": sd}

    nz = load_stage1_config().networks.latent_dim  # the skill latent Stage 1 trains
    common = dict(joint_names=JOINT_NAMES, policy_rate_hz=config.sim.policy_rate_hz,
                  physics_rate_hz=config.sim.physics_rate_hz, latent_dim=nz, obs_mean=0.0,
                  obs_std=1.0)  # fmt: skip
    ll_names = obs_names(("z", "base_lin_vel_B", "base_ang_vel_B", "projected_gravity_B",
                          "joint_pos_rel", "joint_vel", "last_action"), nz)  # fmt: skip
    pl_names = obs_names(("planner_obs", "base_ang_vel_B", "projected_gravity_B", "joint_pos_rel",
                          "joint_vel"))  # fmt: skip
    out = {}
    with tempfile.TemporaryDirectory() as d:
        save_policy_checkpoint(Path(d) / "ll.npz", kind="low_level",
                               network=net(len(ll_names), 29, (512, 256, 128)), obs_names=ll_names,
                               action_scale=0.25, action_offset=0.0, **common)  # fmt: skip
        save_policy_checkpoint(Path(d) / "pl.npz", kind="planner",
                               network=net(len(pl_names), nz, (256, 128)), obs_names=pl_names,
                               action_scale=1.0, action_offset=0.0, **common)  # fmt: skip
        low = LowLevelPolicy(plant, robot, Path(d) / "ll.npz", config.sim)
        planner = PlannerPolicy(plant, robot, Path(d) / "pl.npz", config.sim)
    pctx = plant.CreateDefaultContext()
    set_home_state(plant, pctx, robot)
    x0 = plant.GetPositionsAndVelocities(pctx, robot.model_instance)
    states = [x0 + rng.normal(size=x0.shape) * 1e-3 for _ in range(2)]
    ctx = low.CreateDefaultContext()
    low.GetInputPort("z").FixValue(ctx, np.zeros(nz))
    t0 = _cpu_s()
    for i in range(n):  # a new input value each tick invalidates the cached update
        low.GetInputPort("robot_state").FixValue(ctx, states[i % 2])
        ctx.SetDiscreteState(low.EvalUniquePeriodicDiscreteUpdate(ctx))
    out["low_level"] = 1e6 * (_cpu_s() - t0) / n
    pc = planner.CreateDefaultContext()
    planner.GetInputPort("planner_observation").FixValue(pc, rng.normal(size=35))
    t0 = _cpu_s()
    for i in range(n):
        planner.GetInputPort("robot_state").FixValue(pc, states[i % 2])
        planner.GetOutputPort("z").Eval(pc)
    out["planner"] = 1e6 * (_cpu_s() - t0) / n
    return out


@benchmark("rally_rtf")
def run(duration_s: float = 6.0, repeats: int = 2, config_path: str | None = None) -> list[Figure]:
    from hb_drake.config import load_config

    config = load_config(config_path)
    # Interleaved repeats, the best of each: a load spike on a shared machine slows one run,
    # and the ratios compare runs made moments apart.
    bare = full = floor = 0.0
    for _ in range(repeats):
        bare = max(bare, bare_plant_rate(config, duration_s))
        full = max(full, rally_rate(config, duration_s)[0])
        floor = max(floor, noop_rally_rate(config, duration_s))
    timers = _Timers()
    for label, cls in _python_system_classes().items():
        timers.wrap(cls, label)
    try:
        _, wall = rally_rate(config, duration_s)
    finally:
        timers.restore()
    figs = [
        Figure("bare plant (no Python systems), sim s / CPU s", bare, "x real time",
               f"{duration_s:.0f} s standing, 1 kHz SAP"),
        Figure("full rally diagram, sim s / CPU s", full, "x real time",
               f"model-based, {duration_s:.0f} s with serves"),
        Figure("full rally / bare plant", full / bare, "ratio", "goal >= 0.7; >= 1.0x real time"),
        Figure("same diagram, Python handlers no-ops (framework floor) / bare plant", floor / bare,
               "ratio", f"{1e3 / floor:.0f} ms per sim s vs bare {1e3 / bare:.0f}, full "
                        f"{1e3 / full:.0f}"),
    ]
    python_s = sum(timers.total_s.values())
    rest_ms = 1e3 * (wall - python_s) / duration_s
    figs.append(Figure("split: plant step + framework (not Python)", rest_ms, "ms/sim s",
                       f"{100 * (wall - python_s) / wall:.0f}% of CPU (timed run)"))
    figs.append(Figure("  of which beyond the bare plant's step", rest_ms - 1e3 / bare, "ms/sim s",
                       "callback dispatch, force lists, contact results, harder SAP solves "
                       "while swinging"))  # fmt: skip
    for label, s in sorted(timers.total_s.items(), key=lambda kv: -kv[1]):
        figs.append(Figure(f"split: {label}", 1e3 * s / duration_s, "ms/sim s",
                           f"{100 * s / wall:.0f}% of CPU, {timers.calls[label] / duration_s:.0f} "
                           f"calls/sim s"))  # fmt: skip
    for name, us in policy_tick_us(config).items():
        figs.append(Figure(f"{name} policy tick (isolated)", us, "us/tick",
                           "NumPy MLP; goal well under 1000 us"))
    return figs
