"""Benchmarks of the stages' single-core parts (``python benchmarks/run.py --only stages``): each against the way
it ran before, in the same process, with a check that both give the same numbers.

1. the report's learning-curve law: 400 bootstrap resamples, each fitted anew (before) against each distinct draw
   of replicates fitted once (a draw of k replicates is one of k^k ordered tuples: 27 for three);
2. one robot's four simulated recordings of the data stage: one after the other (before) against two processes;
3. the calibration check's re-measure of every target on two seeds: in turn (before) against a process per seed;
4. a study's independent units (the Classic's sensitivity sweep, its main run made in memory: each arm level's
   refit, then the main run's own levels): one unit at a time with its fits on both cores (before) against a unit
   per core; the same for the replicate stage's two seeds.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def _median(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _boot_every_resample(x, y, replicate, at, seed):
    """The first implementation of ``forceest.report.curve._boot``: one fit per resample."""
    from forceest.report.curve import BOOT, _law, fit_law

    rng = np.random.default_rng([seed, 22])
    ids = [r for r in dict.fromkeys(replicate) if r != "main"]
    rows = {r: np.flatnonzero(replicate == r) for r in ids}
    main = np.flatnonzero(replicate == "main")
    vals, asym = np.empty(BOOT), np.empty(BOOT)
    for b in range(BOOT):
        pick = np.concatenate([main, *(rows[r] for r in rng.choice(ids, size=len(ids), replace=True))])
        a_, b_, c_ = fit_law(x[pick], y[pick])
        vals[b], asym[b] = _law(np.array([at]), a_, b_, c_)[0], a_
    return vals, asym


def bench_curve_law(quick: bool) -> list[tuple]:
    from forceest.report.curve import _boot

    rng = np.random.default_rng(3)
    sizes = np.array([0.75, 1.5, 4.0])
    x = np.concatenate([sizes[:2]] * 3 + [sizes[2:]])
    rep = np.array(["0", "0", "1", "1", "2", "2", "main"])
    y = 2.0 + 3.0 * x ** -0.6 + rng.normal(0, 0.05, len(x))
    n = 1 if quick else 3
    before, (v0, a0) = _median(lambda: _boot_every_resample(x, y, rep, 50.0, 0), n)
    after, (v1, a1) = _median(lambda: _boot(x, y, rep, 50.0, 0), n)
    same = np.array_equal(v0, v1) and np.array_equal(a0, a1)
    return [("report: one learning-curve law's bootstrap, 400 resamples, 3 replicates (before: a fit each)",
             f"{before:.2f} s", "first implementation"),
            ("report: the same, each distinct draw fitted once", f"{after:.3f} s",
             f"{before / after:.0f}× faster; the same 400 values bit for bit: {'yes' if same else 'NO'} "
             "(the report fits 10 laws at the defaults)")]


def _md5s(paths) -> list[str]:
    return [hashlib.md5(Path(p).read_bytes()).hexdigest() for p in paths]


def bench_data_stage(quick: bool) -> list[tuple]:
    from forceest.app import pipeline
    from forceest.base.config import load_params

    params = load_params("params/smoke.yaml" if quick else "params.yaml")
    n = 1 if quick else 3
    with tempfile.TemporaryDirectory() as d:
        serial, p0 = _median(lambda: [pipeline._record(params, "classic", k, Path(d) / "a")
                                      for k in pipeline.KINDS_FOR_PIPELINE], n)
        m0 = _md5s(p0)
        parallel, p1 = _median(lambda: pipeline.simulate_robot(params, "classic", Path(d) / "b"), n)
        same = m0 == _md5s(p1)
    size = "smoke" if quick else "default"
    return [(f"data stage, Classic's four recordings ({size} sizes), one after the other (before)",
             f"{serial:.1f} s", "first implementation"),
            ("data stage, the same in two processes, contact first", f"{parallel:.1f} s",
             f"{serial / parallel:.2f}× faster (spawn included); the same Parquet bytes: {'yes' if same else 'NO'}")]


def bench_calibration_check(quick: bool) -> list[tuple]:
    from forceest.analysis import calibration
    from forceest.app.calibrate import loop_params, remeasure
    from forceest.base import world
    from forceest.base.config import load_params

    params = load_params("params.yaml")
    record = world.calibration_record()
    seeds = params.sim.calibration_seeds
    budget = calibration.Budget(**record["budget"])
    serial, m0 = _median(lambda: [calibration.measure(loop_params(params), params.world, s, budget) for s in seeds], 1)
    parallel, table = _median(lambda: remeasure(params, record, seeds), 1)
    ours = table.set_index("target")["ours"]
    same = all(ours[k] == r["ours"] for k, r in calibration.residuals(m0).items())
    return [(f"calibration check, every target on seeds {list(seeds)} in turn (before)", f"{serial:.1f} s",
             "first implementation (the re-measure only)"),
            ("calibration check, a process per seed (re-measure and its table)", f"{parallel:.1f} s",
             f"{serial / parallel:.2f}× faster; the same values: {'yes' if same else 'NO'}")]


@contextlib.contextmanager
def _one_unit_at_a_time():
    """The first implementation of a study's units: one after the other, each unit's fits on every core."""
    from forceest.base import compute

    real = compute.split_cores
    compute.split_cores = lambda jobs, cores, gpu=False: (1, cores)
    try:
        yield
    finally:
        compute.split_cores = real


def bench_study_units(quick: bool) -> list[tuple]:
    from forceest.base.config import load_params
    from forceest.studies.sensitivity import analysis as sensitivity

    params = load_params("params/smoke.yaml" if quick else "params.yaml")
    with _one_unit_at_a_time():
        serial, rows0 = _median(lambda: sensitivity.run(params, "classic"), 1)
    parallel, rows1 = _median(lambda: sensitivity.run(params, "classic"), 1)
    same = rows0.equals(rows1)
    size = "smoke" if quick else "default"
    return [(f"sensitivity sweep, Classic ({size} sizes), one unit at a time, fits on {params.lstm.threads} cores "
             "(before)", f"{serial:.1f} s", "first implementation"),
            ("sensitivity sweep, a unit per core (the main run's levels one unit)", f"{parallel:.1f} s",
             f"{serial / parallel:.2f}× faster; the same rows: {'yes' if same else 'NO'}")]


def bench_replicate_units(quick: bool) -> list[tuple]:
    from forceest.analysis import replicates
    from forceest.base.config import load_params

    params = load_params("params/smoke.yaml" if quick else "params.yaml")
    params = dataclasses.replace(params, replicates=dataclasses.replace(params.replicates, count=2))
    with tempfile.TemporaryDirectory() as d:
        with _one_unit_at_a_time():
            serial, _ = _median(lambda: replicates.write(params, "classic", Path(d) / "a"), 1)
        parallel, _ = _median(lambda: replicates.write(params, "classic", Path(d) / "b"), 1)
        folder = Path("results") / "replicates" / "classic"
        same = all(_md5s([Path(d) / "a" / folder / f.name]) == _md5s([Path(d) / "b" / folder / f.name])
                   for f in (Path(d) / "a" / folder).iterdir())
    size = "smoke" if quick else "default"
    return [(f"replicate stage, Classic ({size} sizes, 2 seeds), a seed at a time, fits on 2 cores (before)",
             f"{serial:.1f} s", "first implementation"),
            ("replicate stage, a seed per core", f"{parallel:.1f} s",
             f"{serial / parallel:.2f}× faster; the same files: {'yes' if same else 'NO'}")]


def bench_stages(quick: bool) -> list[tuple]:
    return (bench_curve_law(quick) + bench_data_stage(quick) + bench_calibration_check(quick)
            + bench_study_units(quick) + bench_replicate_units(quick))
