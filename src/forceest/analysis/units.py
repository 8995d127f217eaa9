"""Unit-to-unit transfer on a lab's own recordings: two or more units of one kind in ``robots`` (``si_a``, ``si_b``,
each with its files; see :func:`forceest.base.names.kind`).

For every ordered pair of units (A, B) of one kind, the estimators fitted on A's free space (``models/A``, the
train stage's) are used on B: **matched** when A = B, **transfer** otherwise. Two measures, neither needing an F/T
sensor unless one was recorded:

- ``torque``: τ̂ against B's measured effort on B's held-out free-space split (the last ``data.test_frac``), the
  RMSE per joint and ``value`` = its mean over the rotary joints [N·m];
- ``force``: the tip force on B's contact run against the best truth B has: its F/T sensor, else its reference run,
  else its known load (``against``; :mod:`forceest.core.evaluation`), ``value`` = the mean of the three axes [N].

``ratio_to_matched`` is each value over the matched one on the same unit, method and measure (1: the unit's own
estimators do no better). The simulated counterpart, with fine-tuning, is :mod:`forceest.analysis.transfer`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base.config import Params
from forceest.base.names import AXES, kind
from forceest.core.estimation import estimate_forces, load_estimators
from forceest.core.evaluation import STAND_INS, stand_in_columns, stand_in_rows
from forceest.core.metrics import has_sensor, rmse
from forceest.data import schema

COLUMNS = ["kind", "train_unit", "test_unit", "scenario", "method", "measure", "against", "value",
           *(f"joint{j}" for j in schema.JOINTS), *AXES, "ratio_to_matched"]


def pairs(robots: list[str]) -> list[tuple[str, str]]:
    """Every ordered pair (train unit, test unit) of one kind, itself included, for kinds with two units or more."""
    kinds = [kind(r) for r in robots]
    return [(a, b) for a in robots for b in robots if kind(a) == kind(b) and kinds.count(kind(a)) > 1]


def _prepared(root: Path, unit: str, name: str) -> schema.Recording | None:
    path = Path(root) / "data" / "prepared" / unit / f"{name}.parquet"
    return schema.read_parquet(path) if path.exists() else None


def _contact_frame(params: Params, root: Path, unit: str, ests: dict) -> tuple[pd.DataFrame, dict, str | None]:
    """Forces of ``ests`` on ``unit``'s contact run, and what they can be scored against (None: nothing)."""
    rec = _prepared(root, unit, "contact")
    frame, meta = estimate_forces(params, rec, ests)
    if has_sensor(frame):
        return frame, meta, "truth"
    ref = _prepared(root, unit, "reference")
    if ref is not None:
        ref = (ref, estimate_forces(params, ref, {"measured_only": ests["measured_only"]})[0])
    frame, meta = stand_in_columns(frame, meta, rec, ref)
    return frame, meta, next((s for s in STAND_INS if f"{s}_Fx" in frame.columns), None)


def one_pair(params: Params, root: Path, a: str, b: str) -> list[dict]:
    """The rows of estimators fitted on unit ``a`` used on unit ``b``."""
    test = _prepared(root, b, "test")
    ests = load_estimators(Path(root) / "models" / a, robot=test.robot, rate_hz=test.rate_hz)
    base = {"kind": kind(a), "train_unit": a, "test_unit": b, "scenario": "matched" if a == b else "transfer"}
    rows = []
    for method, est in ests.items():
        err = rmse(est.predict_torque(test), test.array(schema.TAU))
        rows.append({**base, "method": method, "measure": "torque", "against": "held-out free space",
                     "value": float(np.mean(err[[0, 1, 3, 4, 5]])),
                     **{f"joint{j}": float(e) for j, e in zip(schema.JOINTS, err, strict=True)}})
    frame, meta, against = _contact_frame(params, root, b, ests)
    for r in stand_in_rows(frame, meta, against) if against else []:
        rows.append({**base, "method": r["method"], "measure": "force", "against": against, "value": r["ave"],
                     **{a_: r[a_] for a_ in AXES}})
    return rows


def run(params: Params, root: Path = Path(".")) -> pd.DataFrame:
    """Every pair of :func:`pairs` (none in a run without two units of one kind: no rows)."""
    rows = [row for a, b in pairs(params.robots) for row in one_pair(params, root, a, b)]
    df = pd.DataFrame(rows, columns=COLUMNS)
    keys = ["test_unit", "method", "measure"]
    matched = df[df["scenario"] == "matched"].set_index(keys)["value"]
    df["ratio_to_matched"] = [v / matched.get(tuple(k), np.nan) for v, k in zip(df["value"], df[keys].values,
                                                                                 strict=True)]
    return df
