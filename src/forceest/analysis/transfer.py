"""Unit-to-unit transfer (beyond the paper): estimators fitted on one Si, used on another.

Two simulated units of one robot: **A**, the calibrated arm of the main pipeline, and **B**, the same
arm with every link mass (and its inertia) and every joint's Coulomb and viscous friction scaled by
1 ± ``transfer.spread`` — the sign of each drawn from ``seed`` (so B differs from A by exactly that
fraction, in both directions across the parameters). Kinematics, drives and control are the same.

For every method (the paper's four, the model-based baseline and the hybrid):

- **matched**: fitted on the unit's own free space (``freespace_s``, its training split), scored on its own
  contact set;
- **transfer**: fitted on one unit, scored on the other's contact set (A→B and B→A);
- **fine-tuned**: the transferred estimators given ``finetune_s`` seconds (30 s, 2 min, 5 min) of the new
  unit's free space: the LSTM (and the hybrid's residual LSTM) train on from the old unit's weights for
  the same budget of about ``finetune_steps`` gradient steps (batch 1) whatever the data: several epochs
  of a short recording, or one pass over a seeded random choice of that many windows of a long one — so
  the sizes differ in how much of the new unit they show, not in compute; the bias, the vector search and
  the model-based identification, which have no weights to start from, are re-fitted on that data.

Scores are the contact-set RMSE against the F/T sensor, as Table II computes it, unfiltered and after
the causal SMA (``filter.k``). The sizes are ``transfer:``'s own (smaller than the main run).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pandas as pd

from forceest.base.config import Params
from forceest.base.names import AXES, TRANSFER_METHODS, stream_seed
from forceest.core.estimation import estimate_forces, filter_frame, fit_in_memory
from forceest.core.metrics import column_rmse
from forceest.data import preprocess, schema
from forceest.estimators.factory import from_params
from forceest.robots import PSM
from forceest.robots.params import Body
from forceest.sim import SimConfig, SimOptions, simulate

METHODS = TRANSFER_METHODS
LEARNED = ("lstm", "hybrid")  #: fine-tuned from their weights; the others are re-fitted


def unit(robot: str, spread: float, seed: int, world=None) -> tuple[PSM, pd.DataFrame]:
    """Unit B of ``robot`` and the table of its factors against unit A (the calibrated arm)."""
    spec = PSM.from_name(robot, world).spec
    rng = np.random.default_rng([seed, 11])
    mass_f = 1.0 + spread * rng.choice([-1.0, 1.0], size=len(spec.bodies))
    coul_f = 1.0 + spread * rng.choice([-1.0, 1.0], size=6)
    visc_f = 1.0 + spread * rng.choice([-1.0, 1.0], size=6)
    bodies = tuple(Body(b.mass * f, b.com, tuple(np.asarray(b.inertia) * f)) for b, f in
                   zip(spec.bodies, mass_f, strict=True))
    # a counter-mass (the Classic's) scales with the link it balances
    counter = {j: Body(b.mass * mass_f[j], b.com, tuple(np.asarray(b.inertia) * mass_f[j]))
               for j, b in spec.counter_bodies.items()}
    new = dataclasses.replace(spec, bodies=bodies, counter_bodies=counter,
                              coulomb=tuple(np.asarray(spec.coulomb) * coul_f),
                              viscous=tuple(np.asarray(spec.viscous) * visc_f))
    rows = []
    for j in range(6):
        rows += [{"parameter": f"body{j + 1}.mass", "unit_a": spec.bodies[j].mass, "unit_b": bodies[j].mass,
                  "factor": mass_f[j]},
                 {"parameter": f"joint{j + 1}.coulomb", "unit_a": spec.coulomb[j], "unit_b": new.coulomb[j],
                  "factor": coul_f[j]},
                 {"parameter": f"joint{j + 1}.viscous", "unit_a": spec.viscous[j], "unit_b": new.viscous[j],
                  "factor": visc_f[j]}]
    return PSM(new), pd.DataFrame(rows).sort_values("parameter", kind="stable").reset_index(drop=True)


def first_seconds(rec: schema.Recording, seconds: float) -> schema.Recording:
    n = int(round(seconds * rec.rate_hz))
    return schema.Recording(rec.frame.iloc[:n].reset_index(drop=True), dict(rec.meta))


class Study:
    def __init__(self, params: Params, robot: str):
        self.params, self.robot, self.tp = params, robot, params.transfer
        self.options = SimOptions.from_params(params.sim, params.world)
        tp = params.transfer
        lstm = dataclasses.replace(params.lstm, epochs=tp.epochs, batch=tp.batch)
        # the hybrid's residual LSTM keeps the main run's ratio to the LSTM: at most model_based.hybrid_epochs
        mb = dataclasses.replace(params.model_based, hybrid_epochs=min(tp.epochs, params.model_based.hybrid_epochs))
        self.fit_params = dataclasses.replace(params, lstm=lstm, model_based=mb)

    def record(self, psm: PSM) -> tuple[schema.Recording, schema.Recording]:
        """(free space of the longest fine-tuning size, contact set) of one unit, at the pipeline's rate.

        Both units get the same seeds — the same operator trajectories and noise draws — so the two
        recordings differ by the units' physics only, not by how the data happen to cover the contact."""
        p = self.params
        seconds = max(self.tp.freespace_s, *self.tp.finetune_s)
        fs = simulate(psm, "freespace", seconds, seed=stream_seed(p.seed, "transfer_freespace"), options=self.options,
                      config=SimConfig(episode_s=min(p.sim.episode_s, seconds)))
        ct = simulate(psm, "contact", self.tp.contact_s, seed=stream_seed(p.seed, "transfer_contact"),
                      options=self.options)
        return preprocess.resample(fs, p.data.rate_hz), preprocess.resample(ct, p.data.rate_hz)

    def fit(self, fs: schema.Recording) -> dict:
        p = self.fit_params
        return fit_in_memory(p, preprocess.split(first_seconds(fs, self.tp.freespace_s), p.data.split_fractions,
                                                 p.data.window), METHODS)

    def fine_tune(self, ests: dict, fs: schema.Recording, seconds: float) -> dict:
        data = first_seconds(fs, seconds)
        n_windows = max(1, len(data.frame) // self.params.data.window)
        budget = self.tp.finetune_steps  # equal compute for every size: epochs of a short recording, or a subset
        epochs = max(1, int(round(budget / n_windows)))
        fresh = from_params(self.fit_params, progress=False)
        out = {name: fresh[name].fit(data) for name in ests if name not in LEARNED}
        out["lstm"] = ests["lstm"].fine_tune(data, None, epochs, budget)
        # the hybrid: its identification is the model-based one just re-fitted on this data (the same fit that
        # Hybrid.fine_tune would redo), its residual LSTM trained on from the old unit's weights
        out["hybrid"] = ests["hybrid"].fine_tune(data, None, epochs, budget, model=out["model_based"])
        return {name: out[name] for name in ests}

    def score(self, ests: dict, ct: schema.Recording) -> dict[str, tuple[np.ndarray, float]]:
        frame, _ = filter_frame(*estimate_forces(self.params, ct, ests), self.params.filter.k)
        return {m: (column_rmse(frame, m), float(np.mean(column_rmse(frame, f"{m}_sma")))) for m in ests}


def run(params: Params, robot: str, timings: dict | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(one row per scenario and method, the units' factors)."""
    tp = params.transfer
    study = Study(params, robot)
    unit_b, factors = unit(robot, tp.spread, params.seed, params.world)
    units = {"A": PSM.from_name(robot, params.world), "B": unit_b}
    t0 = time.perf_counter()
    data = {name: study.record(psm) for name, psm in units.items()}
    clock = {"simulate": time.perf_counter() - t0}
    t0 = time.perf_counter()
    fitted = {name: study.fit(data[name][0]) for name in units}
    clock["fit"] = time.perf_counter() - t0
    rows = []

    def add(scenario: str, train: str, test: str, seconds: float, scores: dict) -> None:
        for m, (err, sma_ave) in scores.items():
            rows.append({"robot": robot, "scenario": scenario, "train_unit": train, "test_unit": test,
                         "finetune_s": float(seconds), "method": m,
                         **{f"rmse_{a}": float(e) for a, e in zip(AXES, err, strict=True)},
                         "rmse_ave": float(np.mean(err)), "rmse_sma_ave": sma_ave})

    t0 = time.perf_counter()
    for train in units:
        for test in units:
            add("matched" if train == test else "transfer", train, test, 0.0, study.score(fitted[train], data[test][1]))
    clock["score"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    for train, test in (("A", "B"), ("B", "A")):
        for seconds in tp.finetune_s:
            tuned = study.fine_tune(fitted[train], data[test][0], float(seconds))
            add("fine-tuned", train, test, seconds, study.score(tuned, data[test][1]))
    clock["fine_tune"] = time.perf_counter() - t0
    if timings is not None:
        timings.update({k: round(v, 2) for k, v in clock.items()})
    df = pd.DataFrame(rows)
    matched = df[df["scenario"] == "matched"].set_index(["test_unit", "method"])
    key = list(zip(df["test_unit"], df["method"], strict=True))
    df["ratio_to_matched"] = df["rmse_ave"].to_numpy() / matched.loc[key, "rmse_ave"].to_numpy()
    df["ratio_to_matched_sma"] = df["rmse_sma_ave"].to_numpy() / matched.loc[key, "rmse_sma_ave"].to_numpy()
    return df, factors
