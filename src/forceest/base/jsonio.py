"""The one reader of JSON that comes from outside this process: a model folder's manifest and configs, a
recording's forceest metadata, a ``--sensor-to-base`` file.

Bounded before the work: a file over :data:`MAX_BYTES` is refused from its size, before it is read; a document
nested deeper than :data:`MAX_DEPTH` levels is refused with one line naming the file and field (Python's decoder
recurses once per level, so 100,000 brackets ended in a RecursionError traceback).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from forceest.base.errors import RecordingError

MAX_BYTES = 64 * 2**20  #: a manifest, config or metadata block is kilobytes; a model's largest config ~1 MiB
MAX_DEPTH = 64  #: forceest writes at most 5 levels


def _depth(obj) -> int:
    """How deeply ``obj`` nests lists and dicts (iterative: a deep document cannot overflow the stack here)."""
    deepest, todo = 0, [(obj, 1)]
    while todo:
        item, level = todo.pop()
        if isinstance(item, (list, dict)):
            deepest = max(deepest, level)
            todo.extend((v, level + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def loads(raw: bytes | str, where, field: str, error=RecordingError):
    """``json.loads(raw)``, or ``error(where, field, expected)`` when ``raw`` is too large, not JSON or too deep."""
    if len(raw) > MAX_BYTES:
        raise error(where, field, f"JSON of at most {MAX_BYTES // 2**20} MiB (got {len(raw) / 2**20:.0f} MiB)")
    try:
        obj = json.loads(raw)
    except RecursionError:
        obj = None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise error(where, field, f"valid JSON ({exc})") from None
    if obj is None and raw.strip() not in (b"null", "null") or _depth(obj) > MAX_DEPTH:
        raise error(where, field, f"JSON nested at most {MAX_DEPTH} levels deep (this one is deeper: not a file "
                    "forceest wrote)")
    return obj


def read(path: str | os.PathLike, field: str, error=RecordingError, what: str = "a JSON file"):
    """The JSON in ``path``: a regular file of at most :data:`MAX_BYTES`, read whole only then."""
    path = Path(path)
    if not path.is_file():
        raise error(path, field, f"{what} (not found)" if not path.exists() else f"{what}, a regular file")
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise error(path, field, f"{what} of at most {MAX_BYTES // 2**20} MiB (this one is {size / 2**20:.0f} MiB)")
    return loads(path.read_bytes(), path, field, error)
