"""The shuttle's step law against the continuous ODE, and against the spread of k.

For launches of 8 / 18 / 30 m/s (elevation 50 deg, 1.5 s of flight) and k = 0.15 / 0.225 / 0.30
1/m: the largest distance over 1.5 s between

1. the step law (``hb_drake.physics.flight.law_flight``, 1 ms) and the continuous ODE
   v' = g - k|v|v (scipy ``solve_ivp``, DOP853, rtol 1e-12);
2. the same with the law's half-step offset removed (p - (h/2)(v - v0)): what is left is the law's
   drag, which acts like a k larger by about h k |v| / 2;
3. the ODE with k and with k (1 + 1 %): a 1 % change of the shuttle;
4. the ODE with the middle k and with k at the ends of the +-33 % range (0.15, 0.30);
5. the fast model (``fast_step`` at 25 ms) and the law.

The law is the flight both engines produce (tests/parity/test_flight_parity.py), so (1) is the
distance of every flight the runtime and the env fly from the textbook ODE: a property of the
1 kHz discretization, smaller than the difference between two shuttles.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from benchmarks.registry import Figure, benchmark
from hb_drake.physics.drag import drag_acceleration
from hb_drake.physics.flight import LAW_STEP_S, fast_step, law_flight

_P0_C_M = np.array([-4.0, 2.0, 2.5])
_N = 1500  # 1.5 s of 1 ms steps


def _v0(speed_mps: float, elevation_deg: float = 50.0) -> np.ndarray:
    e = np.radians(elevation_deg)
    return speed_mps * np.array([-np.cos(e), 0.0, np.sin(e)])


def _ode(v0, k, t):
    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    sol = solve_ivp(f, (0.0, t[-1]), np.concatenate([_P0_C_M, v0]), t_eval=t, method="DOP853",
                    rtol=1e-12, atol=1e-12)  # fmt: skip
    return sol.y[:3].T


def _max_mm(a, b) -> float:
    return 1e3 * float(np.linalg.norm(a - b, axis=1).max())


@benchmark("shuttle_flight")
def run() -> list[Figure]:
    t = np.arange(_N + 1) * LAW_STEP_S
    figs: list[Figure] = []
    for speed in (8.0, 18.0, 30.0):
        v0 = _v0(speed)
        for k in (0.15, 0.225, 0.30):
            p_law, v_law = law_flight(_P0_C_M, v0, k, _N)
            p_ode = _ode(v0, k, t)
            tag = f"{speed:.0f} m/s k={k}"
            figs.append(Figure(f"{tag}: law vs ODE", _max_mm(p_law, p_ode), "mm", "1.5 s"))
            shifted = p_law - 0.5 * LAW_STEP_S * (v_law - v0)
            figs.append(Figure(f"{tag}: law - (h/2)(v - v0) vs ODE", _max_mm(shifted, p_ode),
                               "mm", "the law's drag alone"))  # fmt: skip
            figs.append(Figure(f"{tag}: ODE k vs ODE 1.01 k", _max_mm(_ode(v0, 1.01 * k, t), p_ode),
                               "mm", "a 1 % different shuttle"))  # fmt: skip
            p, v, worst = _P0_C_M, v0, 0.0
            for i in range(_N // 25):
                p, v = fast_step(p, v, k, 0.025)
                worst = max(worst, float(np.linalg.norm(p - p_law[25 * (i + 1)])))
            figs.append(Figure(f"{tag}: fast model (25 ms) vs law", 1e3 * worst, "mm"))
        mid = _ode(v0, 0.225, t)
        spread = max(_max_mm(_ode(v0, 0.15, t), mid), _max_mm(_ode(v0, 0.30, t), mid))
        figs.append(Figure(f"{speed:.0f} m/s: ODE k=0.225 vs k at the range ends", spread, "mm",
                           "the +-33 % spread of k between shuttles"))  # fmt: skip
    return figs
