"""The one interface every free-space torque estimator shares.

``fit(train, val=None) → self`` learns τ̂(q, q̇) from free-space recordings;
``predict_torque(recording) → (n, 6)`` returns τ̂ for every sample of any recording (before ``fit``
or ``load`` it raises :class:`~forceest.errors.NotFittedError`); ``save(folder)`` / ``load(folder)``
store it without pickles (JSON + NumPy/FAISS/torch state_dict files). Constructors take keyword
arguments only and check them, naming the ``params.yaml`` key each one comes from.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from pathlib import Path
from typing import ClassVar

import numpy as np

from forceest.data.schema import Recording
from forceest.errors import ModelError, NotFittedError


def check_int(key: str, value, low: int = 1) -> int:
    """An integer ≥ ``low`` (named by its params key), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{key}: expected an integer ≥ {low}, got {value!r}")
    return int(value)


def check_float(key: str, value, low: float = 0.0, strict: bool = True) -> float:
    """A finite number > ``low`` (≥ when not strict), else ValueError."""
    ok = isinstance(value, (int, float, np.floating)) and not isinstance(value, bool) and np.isfinite(value)
    if not ok or (value <= low if strict else value < low):
        raise ValueError(f"{key}: expected a number {'>' if strict else '≥'} {low:g}, got {value!r}")
    return float(value)


class TorqueEstimator(ABC):
    """Base class: subclasses set ``name`` and implement fit / predict_torque / save / load."""

    name: ClassVar[str]
    label: ClassVar[str]  #: for tables and figures
    fitted_: bool = False

    @abstractmethod
    def fit(self, train: Recording, val: Recording | None = None) -> TorqueEstimator: ...

    @abstractmethod
    def predict_torque(self, rec: Recording) -> np.ndarray: ...

    @abstractmethod
    def save(self, folder: Path) -> None: ...

    @classmethod
    @abstractmethod
    def load(cls, folder: Path) -> TorqueEstimator: ...

    def check_fitted(self) -> None:
        if not self.fitted_:
            raise NotFittedError(self.name)

    # helpers shared by the implementations
    @staticmethod
    def _write_json(folder: Path, obj: dict) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "config.json").write_text(json.dumps(obj, indent=2, sort_keys=True))

    @staticmethod
    def _read_json(folder: Path) -> dict:
        path = Path(folder) / "config.json"
        if not path.is_file():
            raise ModelError(path, "config.json", "the estimator's config.json (not found)")
        try:
            cfg = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ModelError(path, "config.json", f"valid JSON ({exc})") from None
        if not isinstance(cfg, dict):
            raise ModelError(path, "config.json", "a JSON object")
        return cfg

    @staticmethod
    def _get(cfg: dict, folder: Path, key: str, kind=None, shape: tuple | None = None):
        """``cfg[key]``, checked: a missing key or a wrong type is a ModelError naming the file and key."""
        where = Path(folder) / "config.json"
        if key not in cfg:
            raise ModelError(where, key, "this key (missing)")
        value = cfg[key]
        if shape is not None:
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ModelError(where, key, f"numbers of shape {shape}, got {value!r:.60}") from None
            if arr.shape != shape or not np.isfinite(arr).all():
                raise ModelError(where, key, f"finite numbers of shape {shape}, got shape {arr.shape}")
            return arr
        if kind is not None and (not isinstance(value, kind) or isinstance(value, bool) and bool not in
                                 (kind if isinstance(kind, tuple) else (kind,))):
            raise ModelError(where, key, f"a value of type {getattr(kind, '__name__', kind)}, got {value!r:.60}")
        return value
