"""ROS 1 (``.bag``) and ROS 2 (folder) bags through ``rosbags``: the streams of a bag, and a recording written as one.

:func:`read_streams` gives the joint, Jacobian and wrench streams on one clock; putting them on the joint
stream's clock as a recording is :func:`forceest.data.readers.read_rosbag`'s. In a bag every stream is
timed by the same clock: the header stamps when every stream read has a header, else the bag's receive
stamps for all of them (mixing the two would put the Jacobian — ``Float64MultiArray``, no header — one
message off in about half of the rows).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forceest.data import schema

DEFAULT_TOPICS = {
    "joints": "/PSM1/measured_js",  # sensor_msgs/JointState
    "jacobian": "/PSM1/spatial/jacobian",  # std_msgs/Float64MultiArray, 6×6 row-major
    "wrench": "/measured_cf",  # geometry_msgs/WrenchStamped (the ATI sensor)
}
#: the message types each bag stream may have
MSGTYPES = {"joints": ("sensor_msgs/msg/JointState",),
            "jacobian": ("std_msgs/msg/Float64MultiArray",),
            "wrench": ("geometry_msgs/msg/WrenchStamped",)}


# --- reading -----------------------------------------------------------------------------------

def _open(path: Path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    if not path.exists():
        raise schema.RecordingError(path, "path", "an existing ROS 1 .bag file or ROS 2 bag folder")
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own types for unreadable bags
        raise schema.RecordingError(path, "path", f"a readable ROS bag ({exc})") from None
    return reader


def _connections(path: Path, reader, topics: dict, asked: set) -> dict:
    """{stream: connection} of the topics to read; a named (or the joints') topic must be there, of its type."""
    available = {c.topic: c for c in reader.connections}
    chosen = {}
    for key, topic in topics.items():
        if topic is None:
            continue
        if topic in available:
            chosen[key] = available[topic]
        elif key == "joints" or key in asked:  # a default optional topic may be absent
            raise schema.RecordingError(path, f"topics.{key}", f"a topic in the bag: {topic!r} is "
                                        f"not there (have {sorted(available)})")
    for key, conn in chosen.items():
        if conn.msgtype not in MSGTYPES[key]:
            raise schema.RecordingError(path, f"topics.{key} ({conn.topic})", f"a topic of type "
                                        f"{' or '.join(MSGTYPES[key])} (it is {conn.msgtype})")
    return chosen


def _value(path: Path, key: str, topic: str, msg) -> np.ndarray:
    """One message as numbers: q, q̇, τ of six joints (18); a 6×6 Jacobian (36); a wrench (6)."""
    if key == "joints":
        vals = [np.asarray(msg.position, float)[:6], np.asarray(msg.velocity, float)[:6],
                np.asarray(msg.effort, float)[:6]]
        if any(len(v) < 6 for v in vals):
            raise schema.RecordingError(path, f"topics.joints ({topic})",
                                        "position, velocity and effort of at least 6 joints")
        return np.concatenate(vals)
    if key == "jacobian":
        value = np.asarray(msg.data, float)
        if value.size != 36:
            raise schema.RecordingError(path, f"topics.jacobian ({topic})",
                                        f"36 entries (6×6 row-major), got {value.size}")
        return value
    w = msg.wrench
    return np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])


def _messages(path: Path, reader, chosen: dict) -> tuple[dict, dict]:
    """{stream: ([receive stamp ns], [values])} and {stream: [header stamp ns, or None without a header]}."""
    streams: dict[str, tuple[list, list]] = {k: ([], []) for k in chosen}
    headers: dict[str, list] = {k: [] for k in chosen}
    by_topic = {conn.topic: k for k, conn in chosen.items()}
    for conn, stamp, raw in reader.messages(connections=list(chosen.values())):
        key = by_topic[conn.topic]
        msg = reader.deserialize(raw, conn.msgtype)
        header = getattr(msg, "header", None)
        headers[key].append(None if header is None else header.stamp.sec * 1_000_000_000 + header.stamp.nanosec)
        streams[key][0].append(stamp)
        streams[key][1].append(_value(path, key, conn.topic, msg))
    return streams, headers


def read_streams(path: str | Path, topics: dict[str, str] | None = None) -> tuple[dict, str, int]:
    """The streams of a bag → ({stream: (t [s from the first joint sample], values)}, clock, first joint stamp [ns]).

    Streams without messages are left out; the joints must have some. ``clock`` is ``"header"`` when every
    message read has a header stamp, else ``"bag"`` (the receive stamps). Set a topic to ``None`` to skip it;
    a named topic that is not in the bag is an error.
    """
    path = Path(path)
    topics_given = dict(topics or {})
    topics = {**DEFAULT_TOPICS, **topics_given}
    reader = _open(path)
    try:
        streams, headers = _messages(path, reader, _connections(path, reader, topics, set(topics_given)))
    finally:
        reader.close()
    if not streams["joints"][0]:
        raise schema.RecordingError(path, "topics.joints", f"messages on {topics['joints']!r} (none)")
    # one clock for every stream: header stamps only when every message read carries one
    clock = "header" if all(h is not None for hs in headers.values() for h in hs) else "bag"
    if clock == "header":
        streams = {key: (headers[key], values) for key, (_, values) in streams.items()}
    t0 = streams["joints"][0][0]  # integer nanoseconds: subtract before going to float seconds

    def seconds(ns: list[int]) -> np.ndarray:
        return np.array([(x - t0) * 1e-9 for x in ns])

    out = {k: (seconds(v[0]), np.asarray(v[1])) for k, v in streams.items() if v[0]}
    return out, clock, t0


# --- writing -----------------------------------------------------------------------------------

def _writer(path: Path, version: int, store):
    """A bag writer of ``version`` and its message serialiser."""
    if version == 1:
        from rosbags.rosbag1 import Writer

        return Writer(path), store.serialize_ros1
    from rosbags.rosbag2 import Writer

    return Writer(path, version=9), store.serialize_cdr


def write_rosbag(rec: schema.Recording, path: str | Path, version: int = 2,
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
    t0 = 1_700_000_000 * 1_000_000_000  # an epoch stamp, in integer nanoseconds

    def header(ns: int):
        stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return Header(stamp=stamp, frame_id="") if version == 2 else Header(seq=0, stamp=stamp, frame_id="")

    writer, ser = _writer(path, version, store)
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
        names = [f"joint{j}" for j in schema.JOINTS]
        for row in rec.frame.itertuples(index=False):
            r = row._asdict()
            stamp = t0 + int(round(r["t"] * 1e9))
            msg = JS(header=header(stamp), name=names, position=np.array([r[c] for c in schema.Q]),
                     velocity=np.array([r[c] for c in schema.QD]), effort=np.array([r[c] for c in schema.TAU]))
            writer.write(cj, stamp, ser(msg, JS.__msgtype__))
            if cJ is not None:
                layout = Layout(dim=[Dim(label="rows", size=6, stride=36), Dim(label="cols", size=6, stride=6)],
                                data_offset=0)
                writer.write(cJ, stamp, ser(FMA(layout=layout, data=np.array([r[c] for c in schema.JAC])),
                                            FMA.__msgtype__))
            if cw is not None:
                w = Wrench(force=Vec(x=r["Fx"], y=r["Fy"], z=r["Fz"]), torque=Vec(x=r["Tx"], y=r["Ty"], z=r["Tz"]))
                writer.write(cw, stamp, ser(WS(header=header(stamp), wrench=w), WS.__msgtype__))
    return path
