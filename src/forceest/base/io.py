"""Atomic writes (temp file or folder + rename) and checked reads for every output forceest produces.

A temporary sibling is named ``.{name}.{pid}.{random}.tmp`` (``.tmpdir`` for folders). It is removed on
any exception; one left by a killed process (its pid no longer running) is removed by the next write
to the same path. Outputs follow the umask. Parquet is written with page checksums (CRC32) and read
with their verification, so a corrupted file is refused instead of read as numbers.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pandas as pd

from forceest.base import jsonio
from forceest.base.errors import RecordingError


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
        if tmp.name.endswith(".old.tmpdir") and not path.exists():  # killed between moving aside and renaming
            os.replace(tmp, path)  # put the old complete folder back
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
    try:
        os.fsdecode(path).encode("utf-8")
    except UnicodeEncodeError:  # pyarrow encodes a path as UTF-8: deep inside it, this was a bare UnicodeEncodeError
        raise RecordingError(path, "out", "a file name in UTF-8 (this one holds bytes that are not: rename it)") \
            from None
    if path.exists() and not (path.is_file() or path.is_dir()):  # a rename would put a file in its place
        raise RecordingError(path, "out", "a file path (this is a device, FIFO or socket, which writing would replace "
                             "with a file)")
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


def check_space(path: str | os.PathLike, need_bytes: float, what: str = "out") -> None:
    """Fail before the work when the device that would hold ``path`` has less than ``need_bytes`` free."""
    probe = Path(path).absolute()
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    if free < need_bytes:
        raise RecordingError(path, what, f"about {need_bytes / 1e6:.0f} MB free on its device to write it "
                             f"(only {free / 1e6:.0f} MB free under {probe}: free some space or write elsewhere)")


#: errno values of a full device (ENOSPC) and of an exceeded quota (EDQUOT)
DISK_FULL = (28, 122)


def disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` is a write that failed for want of space (an OSError, or torch.save's RuntimeError)."""
    if isinstance(exc, OSError):
        return exc.errno in DISK_FULL
    text = str(exc)
    return isinstance(exc, RuntimeError) and ("file write failed" in text or "No space left" in text)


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


_RENAME_EXCHANGE, _RENAME_NOREPLACE = 2, 1  # renameat2 flags (Linux ≥ 3.15)


def _renameat2(src: Path, dst: Path, flag: int) -> bool:
    """Linux renameat2 with ``flag``; False where the system or file system lacks it (then a fallback runs)."""
    import ctypes
    import errno

    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    at_fdcwd = -100
    if fn(at_fdcwd, os.fsencode(src), at_fdcwd, os.fsencode(dst), flag) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(dst))


def _commit_dir(tmp: Path, path: Path, replace: bool) -> Path | None:
    """Put the complete folder ``tmp`` at ``path``; return where the old folder went (to delete), if any.

    With ``replace``, an existing ``path`` is swapped with ``tmp`` in one atomic exchange, so ``path`` is
    at every instant the old or the new complete folder (where the exchange is unsupported: move aside,
    rename, and a killed process's moved-aside folder is put back by the next write). Without it, a
    folder that appeared at ``path`` since the start (another writer) is refused, not replaced."""
    if not replace:
        if path.is_dir() and not path.is_symlink() and not any(path.iterdir()):
            os.rmdir(path)  # an empty folder given as the output is taken
        if _renameat2(tmp, path, _RENAME_NOREPLACE):
            return None
        if path.exists() and (not path.is_dir() or any(path.iterdir())):
            raise FileExistsError(path)
        os.replace(tmp, path)
        return None
    if path.exists() and _renameat2(tmp, path, _RENAME_EXCHANGE):
        return tmp  # tmp now holds the old folder
    old = None
    if path.exists():
        old = path.parent / f".{path.name}.{os.getpid()}.old.tmpdir"
        os.replace(path, old)
    os.replace(tmp, path)
    return old


@contextmanager
def atomic_dir(path: str | os.PathLike, replace: bool = True):
    """Yield a temporary sibling folder; it becomes ``path`` only on success.

    ``replace``: an existing folder at ``path`` is replaced (atomically: see :func:`_commit_dir`);
    without it, a non-empty folder there at commit time is refused with a RecordingError (a second
    writer), and this folder is discarded.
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
        try:
            old = _commit_dir(tmp, path, replace)
        except FileExistsError:
            raise RecordingError(path, "out", "a new folder (another process wrote one here while this one "
                                 "worked: left as it is; pass --force to replace it)") from None
    finally:
        if tmp.exists() and tmp != old:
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


def _kind(mode: int) -> str:
    import stat

    return ("a folder" if stat.S_ISDIR(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")


def missing_file(path, what: str) -> str:
    """What a reader expected of ``path``, which is not a regular file: 'an existing {what}' where nothing is there,
    else 'a regular {what} (this is a FIFO (named pipe))' (a FIFO or a device was told "not found")."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return f"an existing {what}"
    return f"a regular {what} (this is {_kind(mode)})"


def read_table(path, columns: list[str] | None = None):
    """A Parquet file as a pyarrow Table, its page checksums verified; one clear error otherwise."""
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise RecordingError(path, "path", missing_file(path, "Parquet file"))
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
    return jsonio.loads(raw, path, "meta")


def read_frame(path, columns: list[str] | None = None) -> tuple[pd.DataFrame, dict]:
    table = read_table(path, columns)
    raw = (table.schema.metadata or {}).get(META_KEY, b"{}")
    return table.to_pandas(), jsonio.loads(raw, path, "meta")


def copy_file(src, dst) -> Path:
    """``src``'s bytes at ``dst``, written atomically (a table one stage wrote that another stage's folder holds)."""
    import shutil

    with atomic(dst) as tmp:
        shutil.copyfile(src, tmp)
    return Path(dst)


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


# --- small, safe reads of the YAML a user writes (params.yaml, mapping files) --------------------------



def short(value, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters: what a message may echo of a user's value."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 1]}… ({len(text)} characters)"



def read_small(path: str | os.PathLike, limit: int, error=ValueError, what: str = "a file",
               small: str = "a small file") -> bytes:
    """The bytes of a small regular file, or ``error(message)``: opened without blocking, its kind read from the open
    descriptor (a FIFO would block for ever, a device never end), then at most ``limit`` bytes read."""
    import stat

    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise error(f"{path}: expected {what} ({'not found' if exc.errno == errno.ENOENT else exc.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{path}: expected {what}, a regular file (this is {_kind(st.st_mode)})")
        if st.st_size > limit:
            raise error(f"{path}: expected {small} (at most {limit} bytes), got {st.st_size} bytes")
        chunks, left = [], limit + 1
        while left > 0 and (chunk := os.read(fd, min(left, 1 << 20))):
            chunks.append(chunk)
            left -= len(chunk)
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit:
        raise error(f"{path}: expected {small} (at most {limit} bytes); it grew while it was read")
    return data
