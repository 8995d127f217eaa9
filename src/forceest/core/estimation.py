"""The core operations: fit, load, estimate, filter and score — one way, for the pipeline, the CLI and every study.

Above the estimators, the force mapping, the filters and the metrics; below the studies (``analysis``),
the report and the applications (``pipeline``, ``commands``, ``book``). Reads and writes no path of
the pipeline's layout: a caller passes recordings and folders in.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import paper
from forceest.base.config import Params
from forceest.base.names import AXES
from forceest.core.filters import sma, sma_delay
from forceest.core.forces import tip_forces, to_sensor_frame
from forceest.core.metrics import column_rmse, torque_rmse
from forceest.data import schema as S
from forceest.estimators import BiasCompensation, Oracle, VectorSearch
from forceest.estimators.factory import from_params
from forceest.estimators.store import load_model, save_model

# --- fit / load --------------------------------------------------------------------------------

def held_out_torque_rmse(est, rec: S.Recording) -> list[float]:
    """Per-joint RMSE of τ̂ against the measured effort on a free-space recording [N·m | N]."""
    return torque_rmse(est.predict_torque(rec), rec.array(S.TAU))


def vs_distances(fitted: dict, test: S.Recording) -> dict:
    """Median and 99th percentile of the held-out samples' distance to their nearest vector-search entry."""
    out = {}
    for name, est in fitted.items():
        if isinstance(est, VectorSearch):
            d = est.neighbour_distance(test)
            out[name] = {"median": float(np.median(d)), "p99": float(np.percentile(d, 99))}
    return out


def _fit_one(name: str, est, train: S.Recording, val: S.Recording | None, test: S.Recording | None,
             summary: dict) -> None:
    t0 = time.perf_counter()
    est.fit(train, val)
    summary["fit_seconds"][name] = time.perf_counter() - t0
    summary[name] = {}
    for line in getattr(est, "warnings_", []):
        print(f"warning: {line}", file=sys.stderr)
        summary["warnings"].append(line)
    if isinstance(est, BiasCompensation):
        summary[name].update(n_still=est.n_still_, n_poses=est.n_poses_, thresholds=est.thresholds_.tolist())
    if test is not None:
        summary[name]["test_torque_rmse"] = held_out_torque_rmse(est, test)


def fit_estimators(params: Params, train: S.Recording, val: S.Recording | None, model_dir: Path,
                   test: S.Recording | None = None, progress: bool = True, replace: bool = True) -> dict:
    """Fit every estimator of ``params`` on free space and save them as one model folder (atomic, with a manifest;
    ``replace=False``: refuse a folder another writer made at ``model_dir`` while this one trained).

    With ``test`` (the held-out free-space split), each method's per-joint torque RMSE on it goes into
    the manifest and the returned summary. Warnings go to stderr, the summary and the manifest.
    """
    if params.baselines.vs_k > len(train.frame):  # before any fitting, not after the first methods
        raise ValueError(f"baselines.vs_k: expected at most the table size ({len(train.frame)} training samples), "
                         f"got {params.baselines.vs_k}")
    summary: dict = {"warnings": [], "fit_seconds": {}}
    fitted = from_params(params, progress)
    for name, est in fitted.items():
        _fit_one(name, est, train, val, test, summary)
    seen = train.array(S.Q) if val is None else np.vstack([train.array(S.Q), val.array(S.Q)])
    extra = {"source": train.meta.get("source"), "train_rows": len(train.frame),
             "test_rows": None if test is None else len(test.frame), "warnings": summary["warnings"],
             "summary": {k: v for k, v in summary.items() if k in fitted},
             # what `forceest estimate` compares a recording with: the q range the estimators saw, and how far
             # held-out free space lies from the vector-search tables (its nearest-neighbour distances)
             "train_range": {"q_min": seen.min(axis=0).tolist(), "q_max": seen.max(axis=0).tolist()},
             "vs_test_distance": {} if test is None else vs_distances(fitted, test)}
    save_model(model_dir, fitted, robot=train.robot, rate_hz=train.rate_hz, extra=extra, replace=replace)
    return summary


def fit_in_memory(params: Params, parts, methods: tuple[str, ...]) -> dict:
    """Fit a subset of the estimators on a free-space split without saving them (the studies' short fits)."""
    ests = from_params(params, progress=False, methods=methods)
    for est in ests.values():
        est.fit(parts.train, parts.val)
    return ests


def load_estimators(model_dir: Path, robot: str | None = None, rate_hz: float | None = None,
                    methods: list[str] | None = None) -> dict:
    """The verified estimators of a model folder (see :mod:`forceest.estimators.store`)."""
    return load_model(model_dir, robot=robot, rate_hz=rate_hz, methods=methods)[0]


# --- estimate ----------------------------------------------------------------------------------

def _truth_columns(rec: S.Recording, frame_name: str) -> tuple[dict, str]:
    """The F/T sensor's force in the evaluation frame (and the frame's name, qualified when assumed)."""
    f_sensor = rec.array(list(AXES))
    s2b = rec.sensor_to_base
    if frame_name == "sensor":
        truth = f_sensor
    elif s2b is not None:
        truth = f_sensor @ np.asarray(s2b, dtype=float)[:3, :3].T
    else:  # no sensor-to-base transform: the sensor axes are taken as the base axes
        truth, frame_name = f_sensor, "base (sensor axes assumed aligned: no sensor_to_base)"
    return {f"truth_{a}": truth[:, i] for i, a in enumerate(AXES)}, frame_name


def estimate_forces(params: Params, rec: S.Recording, estimators: dict) -> tuple[pd.DataFrame, dict]:
    """Forces of every method on ``rec`` (in the sensor frame when asked and known).

    Columns: t, episode, truth_F{x,y,z} (the F/T sensor, when recorded), gt_F{x,y,z}
    (simulator truth, sim only), and {method}_F{x,y,z}.
    """
    frame_name = params.forces.frame
    s2b = rec.sensor_to_base
    if frame_name == "sensor" and s2b is None:
        frame_name = "base"
    out = {"t": rec.frame["t"].to_numpy(), "episode": rec.frame["episode"].to_numpy()}

    def in_frame(f_base: np.ndarray) -> np.ndarray:
        return to_sensor_frame(f_base, s2b) if frame_name == "sensor" else f_base

    if rec.has("wrench"):
        cols, frame_name = _truth_columns(rec, frame_name)
        out.update(cols)
    if rec.has("gt_force"):
        gt = in_frame(rec.array(S.GT_F))
        out.update({f"gt_{a}": gt[:, i] for i, a in enumerate(AXES)})
    estimators = dict(estimators)
    if rec.has("gt_tau_free") and "oracle" not in estimators:
        estimators["oracle"] = Oracle().fit(rec)  # the simulator's noise floor (sim recordings only)
    for name, est in estimators.items():
        force = in_frame(tip_forces(rec, est.predict_torque(rec), damping=params.forces.damping,
                                    cond_threshold=params.forces.cond_threshold))
        out.update({f"{name}_{a}": force[:, i] for i, a in enumerate(AXES)})
    meta = {"robot": rec.robot, "source": rec.meta.get("source"), "frame": frame_name,
            "rate_hz": rec.rate_hz, "methods": list(estimators)}
    return pd.DataFrame(out), meta


# --- filter ------------------------------------------------------------------------------------

def filter_frame(frame: pd.DataFrame, meta: dict, k: int) -> tuple[pd.DataFrame, dict]:
    """Add {method}_sma_F{x,y,z}: the causal SMA of each method's force, per episode."""
    out = frame.copy()
    for m in meta["methods"]:
        cols = [f"{m}_{a}" for a in AXES]
        filtered = sma(frame[cols].to_numpy(), k, frame["episode"].to_numpy())
        for i, a in enumerate(AXES):
            out[f"{m}_sma_{a}"] = filtered[:, i]
    return out, dict(meta, sma_k=k, sma_delay_s=sma_delay(k, meta["rate_hz"]))


# --- score -------------------------------------------------------------------------------------

def score(frame: pd.DataFrame, robot: str, method: str) -> np.ndarray:
    """Per-axis RMSE [N] of one method against the F/T sensor, scored as Table II scores it on ``robot``."""
    return column_rmse(frame, paper.protocol_column(robot, method))
