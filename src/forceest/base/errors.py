"""The exceptions of forceest: each one names the file (or argument), the field and what was expected.

The command line turns every one of them into one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import unicodedata


class RecordingError(ValueError):
    """Bad input: names the file, the field and what was expected."""

    def __init__(self, where: str | os.PathLike | None, fld: str, expected: str):
        self.where, self.field, self.expected = str(where or "<recording>"), fld, expected
        super().__init__(f"{self.where}: field {fld!r}: {expected}")


class ModelError(RecordingError):
    """A model folder that is missing, partial, tampered with or made for another robot or rate."""


class NotFittedError(ValueError, AttributeError):
    """An estimator used before ``fit`` or ``load`` (as scikit-learn's ``NotFittedError``)."""

    def __init__(self, name: str):
        super().__init__(f"{name}: this estimator is not fitted yet; call fit() or load() first")


def _hidden(ch: str) -> bool:
    """A character a terminal obeys or a reader cannot see: Unicode categories Cc (controls), Cf (format: the
    bidirectional overrides, zero-width joiners), Zl, Zp (line and paragraph separators), and Cs (a surrogate: the
    byte of a file name that is not UTF-8, which no terminal encoding can print)."""
    return unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp", "Cs")


def visible(text: object, keep: str = "") -> str:
    """``text`` with each control or invisible character as its escape (a newline is ``\\n``, ESC ``\\x1b``);
    ``keep``: characters left as they are (``"\\n"`` for a table of several lines)."""
    s = str(text)
    if not any(_hidden(ch) and ch not in keep for ch in s):
        return s
    return "".join(_escape(ch) if _hidden(ch) and ch not in keep else ch for ch in s)


def _escape(ch: str) -> str:
    """One hidden character's escape; a byte that was not UTF-8 in a file name (Python's surrogate escape, U+DC80 ..
    U+DCFF) as the byte itself, ``\\xff``, not ``\\udcff``."""
    if "\udc80" <= ch <= "\udcff":
        return f"\\x{ord(ch) - 0xDC00:02x}"
    return ch.encode("unicode_escape").decode("ascii")


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a bad argument is one line (no usage block), its text shown inert, and exit status 2."""

    def error(self, message: str):
        text = " ".join(message.split())
        self.exit(2, visible(f"{self.prog}: error: {text} (see '{self.prog} --help')") + "\n")
