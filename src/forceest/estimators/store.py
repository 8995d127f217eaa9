"""Model folders: written atomically with a manifest, refused when partial, tampered or mismatched.

A model folder holds one sub-folder per estimator and ``manifest.json``, written last by the fitting
code (the pipeline's ``train`` stage and ``forceest train`` alike)::

    {"schema": "forceest.model/1", "robot": "si", "rate_hz": 200.0, "methods": [...],
     "forceest": "0.1.0", "files": {"lstm/joint1.pt": "<sha256>", ...}, ...}

The folder appears under its name only when complete (temp folder + rename), so a killed or failed
``train`` leaves the old model or none. :func:`load_model` checks the manifest, every file's sha256, the
robot, the rate and that the paper's four methods are there (unless a subset is asked for). Each method's
class is the one its own ``config.json`` names (``"name"``), not a guess from the folder's name.
"""

from __future__ import annotations

import json
from pathlib import Path

from forceest.base import io, jsonio
from forceest.base.errors import ModelError

MANIFEST = "manifest.json"
MODEL_SCHEMA = "forceest.model/1"


def save_model(folder: str | Path, estimators: dict, *, robot: str, rate_hz: float, extra: dict | None = None,
               replace: bool = True) -> dict:
    """Save fitted estimators into ``folder`` atomically; return the manifest written. ``replace=False``: a
    folder that another writer put at ``folder`` meanwhile is refused, not replaced (see ``io.atomic_dir``)."""
    import forceest

    with io.atomic_dir(folder, replace=replace) as tmp:
        for name, est in estimators.items():
            try:
                est.save(tmp / name)
            except (OSError, RuntimeError) as exc:
                if not io.disk_full(exc):
                    raise
                raise ModelError(folder, "out", f"room on its device to write the model ({name} failed: the disk "
                                 "is full; nothing was left behind, the old model, if any, is untouched)") from None
        files = {p.relative_to(tmp).as_posix(): io.sha256(p) for p in sorted(tmp.rglob("*")) if p.is_file()}
        manifest = {"schema": MODEL_SCHEMA, "robot": robot, "rate_hz": float(rate_hz),
                    "methods": list(estimators), "forceest": forceest.__version__, "files": files,
                    **(extra or {})}
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2, sort_keys=True, default=float) + "\n")
    return manifest


def read_manifest(folder: str | Path) -> dict:
    """The manifest of a model folder, checked for shape; a ModelError naming what is wrong otherwise."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ModelError(folder, "model", "a model folder written by `forceest train` or the pipeline "
                         "(not found)" if not folder.exists() else "a model folder, not a file")
    path = folder / MANIFEST
    if path.exists() and not path.is_file():
        raise ModelError(path, "manifest", f"the manifest that training writes last, {io.missing_file(path, 'file')}")
    if not path.is_file():
        raise ModelError(path, "manifest", "the manifest that training writes last (missing: not a model "
                         "folder, written by an older forceest, or an interrupted train — train again)")
    man = jsonio.read(path, "manifest", ModelError, "the manifest")
    if not isinstance(man, dict) or man.get("schema") != MODEL_SCHEMA:
        got = man.get("schema") if isinstance(man, dict) else man
        raise ModelError(path, "schema", f"{MODEL_SCHEMA!r} (got {got!r:.60})")
    for key, kind in (("robot", str), ("rate_hz", (int, float)), ("methods", list), ("files", dict)):
        if not isinstance(man.get(key), kind):
            raise ModelError(path, key, f"a {getattr(kind, '__name__', 'number')} (got {man.get(key)!r:.60})")
    _check_version(path, man.get("forceest"))
    return man


def _version(text) -> tuple[int, ...] | None:
    import re

    m = re.match(r"(\d+)\.(\d+)(?:\.(\d+))?", str(text))
    return None if m is None else tuple(int(x or 0) for x in m.groups())


def _check_version(path: Path, written) -> None:
    """A manifest's ``forceest`` version (the package that wrote it): none (older models) is accepted; a newer
    major.minor than this package's is refused (its format may differ); patch releases share the format."""
    import forceest

    if written is None:
        return
    got, mine = _version(written), _version(forceest.__version__)
    if got is None:
        raise ModelError(path, "forceest", f"the version of forceest that wrote the model, like "
                         f"{forceest.__version__!r} (got {written!r:.40})")
    if mine is not None and got[:2] > mine[:2]:
        raise ModelError(path, "forceest", f"a model written by forceest {'.'.join(map(str, mine[:2]))}.x or "
                         f"older (this one was written by forceest {written}, a newer format: upgrade forceest "
                         "or train the model again with this one)")


def load_model(folder: str | Path, *, robot: str | None = None, rate_hz: float | None = None,
               methods: list[str] | None = None) -> tuple[dict, dict]:
    """Load and verify a model folder → ({name: estimator}, manifest).

    ``robot`` / ``rate_hz``: what the recording needs (a mismatch is refused). ``methods``: a subset
    to load; without it the folder must hold the paper's four methods.
    """
    from forceest.estimators import ESTIMATORS

    folder = Path(folder)
    man = read_manifest(folder)
    where = folder / MANIFEST
    if robot is not None and man["robot"] != robot:
        raise ModelError(where, "robot", f"a model of the recording's robot {robot!r} (this one is for "
                         f"{man['robot']!r})")
    if rate_hz is not None and abs(float(man["rate_hz"]) - float(rate_hz)) > 1e-9:
        raise ModelError(where, "rate_hz", f"the recording's rate after resampling, {rate_hz:g} Hz (the model "
                         f"was trained at {man['rate_hz']:g} Hz)")
    have = [m for m in man["methods"] if isinstance(m, str)]
    if methods:
        unknown = [m for m in methods if m not in have]
        if unknown:
            raise ModelError(where, "methods", f"methods this model has ({have}); not there: {unknown}")
        wanted = list(methods)
    else:
        missing = [m for m in ESTIMATORS if m not in have]
        if missing:
            raise ModelError(where, "methods", f"the paper's four methods {list(ESTIMATORS)} (a partial model: "
                             f"{missing} missing; pass --methods to use a subset)")
        wanted = have
    _verify_files(folder, man, wanted)
    return {name: load_estimator(folder / name, method=name) for name in wanted}, man


def _verify_files(folder: Path, man: dict, wanted: list[str]) -> None:
    """Every file the manifest lists for ``wanted`` is there with its sha256, and no other file is."""
    for rel, digest in man["files"].items():
        if rel.split("/")[0] not in wanted:
            continue
        path = folder / rel
        if not path.is_file():
            raise ModelError(path, rel, "the file the manifest lists (missing)")
        if io.sha256(path) != digest:
            raise ModelError(path, rel, "the bytes the manifest records (sha256 differs: the file was "
                             "changed or damaged after training)")
        _check_size(path, rel)
    for name in wanted:
        listed = {rel for rel in man["files"] if rel.startswith(name + "/")}
        on_disk = {p.relative_to(folder).as_posix() for p in (folder / name).rglob("*") if p.is_file()}
        extra = sorted(on_disk - listed)
        if extra:
            raise ModelError(folder / extra[0], extra[0], "only the files the manifest lists (this one is not)")


def load_estimator(folder: str | Path, method: str | None = None):
    """The estimator saved in ``folder``, of the class its config.json's ``"name"`` records.

    An unknown name is a ModelError naming the file and the field; so is, with ``method`` (the name the
    manifest lists it under), a folder of one of forceest's methods that holds another one.
    """
    from forceest.estimators import BY_NAME, TorqueEstimator

    folder = Path(folder)
    path = folder / "config.json"
    cfg = TorqueEstimator._read_json(folder)
    name = TorqueEstimator._get(cfg, folder, "name", kind=str)
    if name not in BY_NAME:
        raise ModelError(path, "name", f"the name of one of forceest's estimators {sorted(BY_NAME)}, got {name!r:.60}")
    if method is not None and method in BY_NAME and method != name:
        raise ModelError(path, "name", f"{method!r}, the method the manifest lists this folder as, got {name!r}")
    return BY_NAME[name].load(folder)


def _check_size(path: Path, rel: str) -> None:
    """A NumPy or FAISS file whose header claims more data than the file holds is refused before NumPy or FAISS
    allocate what it claims (a 300 kB index claiming 2^28 vectors filled 1 GB; a .npy claiming 10^12 rows)."""
    size = path.stat().st_size
    if path.suffix == ".npy":
        import numpy as np

        try:
            with open(path, "rb") as f:
                version = np.lib.format.read_magic(f)
                read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                shape, _, dtype = read(f)
                need = f.tell() + int(np.prod(shape, dtype=object)) * dtype.itemsize
        except (ValueError, OSError, EOFError) as exc:
            raise ModelError(path, rel, f"a NumPy array file ({exc})") from None
        if need != size:
            raise ModelError(path, rel, f"a NumPy array file whose header matches its size (shape {shape} of "
                             f"{dtype} needs {need} bytes; the file has {size})")
    elif path.suffix == ".faiss":
        problem = _faiss_layout(path, size)
        if problem:
            raise ModelError(path, rel, problem)


def _faiss_layout(path: Path, size: int) -> str | None:
    """What is wrong with a FAISS file's layout against its size, or None: the counts its header and its inverted
    lists claim are checked before FAISS reads them (an IVF list claiming 2^40 vectors is one allocation)."""
    import struct

    want = "a flat or IVF-flat FAISS index whose header matches its size"
    with open(path, "rb") as f:
        def take(fmt: str):  # little-endian, unpadded, as FAISS writes
            raw = f.read(struct.calcsize("<" + fmt))
            if len(raw) < struct.calcsize("<" + fmt):
                raise EOFError
            return struct.unpack("<" + fmt, raw)

        try:
            kind, d, ntotal = f.read(4), *take("iq")
            f.seek(37)
            if not 0 < d <= 1024 or not 0 <= ntotal <= size // (4 * d):
                most = size // (4 * max(d, 1))
                return f"{want} (it claims {ntotal} vectors of {d} floats; {size} bytes hold at most {most})"
            if kind == b"IxF2":  # a flat index: its vector of d·ntotal floats follows the header
                (codes,) = take("Q")
                if size != 45 + 4 * d * ntotal or codes != d * ntotal:
                    return (f"a flat FAISS index of {ntotal} × {d} floats ({45 + 4 * d * ntotal} bytes; the file has "
                            f"{size})")
                return None
            if kind != b"IwFl":
                return f"{want} (it begins with {kind!r}, which forceest does not write)"
            nlist, _ = take("QQ")
            if f.read(4) != b"IxF2" or take("iq")[0] != d:
                return f"{want} (an IVF index whose quantizer is not a flat index of {d} floats)"
            f.seek(33 - 12, 1)
            (codes,) = take("Q")
            if codes > size or codes != d * nlist:
                return f"{want} (its quantizer claims {codes} floats for {nlist} cells of {d})"
            f.seek(4 * codes + 1, 1)  # the cells' centroids, then the direct map's type
            (mapped,) = take("Q")
            if mapped > size // 8:
                return f"{want} (its direct map claims {mapped} ids)"
            f.seek(8 * mapped, 1)
            if f.read(4) != b"ilar" or take("QQ") != (nlist, 4 * d):
                return f"{want} (an IVF index without its {nlist} inverted lists of {4 * d}-byte codes)"
            layout, (n,) = f.read(4), take("Q")
            if layout not in (b"full", b"sprs") or n > size // 8:
                return f"{want} (inverted lists of an unknown layout {layout!r} or {n} sizes)"
            sizes = take(f"{n}Q")
            if layout == b"sprs":  # (list, size) pairs of the lists that hold vectors, in the lists' order
                cells, sizes = sizes[::2], sizes[1::2]
                if list(cells) != sorted(set(cells)) or (cells and cells[-1] >= nlist) or 0 in sizes:
                    return f"{want} (its sparse inverted lists name cells out of order, twice or past {nlist})"
        except EOFError:
            return f"{want} (the file ends inside its header)"
        listed, rest = sum(sizes), size - f.tell()
        if listed != ntotal or listed * (4 * d + 8) != rest:
            return (f"{want} (its inverted lists claim {listed:,} vectors of {4 * d + 8} bytes, the header {ntotal:,}; "
                    f"{rest:,} bytes follow)")
        return _ivf_ids(f, sizes, 4 * d, ntotal, want)


def _ivf_ids(f, sizes, code_size: int, ntotal: int, want: str) -> str | None:
    """The ids of an IVF index's lists (each list: its codes, then its ids) must be the table's rows 0 .. ntotal − 1,
    each once: an id past the table was an IndexError deep in the search, a negative one a silently wrong row."""
    import numpy as np

    ids = []
    for n in sizes:
        if n:
            f.seek(n * code_size, 1)
            ids.append(np.frombuffer(f.read(8 * n), dtype="<i8"))
    ids = np.sort(np.concatenate(ids)) if ids else np.zeros(0, dtype="<i8")
    if not np.array_equal(ids, np.arange(ntotal)):
        bad = ids[ids != np.arange(len(ids))][:1]
        return (f"{want} (its lists' ids must be the table's rows 0 .. {ntotal - 1}, each once; "
                f"{int(bad[0]) if len(bad) else 'one'} is not)")
    return None
