"""What the command line's arguments mean: argparse types, and the readers of the small files an argument names
(a ``--params`` file, a ``--mapping``, a ``--sensor-to-base`` transform), of ``--topic KEY=/name`` pairs, and
whether a simulated ``--duration`` fits in memory.

Every refusal is one line naming the argument or the file and field (the CLI exits 2 with it). Imports only
numpy and forceest's errors at load time, so ``forceest --help`` stays quick.
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

import numpy as np

from forceest.base import jsonio
from forceest.base.errors import RecordingError
from forceest.base.ranges import RULES

#: the streams a rosbag ``--topic`` may rename
TOPIC_KEYS = ("joints", "jacobian", "wrench")


# --- argparse types ----------------------------------------------------------------------------

def ranged(key: str):
    """An argparse type for a value of the one range table (:data:`forceest.base.ranges.RULES`): the same bounds and
    words as the params checker and the constructors give that key."""
    rule = RULES[key]

    def parse(text: str):
        try:
            value = int(text) if rule.kind is int else float(text)
        except ValueError:
            value = None
        if value is None or not rule.holds(value):
            raise argparse.ArgumentTypeError(f"expected {rule.expected()}, got {text[:40]!r}")
        return value

    parse.__name__ = key  # argparse names the type in its own messages
    return parse


#: a positive duration [s]
seconds = ranged("simulate.duration")
#: the largest time shift `evaluate --mode reference` searches [s]: each shift costs a pass over the overlap
max_lag = ranged("evaluate.max_lag")
#: a recording's sampling rate [Hz] (a dVRK arm streams at 100 Hz .. a few kHz)
rate = ranged("recording.rate_hz")
#: a random seed: the params' ``seed``
seed = ranged("seed")
#: the LSTM's epochs: the params' ``lstm.epochs``
epochs = ranged("lstm.epochs")
#: the SMA's window: the params' ``filter.k``
window_k = ranged("filter.k")


def numbers(count: int, what: str, key: str | None = None):
    """An argparse type: ``count`` finite numbers (each allowed by the range table's ``key``, when given) separated
    by commas or spaces, else one clear line."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(x) for x in text.replace(",", " ").split())
        except ValueError:
            values = ()
        if len(values) != count or not np.isfinite(values).all() or (key and not all(map(RULES[key].holds,
                                                                                          values))):
            bound = f", each {RULES[key].expected()}" if key else ""
            raise argparse.ArgumentTypeError(f"expected {what}{bound}, got {text[:80]!r}")
        return values

    return parse


#: a joint configuration q1..q6
six_numbers = numbers(6, "six finite numbers (q1..q6)")
#: a force FX,FY,FZ [N]: a tip load a PSM can bear
force3 = numbers(3, "three numbers FX,FY,FZ", key="known_force")


def delimiter(text: str) -> str:
    """An argparse type: one character, or its name (tab, comma, space, semicolon)."""
    named = {"tab": "\t", "\\t": "\t", "comma": ",", "space": " ", "semicolon": ";"}
    value = named.get(text, text)
    if len(value) != 1:
        raise argparse.ArgumentTypeError(f"expected one character (or tab, comma, space, semicolon), got {text!r}")
    return value


# --- simulate's --duration ---------------------------------------------------------------------

#: memory one simulated servo sample costs: the peak RSS of `forceest simulate` grows ≈ 1.8 kB per sample
#: for the contact kind (1.8 MB per second at 1 kHz; free space ≈ 0.7 kB), measured with /usr/bin/time
SIM_BYTES_PER_SAMPLE = 2000


def available_memory() -> int:
    """Bytes of memory available now (MemAvailable), or the physical memory where that is unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    import os

    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_duration(duration: float, rate_hz: float, minimum_s: float) -> None:
    """A simulated duration must hold a few samples and fit in memory; checked before allocating."""
    if duration < minimum_s:
        raise ValueError(f"--duration: expected at least {minimum_s:g} s for this kind, got {duration:g} s")
    need = duration * rate_hz * SIM_BYTES_PER_SAMPLE
    have = available_memory()
    if need > 0.8 * have:
        raise ValueError(f"--duration: {duration:g} s needs about {need / 2**30:,.1f} GiB; expected at most "
                         f"{0.8 * have / (rate_hz * SIM_BYTES_PER_SAMPLE):,.0f} s "
                         f"(80 % of the {have / 2**30:.1f} GiB available)")


#: the shortest duration each simulated kind is defined for [s]
MIN_DURATION = {"freespace": 1.0, "contact": 1.0, "transient": 0.05, "pid_step": 0.05}


# --- what an argument names ----------------------------------------------------------------------

def params(path: str | None):
    """The parameters of ``--params`` (the defaults without one)."""
    from forceest.base.config import Params, load_params

    if path:
        check_input(path, "--params")
    return load_params(path) if path else Params()


def topics(items: list[str] | None) -> dict:
    """``--topic KEY=/topic/name`` pairs → {key: topic}; an empty name skips that stream (None)."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--topic: expected KEY=/topic/name with KEY in joints, jacobian, wrench; got {item!r}")
        key, name = item.split("=", 1)
        if key not in TOPIC_KEYS:
            raise ValueError(f"--topic: unknown stream {key!r}; expected joints, jacobian or wrench")
        out[key] = name or None
    return out


def transform(path: str | None) -> np.ndarray | None:
    """The 4×4 sensor-to-base transform of ``--sensor-to-base`` (JSON or CSV), or None without one; it must be
    rigid (see :func:`forceest.data.schema.check_transform`)."""
    if path is None:
        return None
    from forceest.data.schema import check_transform

    p = Path(path)
    check_input(path, "--sensor-to-base")
    if not p.is_file():
        raise FileNotFoundError(f"{p}: expected a sensor-to-base transform file (4×4, CSV or JSON)")
    if p.stat().st_size > 2**20:
        raise RecordingError(p, "sensor_to_base", "a 4×4 transform file of at most 1 MiB")
    with open(p, "rb") as f:
        head = f.read(64).lstrip()
    try:
        if head[:1] == b"[":  # JSON: bounded in depth
            arr = np.asarray(jsonio.read(p, "sensor_to_base", what="a sensor-to-base transform"), dtype=float)
        else:
            arr = np.loadtxt(p, delimiter=",", ndmin=2)
    except (ValueError, TypeError, UnicodeDecodeError) as exc:
        if isinstance(exc, RecordingError):
            raise
        raise RecordingError(p, "sensor_to_base", "a 4×4 transform of numbers (CSV rows or a JSON list of "
                             "4 rows)") from None
    if arr.shape != (4, 4):
        raise ValueError(f"{p}: field 'sensor_to_base': expected a 4×4 transform, got shape {arr.shape}")
    check_transform(arr, p, "sensor_to_base")
    return arr


def check_input(path, flag: str) -> None:
    """An input path that is a loop of symbolic links: one line naming ``flag`` (other faults are the readers')."""
    import errno
    import os

    try:
        os.stat(path)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ValueError(f"{flag}: {path} is a loop of symbolic links (expected a file or folder that "
                             "exists)") from None
    except (TypeError, ValueError):
        pass


def check_outputs(outputs, inputs, folders=()) -> None:
    """Refuse, before any work, an output that would destroy an input: one that is an input file or a folder that
    holds an input, or one that lies inside a folder whose every file is the input (``folders``: a model folder,
    whose manifest lists its files). Arguments are (flag, path) pairs; a path of None is skipped. Inputs are compared
    after following their links; an output's own name is not followed (a write replaces a link, not its target)."""
    def where(path, follow: bool = True) -> Path:
        p = Path(path)
        try:
            return p.resolve() if follow else p.parent.resolve() / p.name
        except (OSError, RuntimeError):  # a loop of links: check_input names it where it matters
            return p.absolute()

    ins = [(flag, path, where(path), whole) for whole, pairs in ((False, inputs), (True, folders))
           for flag, path in pairs if path]
    for oflag, opath in outputs:
        if not opath:
            continue
        special = Path(opath).exists() and not (Path(opath).is_file() or Path(opath).is_dir())
        if special:  # a write renames a regular file over it: /dev/full or a FIFO was replaced by a file
            raise RecordingError(opath, "out", f"a file or folder path for {oflag} (this is a device, FIFO or socket, "
                                 "which writing would replace with the output; nothing was written)")
        o = where(opath, follow=False)
        for iflag, ipath, i, whole in ins:
            how = ("is" if o == i else "holds" if o in i.parents else "lies inside" if whole and i in o.parents
                   else None)
            if how:
                raise ValueError(f"{oflag}: {opath} {how} the {iflag} {ipath}, which writing it would destroy; "
                                 "expected an output apart from every input (nothing was written)")


def method_list(text: str | None) -> list[str] | None:
    """``--methods a,b`` → ['a', 'b']; None (all methods) without it; an empty list is refused."""
    if text is None:
        return None
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise ValueError(f"--methods: expected a comma-separated list of method names, got {text!r} "
                         "(leave --methods out to use all of the model's methods)")
    return names


def _load_yaml(mp: Path) -> dict:
    """The file's YAML (:func:`forceest.base.yamlio.read_yaml`: the one reader of a user's YAML), which must be a
    mapping."""
    from forceest.base.yamlio import read_yaml

    def refuse(message: str) -> RecordingError:  # the reader's words, as what was expected of the field
        why = message.removeprefix(f"{mp}: ")
        return RecordingError(mp, "mapping", why.removeprefix("expected ").replace("not valid YAML", "valid YAML", 1))

    mapping = read_yaml(mp, refuse, "a YAML file: canonical column → your column") or {}
    if not isinstance(mapping, dict):
        raise RecordingError(mp, "mapping", "a mapping canonical column → your column name or 0-based index")
    return mapping


def mapping(path: str | None) -> dict | None:
    """The ``--mapping`` YAML (canonical column → a column name or 0-based index, each column once), or None."""
    if not path:
        return None
    check_input(path, "--mapping")
    mp = Path(path)
    out = _load_yaml(mp)
    for key, value in out.items():
        if value is not None and (isinstance(value, bool) or not isinstance(value, (str, int))):
            raise RecordingError(mp, f"mapping.{key}", f"a column name or a 0-based column index (got {value!r})")
    used: dict = {}
    for key, value in out.items():
        if value is not None and value in used:
            raise RecordingError(mp, f"mapping.{key}", f"a column of its own (column {value!r} is already "
                                 f"mapped to {used[value]!r})")
        used[value] = key
    return out


def distinct_files(paths: list[str], flag: str) -> None:
    """Each input file once: the same path twice, or one file through a symbolic or hard link, is refused."""
    import os

    seen: dict = {}
    for path in paths:
        check_input(path, flag)
        try:
            st = os.stat(path)
            key = (st.st_dev, st.st_ino)
        except OSError:
            key = ("path", str(Path(path).absolute()))  # not there: the reader names it
        if key in seen:
            same = "" if seen[key] == path else f" (the same file as {seen[key]}, through a link)"
            raise ValueError(f"{flag}: {path} is given twice{same}; expected each recording once")
        seen[key] = path


def eval_paths(estimates: str, mode: str, out: str | None = None) -> tuple[Path, Path]:
    """Where `evaluate` writes: with ``--out FILE.json`` there and its table beside it as ``FILE.csv``; without,
    beside the estimates, ``{stem}.eval_{mode}.csv`` and ``.json`` (refused when that folder is not writable)."""
    import os

    if out and Path(out).suffix == ".csv":
        raise ValueError(f"--out: {out} is where the JSON goes (its table goes beside it as .csv): "
                         "expected a .json path")
    if out:
        return Path(out).with_suffix(".csv"), Path(out)
    stem = Path(estimates)
    folder = stem.parent
    if folder.is_dir() and not os.access(folder, os.W_OK):
        raise ValueError(f"--estimates: the results are written beside the estimates, and {folder} is not "
                         "writable; pass --out FILE.json to write them elsewhere")
    csv_path, json_path = (stem.with_name(f"{stem.stem}.eval_{mode}.{x}") for x in ("csv", "json"))
    return csv_path, json_path


#: the warnings of the command running: shown on stderr once it has succeeded (on a refusal, its one line alone)
WARNINGS: list[str] = []


def warn(line: str) -> None:
    """A warning of the command running, shown (inert) after its outputs are written: :func:`forceest.app.cli.main`."""
    WARNINGS.append(line)


def check_recording(rec, path, command: str, kind: str | None = None) -> None:
    """What a recording's schema allows but no arm records, before a command uses it
    (:func:`forceest.data.plausible.check`): refused naming the file, field and row, or a named warning.
    ``kind``: what the command takes it for ('freespace' for train; None: the recording's own)."""
    from forceest.data import plausible

    for warning in plausible.check(rec, path, kind or ("freespace" if command == "train" else None)):
        warn(f"forceest {command}: warning: {warning}")


@contextlib.contextmanager
def blaming_mapping(mapping_path):
    """A recording's fault in a field of the mapping (``mapping.q1``) raised naming the --mapping file (the reader
    knows only the CSV it was reading)."""
    try:
        yield
    except RecordingError as exc:
        if not (mapping_path and exc.field.startswith("mapping")):
            raise
        raise RecordingError(mapping_path, exc.field, f"{exc.expected} (reading {exc.where})") from None


def check_mode_arguments(args, mode: str) -> None:
    """evaluate's --reference and --known-force belong to their mode, and their mode needs them."""
    if args.reference and mode != "reference":
        raise ValueError(f"--reference: only with --mode reference (this is --mode {mode})")
    if args.known_force is not None and mode != "known":
        raise ValueError(f"--known-force: only with --mode known (this is --mode {mode})")
    if mode == "reference" and not args.reference:
        raise ValueError("--mode reference: needs --reference UNLOADED.parquet (estimates of the same trajectory "
                         "without the load)")
    if mode == "known" and args.known_force is None:
        raise ValueError("--mode known: needs --known-force FX,FY,FZ (the constant force of the tip on the "
                         "load, base frame [N])")
