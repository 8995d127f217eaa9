"""The sensitivity sweep, step 2 (the ``sensitivity@{robot}`` stage): why our Table II differs from the paper's, the
main run with one inferred quantity or protocol choice changed.

Every factor of :data:`FACTORS` is swept over its levels (``params.sensitivity``) around the main run. A factor's
base level *is* the main run: its contact set's forces (``results/estimates/{robot}.parquet``) after the filter
stage's SMA, so the sweep's base rows are Table II's numbers. Every other level is the main run again, at its sizes
and under its seed, with that one thing changed:

- ``si_friction`` and ``sense_noise`` change the arm: the data, prepare and train stages' functions again (the
  paper's four methods), the same recordings' random streams, so a level differs from the main run by its
  factor alone (common random numbers);
- ``contact_speed`` and ``ft_calibration_deg`` change the contact set only: one recorded at that level under the
  main run's contact seed, estimated by the main run's own fitted estimators.

Where the main run is not simulated (a lab's recordings), the sweep's base is a simulated main run made in the
stage by the same functions: the sweep is of the simulated world. The free-space minutes and the training budget
are the learning curve's axes (``forceest.analysis.curve``), not this sweep's. One row per (factor, level, method,
axis) of ``results/sensitivity/{robot}.csv``.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.analysis.workers import over_cores
from forceest.base.config import Params
from forceest.base.names import AXES, PAPER_METHODS, VOLATILE, stream_seed
from forceest.data import schema
from forceest.studies.sensitivity.design import ARM_FACTORS, FACTORS, METHODS


def _arm(params: Params, robot: str, factor: str, level: float):
    """The arm of an arm factor's level: the Si's Coulomb friction (joints 1–3) or the current-sense noise scaled."""
    from forceest.robots import PSM

    spec = PSM.from_name(robot, params.world).spec
    coulomb = np.asarray(spec.coulomb, dtype=float)
    noise = np.asarray(spec.sense_noise, dtype=float)
    if factor == "si_friction":
        coulomb[:3] *= level
    else:
        noise = noise * level
    return PSM(dataclasses.replace(spec, coulomb=tuple(coulomb), sense_noise=tuple(noise)))


def _contact(params: Params, robot: str, speed: float, calib_deg: float) -> schema.Recording:
    """The main run's contact set (its seed, duration and episodes) at another stroke rate or sensor calibration
    error, written and read back as the data stage does and resampled as the prepare stage does."""
    from forceest.data import preprocess
    from forceest.sim import SimConfig, SimOptions, simulate
    from forceest.sim.experiments import SensorSpec

    cfg = SimConfig(episode_s=params.sim.episode_s, stroke_speed=speed,
                    sensor=SensorSpec(calibration_error_deg=calib_deg))
    rec = simulate(robot, "contact", params.sim.contact_s, seed=stream_seed(params.seed, "contact"),
                   options=SimOptions.from_params(params.sim, params.world), config=cfg)
    with tempfile.TemporaryDirectory(prefix=f"sensitivity_{robot}_") as d:
        rec = schema.read_parquet(schema.write_parquet(rec, Path(d) / "contact.parquet"))
    return preprocess.resample(rec, params.data.rate_hz)


def _fitted(params: Params, robot: str, arm=None) -> tuple[dict, schema.Recording]:
    """The main run's data, prepare and train stages in memory (``arm``: another arm; None: the data stage's):
    the paper's four methods fitted on its free space, and its contact set."""
    from forceest.analysis.replicates import _prepared, _simulated
    from forceest.core.estimation import fit_in_memory
    from forceest.data import preprocess

    with tempfile.TemporaryDirectory(prefix=f"sensitivity_{robot}_") as d:
        rec = _prepared(params, _simulated(params, robot, Path(d), arm, 1.0, ("freespace", "contact")), Path(d))
    parts = preprocess.Splits(rec["train"], rec["val"], rec["test"])
    return fit_in_memory(params, parts, PAPER_METHODS), rec["contact"]


def _estimated(params: Params, ct: schema.Recording, ests: dict) -> tuple[pd.DataFrame, dict]:
    """The estimate stage on one contact set: the forces of every method, written and read back as it writes them."""
    from forceest.base import io
    from forceest.core.estimation import estimate_forces
    from forceest.core.evaluation import with_rotation

    frame, meta = estimate_forces(params, ct, dict(ests))
    with tempfile.TemporaryDirectory(prefix="sensitivity_") as d:
        return io.read_frame(io.write_frame(Path(d) / "estimates.parquet", frame, with_rotation(meta, ct)))


def _rows(params: Params, robot: str, frame: pd.DataFrame, meta: dict, ct: schema.Recording) -> list[dict]:
    """Every method's RMSE per axis after the filter stage's SMA, scored as Table II is, and the stroke rate."""
    from forceest.core.estimation import filter_frame, score

    filtered, _ = filter_frame(frame, meta, params.filter.k)
    speed = float(np.median(np.abs(ct.array(schema.QD[:2])), axis=0).max())  # joints 1–2 [rad/s]
    rows = []
    for m in METHODS:
        err = score(filtered, robot, m)
        for axis, v in zip((*AXES, "Ave"), (*err, float(np.mean(err))), strict=True):
            rows.append({"method": m, "axis": axis, "rmse": float(v), "contact_speed_rad_s": speed})
    return rows


def _main(params: Params, robot: str, main: str | None) -> tuple[dict, schema.Recording, tuple]:
    """(the main run's fitted estimators, its contact set, its forces and their metadata): read from the main run's
    folder ``main``, or made here (None: a lab's recordings are not the simulated main run)."""
    from forceest.base import io

    if main is None:
        ests, ct = _fitted(params, robot)
        return ests, ct, _estimated(params, ct, ests)
    from forceest.core.estimation import load_estimators

    ct = schema.read_parquet(Path(main) / "data" / "prepared" / robot / "contact.parquet")  # the prepare stage's
    ests = load_estimators(Path(main) / "models" / robot, robot=ct.robot, rate_hz=ct.rate_hz,
                           methods=list(PAPER_METHODS))
    return ests, ct, io.read_frame(Path(main) / "results" / "estimates" / f"{robot}.parquet")


def _unit(params: Params, robot: str, levels: list[tuple[str, float]], main: str | None) -> dict:
    """Some levels of one robot's sweep in a worker process: (factor, level) → (its rows, its wall time). An arm
    level is a unit alone; the main run's unit holds the base levels and the contact-set levels."""
    out: dict = {}
    t0 = time.perf_counter()
    if len(levels) == 1 and levels[0][0] in ARM_FACTORS and levels[0][1] != FACTORS[levels[0][0]][2]:
        (factor, level), = levels
        ests, ct = _fitted(params, robot, _arm(params, robot, factor, level))
        rows = _rows(params, robot, *_estimated(params, ct, ests), ct)
        out[(factor, level)] = rows, round(time.perf_counter() - t0, 2)
        print(f"{VOLATILE}sensitivity {robot} {factor}={level:g}: done ({out[(factor, level)][1]:.0f} s)")
        return out
    ests, ct, (frame, meta) = _main(params, robot, main)
    base = _rows(params, robot, frame, meta, ct)
    for factor, level in levels:
        t1 = t0 if factor == levels[0][0] and level == levels[0][1] else time.perf_counter()  # the first: + the main
        if level == FACTORS[factor][2]:
            rows = base
        else:
            speed, deg = (level, FACTORS["ft_calibration_deg"][2]) if factor == "contact_speed" \
                else (FACTORS["contact_speed"][2], level)
            ct_level = _contact(params, robot, speed, deg)
            rows = _rows(params, robot, *_estimated(params, ct_level, ests), ct_level)
        out[(factor, level)] = rows, round(time.perf_counter() - t1, 2)
        print(f"{VOLATILE}sensitivity {robot} {factor}={level:g}: done ({out[(factor, level)][1]:.0f} s)")
    return out


#: the columns of ``results/sensitivity/{robot}.csv``
COLUMNS = ("factor", "level", "robot", "method", "axis", "rmse", "contact_speed_rad_s", "meaning")


def run(params: Params, robot: str, timings: dict | None = None, main: str | Path | None = None) -> pd.DataFrame:
    """Every factor that applies to ``robot`` at every level: the sensitivity rows. ``main``: the folder of the
    main run whose outputs are the base (its models, contact set and estimates); None: a simulated main run is
    made here.

    The wall time of each level goes into ``timings`` (not into the output, which must be the same bytes on every
    run)."""
    levels = [(factor, float(level)) for factor, (_, robots, _) in FACTORS.items() if robot in robots
              for level in getattr(params.sensitivity, factor)]
    # an arm level refits the main run: a unit each (a core each); the base and the contact-set levels share the
    # main run's fit: one unit, started last (it is the shortest)
    own = [fl for fl in levels if fl[0] in ARM_FACTORS and fl[1] != FACTORS[fl[0]][2]]
    shared = [fl for fl in levels if fl not in own]
    units = [[fl] for fl in own] + ([shared] if shared else [])
    done: dict = {}
    where = None if main is None else str(main)
    for out in over_cores(params, _unit, [(robot, u, where) for u in units]):
        done.update(out)
    rows = []
    for factor, level in levels:
        level_rows, seconds = done[(factor, level)]
        rows += [{"factor": factor, "level": level, "robot": robot, **r, "meaning": FACTORS[factor][0]}
                 for r in level_rows]
        if timings is not None:
            timings[f"{factor}={level:g}"] = seconds
        print(f"sensitivity {robot} {factor}={level:g}: done")  # in the sweep's order, whichever unit ran it
    return pd.DataFrame(rows, columns=list(COLUMNS))
