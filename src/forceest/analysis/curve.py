"""The NN's learning curve: Table II's RMSE against free-space minutes and training epochs, over replicates.

The paper trains on ~50 min of free space per robot for 1000 epochs; the default run uses
``sim.freespace_s`` and ``lstm.epochs``. This study measures how far the NN (and the other methods) move
with the budget, so the book can say how much of the gap to the paper more data or epochs would close.

Per robot and replicate r (0 … ``curve.replicates`` − 1), one free-space recording of
``max(curve.minutes)`` minutes is simulated on its own seed stream (a new teleoperation and new noise:
the simulation seed is what a replicate redraws, with the network's seed, ``seed + 1000 · r``), at the
main run's rate. Each size m is the recording's first m minutes (a nested design, like a lab recording
more), split train / val / test as the main run splits, and every method of :data:`METHODS` is fitted on
it. The LSTM trains to the main run's ``lstm.epochs`` (the data axis); at ``curve.epoch_minutes`` it trains
to the largest budget of ``curve.epochs`` once and is read at each (the best validation state within E
epochs: the weights a fit with ``epochs=E`` gives, :meth:`LSTMEstimator.fit_budgets`) — the epoch axis.
Every fit is scored on the main run's contact set exactly as Table II scores it (the paper's protocol,
``paper.protocol_column``: on the Si the NN and vector search after the SMA), so the curve's points and Table II's
cells are one measure.

One row per (robot, replicate, minutes, epochs, method, axis) of ``results/curve/{robot}.csv``; the
methods without epochs carry the main run's ``lstm.epochs`` (the hybrid its residual's budget).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pandas as pd

from forceest.analysis.transfer import first_seconds
from forceest.analysis.workers import over_cores
from forceest.base.config import Params
from forceest.base.names import AXES, SIM, TRANSFER_METHODS, VOLATILE, stream_seed
from forceest.core.estimation import estimate_forces, filter_frame, fit_in_memory, score
from forceest.data import preprocess, schema
from forceest.sim import SimConfig, SimOptions, simulate

#: the paper's four methods and the two that identify dynamics
METHODS = TRANSFER_METHODS
#: the network seed of replicate r is ``seed + SEED_STRIDE · r``
SEED_STRIDE = 1000
#: the columns of ``results/curve/{robot}.csv``
COLUMNS = ("robot", "replicate", "minutes", "train_windows", "epochs", "method", "axis", "rmse")


def replicate_freespace(params: Params, robot: str, replicate: int) -> schema.Recording:
    """Replicate ``replicate``'s free-space recording: ``max(curve.minutes)`` minutes at ``data.rate_hz``."""
    seconds = 60.0 * max(params.curve.minutes)
    cfg = SimConfig(episode_s=min(params.sim.episode_s, seconds))
    rec = simulate(robot, "freespace", seconds, seed=stream_seed(params.seed, "curve_freespace", replicate),
                   options=SimOptions.from_params(params.sim, params.world), config=cfg)
    return preprocess.resample(rec, params.data.rate_hz)


def budgets(params: Params, minutes: float) -> list[int]:
    """The LSTM budgets read at one size: the main run's ``lstm.epochs`` (the data axis), and at
    ``curve.epoch_minutes`` every budget of ``curve.epochs`` too (the epoch axis). Each budget read costs a
    prediction on the contact set; the fit itself is one."""
    out = {params.lstm.epochs}
    if minutes == params.curve.epoch_minutes:
        out |= set(params.curve.epochs)
    return sorted(out)


def _fit_lstm(params: Params, parts: preprocess.Splits, wanted: list[int]) -> dict:
    """The LSTM at every budget of ``wanted`` from as few fits as the prefix rule allows: one, unless
    ``lstm.epochs`` is not a multiple of ``lstm.val_every`` and budgets lie past it (then two)."""
    from forceest.estimators.factory import from_params

    main, every = params.lstm.epochs, params.lstm.val_every
    groups = [wanted] if main % every == 0 or max(wanted) == main else [
        [e for e in wanted if e <= main], [e for e in wanted if e > main]]
    out = {}
    for group in groups:
        p = dataclasses.replace(params, lstm=dataclasses.replace(params.lstm, epochs=max(group)))
        est = from_params(p, progress=False, methods=("lstm",))["lstm"]
        out.update(est.fit_budgets(parts.train, parts.val, group))
    return out


def _score(params: Params, robot: str, contact: schema.Recording, ests: dict) -> dict[str, list[float]]:
    """Per method: per-axis RMSE and their mean on the contact set, as Table II scores it."""
    frame, meta = filter_frame(*estimate_forces(params, contact, ests), params.filter.k)
    out = {}
    for m in ests:
        err = score(frame, robot, m)
        out[m] = [*map(float, err), float(np.mean(err))]
    return out


def one_size(params: Params, robot: str, rec: schema.Recording, minutes: float, contact: schema.Recording,
             replicate: int) -> list[dict]:
    """Every method fitted on the first ``minutes`` of ``rec`` and scored on ``contact``: the rows of one point."""
    p = dataclasses.replace(params, seed=params.seed + SEED_STRIDE * replicate)
    parts = preprocess.split(first_seconds(rec, 60.0 * minutes), p.data.split_fractions, p.data.window)
    if not (len(parts.val.frame) and len(parts.test.frame)):  # the cuts snap to whole windows
        raise ValueError(f"curve.minutes: {minutes:g} min leaves an empty validation or test split once the cuts "
                         f"snap to whole LSTM windows ({p.data.window} samples); expected a larger size")
    n_windows = len(preprocess.windows(parts.train, p.data.window)[0])
    others = fit_in_memory(p, parts, tuple(m for m in METHODS if m != "lstm"))
    rows = []

    def add(scores: dict, epochs: dict) -> None:
        for m, errs in scores.items():
            for axis, v in zip((*AXES, "Ave"), errs, strict=True):
                rows.append({"robot": robot, "replicate": replicate, "minutes": float(minutes),
                             "train_windows": n_windows, "epochs": epochs[m], "method": m, "axis": axis,
                             "rmse": v})

    add(_score(p, robot, contact, others),
        {m: min(p.lstm.epochs, p.model_based.hybrid_epochs) if m == "hybrid" else p.lstm.epochs for m in others})
    for e, est in _fit_lstm(p, parts, budgets(p, minutes)).items():
        add(_score(p, robot, contact, {"lstm": est}), {"lstm": e})
    return rows


def _point(params: Params, robot: str, rec: schema.Recording, minutes: float, contact: schema.Recording,
           replicate: int) -> tuple[list[dict], float]:
    """One point of the curve in a worker process: :func:`one_size`'s rows and its wall time."""
    t0 = time.perf_counter()
    rows = one_size(params, robot, rec, minutes, contact, replicate)
    seconds = round(time.perf_counter() - t0, 2)
    print(f"{VOLATILE}curve {robot} replicate {replicate} {minutes:g} min: done ({seconds:.0f} s)")
    return rows, seconds


def run(params: Params, robot: str, contact: schema.Recording, timings: dict | None = None) -> pd.DataFrame:
    """The learning curve of one robot on its main contact set ``contact`` (see the module docstring; a lab's
    real contact set is replaced by the simulated one of the run's seed: the curve's free space is simulated).
    The wall time of each point goes into ``timings``, never into the output."""
    if contact.meta.get("source") != SIM:
        recorded = simulate(robot, "contact", params.sim.contact_s, seed=stream_seed(params.seed, "contact"),
                            options=SimOptions.from_params(params.sim, params.world),
                            config=SimConfig(episode_s=params.sim.episode_s))
        contact = preprocess.resample(recorded, params.data.rate_hz)
    from forceest.base.compute import process_map

    n = params.curve.replicates
    t0 = time.perf_counter()  # every replicate's free space at once, over the CPUs (each seeds its own numbers)
    recs = process_map(replicate_freespace, [params] * n, [robot] * n, range(n), workers=params.lstm.threads)
    if timings is not None:
        timings["simulate"] = round(time.perf_counter() - t0, 2)
    points = [(r, float(m)) for r in range(n) for m in sorted(params.curve.minutes)]
    # a point per core, the largest first (the epoch axis's size reads every budget: one fit, more predictions)
    order = sorted(points, key=lambda rm: -rm[1])
    done = dict(zip(order, over_cores(params, _point, [(robot, recs[r], m, contact, r) for r, m in order]),
                    strict=True))
    rows = []
    for r, m in points:
        point_rows, seconds = done[(r, m)]
        rows += point_rows
        if timings is not None:
            timings[f"r{r} {m:g} min"] = seconds
        print(f"curve {robot} replicate {r} {m:g} min: done")  # in the curve's order, whichever process ran it
    return pd.DataFrame(rows, columns=list(COLUMNS)).sort_values(["method", "minutes", "epochs", "replicate", "axis"],
                                                                 kind="stable", ignore_index=True)
