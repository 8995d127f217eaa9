"""What the model-based baseline identified (the diagnostics stage's ``identified_parameters.csv``,
``identified_summary.csv``, ``model_based_at_rest.csv``): each parameter beside the simulator's true value, how
much of it the free-space data determine, and where its torque error lives (joints at rest against moving)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base.names import SIM, kind


def identified_parameters(models: Path, robots: list[str], sources: dict[str, str | None]) -> pd.DataFrame:
    """Every identified parameter of the model-based baseline, beside the simulator's true value (sim only),
    with how much of it the free-space data determine (``identifiable``, 1 = alone)."""
    from forceest.estimators.model_based import true_parameters
    from forceest.robots import PSM

    rows = []
    for robot in robots:
        cfg = json.loads((Path(models) / robot / "model_based" / "config.json").read_text())
        sim_arm = PSM.from_name(kind(robot)) if sources.get(robot) == SIM else None  # a unit: its kind
        truth = None if sim_arm is None else true_parameters(sim_arm)
        for i, (name, value, ident) in enumerate(zip(cfg["parameters"], cfg["theta"], cfg["identifiable"],
                                                     strict=True)):
            true = None if truth is None else float(truth[i])
            rows.append({"robot": robot, "parameter": name, "identified": float(value),
                         "true": true, "identifiable": float(ident),
                         "rel_error": None if true is None or abs(true) < 1e-12 else (float(value) - true) / abs(true)})
    return pd.DataFrame(rows)


def parameter_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per robot: rank, how many parameters are identifiable alone, and the median |relative error| of those."""
    rows = []
    for robot, g in df.groupby("robot", sort=False):
        alone = g[(g["identifiable"] > 0.99) & g["rel_error"].notna()]
        fr = alone[alone["parameter"].str.contains("coulomb|viscous")]
        rows.append({"robot": robot, "parameters": len(g), "identifiable_alone": int((g["identifiable"] > 0.99).sum()),
                     "median_abs_rel_error_alone": float(np.median(np.abs(alone["rel_error"]))) if len(alone) else None,
                     "median_abs_rel_error_friction": float(np.median(np.abs(fr["rel_error"]))) if len(fr) else None})
    return pd.DataFrame(rows)


def rest_split(root: Path, robots: list[str]) -> pd.DataFrame:
    """Where the model-based torque error lives: joints 1–3 at rest against moving. At rest: |q̇_j| below the
    velocity one encoder count per servo period reads as (the arm's encoder count over 1 ms; ``rest_below``).

    On the held-out free space the error is τ̂ − the measured effort; on the contact set (sim only) it is
    τ̂ − the simulator's true free-space torque, so the contact force itself does not count as error."""
    from forceest.data import schema
    from forceest.estimators.model_based import ModelBased
    from forceest.robots import spec_for
    from forceest.sim import SimOptions

    rows = []
    for robot in robots:
        est = ModelBased.load(Path(root) / "models" / robot / "model_based")
        spec = spec_for(kind(robot))  # a unit (classic_b): its kind's encoders
        count = np.asarray(spec.encoder_resolution[:3]) * SimOptions().servo_rate  # one count per servo period
        for name, target in (("free-space test", schema.TAU), ("contact", schema.GT_TAU_FREE)):
            split = "contact" if name == "contact" else "test"
            rec = schema.read_parquet(Path(root) / "data" / "prepared" / robot / f"{split}.parquet")
            if not all(c in rec.frame.columns for c in target):
                continue
            err = est.predict_torque(rec) - rec.array(target)
            qd = np.abs(rec.array(schema.QD))
            for j in range(3):
                still = qd[:, j] < count[j]
                at_rest, moving = (float(np.sqrt(np.mean(err[m, j] ** 2))) if m.any() else None
                                   for m in (still, ~still))
                sq = err[:, j] ** 2
                rows.append({"robot": robot, "set": name, "joint": j + 1, "rest_below": float(count[j]),
                             "share_at_rest": float(still.mean()),
                             "rmse_at_rest": at_rest, "rmse_moving": moving,
                             "share_of_sq_error_at_rest": float(sq[still].sum() / sq.sum()) if sq.sum() > 0 else None})
    return pd.DataFrame(rows)
