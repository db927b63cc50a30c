"""reward = 1[t not in W] r_track + 1[t in W] r_target + w_reg r_reg, W = [t* - h, t* + h].

Terms arrive as dicts name -> (N,) arrays; weights as dicts name -> float (from the YAML
config). Regularization terms are penalties (>= 0), so r_reg = -sum_k w_k p_k.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def hit_window_mask(tick: np.ndarray, hit_ticks: np.ndarray, half_width: int) -> np.ndarray:
    """Whether each world's policy tick lies within ``half_width`` ticks of one of its hits.

    Args:
        tick: current policy tick per world (N,), int.
        hit_ticks: hit ticks t* per world (N, K), int; entries < 0 are padding (no hit).
        half_width: h, in policy ticks (the window is [t* - h, t* + h], closed).
    """
    tick = np.asarray(tick)[:, None]
    hit_ticks = np.asarray(hit_ticks)
    near = (np.abs(tick - hit_ticks) <= half_width) & (hit_ticks >= 0)
    return np.any(near, axis=-1)


def weighted_sum(terms: Mapping[str, np.ndarray], weights: Mapping[str, float]) -> np.ndarray:
    """sum_k w_k term_k; the names must match exactly (a typo in a config is an error)."""
    if set(terms) != set(weights):
        raise KeyError(f"reward terms {sorted(terms)} do not match weights {sorted(weights)}")
    total = None
    for name, value in terms.items():
        part = weights[name] * np.asarray(value, dtype=float)
        total = part if total is None else total + part
    if total is None:
        raise ValueError("no reward terms")
    return total


def compose_reward(track: Mapping[str, np.ndarray], target: Mapping[str, np.ndarray],
                   reg: Mapping[str, np.ndarray], in_window: np.ndarray,
                   track_weights: Mapping[str, float], target_weights: Mapping[str, float],
                   reg_weights: Mapping[str, float], reg_scale: float
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:  # fmt: skip
    """The Stage 1 reward and its logged parts.

    Returns:
        total (N,) and a dict of the weighted, window-gated parts ("track/<name>",
        "target/<name>", "reg/<name>") whose sum is ``total``, for per-term logging.
    """
    in_window = np.asarray(in_window, dtype=bool)
    out_w = (~in_window).astype(float)
    in_w = in_window.astype(float)
    parts: dict[str, np.ndarray] = {}
    for name, value in track.items():
        parts[f"track/{name}"] = out_w * track_weights[name] * value
    for name, value in target.items():
        parts[f"target/{name}"] = in_w * target_weights[name] * value
    for name, value in reg.items():
        parts[f"reg/{name}"] = -reg_scale * reg_weights[name] * value
    r_track = weighted_sum(track, track_weights)
    r_target = weighted_sum(target, target_weights)
    r_reg = -weighted_sum(reg, reg_weights)
    total = out_w * r_track + in_w * r_target + reg_scale * r_reg
    return total, parts
