"""The canonical recording: one table at one rate, plus metadata, stored as Parquet.

Columns (units; frames):

=====================  ============================================================  ========
column                 meaning                                                       required
=====================  ============================================================  ========
``t``                  time since the start of the recording [s], strictly rising   yes
``episode``            integer id of a continuous segment (a bag, a sim episode)     yes
``q1..q6``             measured joint positions [rad; q3 in m]                      yes
``qd1..qd6``           measured joint velocities [rad/s; qd3 in m/s]                yes
``tau1..tau6``         measured joint effort as the drive reports it [N·m; tau3 N]  yes
``qsp1..qsp6``         position setpoints of the PID [rad; m]                        no
``tau_cmd1..6``        commanded effort [N·m; N]                                     no
``Fx Fy Fz Tx Ty Tz``  F/T sensor wrench on the sensor, sensor frame [N; N·m]        no
``J11..J66``           6×6 spatial Jacobian, row-major (dVRK ``spatial/jacobian``)   no
``gt_tau_ext1..6``     sim only: Jᵀ·F, joint effort the contact adds [N·m; N]         no
``gt_tau_free1..6``    sim only: motor effort minus gt_tau_ext (no noise) [N·m; N]   no
``gt_Fx gt_Fy gt_Fz``  sim only: true force of the tip on the environment, base [N] no
=====================  ============================================================  ========

Metadata (``meta``): ``schema``, ``robot`` (classic|si), ``source`` (sim|real), ``kind``
(freespace|contact|transient|pid_step|…), ``rate_hz``, ``seed``, ``params_hash``,
``sensor_to_base`` (4×4 homogeneous transform, or null), ``notes``.

:func:`validate` (run on every read and write) also checks plausibility: joint positions within the
robot's limits plus ``LIMIT_MARGIN`` of the range, efforts within ``EFFORT_MARGIN`` × the drive's
command limit; the Parquet file itself carries page checksums, verified on read (:mod:`forceest.base.io`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import io, jsonio
from forceest.base.errors import RecordingError
from forceest.base.io import META_KEY
from forceest.base.names import ROBOTS, SOURCES

SCHEMA = "forceest.recording/1"
JOINTS = tuple(range(1, 7))
Q = [f"q{j}" for j in JOINTS]
QD = [f"qd{j}" for j in JOINTS]
TAU = [f"tau{j}" for j in JOINTS]
QSP = [f"qsp{j}" for j in JOINTS]
TAU_CMD = [f"tau_cmd{j}" for j in JOINTS]
WRENCH = ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"]
JAC = [f"J{r}{c}" for r in JOINTS for c in JOINTS]
GT_TAU_EXT = [f"gt_tau_ext{j}" for j in JOINTS]
GT_TAU_FREE = [f"gt_tau_free{j}" for j in JOINTS]
GT_F = ["gt_Fx", "gt_Fy", "gt_Fz"]
REQUIRED = ["t", "episode", *Q, *QD, *TAU]
OPTIONAL_GROUPS = {"qsp": QSP, "tau_cmd": TAU_CMD, "wrench": WRENCH, "jacobian": JAC,
                   "gt_tau_ext": GT_TAU_EXT, "gt_tau_free": GT_TAU_FREE, "gt_force": GT_F}


@dataclass
class Recording:
    """A validated recording: ``frame`` holds the columns above, ``meta`` the metadata."""

    frame: pd.DataFrame
    meta: dict = field(default_factory=dict)

    def has(self, group: str) -> bool:
        """Whether an optional column group (see ``OPTIONAL_GROUPS``) is present."""
        return all(c in self.frame.columns for c in OPTIONAL_GROUPS[group])

    def array(self, columns: list[str]) -> np.ndarray:
        """The named columns as a float64 array (n, len(columns))."""
        return self.frame[columns].to_numpy(dtype=np.float64)

    @property
    def rate_hz(self) -> float:
        return float(self.meta["rate_hz"])

    @property
    def robot(self) -> str:
        return str(self.meta["robot"])

    @property
    def sensor_to_base(self) -> np.ndarray | None:
        t = self.meta.get("sensor_to_base")
        return None if t is None else np.asarray(t, dtype=float)

    def jacobians(self) -> np.ndarray:
        """Recorded spatial Jacobians (n, 6, 6)."""
        return self.array(JAC).reshape(-1, 6, 6)


def episode_segments(episodes: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the contiguous runs of one episode id (empty input: no segment)."""
    episodes = np.asarray(episodes)
    return [s for s in np.split(np.arange(len(episodes)), np.flatnonzero(np.diff(episodes) != 0) + 1) if len(s)]


def check_time(t: np.ndarray, where, fld: str = "t") -> None:
    """A time stream must be non-empty, finite and strictly increasing; else name the row."""
    if len(t) == 0:
        raise RecordingError(where, fld, "at least one sample (the stream is empty)")
    if not np.isfinite(t).all():
        raise RecordingError(where, fld, f"finite times (NaN at row {int(np.argmax(~np.isfinite(t)))})")
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0])
        what = "duplicated" if dt[i] == 0 else "decreasing"
        raise RecordingError(where, fld, f"strictly increasing time ({what} at row {i + 1}: "
                             f"{float(t[i]):.15g} then {float(t[i + 1]):.15g} s)")


def check_transform(T, where, fld: str = "sensor_to_base", tol: float = 1e-4) -> np.ndarray:
    """A 4×4 homogeneous rigid transform: finite, last row 0 0 0 1, a rotation block R with RᵀR = I (to ``tol``)
    and det R = +1 (not a reflection); else one RecordingError naming ``fld``."""
    try:
        arr = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise RecordingError(where, fld, "a 4×4 homogeneous transform of numbers") from None
    if arr.shape != (4, 4):
        raise RecordingError(where, fld, f"a 4×4 homogeneous transform (got shape {arr.shape})")
    if not np.isfinite(arr).all():
        raise RecordingError(where, fld, "a rigid transform of finite numbers (it holds NaN or inf)")
    if not np.allclose(arr[3], [0, 0, 0, 1], atol=1e-9):
        raise RecordingError(where, fld, f"a rigid transform whose last row is 0 0 0 1 (got {arr[3].tolist()})")
    R = arr[:3, :3]
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > tol:
        raise RecordingError(where, fld, f"a rigid transform: an orthonormal rotation block (RᵀR differs from I "
                             f"by {err:.3g}; scaled, sheared or in other units?)")
    if np.linalg.det(R) < 0:
        raise RecordingError(where, fld, "a rigid transform: a rotation with det +1 (det is −1: a reflection, "
                             "e.g. one axis flipped)")
    return arr


#: plausibility on every read and write: a joint may pass its software limit by this fraction of its
#: range, a measured effort may reach this multiple of the drive's command limit (|τ| ≤ 2 × effort_limit)
LIMIT_MARGIN = 0.1
EFFORT_MARGIN = 2.0
#: a joint speed no PSM reaches (its joints turn a few rad/s; the insertion axis moves < 1 m/s): beyond it a sample is
#: corrupt or in another unit (one 1e300 made the LSTM's, the model-based and the hybrid outputs NaN)
MAX_SPEED = (100.0, 100.0, 10.0, 100.0, 100.0, 100.0)


def check_plausible(df: pd.DataFrame, robot: str, where) -> None:
    """Joint values within the robot's limits (with a margin) and efforts within the drives' range.

    What this catches: a file of another robot or in other units (degrees, mm, mN·m), and numbers
    that no arm can produce (a damaged file read as floats).
    """
    from forceest.robots.params import spec_for

    spec = spec_for(robot)
    lo, hi = np.asarray(spec.lower), np.asarray(spec.upper)
    pad = LIMIT_MARGIN * (hi - lo)
    units = ["rad", "rad", "m", "rad", "rad", "rad"]
    for cols, low, high, what in ((Q, lo - pad, hi + pad, "joint positions within the {robot} limits"),
                                  (TAU, -EFFORT_MARGIN * np.asarray(spec.effort_limit),
                                   EFFORT_MARGIN * np.asarray(spec.effort_limit),
                                   "efforts within the {robot} drives' range"),
                                  (QD, -np.asarray(MAX_SPEED), np.asarray(MAX_SPEED),
                                   "joint velocities no PSM exceeds")):
        x = df[cols].to_numpy(dtype=float)
        bad = (x < low) | (x > high)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            unit = units[c] if cols is Q else (units[c] + "/s" if cols is QD else "N" if c == 2 else "N·m")
            raise RecordingError(where, cols[c], f"{what.format(robot=robot)}, {low[c]:.4g} .. {high[c]:.4g} "
                                 f"{unit} with the margin (got {x[r, c]:.6g} at row {r}: another robot, "
                                 "another unit or a damaged file?)")


def validate(rec: Recording, where: str | os.PathLike | None = None) -> Recording:
    """Check the schema; raise :class:`RecordingError` naming the first bad field."""
    df, meta = rec.frame, rec.meta
    if len(df) == 0:
        raise RecordingError(where, "t", "at least one row (the recording is empty)")
    for col in REQUIRED:
        if col not in df.columns:
            raise RecordingError(where, col, "a column of this name (missing)")
    for group, cols in OPTIONAL_GROUPS.items():
        present = [c for c in cols if c in df.columns]
        if present and len(present) != len(cols):
            missing = [c for c in cols if c not in df.columns]
            raise RecordingError(where, missing[0], f"all columns of group {group!r} or none")
    for col in df.columns:
        if not pd.api.types.is_numeric_dtype(df[col]):
            raise RecordingError(where, col, f"numeric values (got dtype {df[col].dtype})")
    for col in (*Q, *QD, *TAU):
        if not pd.api.types.is_float_dtype(df[col]):
            raise RecordingError(where, col, f"floating-point values (got dtype {df[col].dtype}: joint angles, "
                                 "velocities and efforts stored as integers have lost their fractions)")
    numeric = list(df.columns)
    bad = df[numeric].isna().any()
    if bad.any():
        col = bad[bad].index[0]
        row = int(np.flatnonzero(df[col].isna().to_numpy())[0])
        raise RecordingError(where, col, f"finite numbers (NaN at row {row})")
    finite = np.isfinite(df[numeric].to_numpy(dtype=float))
    if not finite.all():
        r, c = np.argwhere(~finite)[0]
        raise RecordingError(where, numeric[c], f"finite numbers (inf at row {r})")
    t = df["t"].to_numpy(dtype=float)
    check_time(t, where)
    dt = np.diff(t)
    ep = df["episode"].to_numpy()
    if len(ep) > 1 and int((np.diff(ep) != 0).sum()) + 1 != len(np.unique(ep)):
        raise RecordingError(where, "episode", "each episode as one contiguous block of rows")
    robot = meta.get("robot")
    if robot not in ROBOTS:
        raise RecordingError(where, "meta.robot", f"one of {ROBOTS} (got {robot!r})")
    if meta.get("source") not in SOURCES:
        raise RecordingError(where, "meta.source", f"one of {SOURCES} (got {meta.get('source')!r})")
    rate = meta.get("rate_hz")
    if not isinstance(rate, (int, float)) or not rate > 0:
        raise RecordingError(where, "meta.rate_hz", f"a positive sampling rate in Hz (got {rate!r})")
    if len(t) > 2:
        same_ep = np.diff(df["episode"].to_numpy()) == 0
        if same_ep.any():
            median = float(np.median(dt[same_ep]))
            if abs(median * rate - 1.0) > 0.05:
                raise RecordingError(where, "t", f"samples every 1/rate_hz = {1 / rate:.6g} s "
                                     f"(median step is {median:.6g} s)")
    check_plausible(df, robot, where)
    s2b = meta.get("sensor_to_base")
    if s2b is not None:
        check_transform(s2b, where, "meta.sensor_to_base")
    meta.setdefault("schema", SCHEMA)
    return rec


def _jsonable(meta: dict) -> dict:
    def conv(x):
        if isinstance(x, np.ndarray):
            return x.tolist()
        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, dict):
            return {k: conv(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [conv(v) for v in x]
        return x

    return conv(meta)


def write_parquet(rec: Recording, path: str | os.PathLike) -> Path:
    """Validate and write ``rec`` atomically (temp file + rename); return the path."""
    validate(rec, path)
    return io.write_frame(path, rec.frame, _jsonable(rec.meta))


def read_meta(path: str | os.PathLike) -> dict:
    """Only the forceest metadata of a Parquet file (reads the footer, not the data)."""
    return io.read_meta(path)


def read_parquet(path: str | os.PathLike) -> Recording:
    """Read (page checksums verified) and validate a canonical Parquet recording.

    float16 and float32 columns are widened to float64 on read (silently: no value changes); integer joint
    angle, velocity or effort columns are refused by :func:`validate`."""
    path = Path(path)
    table = io.read_table(path)
    raw = (table.schema.metadata or {}).get(META_KEY)
    if raw is None:
        raise RecordingError(path, "meta", "forceest metadata (robot, source, rate_hz); "
                             "convert other files with `forceest ingest`")
    meta = jsonio.loads(raw, path, "meta")
    frame = table.to_pandas()
    narrow = [c for c in frame.columns if frame[c].dtype in (np.float16, np.float32)]
    if narrow:
        frame = frame.astype({c: np.float64 for c in narrow})
    return validate(Recording(frame, meta), path)
