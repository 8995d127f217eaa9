"""The factorial study, step 2 (the ``factorial@{robot}`` stage): a replicated two-level fractional factorial over
six factors, a sensitivity design that explains.

The factors (``params.factorial``, each at two levels, the first the main run's):

- ``friction`` — × the Coulomb friction of joints 1–3 (both arms);
- ``effort_noise`` — × the current-sense (effort) noise;
- ``rests`` — the operator's holds: on (the world's ``teleop`` as configured) or off (no hold in free space or in
  contact: ``world.teleop.rest`` and ``contact_hold`` false);
- ``contact_speed`` — × the operator's stroke rate in contact;
- ``mass_scale`` — × every link's mass and inertia (the gravity and inertial load);
- ``epochs_x`` — × ``lstm.epochs`` (the training budget).

The design is the 2^(6−1) half fraction with generator F = ABCDE (defining relation I = ABCDEF, resolution VI):
32 corners, every main effect aliased only with a five-factor interaction and every two-factor interaction with a
four-factor one, so main effects and two-factor interactions are estimated clear of each other. Coded −1 is the
main run's level; the all-(−1) corner is in the fraction (the product of five −1 is −1), and at it every factor is
at the main run's level, so corner 0 under the run seed **is** the main run — the same functions in the same order
(:func:`forceest.analysis.replicates.run_seed`), tested against ``results/tables/table2_benchmark.csv``.

Replicate r of every corner runs under seed + 1000·r (the seeds of ``replicates:``), and corner 0 of replicate r is
replicate r of the main run. The corners of one replicate start from the same random streams (common random
numbers: the report takes each replicate's shift out of the error), but only partly share them: with the rests off
or another stroke rate the operator draws fewer or other numbers, and every draw after those differs, so corners
that differ in ``rests`` or ``contact_speed`` see other noise. The effects stay unbiased; they are just less
sharpened by the common numbers than a full sharing would make them. ``contact_speed`` keeps ``sim.contact_s``: a
slower stroke gives fewer strokes in the same contact set (and another force range).

Each corner keeps, per method column (unfiltered and after the SMA of ``filter.k``) and axis, the RMSE against the
F/T sensor, the contact set's force range and each column's largest |error| on x: what Table II and claims 1–4 are
computed from (:mod:`forceest.studies.factorial.tables` fits the effects). Simulated data only.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import io
from forceest.base.config import Params
from forceest.base.names import AXES, SIM, VOLATILE
from forceest.base.names import kind as arm_kind
from forceest.base.study_params import REPLICATE_SEED_STRIDE
from forceest.studies.factorial.design import FACTORS, GENERATOR, MEANING, design
from forceest.studies.factorial.design import read as read  # the cells a run wrote (re-exported)

CHECKPOINTS = Path(".cache") / "factorial"  # finished corners of a run not yet written (gitignored)


def levels(params: Params, codes) -> dict:
    """The factors' levels at one corner (its codes, −1/+1 in the order of :data:`FACTORS`)."""
    fp = params.factorial
    return {f: getattr(fp, f)[0 if c < 0 else 1] for f, c in zip(FACTORS, codes, strict=True)}


def corner_params(params: Params, lv: dict) -> Params:
    """``params`` with a corner's levels of the factors that params carry: the training budget and the rests."""
    p = params
    if lv["epochs_x"] != 1.0:
        epochs = max(1, int(round(p.lstm.epochs * lv["epochs_x"])))  # at least one
        p = dataclasses.replace(p, lstm=dataclasses.replace(p.lstm, epochs=epochs))
    if lv["rests"] != params.world.teleop.rest:
        teleop = dataclasses.replace(p.world.teleop, rest=bool(lv["rests"]),
                                     contact_hold=bool(lv["rests"]) and p.world.teleop.contact_hold)
        p = dataclasses.replace(p, world=dataclasses.replace(p.world, teleop=teleop))
    return p


def corner_arm(params: Params, robot: str, lv: dict):
    """The arm of a corner (friction, effort noise and masses scaled), or None at the main run's levels (the data
    stage's arm, built as it builds it)."""
    if lv["friction"] == 1.0 and lv["effort_noise"] == 1.0 and lv["mass_scale"] == 1.0:
        return None
    from forceest.robots import PSM

    spec = PSM.from_name(arm_kind(robot), params.world).spec
    coulomb = np.asarray(spec.coulomb, dtype=float)
    coulomb[:3] *= lv["friction"]
    s = float(lv["mass_scale"])

    def scaled(b):
        return dataclasses.replace(b, mass=b.mass * s, inertia=tuple(float(v) * s for v in b.inertia))

    return PSM(dataclasses.replace(spec, coulomb=tuple(coulomb),
                                   sense_noise=tuple(np.asarray(spec.sense_noise, dtype=float) * lv["effort_noise"]),
                                   bodies=tuple(scaled(b) for b in spec.bodies),
                                   counter_bodies={j: scaled(b) for j, b in spec.counter_bodies.items()}))


def cells(frame: pd.DataFrame, meta: dict, k: int) -> list[dict]:
    """What Table II and claims 1–4 read from one contact set: per method column (unfiltered and after the SMA of
    ``k`` samples, as the filter stage's) and axis its RMSE against the sensor, its largest |error| on x, and the
    sensor force's range per axis."""
    from forceest.core.estimation import filter_frame
    from forceest.core.metrics import column_rmse, force_range

    f, _ = filter_frame(frame, meta, k)
    truth = f[[f"truth_{a}" for a in AXES]].to_numpy()
    rows = [{"quantity": "range", "column": "truth", "axis": a, "value": float(v)}
            for a, v in zip(AXES, force_range(truth), strict=True)]
    for m in meta["methods"]:
        for col in (m, f"{m}_sma"):
            rows += [{"quantity": "rmse", "column": col, "axis": a, "value": float(v)}
                     for a, v in zip(AXES, column_rmse(f, col), strict=True)]
            rows.append({"quantity": "max_abs", "column": col, "axis": AXES[0],
                         "value": float(np.abs(f[f"{col}_{AXES[0]}"] - f[f"truth_{AXES[0]}"]).max())})
    return rows


def run_corner(params: Params, robot: str, corner: int, replicate: int, timings: dict | None = None) -> list[dict]:
    """One corner of one replicate: its rows (:func:`cells`), each with the corner's codes and seed."""
    from forceest.analysis.replicates import run_seed

    codes = design()[corner]
    lv = levels(params, codes)
    seed = params.seed + REPLICATE_SEED_STRIDE * replicate
    frame, meta, _ = run_seed(corner_params(params, lv), robot, seed, timings, arm=corner_arm(params, robot, lv),
                              contact_speed=float(lv["contact_speed"]), analysis=False)
    head = {"corner": corner, "replicate": replicate, "seed": seed, **dict(zip(FACTORS, codes.tolist(), strict=True))}
    return [{**head, **r} for r in cells(frame, meta, params.filter.k)]


def _corner_job(params: Params, robot: str, corner: int, replicate: int, keep: Path | None = None
                ) -> tuple[list[dict], float]:
    """One corner run in a worker process: its rows and its wall time, kept at ``keep`` (a checkpoint) if given:
    plain JSON (a value JSON cannot hold exactly is an error, not a silent float); a checkpoint that cannot be
    written (a full disk) is only a warning, the rows stand."""
    import json

    t0 = time.perf_counter()
    rows = run_corner(params, robot, corner, replicate, {})
    seconds = round(time.perf_counter() - t0, 2)
    print(f"{VOLATILE}factorial {robot}: replicate {replicate}, corner {corner} done ({seconds:.0f} s)")
    if keep is not None:
        text = json.dumps({"rows": rows, "seconds": seconds})
        try:
            io.write_text(keep, text)
        except OSError as exc:
            print(f"warning: factorial {robot}: replicate {replicate}, corner {corner} not kept ({keep}: "
                  f"{exc.strerror}); a stopped run would run it again")
    return rows, seconds


#: environment variables that reach the numbers: the pins (compute), the runner's kernel's, thread counts, the GPU
KEY_ENV = ("OMP_DYNAMIC", "MKL_DYNAMIC", "PYTHONHASHSEED", "OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS",
           "CUDA_VISIBLE_DEVICES")


def checkpoint_key(params: Params, robot: str, corner: int, replicate: int) -> str:
    """sha256 over everything a corner's rows depend on: the params, the corner, every source file of the package
    (and ``calibration.json``), Python's, libc's and the numeric libraries' versions, the CPU's flags and core
    count, the device the LSTM fits on (and the GPU's name and CUDA's version) and the environment that reaches the
    numbers; a checkpoint is read back only under the same key, so it cannot be stale."""
    import hashlib
    import json
    import os
    import platform
    import sys
    from importlib.metadata import version

    import torch

    import forceest
    from forceest.base import compute
    from forceest.estimators.lstm import device

    h = hashlib.sha256()
    package = Path(forceest.__file__).parent
    for f in sorted(package.rglob("*")):
        if f.suffix in (".py", ".json") and "__pycache__" not in f.parts:
            h.update(f.relative_to(package).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    names = sorted({*compute.ISA_PINS, *compute.THREAD_PINS, *compute.LIBRARY_PINS, *compute.CONFLICTS.values(),
                    *KEY_ENV})
    dev = device().type
    gpu = [torch.cuda.get_device_name(0), torch.version.cuda, torch.backends.cudnn.version()] if dev == "cuda" else []
    state = {"params": dataclasses.asdict(params), "robot": robot, "corner": corner, "replicate": replicate,
             "versions": {m: version(m) for m in ("numpy", "scipy", "pandas", "torch", "pin", "faiss-cpu")},
             "python": sys.version, "libc": platform.libc_ver(), "machine": platform.machine(),
             "cpu": sorted(compute.cpu_flags()), "cores": os.cpu_count(), "device": [dev, *gpu],
             "env": {n: os.environ.get(n) for n in names}}
    h.update(json.dumps(state, sort_keys=True, default=str).encode())
    return h.hexdigest()


def _kept(folder: Path, keys: list[str]) -> dict[str, tuple[list[dict], float]]:
    """The checkpoints in ``folder`` under ``keys``; one that is not whole is named, and its corner runs again.
    Checkpoints under other keys (another variant's, or before an edit) are left alone: never read here."""
    import json

    found = {}
    for key in keys:
        f = folder / f"{key}.json"
        if f.is_file():
            try:
                kept = json.loads(f.read_text())
                found[key] = (kept["rows"], kept["seconds"])
            except (ValueError, KeyError, TypeError) as exc:
                print(f"warning: {f}: not a whole checkpoint ({type(exc).__name__}: {exc}); its corner runs again")
    return found


def _run(params: Params, todo: list[tuple], runs: int) -> list:
    """The corner runs ``todo`` over the cores, laid out as all ``runs`` of the design would be (as
    :func:`forceest.analysis.workers.over_cores` lays them): a resumed run's last corners fit with the threads of
    an uninterrupted one's."""
    from forceest.base.compute import process_map, split_cores
    from forceest.estimators.lstm import device

    outer, inner = split_cores(runs, params.lstm.threads, gpu=device().type == "cuda")
    p = dataclasses.replace(params, lstm=dataclasses.replace(params.lstm, threads=inner))
    return process_map(_corner_job, [p] * len(todo), *zip(*todo, strict=True), workers=outer) if todo else []


def write(params: Params, robot: str, root: Path = Path(".")) -> pd.DataFrame:
    """Every corner of every replicate of ``robot`` into ``results/factorial/{robot}/cells.csv`` (no row with
    ``factorial.replicates: 0`` or a lab's own recordings), the design's description beside it
    (``design.json``); each corner's time to ``results/timings/factorial_{robot}.json``.

    Each finished corner is kept at once under ``.cache/factorial/{robot}/`` (named by :func:`checkpoint_key`), so
    that a run stopped part-way (the variant's 64 corner runs take hours) resumes at its first missing corner with
    the same rows; this run's checkpoints are removed once its outputs are written."""
    import contextlib

    n = params.factorial.replicates if params.data.source == SIM else 0
    runs = list(itertools.product(range(n), range(len(design()))))  # independent: a corner run per core
    folder = Path(root) / CHECKPOINTS / robot
    keys = [checkpoint_key(params, robot, c, r) for r, c in runs]
    found = _kept(folder, keys)
    if runs:
        folder.mkdir(parents=True, exist_ok=True)
        print(f"factorial {robot}: {len(found)} of {len(runs)} corner runs kept from a stopped run" if found else
              f"factorial {robot}: {len(runs)} corner runs")
    todo = [(robot, c, r, folder / f"{key}.json") for (r, c), key in zip(runs, keys, strict=True) if key not in found]
    done = iter(_run(params, todo, len(runs)))
    timings: dict = {}
    rows = []
    for (r, c), key in zip(runs, keys, strict=True):
        corner_rows, seconds = found[key] if key in found else next(done)
        rows += corner_rows
        timings[f"r{r} corner {c}"] = seconds  # a kept corner: the time it took when it ran
        print(f"factorial {robot}: replicate {r}, corner {c} done")  # in the design's order (times: the timings)
    cols = ["corner", "replicate", "seed", *FACTORS, "quantity", "column", "axis", "value"]
    table = pd.DataFrame(rows, columns=cols)
    about = {"robot": robot, "generator": GENERATOR, "replicates": n, "factors": list(FACTORS),
             "levels": {f: getattr(params.factorial, f) for f in FACTORS}, "meaning": MEANING,
             "seeds": [params.seed + REPLICATE_SEED_STRIDE * r for r in range(n)], "filter_k": params.filter.k}
    with io.atomic_dir(Path(root) / "results" / "factorial" / robot) as tmp:
        io.write_csv(tmp / "cells.csv", table)
        io.write_json(tmp / "design.json", about)
    io.write_json(Path(root) / "results" / "timings" / f"factorial_{robot}.json", timings)  # not a stage output
    for key in keys:
        (folder / f"{key}.json").unlink(missing_ok=True)
    for empty in (folder, folder.parent, folder.parent.parent):  # .cache/factorial/{robot}, when nothing else is kept
        with contextlib.suppress(OSError):
            empty.rmdir()
    return table
