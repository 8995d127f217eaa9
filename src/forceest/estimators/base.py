"""The one interface every free-space torque estimator shares.

``fit(train, val=None) → self`` learns τ̂(q, q̇) from free-space recordings;
``predict_torque(recording) → (n, 6)`` returns τ̂ for every sample of any recording;
``save(folder)`` / ``load(folder)`` store it without pickles (JSON + NumPy/FAISS/torch
state_dict files).
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from pathlib import Path
from typing import ClassVar

import numpy as np

from forceest.data.schema import Recording


class TorqueEstimator(ABC):
    """Base class: subclasses set ``name`` and implement fit / predict_torque / save / load."""

    name: ClassVar[str]
    label: ClassVar[str]  #: for tables and figures

    @abstractmethod
    def fit(self, train: Recording, val: Recording | None = None) -> TorqueEstimator: ...

    @abstractmethod
    def predict_torque(self, rec: Recording) -> np.ndarray: ...

    @abstractmethod
    def save(self, folder: Path) -> None: ...

    @classmethod
    @abstractmethod
    def load(cls, folder: Path) -> TorqueEstimator: ...

    # helpers shared by the implementations
    @staticmethod
    def _write_json(folder: Path, obj: dict) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "config.json").write_text(json.dumps(obj, indent=2, sort_keys=True))

    @staticmethod
    def _read_json(folder: Path) -> dict:
        path = Path(folder) / "config.json"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: expected the estimator's config.json (not found)")
        return json.loads(path.read_text())
