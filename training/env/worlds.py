"""N batched G1 + racket + shuttle worlds: MuJoCo physics, analytic shuttle, serves, resets.

Rates: physics at ``sim.physics_rate_hz`` (1 kHz), one :meth:`BatchedWorlds.step` per policy
step advances ``sim.decimation`` (20) physics steps of every world in one backend call. The
shuttle (``shuttle_flight``) is updated per physics step between the racket sensor samples of
that call. Frames: world = court frame C. Quaternions wxyz.

Randomness: world i draws everything (reset noise, model randomization, serves and their
timing, observation noise through :meth:`BatchedWorlds.noise`) from its own generator
``rngs[i]``, spawned from ``np.random.SeedSequence(seed)``; the same seed gives the same rollouts
and world i's draws do not depend on the number of worlds.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hb_drake.config import load_config
from hb_drake.models import SHUTTLE_BODY_NAME, robot_table
from hb_drake.models.mjcf_writer import SHUTTLE_PARK_POSITION_C_M
from hb_drake.models.string_bed import StringBedParams, default_string_bed_params
from training.env.backend import make_backend
from training.env.config import EnvConfig, load_env_config
from training.env.mj_model import FULL_PHYSICS, NUM_BASE_QPOS, NUM_BASE_QVEL, EnvModel
from training.env.randomization import draw_model_params
from training.env.shuttle_flight import NetGeometry, RacketSamples, ShuttleBatch


def string_bed_params(config) -> StringBedParams:
    """The string-bed impact parameters of ``config`` (the same record the Drake side uses)."""
    return default_string_bed_params(config)


class BatchedWorlds:
    """N parallel worlds with arrays (N, ...) for everything a task reads.

    Args:
        model_cfg: the ``HbConfig`` (rates, court, shuttle, serves, robot placement); default
            config when None.
        num_worlds: N.
        seed: root seed of the per-world generators.
        backend: "cpu" (mujoco.rollout) or "warp" (mujoco_warp on a GPU or Warp's CPU device).
        threads: CPU rollout threads.
        env_cfg: an ``EnvConfig`` (``env.yaml`` when None).
        device: the Warp device of the warp backend ("cpu" or "cuda:N"; default cuda:LOCAL_RANK
            under torchrun, else Warp's default device); ignored by the CPU backend.

    State accessors (arrays over worlds, court frame, SI units) after :meth:`reset`/:meth:`step`:
    ``qpos`` (N, 36), ``qvel`` (N, 35), ``joint_pos_rad``/``joint_vel_radps`` (N, 29),
    ``root_pos_m``/``root_quat_wxyz``/``root_linvel_mps``/``root_angvel_radps`` (pelvis, world
    frame velocities), ``body_pos_m`` (N, B, 3), ``body_quat_wxyz`` (N, B, 4),
    ``body_linvel_mps``/``body_angvel_radps`` (N, B, 3) for ``tracked_bodies``,
    ``racket_pos_m`` etc., ``shuttle_pos_m``/``shuttle_vel_mps``/``shuttle_in_flight``,
    ``events`` (the last policy step's hits/landings/net events), ``foot_contact`` (N, F) bool,
    ``torque_Nm`` (N, 29) applied in the last physics step, ``joint_targets_rad`` (N, 29),
    ``time_s`` (N,), the current serve (``serve_*``).
    """

    def __init__(self, model_cfg=None, num_worlds: int = 1, seed: int = 0, backend: str = "cpu",
                 threads: int = 2, env_cfg: EnvConfig | None = None,
                 device: str | None = None):  # fmt: skip
        self.cfg = model_cfg if model_cfg is not None else load_config()
        self.env_cfg = env_cfg if env_cfg is not None else load_env_config()
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        self.num_worlds = n = int(num_worlds)
        self.seed = int(seed)
        self.backend_name = backend
        self.env_model = EnvModel(self.cfg, self.env_cfg.tracked_bodies, self.env_cfg.foot_bodies)
        self.model = self.env_model.model
        self.layout = self.env_model.layout
        self.dt_s = float(self.model.opt.timestep)
        if abs(self.dt_s - self.cfg.sim.time_step_s) > 1e-12:
            raise RuntimeError("MJCF time step differs from the config's physics rate")
        self.decimation = self.cfg.sim.decimation
        self.policy_dt_s = self.decimation * self.dt_s
        self.body_names = self.env_model.tracked_bodies
        self._racket = self.body_names.index("racket")
        self.rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(self.seed).spawn(n)]
        dr = self.env_cfg.randomization
        self.backend = make_backend(backend, self.model, n, threads, per_world_models=dr.enabled,
                                    device=device)  # fmt: skip
        court = self.cfg.court
        self.shuttle = ShuttleBatch(n, string_bed_params(self.cfg),
                                    NetGeometry(court.net_bottom_m, court.net_height_m,
                                                court.net_half_width_m),
                                    SHUTTLE_PARK_POSITION_C_M)  # fmt: skip
        self._scratch = mujoco.MjData(self.model)
        table = robot_table()
        self.home_q_rad = table.home_q_rad()
        self.joint_lower_rad = table.joint_lower_rad()
        self.joint_upper_rad = table.joint_upper_rad()
        self.physics_steps = np.zeros(n, dtype=np.int64)  # since reset (time = steps * dt)
        self.joint_targets_rad = np.tile(self.home_q_rad, (n, 1))
        self._sensors = np.zeros((n, self.model.nsensordata))
        self.torque_Nm = np.zeros((n, self.model.nu))
        self._samples: np.ndarray | None = None
        # Serve schedule and the current serve of each world.
        self.next_serve_t_s = np.full(n, np.inf)
        self.serve_count = np.zeros(n, dtype=int)
        self.serve_t_s = np.full(n, np.nan)
        self.serve_target_p_m = np.full((n, 3), np.nan)
        self.serve_p0_m = np.full((n, 3), np.nan)
        self.serve_v0_mps = np.full((n, 3), np.nan)
        self.serve_flight_time_s = np.full(n, np.nan)
        self.serve_needs_jump = np.zeros(n, dtype=bool)
        self.served = np.zeros(n, dtype=bool)  # a serve was launched in the last policy step
        # Serves drawn ahead of their launch (see EnvConfig.serve_draw_period_s).
        self._pending = np.zeros(n, dtype=bool)
        self._pending_step = np.zeros(n, dtype=np.int64)  # absolute physics step of the launch
        self._pending_records: list = [None] * n
        self._policy_steps = 0
        period = self.env_cfg.serve_draw_period_s
        self._draw_period_steps = max(1, int(round(period / self.policy_dt_s)))
        if self.env_cfg.serves_enabled and period > self.cfg.serve.interval_range_s[0]:
            raise ValueError(f"serve_draw_period_s ({period}) must not exceed the shortest serve "
                             f"interval ({self.cfg.serve.interval_range_s[0]} s)")  # fmt: skip
        if SHUTTLE_BODY_NAME in {self.model.body(i).name for i in range(self.model.nbody)}:
            raise RuntimeError("the env model must not contain the MuJoCo shuttle body")
        self.reset(np.arange(n))

    # ------------------------------------------------------------------------------------
    # resets
    def reset(self, world_ids, qpos: np.ndarray | None = None,
              qvel: np.ndarray | None = None) -> None:  # fmt: skip
        """Reset worlds ``world_ids``: state (home posture at the configured placement unless
        ``qpos`` (k, 36) / ``qvel`` (k, 35) are given), randomized model, time 0, shuttle parked,
        first serve scheduled. Draws from each world's generator in a fixed order."""
        ids = np.atleast_1d(np.asarray(world_ids, dtype=int))
        if ids.size == 0:
            return
        if qpos is not None:
            qpos = np.asarray(qpos, dtype=float).reshape(ids.size, self.model.nq)
        if qvel is not None:
            qvel = np.asarray(qvel, dtype=float).reshape(ids.size, self.model.nv)
        ecfg, dr = self.env_cfg, self.env_cfg.randomization
        base_x, base_y = self.cfg.robot.base_xy_m
        home = self.env_model.home_qpos(base_x, base_y, self.cfg.robot.base_yaw_rad)
        states = np.empty((ids.size, self.backend.nstate))
        params: dict[str, list] = {}
        d = self._scratch
        for row, i in enumerate(ids):
            rng = self.rngs[i]
            if qpos is None:
                q = home.copy()
                a = ecfg.reset_joint_noise_rad
                if a > 0.0:
                    q[NUM_BASE_QPOS:] += rng.uniform(-a, a, size=self.model.nu)
            else:
                q = qpos[row]
            if dr.enabled:
                for name, value in draw_model_params(rng, self.model, dr).items():
                    params.setdefault(name, []).append(value)
            lo, hi = ecfg.first_serve_delay_range_s
            self.next_serve_t_s[i] = rng.uniform(lo, hi) if ecfg.serves_enabled else np.inf
            mujoco.mj_resetData(self.model, d)
            d.qpos[:] = q
            d.qvel[:] = 0.0 if qvel is None else qvel[row]
            d.ctrl[:] = q[NUM_BASE_QPOS:]
            states[row] = self._full_state(d)
        if params:
            self.backend.set_model_params(ids, {k: np.stack(v) for k, v in params.items()})
        self.backend.set_states(ids, states)
        # Kinematics of the new states (sensor values) with each world's (randomized) model,
        # the targets at the joint angles.
        targets = states[:, 1 + NUM_BASE_QPOS:1 + self.model.nq]
        self._sensors[ids] = self.backend.forward_sensors(ids, targets)
        self.torque_Nm[ids] = self._sensors[ids][:, self.layout.actuator_force]
        self.joint_targets_rad[ids] = targets
        self.physics_steps[ids] = 0
        self.shuttle.park(ids)
        self.serve_count[ids] = 0
        self.serve_t_s[ids] = np.nan
        self.serve_target_p_m[ids] = np.nan
        self.serve_p0_m[ids] = np.nan
        self.serve_v0_mps[ids] = np.nan
        self.serve_flight_time_s[ids] = np.nan
        self.serve_needs_jump[ids] = False
        self.served[ids] = False
        self._pending[ids] = False
        for i in ids:
            self._pending_records[i] = None

    def _full_state(self, d: mujoco.MjData) -> np.ndarray:
        s = np.empty(self.backend.nstate)
        mujoco.mj_getState(self.model, d, s, FULL_PHYSICS)
        return s

    # ------------------------------------------------------------------------------------
    # stepping
    def step(self, joint_targets_rad: np.ndarray) -> None:
        """Advance every world one policy step (``decimation`` physics steps) with the position
        targets (N, 29) held (JOINT_NAMES order, rad)."""
        targets = np.asarray(joint_targets_rad, dtype=float)
        if targets.shape != (self.num_worlds, self.model.nu):
            raise ValueError(f"joint targets must be ({self.num_worlds}, {self.model.nu}), "
                             f"got {targets.shape}")  # fmt: skip
        if not np.all(np.isfinite(targets)):
            raise ValueError("joint targets contain NaN or inf")
        self.joint_targets_rad[:] = targets
        n = self.decimation
        samples = self.backend.advance(targets, n)
        lay = self.layout
        r = self._racket
        racket = RacketSamples(p_m=samples[:, :, lay.body_pos[r]],
                               quat_wxyz=samples[:, :, lay.body_quat[r]],
                               v_mps=samples[:, :, lay.body_linvel[r]],
                               w_radps=samples[:, :, lay.body_angvel[r]])  # fmt: skip
        self.shuttle.begin_policy_step()
        self.served[:] = False
        self._draw_due_serves()
        launching = np.flatnonzero(self._pending)
        offset = self._pending_step[launching] - self.physics_steps[launching]
        launching, offset = launching[offset < n], offset[offset < n]
        for i in range(n):
            t = (self.physics_steps + i) * self.dt_s
            now = launching[offset == i]
            if now.size:
                self._launch(now)
            self.shuttle.physics_step(racket, i, t, self.dt_s)
        self._policy_steps += 1
        self.physics_steps += n
        self._sensors[:] = samples[:, n]
        self.torque_Nm[:] = samples[:, n - 1, lay.actuator_force]
        self._samples = samples

    def _draw_due_serves(self) -> None:
        """Draw (before this policy step's physics) the serves of the worlds without a pending
        one whose launch falls in this policy step, and, every ``serve_draw_period_s``, those
        whose launch falls before the next draw: one batched launch solve for all of them.
        A serve launches at the first physics step at or after its scheduled time, aimed at the
        pelvis position at the draw."""
        n = self.decimation
        launch_step = np.ceil(self.next_serve_t_s / self.dt_s - 1e-6)  # inf when no serves
        ahead = n * (self._draw_period_steps if self._policy_steps % self._draw_period_steps == 0
                     else 1)  # fmt: skip
        ids = np.flatnonzero(~self._pending & (launch_step < self.physics_steps + ahead))
        if ids.size == 0:
            return
        from hb_drake.physics.serves import sample_serves

        cfg = self.cfg
        steps = np.maximum(launch_step[ids], self.physics_steps[ids]).astype(np.int64)
        t_s = steps * self.dt_s
        base_xy = self.root_pos_m[ids, :2]
        rngs = [self.rngs[i] for i in ids]
        records = sample_serves(rngs, cfg.serve, cfg.shuttle, base_xy, t_s, self.serve_count[ids])
        lo, hi = cfg.serve.interval_range_s
        for rng, i, rec, step in zip(rngs, ids, records, steps):
            self._pending_records[i] = rec
            self._pending_step[i] = step
            self.next_serve_t_s[i] += rng.uniform(lo, hi)
        self._pending[ids] = True

    def _launch(self, ids: np.ndarray) -> None:
        """Launch the pending serves of worlds ``ids`` and make them the current serves."""
        records = [self._pending_records[i] for i in ids]
        for i, rec in zip(ids, records):
            self.serve_t_s[i] = rec.t_s
            self.serve_target_p_m[i] = rec.target_p_C_m
            self.serve_p0_m[i], self.serve_v0_mps[i] = rec.p0_C_m, rec.v0_C_mps
            self.serve_flight_time_s[i] = rec.flight_time_s
            self.serve_needs_jump[i] = rec.needs_jump
            self._pending_records[i] = None
        self._pending[ids] = False
        self.serve_count[ids] += 1
        self.served[ids] = True
        self.shuttle.launch(ids, np.array([r.p0_C_m for r in records]),
                            np.array([r.v0_C_mps for r in records]),
                            np.array([r.k_per_m for r in records]))  # fmt: skip

    # ------------------------------------------------------------------------------------
    # randomness for tasks
    def noise(self, shape_per_world: tuple[int, ...], std: float | np.ndarray) -> np.ndarray:
        """Gaussian noise (N, *shape) with each world's row drawn from its own generator."""
        out = np.stack([g.standard_normal(shape_per_world) for g in self.rngs])
        return out * std

    def body_index(self, name: str) -> int:
        """Index of ``name`` along the B axis of the body arrays."""
        return self.body_names.index(name)

    # ------------------------------------------------------------------------------------
    # accessors (views of the current state / sensors)
    @property
    def time_s(self) -> np.ndarray:
        """World time (s) since each world's reset."""
        return self.physics_steps * self.dt_s

    @property
    def qpos(self) -> np.ndarray:
        return self.backend.states()[:, 1:1 + self.model.nq]

    @property
    def qvel(self) -> np.ndarray:
        nq = self.model.nq
        return self.backend.states()[:, 1 + nq:1 + nq + self.model.nv]

    @property
    def joint_pos_rad(self) -> np.ndarray:
        return self.qpos[:, NUM_BASE_QPOS:]

    @property
    def joint_vel_radps(self) -> np.ndarray:
        return self.qvel[:, NUM_BASE_QVEL:]

    @property
    def body_pos_m(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_pos]

    @property
    def body_quat_wxyz(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_quat]

    @property
    def body_linvel_mps(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_linvel]

    @property
    def body_angvel_radps(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_angvel]

    @property
    def root_pos_m(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_pos[0]]

    @property
    def root_quat_wxyz(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_quat[0]]

    @property
    def root_linvel_mps(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_linvel[0]]

    @property
    def root_angvel_radps(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_angvel[0]]

    @property
    def racket_pos_m(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_pos[self._racket]]

    @property
    def racket_quat_wxyz(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_quat[self._racket]]

    @property
    def racket_linvel_mps(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_linvel[self._racket]]

    @property
    def racket_angvel_radps(self) -> np.ndarray:
        return self._sensors[:, self.layout.body_angvel[self._racket]]

    @property
    def foot_contact(self) -> np.ndarray:
        return self._sensors[:, self.layout.foot_contacts] > 0.5

    @property
    def shuttle_pos_m(self) -> np.ndarray:
        return self.shuttle.p_m

    @property
    def shuttle_vel_mps(self) -> np.ndarray:
        return self.shuttle.v_mps

    @property
    def shuttle_in_flight(self) -> np.ndarray:
        return self.shuttle.in_flight

    @property
    def shuttle_k_per_m(self) -> np.ndarray:
        return self.shuttle.k_per_m

    @property
    def events(self):
        return self.shuttle.events

    @property
    def physics_samples(self) -> np.ndarray | None:
        """Raw sensor samples (N, decimation + 1, nsensordata) of the last step (or None)."""
        return self._samples

    def close(self) -> None:
        self.backend.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
