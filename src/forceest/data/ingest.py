"""A lab's own recordings, as ``params.yaml`` lists them (``data.source: files``), read into canonical recordings.

An entry is a path (Parquet) or ``{path, format, …}`` with the options of :func:`forceest.data.readers.read_any`
(``mapping``, ``header``, ``rate_hz``, ``delimiter``, ``topics``, ``sensor_to_base``); a free-space entry may be a
list of them (the episodes of one recording). What each entry names is kept in the recording's metadata
(``files``), so every page of the book can name the files it was built from.
"""

from __future__ import annotations

import sys

from forceest.base.config import Params
from forceest.base.errors import visible
from forceest.base.names import kind as arm_kind
from forceest.data import plausible, schema

#: the recordings a lab lists per robot: free space (required), contact (required), the unloaded reference run
KINDS = ("freespace", "contact", "reference")


def read_entry(params: Params, kind: str, robot: str) -> schema.Recording | None:
    """The recording ``data.{kind}.{robot}`` names (None for a reference run that is not listed); a unit's
    (``si_b``) is a recording of its kind (``meta.robot: si``)."""
    from forceest.data.readers import concat_episodes, read_any

    spec = getattr(params.data, kind).get(robot)
    if spec is None:
        if kind == "reference":
            return None
        raise schema.RecordingError("params.yaml", f"data.{kind}.{robot}",
                                    "a recording path or {path, format, …} (or, for free space, a list of "
                                    "them) for data.source: files")
    specs = spec if isinstance(spec, list) else [spec]
    if kind != "freespace" and len(specs) != 1:
        raise schema.RecordingError("params.yaml", f"data.{kind}.{robot}", f"one {kind} recording")
    recs, paths = [], []
    for one in specs:
        one = {"path": one} if isinstance(one, str) else dict(one)
        path = one.pop("path", None)
        if path is None:
            raise schema.RecordingError("params.yaml", f"data.{kind}.{robot}.path", "the recording's path")
        fmt = one.pop("format", "parquet")
        s2b = one.pop("sensor_to_base", None)
        recs.append(read_any(path, fmt, robot=arm_kind(robot), sensor_to_base=s2b, **one))
        paths.append(path)
        for warning in plausible.check(recs[-1], path, kind):  # what the CLI's routes check, file by file
            print(visible(f"data.{kind}.{robot}: warning: {warning}"), file=sys.stderr)
    rec = concat_episodes(recs, paths)  # several free-space files: the episodes of one recording
    rec.meta["kind"] = kind
    rec.meta.setdefault("origin", str(paths[0]))  # a Parquet file keeps no path of its own: the page names it
    return rec
