"""The report stage's tables of the studies (the sensitivity sweep, the filter study, unit-to-unit transfer, the
learning curve, the error's anatomy, the factorial design, the model-based baseline's parameters, the calibration
stage's tables), from their stages' files."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from forceest.base import io
from forceest.base.config import Params
from forceest.base.names import SIM, source_label, stands_for


def concat_csv(root: Path, folder: str, robots: list[str]) -> pd.DataFrame:
    """``results/{folder}/{robot}.csv`` of every robot, one table."""
    return pd.concat([pd.read_csv(Path(root) / "results" / folder / f"{r}.csv") for r in robots], ignore_index=True)


def per_kind(robots: list[str]) -> list[str]:
    """The first robot of each arm kind: a simulated study (the sweep, the learning curve) of a unit is its kind's,
    the same for every unit of that kind, so it is read once."""
    return list(dict.fromkeys(stands_for(robots, r) for r in reversed(robots)))[::-1]


def write_tables(params: Params, root: Path, ext: pd.DataFrame, src: dict, diagnostics: tuple[str, ...]) -> None:
    """The report's tables of the studies: the sensitivity sweep, the filter study, unit-to-unit transfer, the
    learning curve, the diagnostics stage's tables (``diagnostics``: their names) and the calibration stage's."""
    res, tab = root / "results", root / "results" / "tables"
    # the sensitivity sweep: one table and its computed reading (Fig. 8 is its own stage)
    from forceest.studies.sensitivity import tables as sens

    sweep = concat_csv(root, "sensitivity", per_kind(params.robots))
    io.write_csv(tab / "sensitivity.csv", sweep[["factor", "level", "robot", "method", "axis", "rmse",
                                                  "contact_speed_rad_s", "meaning"]])
    io.write_csv(tab / "sensitivity_reading.csv", sens.reading(sweep))
    # beyond the paper: the filter study, unit-to-unit transfer, the model-based baseline's parameters
    from forceest.report import readings

    filters = pd.concat([pd.read_csv(res / "tradeoff" / f"{r}.csv") for r in params.robots], ignore_index=True)
    io.write_csv(tab / "filters.csv", filters)
    io.write_csv(tab / "filters_reading.csv", readings.filters_reading(filters))
    io.write_csv(tab / "unit_transfer.csv", pd.read_csv(res / "transfer" / "unit_transfer.csv"))
    io.write_csv(tab / "transfer_units.csv", pd.read_csv(res / "transfer" / "units.csv"))
    io.write_csv(tab / "recorded_units.csv", pd.read_csv(res / "units" / "units.csv"))  # a lab's units, if any
    # the learning curve: its points beside the main run's cells (simulated ones only), the law, its extrapolation
    from forceest.report import curve as report_curve

    for name, df in report_curve.tables(params, concat_csv(root, "curve", per_kind(params.robots)), ext,
                                        source_label(src.values()) == SIM).items():
        io.write_csv(tab / f"{name}.csv", df)
    for name in diagnostics:  # the diagnostics stage's: the error's anatomy, the identified parameters
        io.copy_file(res / "diagnostics" / f"{name}.csv", tab / f"{name}.csv")
    from forceest.studies.factorial import tables as factorial  # the design's cells, effects, claims, conclusion

    for name, df in factorial.tables(params.robots, root).items():
        io.write_csv(tab / f"{name}.csv", df)
    for name in ("calibration", "calibration_targets"):  # the calibration stage's tables, beside the paper's
        io.write_csv(tab / f"{name}.csv", pd.read_csv(res / "calibration" / f"{name}.csv"))
