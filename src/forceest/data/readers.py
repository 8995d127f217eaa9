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
starts at 0. In a bag every stream is timed by the same clock: the header stamps when every
stream read has a header, else the bag's receive stamps for all of them (``meta.clock``); mixing
the two would put the Jacobian (``Float64MultiArray``, no header) one message off in about half
of the rows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.data import schema as S

DEFAULT_TOPICS = {
    "joints": "/PSM1/measured_js",  # sensor_msgs/JointState
    "jacobian": "/PSM1/spatial/jacobian",  # std_msgs/Float64MultiArray, 6×6 row-major
    "wrench": "/measured_cf",  # geometry_msgs/WrenchStamped (the ATI sensor)
}


def assemble(t: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, robot: str, where,
             jacobian: tuple[np.ndarray, np.ndarray] | None = None,
             wrench: tuple[np.ndarray, np.ndarray] | None = None,
             sensor_to_base: np.ndarray | None = None, rate_hz: float | None = None,
             source: str = "real", kind: str = "recording", extra: dict | None = None) -> S.Recording:
    """Synchronise streams on the joint clock and build a validated recording."""
    t = np.asarray(t, dtype=float)
    S.check_time(t, where)
    for name, arr in (("q", q), ("qd", qd), ("tau", tau)):
        arr = np.asarray(arr)
        if arr.ndim != 2 or arr.shape != (len(t), 6):
            raise S.RecordingError(where, name, f"{len(t)} rows × 6 joints (got shape {arr.shape})")
    keep = np.ones(len(t), bool)
    cols: dict[str, np.ndarray] = {}
    if jacobian is not None:
        tj, J = (np.asarray(x, dtype=float) for x in jacobian)
        S.check_time(tj, where, "jacobian.t")
        if J.ndim != 2 or J.shape[1] != 36:
            raise S.RecordingError(where, "jacobian", f"36 entries per sample (a 6×6 matrix), "
                                   f"got {J.shape[1] if J.ndim == 2 else J.shape}")
        idx = np.searchsorted(tj, t, side="right") - 1
        keep &= idx >= 0
        Jt = J[np.clip(idx, 0, len(tj) - 1)]
        cols.update({c: Jt[:, i] for i, c in enumerate(S.JAC)})
    if wrench is not None:
        tw, W = (np.asarray(x, dtype=float) for x in wrench)
        S.check_time(tw, where, "wrench.t")
        if W.ndim != 2 or W.shape[1] != 6:
            raise S.RecordingError(where, "wrench", "6 values per sample (Fx Fy Fz Tx Ty Tz)")
        keep &= (t >= tw[0]) & (t <= tw[-1])
        cols.update({c: np.interp(t, tw, W[:, i]) for i, c in enumerate(S.WRENCH)})
    if not keep.any():
        raise S.RecordingError(where, "t", "joint samples inside the time span of the other streams "
                               "(they do not overlap)")
    trimmed = float(t[keep][0] - t[0])
    data = {"t": t - t[keep][0], "episode": np.zeros(len(t), dtype=np.int64)}
    for group, arr in ((S.Q, q), (S.QD, qd), (S.TAU, tau)):
        arr = np.asarray(arr, dtype=float)
        data.update({c: arr[:, i] for i, c in enumerate(group)})
    data.update(cols)
    frame = pd.DataFrame(data).loc[keep].reset_index(drop=True)
    if rate_hz is None:
        rate_hz = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        if abs(rate_hz - round(rate_hz)) < 1e-3 * rate_hz:  # clock jitter: 999.97 Hz is 1 kHz
            rate_hz = float(round(rate_hz))
    meta = {"schema": S.SCHEMA, "robot": robot, "source": source, "kind": kind,
            "rate_hz": float(rate_hz), "seed": None, "params_hash": None,
            "sensor_to_base": None if sensor_to_base is None else np.asarray(sensor_to_base).tolist(),
            "origin": str(where), "trimmed_start_s": trimmed, **(extra or {})}
    return S.validate(S.Recording(frame, meta), where)


def _read_numeric_csv(path: Path, n_cols: int, name: str) -> np.ndarray:
    if not path.is_file():
        raise S.RecordingError(path, name, "an existing CSV file")
    if path.stat().st_size == 0:
        raise S.RecordingError(path, name, f"{n_cols} numeric columns (the file is empty)")
    try:
        df = pd.read_csv(path, header=None)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise S.RecordingError(path, name, f"a CSV with {n_cols} numeric columns ({exc})") from None
    if len(df) and not pd.to_numeric(df.iloc[0], errors="coerce").notna().all():
        df = df.iloc[1:]  # a header row
    if df.shape[1] != n_cols:
        raise S.RecordingError(path, name, f"{n_cols} columns, got {df.shape[1]}")
    values = df.apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    if len(values) == 0:
        raise S.RecordingError(path, name, f"at least one row of {n_cols} numbers (no data)")
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise S.RecordingError(path, f"{name}[column {c + 1}]", f"finite numbers (NaN or text at data row {r + 1})")
    return values


def _find(folder: Path, stems: tuple[str, ...]) -> Path | None:
    for stem in stems:
        hits = sorted(folder.glob(f"{stem}*.csv"))
        if hits:
            return hits[0]
    return None


def read_authors_csv(folder: str | Path, robot: str, sensor_to_base: np.ndarray | None = None) -> S.Recording:
    """Read a folder in the authors' CSV layout (joints 19, jacobian 37, sensor 7 columns)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise S.RecordingError(folder, "path", "a folder holding joints*.csv (+ jacobian*, sensor*)")
    jpath = _find(folder, ("joint",))
    if jpath is None:
        raise S.RecordingError(folder, "joints", "a file joints*.csv with 19 columns")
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
             + [(f"q{j}", "m" if j == 3 else "rad", True) for j in S.JOINTS]
             + [(f"qd{j}", "m/s" if j == 3 else "rad/s", True) for j in S.JOINTS]
             + [(f"tau{j}", "N" if j == 3 else "N·m", True) for j in S.JOINTS]
             + [(c, "N (F/T sensor, sensor frame)" if c.startswith("F") else "N·m (F/T sensor)", False)
                for c in S.WRENCH]
             + [(c, "spatial Jacobian entry, row-major", False) for c in S.JAC])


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


def read_generic_csv(path: str | Path, robot: str, mapping: dict, sensor_to_base: np.ndarray | None = None,
                     header: bool = True, rate_hz: float | None = None, delimiter: str = ",") -> S.Recording:
    """Read one CSV whose columns are named by ``mapping`` (canonical name → your column).

    ``mapping`` must name q1..q6, qd1..qd6, tau1..tau6 and ``t`` (or give ``rate_hz`` when the file has
    no time column); it may name the wrench and Jacobian columns. With ``header=False`` the values are
    0-based column indices; with a header they are column names (an integer is a position). Unmapped
    canonical columns that exist under their own name are used.
    """
    path = Path(path)
    if not path.is_file():
        raise S.RecordingError(path, "path", "an existing CSV file")
    if path.stat().st_size == 0:
        raise S.RecordingError(path, "t", "a CSV with data (the file is empty)")
    try:
        df = pd.read_csv(path, header=0 if header else None, sep=delimiter, engine="c")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError) as exc:
        raise S.RecordingError(path, "path", f"a readable CSV ({' '.join(str(exc).split())[:160]})") from None
    mapping = {k: v for k, v in mapping.items() if v is not None}  # a template's unfilled lines
    names = [c[0] for c in CANONICAL]
    for key in mapping:
        if key not in names:
            import difflib

            near = difflib.get_close_matches(str(key), names, n=1)
            raise S.RecordingError(path, f"mapping.{key}", "a canonical name (t, q1..q6, qd1..qd6, tau1..tau6, "
                                   f"Fx..Tz, J11..J66){f'; did you mean {near[0]!r}?' if near else ''}")
    if not header:
        bad = {k: v for k, v in mapping.items() if isinstance(v, bool) or not isinstance(v, int)}
        if bad:
            k = next(iter(bad))
            raise S.RecordingError(path, f"mapping.{k}", f"a 0-based column index with --no-header "
                                   f"(got {bad[k]!r})")
        if header is False and len(df) and df.shape[1] > 0 and \
                not pd.to_numeric(df.iloc[0], errors="coerce").notna().all():
            raise S.RecordingError(path, "header", "numbers in the first row with --no-header (it holds text: "
                                   "is there a header row? drop --no-header and map by name)")

    def source(name: str):
        if name in mapping:
            return mapping[name]
        return name if header and name in df.columns else None

    def col(name: str) -> np.ndarray:
        src = source(name)
        if src is None:
            have = list(df.columns)[:12] if header else f"{df.shape[1]} columns, 0..{df.shape[1] - 1}"
            raise S.RecordingError(path, name, f"a column for {name!r} in the mapping (have {have})")
        if isinstance(src, int) and not isinstance(src, bool):
            if not 0 <= src < df.shape[1]:
                raise S.RecordingError(path, f"mapping.{name}", f"a column index in 0..{df.shape[1] - 1} "
                                       f"(got {src})")
            series, label = df.iloc[:, src], f"{name} (column {src})"
        else:
            if src not in df.columns:
                raise S.RecordingError(path, src, f"a column for {name!r} (have {list(df.columns)[:12]}…)")
            series, label = df[src], src
        values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
        if not np.isfinite(values).all():
            row = int(np.argmax(~np.isfinite(values)))
            raise S.RecordingError(path, label, f"finite numbers (NaN or text at data row {row + 1})")
        return values

    if source("t") is not None:
        t = col("t")
    elif rate_hz is not None:
        t = np.arange(len(df)) / float(rate_hz)
    else:
        raise S.RecordingError(path, "t", "a time column in the mapping, or --rate HZ for a file without one")
    q, qd, tau = (np.column_stack([col(c) for c in g]) for g in (S.Q, S.QD, S.TAU))
    has = lambda group: all(source(c) is not None for c in group)  # noqa: E731
    wrench = (t, np.column_stack([col(c) for c in S.WRENCH])) if has(S.WRENCH) else None
    jac = (t, np.column_stack([col(c) for c in S.JAC])) if has(S.JAC) else None
    return assemble(t, q, qd, tau, robot, path, jacobian=jac, wrench=wrench,
                    sensor_to_base=sensor_to_base, rate_hz=rate_hz)


def concat_episodes(recs: list[S.Recording], paths: list) -> S.Recording:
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
                raise S.RecordingError(path, key, f"the same value as {paths[0]} ({want!r}); got {got!r}")
        if set(rec.frame.columns) != set(first.frame.columns):
            extra = sorted(set(rec.frame.columns) ^ set(first.frame.columns))
            raise S.RecordingError(path, extra[0], f"the same columns as {paths[0]} (differs in {extra[:4]})")
        s2b, s2b0 = rec.sensor_to_base, first.sensor_to_base
        if (s2b is None) != (s2b0 is None) or (s2b is not None and not np.allclose(s2b, s2b0)):
            raise S.RecordingError(path, "meta.sensor_to_base", f"the same sensor transform as {paths[0]}")
        f = rec.frame[list(first.frame.columns)].copy()
        f["t"] = f["t"] - f["t"].iloc[0] + t_next
        ids = {e: ep_next + i for i, e in enumerate(pd.unique(f["episode"]))}
        f["episode"] = f["episode"].map(ids).astype(np.int64)
        origins.append({"file": str(path), "episodes": sorted(ids.values()), "rows": len(f)})
        ep_next += len(ids)
        t_next = float(f["t"].iloc[-1]) + 1.0 / first.rate_hz
        frames.append(f)
    meta = dict(first.meta, origin=[o["file"] for o in origins], files=origins)
    return S.validate(S.Recording(pd.concat(frames, ignore_index=True), meta), paths[0])


def read_rosbag(path: str | Path, robot: str, topics: dict[str, str] | None = None,
                sensor_to_base: np.ndarray | None = None) -> S.Recording:
    """Read a ROS 1 or ROS 2 bag: joints (required), Jacobian and wrench (optional topics).

    Set a topic to ``None`` to skip it; a named topic that is not in the bag is an error.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    topics_given = dict(topics or {})
    topics = {**DEFAULT_TOPICS, **topics_given}
    if not path.exists():
        raise S.RecordingError(path, "path", "an existing ROS 1 .bag file or ROS 2 bag folder")
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own types for unreadable bags
        raise S.RecordingError(path, "path", f"a readable ROS bag ({exc})") from None
    try:
        available = {c.topic: c for c in reader.connections}
        asked = set(topics_given)
        streams: dict[str, tuple[list, list]] = {}
        for key, topic in topics.items():
            if topic is None:
                continue
            if topic in available:
                streams[key] = ([], [])
            elif key == "joints" or key in asked:  # a default optional topic may be absent
                raise S.RecordingError(path, f"topics.{key}", f"a topic in the bag: {topic!r} is "
                                       f"not there (have {sorted(available)})")
        conns = [available[topics[k]] for k in streams]
        for key in streams:
            conn = available[topics[key]]
            if conn.msgtype not in MSGTYPES[key]:
                raise S.RecordingError(path, f"topics.{key} ({conn.topic})", f"a topic of type "
                                       f"{' or '.join(MSGTYPES[key])} (it is {conn.msgtype})")
        by_topic = {topics[k]: k for k in streams}
        headers: dict[str, list] = {k: [] for k in streams}
        for conn, stamp, raw in reader.messages(connections=conns):
            key = by_topic[conn.topic]
            msg = reader.deserialize(raw, conn.msgtype)
            header = getattr(msg, "header", None)
            headers[key].append(None if header is None
                                else header.stamp.sec * 1_000_000_000 + header.stamp.nanosec)
            if key == "joints":
                vals = [np.asarray(msg.position, float)[:6], np.asarray(msg.velocity, float)[:6],
                        np.asarray(msg.effort, float)[:6]]
                if any(len(v) < 6 for v in vals):
                    raise S.RecordingError(path, f"topics.joints ({conn.topic})",
                                           "position, velocity and effort of at least 6 joints")
                value = np.concatenate(vals)
            elif key == "jacobian":
                value = np.asarray(msg.data, float)
                if value.size != 36:
                    raise S.RecordingError(path, f"topics.jacobian ({conn.topic})",
                                           f"36 entries (6×6 row-major), got {value.size}")
            else:
                w = msg.wrench
                value = np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])
            streams[key][0].append(stamp)
            streams[key][1].append(value)
    finally:
        reader.close()
    if not streams["joints"][0]:
        raise S.RecordingError(path, "topics.joints", f"messages on {topics['joints']!r} (none)")
    # one clock for every stream: header stamps only when every message read carries one
    clock = "header" if all(h is not None for hs in headers.values() for h in hs) else "bag"
    if clock == "header":
        for key in streams:
            streams[key] = (headers[key], streams[key][1])
    t0 = streams["joints"][0][0]  # integer nanoseconds: subtract before going to float seconds

    def seconds(ns: list[int]) -> np.ndarray:
        return np.array([(x - t0) * 1e-9 for x in ns])

    tj, js = seconds(streams["joints"][0]), np.asarray(streams["joints"][1])
    opt = {k: (seconds(v[0]), np.asarray(v[1])) for k, v in streams.items() if k != "joints" and v[0]}
    return assemble(tj, js[:, :6], js[:, 6:12], js[:, 12:18], robot, path,
                    jacobian=opt.get("jacobian"), wrench=opt.get("wrench"),
                    sensor_to_base=sensor_to_base, extra={"clock": clock, "first_joint_stamp_ns": int(t0)})


def write_rosbag(rec: S.Recording, path: str | Path, version: int = 2,
                 topics: dict[str, str] | None = None) -> Path:
    """Write a recording as a ROS 1 or ROS 2 bag with the standard message types.

    Used by the tests and to hand simulated data to ROS tools.
    """
    from rosbags.typesys import Stores, get_typestore

    topics = {**DEFAULT_TOPICS, **(topics or {})}
    path = Path(path)
    store = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    f = rec.frame

    t0 = 1_700_000_000 * 1_000_000_000  # an epoch stamp, in integer nanoseconds

    def header(ns: int):
        stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return Header(stamp=stamp, frame_id="") if version == 2 else Header(seq=0, stamp=stamp,
                                                                            frame_id="")

    if version == 1:
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
        ser = store.serialize_ros1
    else:
        from rosbags.rosbag2 import Writer

        writer = Writer(path, version=9)
        ser = store.serialize_cdr
    with writer:
        cj = writer.add_connection(topics["joints"], "sensor_msgs/msg/JointState", typestore=store)
        cJ = writer.add_connection(topics["jacobian"], "std_msgs/msg/Float64MultiArray", typestore=store) \
            if rec.has("jacobian") else None
        cw = writer.add_connection(topics["wrench"], "geometry_msgs/msg/WrenchStamped", typestore=store) \
            if rec.has("wrench") else None
        Layout, Dim = T["std_msgs/msg/MultiArrayLayout"], T["std_msgs/msg/MultiArrayDimension"]
        Vec, Wrench, WS = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Wrench"], \
            T["geometry_msgs/msg/WrenchStamped"]
        JS, FMA = T["sensor_msgs/msg/JointState"], T["std_msgs/msg/Float64MultiArray"]
        names = [f"joint{j}" for j in S.JOINTS]
        for row in f.itertuples(index=False):
            r = row._asdict()
            stamp = t0 + int(round(r["t"] * 1e9))
            msg = JS(header=header(stamp), name=names, position=np.array([r[c] for c in S.Q]),
                     velocity=np.array([r[c] for c in S.QD]), effort=np.array([r[c] for c in S.TAU]))
            writer.write(cj, stamp, ser(msg, JS.__msgtype__))
            if cJ is not None:
                layout = Layout(dim=[Dim(label="rows", size=6, stride=36), Dim(label="cols", size=6, stride=6)],
                                data_offset=0)
                writer.write(cJ, stamp, ser(FMA(layout=layout, data=np.array([r[c] for c in S.JAC])),
                                            FMA.__msgtype__))
            if cw is not None:
                w = Wrench(force=Vec(x=r["Fx"], y=r["Fy"], z=r["Fz"]),
                           torque=Vec(x=r["Tx"], y=r["Ty"], z=r["Tz"]))
                writer.write(cw, stamp, ser(WS(header=header(stamp), wrench=w), WS.__msgtype__))
    return path


FORMATS = ("parquet", "authors-csv", "csv", "rosbag")
#: the message types each bag stream may have
MSGTYPES = {"joints": ("sensor_msgs/msg/JointState",),
            "jacobian": ("std_msgs/msg/Float64MultiArray",),
            "wrench": ("geometry_msgs/msg/WrenchStamped",)}


def read_any(path, fmt: str, robot: str | None = None, mapping: dict | None = None,
             topics: dict | None = None, sensor_to_base=None, header: bool = True, rate_hz: float | None = None,
             delimiter: str = ",") -> S.Recording:
    """Dispatch on ``fmt`` (one of ``FORMATS``); a list of paths becomes the episodes of one recording."""
    if isinstance(path, (list, tuple)):
        if not path:
            raise S.RecordingError(None, "path", "at least one recording")
        recs = [read_any(p, fmt, robot, mapping, topics, sensor_to_base, header, rate_hz, delimiter) for p in path]
        return concat_episodes(recs, list(path))
    if fmt == "parquet":
        return S.read_parquet(path)
    if robot not in S.ROBOTS:
        raise S.RecordingError(path, "robot", f"one of {S.ROBOTS} for a {fmt} recording (got {robot!r})")
    if fmt == "authors-csv":
        return read_authors_csv(path, robot, sensor_to_base)
    if fmt == "csv":
        return read_generic_csv(path, robot, mapping or {}, sensor_to_base, header, rate_hz, delimiter)
    if fmt == "rosbag":
        return read_rosbag(path, robot, topics, sensor_to_base)
    raise S.RecordingError(path, "format", f"one of {FORMATS} (got {fmt!r})")
