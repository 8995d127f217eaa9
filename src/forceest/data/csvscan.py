"""A look at a CSV recording's first lines before pandas reads it: what a lab's logger writes that pandas would read
wrongly, slowly, or with a message that points elsewhere.

- a line longer than :data:`MAX_LINE` bytes (a recording's row of a hundred numbers is under 3 kB): refused before
  pandas builds an index of a megabyte of fields;
- ``#`` comment lines (a logger's preamble): skipped, instead of becoming the header;
- data rows wider than the header: each ending in an empty field (a delimiter at the end of every row) is read
  without it; a row with more values than the header is refused, naming the line, instead of shifting every column
  by one (the last one then blamed);
- rows of varying width, and decimal commas (``0,125`` in a file separated by ``;`` or tabs): refused, naming the
  line and what was seen.

It returns the keyword arguments for :func:`pandas.read_csv` that read the file as it is written, and the fields of
its first row (the header, where it has one).
"""

from __future__ import annotations

import bz2
import csv
import gzip
import lzma
import re
from pathlib import Path

from forceest.data import schema

MAX_LINE = 1 << 16  #: bytes in one line of a recording, at most
SCAN_LINES = 64  #: lines looked at (the header and the first data rows)
_OPENERS = {".gz": gzip.open, ".bz2": bz2.open, ".xz": lzma.open}
_DECIMAL_COMMA = re.compile(r"^[+-]?\d+,\d+(?:[eE][+-]?\d+)?$")


def _lines(path: Path) -> list[tuple[int, str]]:
    """(line number, text) of the first :data:`SCAN_LINES` lines, each checked against :data:`MAX_LINE`."""
    opener = _OPENERS.get(path.suffix.lower(), open)
    out = []
    try:
        with opener(path, "rb") as fh:
            for n in range(1, SCAN_LINES + 1):
                raw = fh.readline(MAX_LINE + 1)
                if not raw:
                    break
                if len(raw) > MAX_LINE and not raw.endswith(b"\n"):
                    raise schema.RecordingError(path, f"line {n}", f"lines of at most {MAX_LINE} bytes (this one is "
                                                "longer: a CSV recording's row holds a few hundred numbers)")
                out.append((n, raw.decode("utf-8", errors="replace").rstrip("\r\n")))
    except (OSError, EOFError, lzma.LZMAError) as exc:
        raise schema.RecordingError(path, "path", f"a readable CSV ({' '.join(str(exc).split())[:120]})") from None
    return out


def read_options(path: Path, header: bool, delimiter: str) -> tuple[dict, list[str]]:
    """``pandas.read_csv`` keywords for ``path`` (``comment``, ``index_col``) and its first row's fields, or a
    RecordingError naming the line."""
    lines = _lines(path)
    options: dict = {}
    if any(text.lstrip().startswith("#") for _, text in lines):
        options["comment"] = "#"
    rows = [(n, next(csv.reader([text], delimiter=delimiter), [])) for n, text in lines
            if text.strip() and not text.lstrip().startswith("#")]
    if not rows:
        return options, []
    if delimiter != ",":
        for n, fields in rows[1 if header else 0:]:
            comma = next((f for f in fields if _DECIMAL_COMMA.match(f.strip())), None)
            if comma is not None:
                raise schema.RecordingError(path, f"line {n}", f"numbers with a decimal point (saw {comma!r}, a "
                                            "decimal comma: convert the file, e.g. with your spreadsheet's export "
                                            "options)")
    width = len(rows[0][1])
    data = rows[1:] if header else rows
    wider = [(n, f) for n, f in data if len(f) > width]
    if wider and all(len(f) == width + 1 and not f[-1].strip() for _, f in data):
        options["index_col"] = False  # every row ends with the delimiter: pandas' own reading of that case
        return options, rows[0][1]
    for n, fields in (wider or [(n, f) for n, f in data if len(f) != width])[:1]:
        what = f"the header's {width} fields" if header else f"the {width} fields of line {rows[0][0]}"
        raise schema.RecordingError(path, f"line {n}", f"as many fields as {what} (this line has {len(fields)}"
                                    + (": a delimiter at the end of some rows?" if not fields[-1].strip() else "")
                                    + ")")
    return options, rows[0][1]
