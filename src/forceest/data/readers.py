"""Readers of real (or exported) recordings into the canonical schema.

- Parquet written by forceest: :func:`forceest.data.schema.read_parquet`.
- The authors' CSV layout (the authors' code): a folder with a joints file ``t, q1..q6, qd1..qd6,
  tau1..tau6`` (19 columns), a jacobian file ``t`` + 36 row-major entries (37) and a sensor
  file ``t, Fx, Fy, Fz, Tx, Ty, Tz`` (7); headers optional.
- A generic CSV: one file, a mapping canonical column → your column, time in seconds.
- ROS 1 (``.bag``) and ROS 2 (folder) bags through ``rosbags``; topics configurable.

All streams are put on the clock of the joint stream: the Jacobian is held from its latest
message (causal), the sensor wrench is linearly interpolated; joint samples outside the
sensor's time span are dropped (``meta.trimmed_start_s`` records how much of the start). Time
starts at 0. In a bag every stream is timed by one clock, header or receive stamps (``meta.clock``;
see :mod:`forceest.data.bags`, which reads and writes bags).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import io
from forceest.base.names import REAL
from forceest.base.ranges import RULES
from forceest.data import schema
from forceest.data.bags import DEFAULT_TOPICS, MSGTYPES, read_streams, write_rosbag
from forceest.data.csvscan import read_options

__all__ = ["CANONICAL", "DEFAULT_TOPICS", "FORMATS", "MSGTYPES", "assemble", "canonical_help", "concat_episodes",
           "mapping_template", "read_any", "read_authors_csv", "read_generic_csv", "read_rosbag", "write_rosbag"]


def assemble(t: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, robot: str, where,
             jacobian: tuple[np.ndarray, np.ndarray] | None = None,
             wrench: tuple[np.ndarray, np.ndarray] | None = None,
             sensor_to_base: np.ndarray | None = None, rate_hz: float | None = None,
             source: str = REAL, kind: str = "recording", extra: dict | None = None) -> schema.Recording:
    """Synchronise streams on the joint clock and build a validated recording."""
    t = np.asarray(t, dtype=float)
    schema.check_time(t, where)
    if len(t) < 2:
        raise schema.RecordingError(where, "t", f"at least 2 rows (got {len(t)}): a sampling rate cannot be derived "
                                    "from fewer, and no estimator can use a single sample")
    for name, arr in (("q", q), ("qd", qd), ("tau", tau)):
        arr = np.asarray(arr)
        if arr.ndim != 2 or arr.shape != (len(t), 6):
            raise schema.RecordingError(where, name, f"{len(t)} rows × 6 joints (got shape {arr.shape})")
    keep = np.ones(len(t), bool)
    cols: dict[str, np.ndarray] = {}
    if jacobian is not None:
        tj, J = (np.asarray(x, dtype=float) for x in jacobian)
        schema.check_time(tj, where, "jacobian.t")
        if J.ndim != 2 or J.shape[1] != 36:
            raise schema.RecordingError(where, "jacobian", f"36 entries per sample (a 6×6 matrix), "
                                        f"got {J.shape[1] if J.ndim == 2 else J.shape}")
        idx = np.searchsorted(tj, t, side="right") - 1
        keep &= idx >= 0
        Jt = J[np.clip(idx, 0, len(tj) - 1)]
        cols.update({c: Jt[:, i] for i, c in enumerate(schema.JAC)})
    if wrench is not None:
        tw, W = (np.asarray(x, dtype=float) for x in wrench)
        schema.check_time(tw, where, "wrench.t")
        if W.ndim != 2 or W.shape[1] != 6:
            raise schema.RecordingError(where, "wrench", "6 values per sample (Fx Fy Fz Tx Ty Tz)")
        keep &= (t >= tw[0]) & (t <= tw[-1])
        cols.update({c: np.interp(t, tw, W[:, i]) for i, c in enumerate(schema.WRENCH)})
    if not keep.any():
        raise schema.RecordingError(where, "t", "joint samples inside the time span of the other streams "
                                    "(they do not overlap)")
    trimmed = float(t[keep][0] - t[0])
    data = {"t": t - t[keep][0], "episode": np.zeros(len(t), dtype=np.int64)}
    for group, arr in ((schema.Q, q), (schema.QD, qd), (schema.TAU, tau)):
        arr = np.asarray(arr, dtype=float)
        data.update({c: arr[:, i] for i, c in enumerate(group)})
    data.update(cols)
    frame = pd.DataFrame(data).loc[keep].reset_index(drop=True)
    if rate_hz is None:
        rate_hz = _rate_from_t(t, where)
    meta = {"schema": schema.SCHEMA, "robot": robot, "source": source, "kind": kind,
            "rate_hz": float(rate_hz), "seed": None, "params_hash": None,
            "sensor_to_base": None if sensor_to_base is None else np.asarray(sensor_to_base).tolist(),
            "origin": str(where), "trimmed_start_s": trimmed, **(extra or {})}
    return schema.validate(schema.Recording(frame, meta), where)


#: the sampling rates a time column may give [Hz]: outside them t is almost surely in another unit (the one range
#: table's rule for a recording's rate, whoever gives it)
RATE_FROM_T = (RULES["recording.rate_hz"].low, RULES["recording.rate_hz"].high)


def _rate_from_t(t: np.ndarray, where) -> float:
    """The sampling rate of a time stream [s] (its median step), refused outside ``RATE_FROM_T``."""
    step = float(np.median(np.diff(t)))
    rate_hz = 1.0 / step
    if abs(rate_hz - round(rate_hz)) < 1e-3 * rate_hz:  # clock jitter: 999.97 Hz is 1 kHz
        rate_hz = float(round(rate_hz))
    lo, hi = RATE_FROM_T
    if not lo <= rate_hz <= hi:
        units = [(u, rate_hz * f) for u, f in (("milliseconds", 1e3), ("microseconds", 1e6), ("nanoseconds", 1e9),
                                                ("minutes", 1 / 60), ("hours", 1 / 3600)) if lo <= rate_hz * f <= hi]
        hint = (f"if t is in {units[0][0]}, that is {units[0][1]:.4g} Hz: write t in seconds" if units
                else "no unit of time makes it a recording's rate")
        raise schema.RecordingError(where, "t", f"time in seconds giving a sampling rate of {lo:g} Hz .. {hi / 1000:g} "
                                    f"kHz (the median step {step:g} s gives {rate_hz:.4g} Hz: {hint})")
    return rate_hz


def _read_numeric_csv(path: Path, n_cols: int, name: str) -> np.ndarray:
    if not path.is_file():
        raise schema.RecordingError(path, name, io.missing_file(path, "CSV file"))
    if path.stat().st_size == 0:
        raise schema.RecordingError(path, name, f"{n_cols} numeric columns (the file is empty)")
    try:
        df = pd.read_csv(path, header=None)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise schema.RecordingError(path, name, f"a CSV with {n_cols} numeric columns ({exc})") from None
    if len(df) and not pd.to_numeric(df.iloc[0], errors="coerce").notna().all():
        df = df.iloc[1:]  # a header row
    if df.shape[1] != n_cols:
        raise schema.RecordingError(path, name, f"{n_cols} columns, got {df.shape[1]}")
    values = df.apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    if len(values) == 0:
        raise schema.RecordingError(path, name, f"at least one row of {n_cols} numbers (no data)")
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise schema.RecordingError(path, f"{name}[column {c + 1}]",
                                    f"finite numbers (NaN or text at data row {r + 1})")
    return values


def _find(folder: Path, stems: tuple[str, ...]) -> Path | None:
    for stem in stems:
        hits = sorted(folder.glob(f"{stem}*.csv"))
        if hits:
            return hits[0]
    return None


def read_authors_csv(folder: str | Path, robot: str, sensor_to_base: np.ndarray | None = None) -> schema.Recording:
    """Read a folder in the authors' CSV layout (joints 19, jacobian 37, sensor 7 columns)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise schema.RecordingError(folder, "path", "a folder holding joints*.csv (+ jacobian*, sensor*)")
    jpath = _find(folder, ("joint",))
    if jpath is None:
        raise schema.RecordingError(folder, "joints", "a file joints*.csv with 19 columns")
    joints = _read_numeric_csv(jpath, 19, "joints")
    jac = wrench = None
    p = _find(folder, ("jacobian",))
    if p is not None:
        arr = _read_numeric_csv(p, 37, "jacobian")
        jac = (arr[:, 0], arr[:, 1:])
    p = _find(folder, ("sensor", "force", "wrench"))
    if p is not None:
        arr = _read_numeric_csv(p, 7, "sensor")
        wrench = (arr[:, 0], arr[:, 1:])
    return assemble(joints[:, 0], joints[:, 1:7], joints[:, 7:13], joints[:, 13:19], robot, jpath,
                    jacobian=jac, wrench=wrench, sensor_to_base=sensor_to_base)


#: the canonical columns a mapping may name: (name, unit, required)
CANONICAL = ([("t", "s, time since any origin, strictly rising (or --rate HZ without a time column)", False)]
             + [(f"q{j}", "m" if j == 3 else "rad", True) for j in schema.JOINTS]
             + [(f"qd{j}", "m/s" if j == 3 else "rad/s", True) for j in schema.JOINTS]
             + [(f"tau{j}", "N" if j == 3 else "N·m", True) for j in schema.JOINTS]
             + [(c, "N (F/T sensor, sensor frame)" if c.startswith("F") else "N·m (F/T sensor)", False)
                for c in schema.WRENCH]
             + [(c, "spatial Jacobian entry, row-major", False) for c in schema.JAC])


def canonical_help() -> str:
    """The canonical names and units, compactly (for --help, the README and the book)."""
    return ("t [s] (or --rate); q1..q6 [rad; q3 m], qd1..qd6 [rad/s; qd3 m/s], tau1..tau6 [N·m; tau3 N] "
            "(required); Fx Fy Fz [N] Tx Ty Tz [N·m] (F/T sensor, sensor frame; optional); J11..J66 "
            "(6×6 spatial Jacobian, row-major; optional, else computed from q)")


def mapping_template() -> str:
    """A YAML mapping with every canonical name and its unit, to fill in (``ingest --mapping-template``)."""
    lines = ["# forceest csv mapping: canonical name -> your column.",
             "# With a header row: the column's name. With --no-header: its 0-based index (0 = first column).",
             "# Delete the optional lines you do not have; columns of the file that are not named are ignored.",
             "# Units are the canonical ones: convert before ingesting (degrees, mm, mN·m are refused).", ""]
    for name, unit, required in CANONICAL:
        lines.append(f"{name}: null    # [{unit}]{'  required' if required else '  optional'}")
    return "\n".join(lines) + "\n"


def _read_table(path: Path, header: bool, delimiter: str) -> pd.DataFrame:
    if not path.is_file():
        raise schema.RecordingError(path, "path", io.missing_file(path, "CSV file"))
    if path.stat().st_size == 0:
        raise schema.RecordingError(path, "t", "a CSV with data (the file is empty)")
    options, first = read_options(path, header, delimiter)  # comment lines, trailing delimiters, wide lines
    try:
        df = pd.read_csv(path, header=0 if header else None, sep=delimiter, engine="c", **options)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError) as exc:
        raise schema.RecordingError(path, "path", f"a readable CSV ({' '.join(str(exc).split())[:160]})") from None
    if header:
        _check_header(path, df, delimiter, first)
    return df


def _check_header(path: Path, df: pd.DataFrame, delimiter: str, first: list[str]) -> None:
    """A header of one column that holds another separator, or one naming a column twice: one clear line."""
    names = {"\t": "tab", ";": "semicolon", ",": "comma", " ": "space"}
    if df.shape[1] == 1:
        for sep in (";", "\t", ","):
            if sep != delimiter and sep in str(df.columns[0]):
                raise schema.RecordingError(path, "header", f"columns separated by {names.get(delimiter, delimiter)!r} "
                                            f"(the header is one column holding {names[sep]}s: pass --delimiter "
                                            f"{names[sep]})")
    seen: set = set()
    for name in (n.strip() for n in first):
        if name in seen:
            raise schema.RecordingError(path, name, f"each column name once in the header (the column {name!r} "
                                        f"appears {[n.strip() for n in first].count(name)} times)")
        seen.add(name)


def _check_mapping(path: Path, mapping: dict, df: pd.DataFrame, header: bool) -> dict:
    """The mapping's filled lines; its keys canonical names, its values column indices with ``header=False``."""
    mapping = {k: v for k, v in mapping.items() if v is not None}  # a template's unfilled lines
    names = [c[0] for c in CANONICAL]
    for key in mapping:
        if key not in names:
            import difflib

            near = difflib.get_close_matches(str(key), names, n=1)
            odd = "" if str(key).isascii() else f"; it is written {ascii(str(key))}, with letters outside ASCII"
            raise schema.RecordingError(path, f"mapping.{key}", "a canonical name (t, q1..q6, qd1..qd6, tau1..tau6, "
                                        f"Fx..Tz, J11..J66){f'; did you mean {near[0]!r}?' if near else ''}{odd}")
    if not header:
        bad = {k: v for k, v in mapping.items() if isinstance(v, bool) or not isinstance(v, int)}
        if bad:
            k = next(iter(bad))
            raise schema.RecordingError(path, f"mapping.{k}", f"a 0-based column index with --no-header "
                                        f"(got {bad[k]!r})")
        if header is False and len(df) and df.shape[1] > 0 and \
                not pd.to_numeric(df.iloc[0], errors="coerce").notna().all():
            raise schema.RecordingError(path, "header", "numbers in the first row with --no-header (it holds text: "
                                        "is there a header row? drop --no-header and map by name)")
    return mapping


class _Columns:
    """The canonical columns of a CSV table through a mapping (a name, or a position)."""

    def __init__(self, path: Path, df: pd.DataFrame, mapping: dict, header: bool):
        self.path, self.df, self.mapping, self.header = path, df, mapping, header

    def source(self, name: str):
        """The column ``name`` is read from (a name or a 0-based index), or None."""
        if name in self.mapping:
            return self.mapping[name]
        return name if self.header and name in self.df.columns else None

    def has(self, group) -> bool:
        return all(self.source(c) is not None for c in group)

    def stack(self, group) -> np.ndarray:
        return np.column_stack([self.get(c) for c in group])

    def get(self, name: str) -> np.ndarray:
        """The canonical column ``name`` as finite floats."""
        path, df, src = self.path, self.df, self.source(name)
        if src is None:
            have = list(df.columns)[:12] if self.header else f"{df.shape[1]} columns, 0..{df.shape[1] - 1}"
            raise schema.RecordingError(path, name, f"a column for {name!r} in the mapping (have {have})")
        if isinstance(src, int) and not isinstance(src, bool):
            if not 0 <= src < df.shape[1]:
                raise schema.RecordingError(path, f"mapping.{name}", f"a column index in 0..{df.shape[1] - 1} "
                                            f"(got {src})")
            series, label = df.iloc[:, src], f"{name} (column {src})"
        else:
            if src not in df.columns:
                raise schema.RecordingError(path, src, f"a column for {name!r} (have {list(df.columns)[:12]}…)")
            series, label = df[src], src
        values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
        if not np.isfinite(values).all():
            row = int(np.argmax(~np.isfinite(values)))
            raise schema.RecordingError(path, label, f"finite numbers (NaN or text at data row {row + 1})")
        return values


def read_generic_csv(path: str | Path, robot: str, mapping: dict, sensor_to_base: np.ndarray | None = None,
                     header: bool = True, rate_hz: float | None = None, delimiter: str = ",") -> schema.Recording:
    """Read one CSV whose columns are named by ``mapping`` (canonical name → your column).

    ``mapping`` must name q1..q6, qd1..qd6, tau1..tau6 and ``t`` (or give ``rate_hz`` when the file has
    no time column); it may name the wrench and Jacobian columns. With ``header=False`` the values are
    0-based column indices; with a header they are column names (an integer is a position). Unmapped
    canonical columns that exist under their own name are used.
    """
    path = Path(path)
    df = _read_table(path, header, delimiter)
    cols = _Columns(path, df, _check_mapping(path, mapping, df, header), header)
    if cols.source("t") is not None:
        t = cols.get("t")
    elif rate_hz is not None:
        if not RULES["recording.rate_hz"].holds(rate_hz):  # --rate or a lab entry's rate_hz in params.yaml
            raise schema.RecordingError(path, "rate_hz",
                                        f"{RULES['recording.rate_hz'].expected()} (got {rate_hz!r:.40})")
        t = np.arange(len(df)) / float(rate_hz)
    else:
        raise schema.RecordingError(path, "t", "a time column in the mapping, or --rate HZ for a file without one")
    q, qd, tau = (cols.stack(g) for g in (schema.Q, schema.QD, schema.TAU))
    wrench = (t, cols.stack(schema.WRENCH)) if cols.has(schema.WRENCH) else None
    jac = (t, cols.stack(schema.JAC)) if cols.has(schema.JAC) else None
    return assemble(t, q, qd, tau, robot, path, jacobian=jac, wrench=wrench,
                    sensor_to_base=sensor_to_base, rate_hz=rate_hz)


def concat_episodes(recs: list[schema.Recording], paths: list) -> schema.Recording:
    """Several recordings of one arm → one recording whose episodes are theirs, renumbered in order.

    Each file keeps its episodes (a window or a split part never spans two files); time runs on,
    one sample period after the previous file's end. Robot, rate, columns and sensor transform must agree.
    """
    if len(recs) == 1:
        return recs[0]
    first = recs[0]
    frames, t_next, ep_next, origins = [], 0.0, 0, []
    for rec, path in zip(recs, paths, strict=True):
        for key, want, got in (("meta.robot", first.robot, rec.robot), ("meta.rate_hz", first.rate_hz, rec.rate_hz)):
            if want != got:
                raise schema.RecordingError(path, key, f"the same value as {paths[0]} ({want!r}); got {got!r}")
        if set(rec.frame.columns) != set(first.frame.columns):
            extra = sorted(set(rec.frame.columns) ^ set(first.frame.columns))
            raise schema.RecordingError(path, extra[0], f"the same columns as {paths[0]} (differs in {extra[:4]})")
        s2b, s2b0 = rec.sensor_to_base, first.sensor_to_base
        if (s2b is None) != (s2b0 is None) or (s2b is not None and not np.allclose(s2b, s2b0)):
            raise schema.RecordingError(path, "meta.sensor_to_base", f"the same sensor transform as {paths[0]}")
        f = rec.frame[list(first.frame.columns)].copy()
        f["t"] = f["t"] - f["t"].iloc[0] + t_next
        ids = {e: ep_next + i for i, e in enumerate(pd.unique(f["episode"]))}
        f["episode"] = f["episode"].map(ids).astype(np.int64)
        origins.append({"file": str(path), "episodes": sorted(ids.values()), "rows": len(f)})
        ep_next += len(ids)
        t_next = float(f["t"].iloc[-1]) + 1.0 / first.rate_hz
        frames.append(f)
    meta = dict(first.meta, origin=[o["file"] for o in origins], files=origins)
    return schema.validate(schema.Recording(pd.concat(frames, ignore_index=True), meta), paths[0])


def read_rosbag(path: str | Path, robot: str, topics: dict[str, str] | None = None,
                sensor_to_base: np.ndarray | None = None) -> schema.Recording:
    """Read a ROS 1 or ROS 2 bag: joints (required), Jacobian and wrench (optional topics).

    Set a topic to ``None`` to skip it; a named topic that is not in the bag is an error.
    """
    path = Path(path)
    streams, clock, t0 = read_streams(path, topics)
    tj, js = streams["joints"]
    return assemble(tj, js[:, :6], js[:, 6:12], js[:, 12:18], robot, path,
                    jacobian=streams.get("jacobian"), wrench=streams.get("wrench"),
                    sensor_to_base=sensor_to_base, extra={"clock": clock, "first_joint_stamp_ns": int(t0)})


FORMATS = ("parquet", "authors-csv", "csv", "rosbag")


def read_any(path, fmt: str, robot: str | None = None, mapping: dict | None = None,
             topics: dict | None = None, sensor_to_base=None, header: bool = True, rate_hz: float | None = None,
             delimiter: str = ",") -> schema.Recording:
    """Dispatch on ``fmt`` (one of ``FORMATS``); a list of paths becomes the episodes of one recording."""
    if isinstance(path, (list, tuple)):
        if not path:
            raise schema.RecordingError(None, "path", "at least one recording")
        recs = [read_any(p, fmt, robot, mapping, topics, sensor_to_base, header, rate_hz, delimiter) for p in path]
        return concat_episodes(recs, list(path))
    if fmt == "parquet":
        return schema.read_parquet(path)
    if robot not in schema.ROBOTS:
        raise schema.RecordingError(path, "robot", f"one of {schema.ROBOTS} for a {fmt} recording (got {robot!r})")
    if fmt == "authors-csv":
        return read_authors_csv(path, robot, sensor_to_base)
    if fmt == "csv":
        return read_generic_csv(path, robot, mapping or {}, sensor_to_base, header, rate_hz, delimiter)
    if fmt == "rosbag":
        return read_rosbag(path, robot, topics, sensor_to_base)
    raise schema.RecordingError(path, "format", f"one of {FORMATS} (got {fmt!r})")
