"""The factorial study, step 1: its design (:mod:`~forceest.studies.factorial.analysis` runs it) — its six factors,
their meaning, the half fraction's corners, and the files a run writes, read back. No simulator, estimator or
filter: the report and the book read the design from here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

FACTORS = ("friction", "effort_noise", "rests", "contact_speed", "mass_scale", "epochs_x")
MEANING = {
    "friction": "Coulomb friction of joints 1–3, × the identified value",
    "effort_noise": "current-sense (effort) noise, × the calibrated value",
    "rests": "the operator's holds (free space and contact): on as configured, or off",
    "contact_speed": "operator stroke rate in contact, × the default",
    "mass_scale": "every link's mass and inertia, × (the gravity and inertial load)",
    "epochs_x": "LSTM training budget, × lstm.epochs",
}
GENERATOR = "F = ABCDE (I = ABCDEF, resolution VI)"


def design() -> np.ndarray:
    """The 32 × 6 coded design (−1: the main run's level, +1: the other), corner 0 all −1: A–E a full 2^5 in
    standard order (A the fastest), F = ABCDE."""
    base = np.array([[-1 if (c >> j) & 1 == 0 else 1 for j in range(5)] for c in range(32)], dtype=int)
    return np.column_stack([base, base.prod(axis=1)])


def read(root: Path, robot: str) -> tuple[pd.DataFrame, dict]:
    """The cells and the design's description written by :func:`forceest.studies.factorial.analysis.write`."""
    folder = Path(root) / "results" / "factorial" / robot
    return pd.read_csv(folder / "cells.csv"), json.loads((folder / "design.json").read_text())
