"""The evaluation protocol: court variant, serve schedule and the split of the serves into blocks.

Protocols (the landing region is the singles region, 6.7 m x 5.18 m, in both):
  - ``paper``: net 1.2 m at the centre, serves every 1.5-2.0 s (the reference design's
    simulation: 1,000 randomized serves, 1.2 m net; Zhang et al. 2025, appendix).
  - ``bwf``: net 1.524 m at the centre (BWF Laws of Badminton, Law 1.6), same serves.

Serve j is the serve machine's own draw: parameters from ``serve_rng(seed, j)`` and the wait
before it from ``serve_wait_s(seed, j, ...)``, so any serve can be produced without the ones
before it.

Blocks: the serves are played in consecutive blocks of ``block_serves`` (default 10). A block
starts from the robot standing in its home posture at t = 0 and plays its serves continuously
(each after its drawn wait); a fall fails the serve and resets the robot to its ready stance
inside the block. Every block depends only on (seed, block index, player, engine), never on
which process runs it or in which order, so ``--workers N`` gives the same results for every N.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

PROTOCOL_NAMES = ("paper", "bwf")
DEFAULT_BLOCK_SERVES = 10


@dataclass(frozen=True)
class Protocol:
    """One evaluation protocol.

    Attributes:
        name: ``paper`` or ``bwf``.
        net_height_m: net height at the centre (m).
        landing_length_m, landing_width_m: the singles landing region (m).
        serve_interval_s: (min, max) wait between serves (s).
    """

    name: str
    net_height_m: float
    landing_length_m: float = 6.7
    landing_width_m: float = 5.18
    serve_interval_s: tuple[float, float] = (1.5, 2.0)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


PROTOCOLS = {
    # Reference design's simulation net (Zhang et al. 2025, appendix: 1.2 m).
    "paper": Protocol("paper", net_height_m=1.2),
    # BWF Laws of Badminton, Law 1.6: 1.524 m at the centre.
    "bwf": Protocol("bwf", net_height_m=1.524),
}


def get_protocol(name: str) -> Protocol:
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol {name!r}; choose one of {PROTOCOL_NAMES}")
    return PROTOCOLS[name]


def apply_protocol(config, protocol: Protocol, seed: int | None = None):
    """``config`` (``HbConfig``) with the protocol's net, landing region and serve interval
    (and ``seed`` when given): the court geometry both engines build their models from."""
    court = dataclasses.replace(config.court, net_height_m=protocol.net_height_m,
                                singles_length_m=protocol.landing_length_m,
                                singles_width_m=protocol.landing_width_m)  # fmt: skip
    serve = dataclasses.replace(config.serve, interval_range_s=tuple(protocol.serve_interval_s))
    out = dataclasses.replace(config, court=court, serve=serve)
    return out if seed is None else dataclasses.replace(out, seed=int(seed))


def blocks(serves: int, block_serves: int = DEFAULT_BLOCK_SERVES) -> list[tuple[int, int]]:
    """[(first serve, one past the last)] of consecutive blocks covering ``range(serves)``."""
    if serves < 1:
        raise ValueError(f"serves must be >= 1, got {serves}")
    if block_serves < 1:
        raise ValueError(f"block_serves must be >= 1, got {block_serves}")
    return [(j, min(j + block_serves, serves)) for j in range(0, serves, block_serves)]


def block_launch_times_s(seed: int, first: int, stop: int, serve_cfg) -> np.ndarray:
    """Scheduled times (s, block clock from 0) of serves ``first .. stop`` inclusive: serve j is
    scheduled ``serve_wait_s(seed, j)`` after the previous one (after t = 0 for the block's
    first) and launches on the first physics step boundary at or after it
    (``hb_drake.physics.flight.launch_time_s``). The extra entry (serve ``stop``) is the block's
    end: the last serve's time limit."""
    from hb_drake.physics.serves import serve_wait_s

    waits = [serve_wait_s(seed, j, serve_cfg) for j in range(first, stop + 1)]
    return np.cumsum(waits)


def mocap_seed(seed: int, block_index: int, noise_stream: int = 0) -> int:
    """The mocap noise seed of a block (its own stream, so blocks do not repeat the noise);
    ``noise_stream`` > 0 (``mocap.noise_stream``) draws another one for the same block."""
    key = [int(seed), int(block_index), 7] + ([int(noise_stream)] if noise_stream else [])
    return int(np.random.default_rng(key).integers(0, 2**31 - 1))
