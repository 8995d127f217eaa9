"""The exceptions of forceest: each one names the file (or argument), the field and what was expected.

The command line turns every one of them into one line on stderr and exit status 2.
"""

from __future__ import annotations

import os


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
