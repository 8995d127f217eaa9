"""Atomic writes (temp file or folder + rename) and checked reads for every output forceest produces.

A temporary sibling is named ``.{name}.{pid}.{random}.tmp`` (``.tmpdir`` for folders). It is removed on
any exception; one left by a killed process (its pid no longer running) is removed by the next write
to the same path. Outputs follow the umask. Parquet is written with page checksums (CRC32) and read
with their verification, so a corrupted file is refused instead of read as numbers.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pandas as pd

from forceest.errors import RecordingError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def clean_orphans(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary siblings of ``path`` left by processes that no longer run."""
    path = Path(path)
    removed = []
    if not path.parent.is_dir():
        return removed
    for tmp in path.parent.glob(f".{path.name}.*.tmp*"):
        parts = tmp.name[len(path.name) + 2:].split(".")
        pid = int(parts[0]) if parts and parts[0].isdigit() else None
        if pid is not None and (pid == os.getpid() or _alive(pid)):
            continue
        if tmp.is_dir() and not tmp.is_symlink():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
        removed.append(tmp)
    return removed


def _check_target(path: Path, folder: bool) -> None:
    if not path.parent.exists():
        raise RecordingError(path, "out", f"an existing folder ({path.parent} does not exist)")
    if not path.parent.is_dir():
        raise RecordingError(path, "out", f"a path inside a folder ({path.parent} is a file)")
    if folder and path.exists() and not path.is_dir():
        raise RecordingError(path, "out", "a folder path, not an existing file")
    if not folder and path.is_dir():
        raise RecordingError(path, "out", "a file path, not a folder")
    if not os.access(path.parent, os.W_OK):
        raise RecordingError(path, "out", f"a writable folder ({path.parent} is not writable)")


def atomic_path(path: str | os.PathLike) -> Path:
    """A new temporary sibling of ``path`` to write to; rename it onto ``path`` when complete."""
    path = Path(path)
    _check_target(path, folder=False)
    clean_orphans(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise RecordingError(path, "out", f"a writable folder ({path.parent}: {exc.strerror})") from None
    os.close(fd)
    return Path(tmp)


def check_out(path: str | os.PathLike) -> Path:
    """Fail early (before any work) when ``path`` cannot be written; return it as a Path."""
    atomic_path(path).unlink()
    return Path(path)


def check_out_dir(path: str | os.PathLike) -> Path:
    """Fail early when a folder output cannot be created or replaced at ``path``; return it as a Path."""
    path = Path(path)
    _check_target(path, folder=True)
    try:
        tempfile.TemporaryDirectory(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmpdir", dir=path.parent).cleanup()
    except OSError as exc:
        raise RecordingError(path, "out", f"a writable folder ({path.parent}: {exc.strerror})") from None
    return path


@contextmanager
def atomic(path: str | os.PathLike):
    """Yield a temporary sibling path; rename it onto ``path`` only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = atomic_path(path)
    try:
        yield tmp
        if tmp.exists():
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; an output follows the umask
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


@contextmanager
def atomic_dir(path: str | os.PathLike):
    """Yield a temporary sibling folder; it replaces ``path`` (a folder, or nothing) only on success.

    The old folder is moved aside before the rename and deleted after, so ``path`` is at every
    moment either the old complete folder or the new complete one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _check_target(path, folder=True)
    clean_orphans(path)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmpdir", dir=path.parent))
    except OSError as exc:
        raise RecordingError(path, "out", f"a writable folder ({path.parent}: {exc.strerror})") from None
    old = None
    try:
        yield tmp
        mode = 0o777 & ~_umask()
        for sub in [tmp, *(p for p in tmp.rglob("*") if p.is_dir())]:
            os.chmod(sub, mode)
        if path.exists():
            old = path.parent / f".{path.name}.{os.getpid()}.old.tmpdir"
            os.replace(path, old)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and old.exists():
            shutil.rmtree(old, ignore_errors=True)


def write_text(path, text: str) -> Path:
    with atomic(path) as tmp:
        Path(tmp).write_text(text)
    return Path(path)


def write_json(path, obj) -> Path:
    return write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=float) + "\n")


META_KEY = b"forceest"


def write_frame(path, frame: pd.DataFrame, meta: dict | None = None) -> Path:
    """A DataFrame as Parquet (page checksums on) with JSON metadata under the ``forceest`` key."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[META_KEY] = json.dumps(meta or {}, sort_keys=True, default=float).encode()
    with atomic(path) as tmp:
        pq.write_table(table.replace_schema_metadata(md), tmp, write_page_checksum=True)
    return Path(path)


def read_table(path, columns: list[str] | None = None):
    """A Parquet file as a pyarrow Table, its page checksums verified; one clear error otherwise."""
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise RecordingError(path, "path", "an existing Parquet file")
    if path.stat().st_size == 0:
        raise RecordingError(path, "path", "a non-empty Parquet file (the file is empty)")
    try:
        return pq.read_table(path, columns=columns, page_checksum_verification=True)
    except OSError as exc:
        if "CRC" in str(exc) or "checksum" in str(exc):
            raise RecordingError(path, "path", "an intact Parquet file (a page checksum does not match: "
                                 "the file is corrupted)") from None
        raise RecordingError(path, "path", f"a readable Parquet file ({exc})") from None
    except Exception as exc:  # pyarrow raises several types (ArrowInvalid, …) for damaged files
        raise RecordingError(path, "path", f"a readable Parquet file ({type(exc).__name__}: {exc})") from None


def read_meta(path) -> dict:
    """Only the forceest metadata of a Parquet file (reads the footer, not the data)."""
    import pyarrow.parquet as pq

    try:
        raw = (pq.read_schema(path).metadata or {}).get(META_KEY, b"{}")
    except Exception as exc:
        raise RecordingError(path, "path", f"a readable Parquet file ({type(exc).__name__}: {exc})") from None
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        raise RecordingError(path, "meta", "forceest metadata as JSON (it does not parse)") from None


def read_frame(path, columns: list[str] | None = None) -> tuple[pd.DataFrame, dict]:
    table = read_table(path, columns)
    raw = (table.schema.metadata or {}).get(META_KEY, b"{}")
    try:
        meta = json.loads(raw)
    except json.JSONDecodeError:
        raise RecordingError(path, "meta", "forceest metadata as JSON (it does not parse)") from None
    return table.to_pandas(), meta


def write_csv(path, frame: pd.DataFrame) -> Path:
    with atomic(path) as tmp:
        frame.to_csv(tmp, index=False)
    return Path(path)


def sha256(path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
