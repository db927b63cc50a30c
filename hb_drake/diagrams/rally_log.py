"""The rally log (``rally_log.npz``): its keys, an incremental atomic writer, and a checked loader.

Time series (sampled at ``rally.log_rate_hz``, default 50 Hz = the policy rate; T samples):

=============== ========== =================================================================
key             shape      content
=============== ========== =================================================================
t               (T,)       simulation time (s)
q               (T, nq)    robot positions (pelvis quaternion wxyz, pelvis xyz, 29 joints)
v               (T, nv)    robot velocities (pelvis w, v in the world frame, 29 joints)
shuttle_p       (T, 3)     true shuttle position (m, court frame C)
shuttle_v       (T, 3)     true shuttle velocity (m/s, C)
estimate_p      (T, 3)     MocapEstimator shuttle position estimate (m, C)
estimate_v      (T, 3)     MocapEstimator shuttle velocity estimate (m/s, C)
pred_cross_t    (T,)       predicted crossing time (s, simulation clock)
pred_cross_p    (T, 3)     predicted crossing point (m, C)
pred_valid      (T,)       1.0 when the prediction is valid
racket_p        (T, 3)     racket frame origin (string-bed centre) in C (m), by FK from q
racket_R        (T, 3, 3)  racket orientation R_CR (columns: shaft, face side, forehand normal)
z               (T, 8)     skill latent (only when a learned policy runs)
joint_targets   (T, 29)    commanded joint positions q_d (rad, JOINT_NAMES order)
tau             (T, 29)    applied joint torques (N m; the plant's net actuation, PD included)
=============== ========== =================================================================

Per serve (S serves launched):

=============== ========== =================================================================
serve_t         (S,)       launch time (s)
serve_p0        (S, 3)     launch position (m, C)
serve_v0        (S, 3)     launch velocity (m/s, C)
serve_k         (S,)       drag coefficient k (1/m)
contact_t       (S,)       racket contact time (s), NaN if none
outcome         (S,)       outcome code (string; "pending" while undecided)
stroke          (S,)       "F" (forehand) / "B" (backhand) / "J" (jump) / "none"
q_names         (nq,)      names of the columns of q
=============== ========== =================================================================

Per serve, the model-based striker's decision and where the return went (NaN where the striker
made no plan for the serve, or for a learned policy; logs written before these keys existed
load without them):

=============== ========== =================================================================
hit_t           (S,)       planned hit time (s) of the serve's last plan
hit_p           (S, 3)     planned hit point (m, C)
return_target   (S, 2)     the return's target on the floor (m, C)
landing_p       (S, 2)     where the return (or the unreturned shuttle) landed (m, C)
landing_error   (S,)       |landing_p - return_target| (m) of a successful return, else NaN
striker_plan    (S,)       "swing", the gate that stopped it ("reach", "face_normal",
                           "prep_speed", "balance"), or "none" (no plan for the serve)
swing_zmp_out   (S,)       the support check of the serve's last plan: how far (m) the swing's
                           fixed-base ZMP leaves the planted soles' hull (<= 0 inside; NaN
                           without a check: no standing swing, a jump)
=============== ========== =================================================================

The writer rewrites the whole file atomically (temporary file + ``os.replace``) each time it is
flushed, so a reader or a crash never sees half a file: the rally runner flushes after every
serve and on every exit path.
"""

from __future__ import annotations

import ast
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.control.placement import landing_errors_m

SERIES_KEYS = ("t", "q", "v", "shuttle_p", "shuttle_v", "estimate_p", "estimate_v",
               "pred_cross_t", "pred_cross_p", "pred_valid", "racket_p", "racket_R",
               "joint_targets", "tau")  # fmt: skip
OPTIONAL_SERIES_KEYS = ("z",)
SERVE_KEYS = ("serve_t", "serve_p0", "serve_v0", "serve_k", "contact_t", "outcome", "stroke")
STRIKER_SERVE_KEYS = ("hit_t", "hit_p", "return_target", "landing_p", "landing_error",
                      "striker_plan", "swing_zmp_out")  # fmt: skip
NAME_KEYS = ("q_names",)
ALL_KEYS = SERIES_KEYS + OPTIONAL_SERIES_KEYS + SERVE_KEYS + STRIKER_SERVE_KEYS + NAME_KEYS

# Trailing shape of each key (None = the robot's nq / nv, checked against q_names).
TRAILING_SHAPES = {
    "t": (), "shuttle_p": (3,), "shuttle_v": (3,), "estimate_p": (3,), "estimate_v": (3,),
    "pred_cross_t": (), "pred_cross_p": (3,), "pred_valid": (), "racket_p": (3,),
    "racket_R": (3, 3), "z": (8,), "joint_targets": (29,), "tau": (29,),
    "serve_t": (), "serve_p0": (3,), "serve_v0": (3,), "serve_k": (), "contact_t": (),
    "outcome": (), "stroke": (), "hit_t": (), "hit_p": (3,), "return_target": (2,),
    "landing_p": (2,), "landing_error": (), "striker_plan": (), "swing_zmp_out": (),
}  # fmt: skip
PENDING = "pending"


class RallyLogError(ValueError):
    """A rally log file is missing, unreadable or inconsistent."""


def _atomic_savez(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    with atomic_write(path) as f:
        np.savez(f, **arrays)


class RallyLogWriter:
    """Accumulates time-series chunks and per-serve records; :meth:`flush` writes the file."""

    def __init__(self, path: str | Path, q_names, with_z: bool):
        self.path = Path(path)
        self.q_names = tuple(q_names)
        self.with_z = bool(with_z)
        self._chunks: dict[str, list[np.ndarray]] = {k: [] for k in self.series_keys}
        self.serves: list[dict] = []

    @property
    def series_keys(self) -> tuple[str, ...]:
        return SERIES_KEYS + (("z",) if self.with_z else ())

    def append_series(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Add samples (every series key, same leading length)."""
        keys = set(self.series_keys)
        if set(chunk) != keys:
            raise RallyLogError(f"series chunk keys differ: missing {sorted(keys - set(chunk))}, "
                                f"unexpected {sorted(set(chunk) - keys)}")  # fmt: skip
        n = {len(np.asarray(chunk[k])) for k in keys}
        if len(n) != 1:
            raise RallyLogError(f"series chunk lengths differ: {sorted(n)}")
        for k in self.series_keys:
            self._chunks[k].append(np.asarray(chunk[k], dtype=np.float64))

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything as the arrays written to the file."""
        nq = len(self.q_names)
        out = {}
        for k in self.series_keys:
            if self._chunks[k]:
                # C order: rows are contiguous, so a cut file still holds whole leading rows
                out[k] = np.ascontiguousarray(np.concatenate(self._chunks[k]))
            else:
                trailing = TRAILING_SHAPES.get(k)
                if trailing is None:
                    trailing = (nq,) if k == "q" else (nq - 1,)
                out[k] = np.zeros((0, *trailing))
        s = self.serves
        out["serve_t"] = np.array([r["t_s"] for r in s], dtype=float)
        out["serve_p0"] = np.array([r["p0_C_m"] for r in s], dtype=float).reshape(-1, 3)
        out["serve_v0"] = np.array([r["v0_C_mps"] for r in s], dtype=float).reshape(-1, 3)
        out["serve_k"] = np.array([r["k_per_m"] for r in s], dtype=float)
        out["contact_t"] = np.array([r.get("contact_t", np.nan) for r in s], dtype=float)
        out["outcome"] = np.array([r.get("outcome", PENDING) for r in s], dtype=np.str_)
        out["stroke"] = np.array([r.get("stroke", "none") for r in s], dtype=np.str_)
        nan2, nan3 = (np.nan,) * 2, (np.nan,) * 3
        out["hit_t"] = np.array([r.get("hit_t_s", np.nan) for r in s], dtype=float)
        out["hit_p"] = np.array([r.get("hit_p_C_m", nan3) for r in s], dtype=float).reshape(-1, 3)
        out["return_target"] = np.array([r.get("return_target_xy_m", nan2) for r in s],
                                        dtype=float).reshape(-1, 2)  # fmt: skip
        out["landing_p"] = np.array([r.get("landing_xy_m", nan2) for r in s],
                                    dtype=float).reshape(-1, 2)  # fmt: skip
        out["landing_error"] = landing_errors_m(out["outcome"], out["landing_p"],
                                                out["return_target"])  # fmt: skip
        out["striker_plan"] = np.array([r.get("plan", "none") for r in s], dtype=np.str_)
        out["swing_zmp_out"] = np.array([r.get("swing_zmp_out_m", np.nan) for r in s], dtype=float)
        out["q_names"] = np.array(self.q_names, dtype=np.str_)
        return out

    def flush(self) -> Path:
        """Write the file atomically (the previous version stays until the new one is whole).

        Members are written small first (per-serve records, names, then the series from ``t``
        on), so a file cut short by something else (a copy, a full disk) still yields the serve
        table and the first rows of every series (:func:`read_rally_log`).
        """
        arrays = self.arrays()
        order = [*SERVE_KEYS, *STRIKER_SERVE_KEYS, *NAME_KEYS, *self.series_keys]
        _atomic_savez(self.path, {k: arrays[k] for k in order})
        return self.path


def load_rally_log(path: str | Path) -> dict[str, np.ndarray]:
    """Read a rally log (salvaging a byte-truncated file) and check its keys and shapes.

    Raises:
        RallyLogError: missing file, nothing recoverable, a missing key, inconsistent shapes.
    """
    return read_rally_log(path)[0]


def read_rally_log(path: str | Path) -> tuple[dict[str, np.ndarray], str]:
    """(log, note): the checked log and "" or a note saying what a truncated file still held."""
    path = Path(path)
    if not path.is_file():
        raise RallyLogError(f"{path}: rally log not found")
    note = ""
    try:
        with np.load(path, allow_pickle=False) as z:
            log = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        log, note = _salvage(path, e)
    check_log(log, str(path))
    return log, note


def _npy_prefix(buf: bytes) -> np.ndarray | None:
    """The complete leading-axis rows of a (possibly cut) .npy member, or None."""
    if len(buf) < 10 or buf[:6] != b"\x93NUMPY":
        return None
    major = buf[6]
    hlen_size = 2 if major == 1 else 4
    hlen = int.from_bytes(buf[8:8 + hlen_size], "little")
    start = 8 + hlen_size + hlen
    if len(buf) < start:
        return None
    header = ast.literal_eval(buf[8 + hlen_size:start].decode("latin1"))
    dtype, shape = np.dtype(header["descr"]), tuple(header["shape"])
    if header.get("fortran_order") or dtype.hasobject:
        return None
    row = dtype.itemsize * int(np.prod(shape[1:], dtype=np.int64)) if shape else dtype.itemsize
    if not shape:
        if len(buf) < start + row:
            return None
        return np.frombuffer(buf[start:start + row], dtype=dtype).reshape(())
    n = min(shape[0], (len(buf) - start) // row) if row else shape[0]
    return np.frombuffer(buf[start:start + n * row], dtype=dtype).reshape((n, *shape[1:])).copy()


def _salvage(path: Path, error: Exception) -> tuple[dict[str, np.ndarray], str]:
    """Recover the members of a cut zip written by np.savez (stored, local headers in order).

    Why by hand: the zip directory sits at the end of the file, so ``zipfile`` rejects a cut
    file outright, while np.savez's members are uncompressed and self-describing (.npy
    headers), so every complete row before the cut is still there.
    """
    data = path.read_bytes()
    pos, members = 0, {}
    while data[pos:pos + 4] == b"PK\x03\x04" and pos + 30 <= len(data):
        method = int.from_bytes(data[pos + 8:pos + 10], "little")
        size = int.from_bytes(data[pos + 18:pos + 22], "little")
        name_len = int.from_bytes(data[pos + 26:pos + 28], "little")
        extra_len = int.from_bytes(data[pos + 28:pos + 30], "little")
        name = data[pos + 30:pos + 30 + name_len].decode("utf8", "replace")
        extra = data[pos + 30 + name_len:pos + 30 + name_len + extra_len]
        if size == 0xFFFFFFFF:  # zip64: the sizes are in the extra field (id 0x0001)
            i = 0
            while i + 4 <= len(extra):
                hid = int.from_bytes(extra[i:i + 2], "little")
                hsz = int.from_bytes(extra[i + 2:i + 4], "little")
                if hid == 1:
                    size = int.from_bytes(extra[i + 12:i + 20], "little")
                    break
                i += 4 + hsz
        start = pos + 30 + name_len + extra_len
        if method != 0:
            break
        arr = _npy_prefix(data[start:start + size])
        key = name[:-4] if name.endswith(".npy") else name
        if arr is not None:
            members[key] = arr
        pos = start + size
    if not members:
        raise RallyLogError(f"{path}: not a readable rally log ({error}); nothing recoverable")
    present = [k for k in SERIES_KEYS + OPTIONAL_SERIES_KEYS if k in members]
    T = min((len(members[k]) for k in present), default=0)
    for k in present:
        members[k] = members[k][:T]
    missing = [k for k in SERIES_KEYS if k not in members]
    if "t" not in members or "q" not in members:
        raise RallyLogError(f"{path}: truncated before the time series ({error}); recovered "
                            f"only {sorted(members)}")  # fmt: skip
    nq = members["q"].shape[1]
    for k in missing:  # cut before this member: present as NaN so the rest still renders
        trailing = TRAILING_SHAPES.get(k, (nq - 1,) if k == "v" else (nq,))
        members[k] = np.full((T, *trailing), np.nan)
    for k in SERVE_KEYS + NAME_KEYS:
        if k not in members:
            raise RallyLogError(f"{path}: truncated log lacks {k} ({error})")
    note = (f"file truncated at {len(data)} bytes: recovered {T} complete samples"
            + (f"; series lost (NaN): {missing}" if missing else ""))
    return members, note


def check_log(log: Mapping[str, np.ndarray], where: str = "rally log") -> None:
    """Raise RallyLogError unless ``log`` has every key with consistent shapes."""
    required = SERIES_KEYS + SERVE_KEYS + NAME_KEYS
    missing = [k for k in required if k not in log]
    unknown = [k for k in log if k not in ALL_KEYS]
    if missing or unknown:
        raise RallyLogError(f"{where}: missing keys {missing}, unknown keys {unknown}")
    T, S, nq = len(log["t"]), len(log["serve_t"]), len(log["q_names"])
    for k in (*SERIES_KEYS, *OPTIONAL_SERIES_KEYS, *SERVE_KEYS, *STRIKER_SERVE_KEYS):
        if k not in log:
            continue
        a = log[k]
        lead = T if k in SERIES_KEYS + OPTIONAL_SERIES_KEYS else S
        trailing = TRAILING_SHAPES.get(k)
        if k == "q":
            trailing = (nq,)
        elif k == "v":
            trailing = (a.shape[1],) if a.ndim == 2 else (-1,)
        if a.shape != (lead, *trailing):
            raise RallyLogError(f"{where}: {k} has shape {a.shape}, expected {(lead, *trailing)}")
    if T > 1 and not np.all(np.diff(log["t"]) > 0):
        raise RallyLogError(f"{where}: t is not strictly increasing")
