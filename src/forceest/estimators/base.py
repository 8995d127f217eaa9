"""The one interface every free-space torque estimator shares, the scikit-learn way.

``fit(train, val=None) → self`` learns τ̂(q, q̇) from free-space recordings;
``predict_torque(recording) → (n, 6)`` returns τ̂ for every sample of any recording;
``save(folder)`` / ``load(folder)`` store it without pickles (JSON + NumPy/FAISS/torch state_dict
files); ``get_params()`` returns the constructor's hyper-parameters. Constructors take keyword
arguments only and check them, naming the ``params.yaml`` key each one comes from.

Hyper-parameters keep their constructor names. What ``fit`` (or ``load``) learns is held in attributes
whose names end in ``_``, and they do not exist before it: predicting with or saving an unfitted
estimator raises :class:`~forceest.base.errors.NotFittedError`. ``save`` writes the hyper-parameters with
the fitted state, and ``load`` restores every one of them (``load(save(est)).get_params() ==
est.get_params()``).
"""

from __future__ import annotations

import copy
import inspect
import json
from abc import ABC, abstractmethod
from pathlib import Path
from typing import ClassVar

import numpy as np

from forceest.base import jsonio, ranges
from forceest.base.errors import ModelError, NotFittedError
from forceest.base.ranges import RULES
from forceest.data.schema import Recording


def check_int(key: str, value, low: int = 1) -> int:
    """An integer that the one range table (:data:`forceest.base.ranges.RULES`) allows for its params key, or, for a
    run-time argument the table does not hold, an integer ≥ ``low``; else ValueError naming the key."""
    if key in RULES:
        return ranges.check(key, value)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{key}: expected an integer ≥ {low}, got {value!r}")
    return int(value)


def check_float(key: str, value, low: float = 0.0, strict: bool = True) -> float:
    """A number that the range table allows for its params key, or, for a key it does not hold, a finite number
    > ``low`` (≥ when not strict); else ValueError naming the key."""
    if key in RULES:
        return ranges.check(key, value)
    ok = isinstance(value, (int, float, np.floating)) and not isinstance(value, bool) and np.isfinite(value)
    if not ok or (value <= low if strict else value < low):
        raise ValueError(f"{key}: expected a number {'>' if strict else '≥'} {low:g}, got {value!r}")
    return float(value)


class TorqueEstimator(ABC):
    """Base class: subclasses set ``name`` and implement ``fit`` / ``predict_torque`` and the three hooks
    of persistence, ``_state`` / ``_write_files`` (what ``save`` writes) and ``_restore`` (what ``load``
    reads back); ``save``, ``load`` and ``get_params`` are the same for every estimator."""

    name: ClassVar[str]
    label: ClassVar[str]  #: for tables and figures

    @abstractmethod
    def fit(self, train: Recording, val: Recording | None = None) -> TorqueEstimator: ...

    @abstractmethod
    def predict_torque(self, rec: Recording) -> np.ndarray: ...

    def get_params(self) -> dict:
        """The constructor's keyword arguments as this estimator holds them (a copy), as scikit-learn's
        ``get_params``: ``type(est)(**est.get_params())`` is an unfitted estimator configured the same."""
        return {key: copy.deepcopy(getattr(self, key)) for key in self._param_names()}

    @classmethod
    def _param_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        return [p.name for p in sig.parameters.values() if p.kind is inspect.Parameter.KEYWORD_ONLY]

    def check_fitted(self) -> None:
        """NotFittedError unless ``fit`` or ``load`` completed (the fitted attributes exist only then)."""
        if not getattr(self, "fitted_", False):
            raise NotFittedError(self.name)

    def _clear_fitted(self) -> None:
        """Remove every fitted attribute (``name_``), so a fit that fails half-way leaves an unfitted estimator."""
        for key in [k for k in vars(self) if k.endswith("_") and not k.startswith("_")]:
            delattr(self, key)

    # --- persistence ------------------------------------------------------------------------------
    def save(self, folder: Path) -> None:
        """Write ``folder/config.json`` (name, hyper-parameters, fitted state) and the estimator's files."""
        self.check_fitted()
        folder = Path(folder)
        self._write_json(folder, {"name": self.name, **self._saved_params(), **self._state()})
        self._write_files(folder)

    @classmethod
    def load(cls, folder: Path) -> TorqueEstimator:
        """The estimator ``save`` wrote into ``folder``; a ModelError naming the file and field otherwise."""
        folder = Path(folder)
        cfg = cls._read_json(folder)
        saved = cls._get(cfg, folder, "name", kind=str)
        if saved != cls.name:
            raise ModelError(folder / "config.json", "name", f"{cls.name!r} (a {cls.__name__}), got {saved!r}")
        est = cls._from_saved_params(cfg, folder)
        est._restore(cfg, folder)
        est.fitted_ = True
        return est

    def _saved_params(self) -> dict:
        """The hyper-parameters as config.json holds them: top-level keys, unless a subclass nests them."""
        return self.get_params()

    @classmethod
    def _from_saved_params(cls, cfg: dict, folder: Path) -> TorqueEstimator:
        """An unfitted estimator with the hyper-parameters of ``cfg`` (the inverse of ``_saved_params``)."""
        params = {key: cls._get(cfg, folder, key) for key in cls._param_names()}
        try:
            return cls(**params)
        except (TypeError, ValueError) as exc:
            raise ModelError(Path(folder) / "config.json", " / ".join(params), str(exc)) from None

    def _state(self) -> dict:
        """The fitted state that config.json holds (JSON values); none by default."""
        return {}

    def _write_files(self, folder: Path) -> None:  # noqa: B027 (an optional hook)
        """The fitted state kept beside config.json (arrays, indexes, checkpoints); none by default."""

    def _restore(self, cfg: dict, folder: Path) -> None:  # noqa: B027 (an optional hook)
        """Set the fitted attributes from what ``_state`` and ``_write_files`` wrote; none by default."""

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
        cfg = jsonio.read(path, "config.json", ModelError, "the estimator's config.json")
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
