"""The rally log's time series from the rally diagram's loggers (``rally_log`` names the keys)."""

from __future__ import annotations

import numpy as np

from hb_drake.diagrams.rally_build import RallyHandles
from hb_drake.models.robot_table import NUM_JOINTS


class SeriesDrain:
    """Drains the rally's loggers into chunks of the log's time series (q, v, shuttle,
    estimate, racket by FK, ...): ``drain`` returns the samples since the last call and clears
    the loggers."""

    def __init__(self, handles: RallyHandles):
        self.h = handles
        plant, robot = handles.plant, handles.robot
        self._fk_ctx = plant.CreateDefaultContext()
        inst = robot.model_instance
        L = handles.layout
        nq = plant.num_positions(inst)
        sq = robot.shuttle.floating_positions_start()
        sv = robot.shuttle.floating_velocities_start_in_v()
        local_q = plant.GetPositionsFromArray(inst, np.arange(plant.num_positions(), dtype=float))
        local_v = plant.GetVelocitiesFromArray(inst, np.arange(plant.num_velocities(), dtype=float))
        self._shuttle_p = np.array([int(np.nonzero(local_q == sq + 4 + i)[0][0]) for i in range(3)])
        self._shuttle_v = nq + np.array([int(np.nonzero(local_v == sv + 3 + i)[0][0])
                                         for i in range(3)])  # fmt: skip
        self._nq = nq
        self._L = L

    def drain(self, root_context) -> dict[str, np.ndarray] | None:
        logs = {n: self.h.loggers[n].FindMutableLog(root_context) for n in self.h.loggers}
        times = logs["state"].sample_times().copy()
        data = {n: lg.data().copy() for n, lg in logs.items()}
        for lg in logs.values():
            lg.Clear()
        n = min(d.shape[1] for d in data.values())
        if n == 0:
            return None
        data = {k: d[:, :n].T for k, d in data.items()}
        x = data["state"]
        plant, robot = self.h.plant, self.h.robot
        racket_p = np.empty((n, 3))
        racket_R = np.empty((n, 3, 3))
        for i in range(n):
            plant.SetPositions(self._fk_ctx, robot.model_instance, x[i, :self._nq])
            X = plant.EvalBodyPoseInWorld(self._fk_ctx, robot.racket)
            racket_p[i] = X.translation()
            racket_R[i] = X.rotation().matrix()
        chunk = {
            "t": times[:n], "q": x[:, self._L.robot_q], "v": x[:, self._L.robot_v],
            "shuttle_p": x[:, self._shuttle_p], "shuttle_v": x[:, self._shuttle_v],
            "estimate_p": data["estimate"][:, 0:3], "estimate_v": data["estimate"][:, 3:6],
            "pred_cross_t": data["crossing"][:, 0], "pred_cross_p": data["crossing"][:, 1:4],
            "pred_valid": data["crossing"][:, 4], "racket_p": racket_p, "racket_R": racket_R,
            "joint_targets": data["desired"][:, :NUM_JOINTS], "tau": data["tau"],
        }  # fmt: skip
        if "z" in data:
            chunk["z"] = data["z"]
        return chunk
