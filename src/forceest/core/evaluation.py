"""Scoring an estimates file (what ``forceest estimate`` wrote) in one of four modes, and the warnings of an estimate.

- ``sensor``: each method's force against the F/T sensor recorded with it (and as % of its range);
- ``torque``: τ̂ against the measured τ per joint, on free space (needs ``estimate --torques``);
- ``reference``: against the difference of the measured-only forces of this run and of an unloaded run of the
  same trajectory, the two aligned in time by :func:`align_lag`;
- ``known``: against a constant known force (base frame).

Each mode's function returns ``(rows, extra)``: one row per method (the CSV table; each also goes into the
JSON under its method's name) and the mode's own entries of the JSON. :func:`evaluate` puts them together.
A core-level module: it reads the reference run it is given, writes nothing and prints nothing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import io
from forceest.base.errors import RecordingError
from forceest.base.names import AXES
from forceest.core.forces import to_sensor_frame
from forceest.core.metrics import force_range, has_sensor, rmse
from forceest.data import schema

MODES = ("sensor", "torque", "reference", "known")
#: the reference mode refuses two runs whose best alignment correlates less than this
MIN_ALIGNMENT_CORR = 0.9


# --- what `forceest estimate` warns about ------------------------------------------------------------

def estimate_warnings(man: dict, rec: schema.Recording, ests: dict) -> list[str]:
    """What makes these estimates less trustworthy than the held-out numbers of the model."""
    out = []
    rng = man.get("train_range")
    if rng:
        lo, hi = np.asarray(rng["q_min"]), np.asarray(rng["q_max"])
        q = rec.array(schema.Q)
        pad = 0.02 * np.maximum(hi - lo, 1e-9)
        outside = (q < lo - pad) | (q > hi + pad)
        for j in np.flatnonzero(outside.any(axis=0)):
            out.append(f"extrapolation: q{j + 1} leaves the training range [{lo[j]:.4g}, {hi[j]:.4g}] in "
                       f"{100 * outside[:, j].mean():.1f} % of the samples; the learned estimators have not seen it")
    ref = man.get("vs_test_distance")
    for name in ("vector_search", "vector_search_scaled"):
        est = ests.get(name)
        if est is None or not ref or name not in ref:
            continue
        dist = est.neighbour_distance(rec)
        far = float((dist > ref[name]["p99"]).mean())
        if far > 0.1:
            out.append(f"{name}: {100 * far:.0f} % of the recording lies farther from the table than 99 % of the "
                       f"held-out free-space samples did ({ref[name]['p99']:.3g}): the table is small for the "
                       "range it is queried on")
    return out


# --- the estimates file ----------------------------------------------------------------------------

def check_estimates(frame: pd.DataFrame, meta: dict, where, hint: str = "estimate it first") -> None:
    """Refuse a file that ``forceest estimate`` did not write (``hint``: what to do instead)."""
    names = meta.get("methods")
    if not isinstance(names, list) or "t" not in frame.columns:
        raise RecordingError(where, "meta.methods", f"an estimates file written by `forceest estimate` "
                             f"(this is not one: {hint})")
    missing = [m for m in names if f"{m}_Fx" not in frame.columns]
    if missing or not names:
        raise RecordingError(where, f"{(missing or ['methods'])[0]}_Fx", f"the force columns of every method "
                             f"meta.methods lists ({names}); missing for {missing} (a damaged or edited file)")
    numeric = frame.select_dtypes("number")
    bad = ~np.isfinite(numeric.to_numpy(dtype=float))
    if bad.any():  # an RMSE over it would be NaN, and NaN is no JSON
        r, c = np.argwhere(bad)[0]
        raise RecordingError(where, numeric.columns[c], f"finite numbers ({numeric.iat[r, c]} at row {r}: a damaged or "
                             "edited file)")


def _present(frame: pd.DataFrame) -> list[str]:
    """The methods whose forces an estimates frame holds (from its columns)."""
    return [c[:-3] for c in frame.columns if c.endswith("_Fx") and not c.startswith(("truth_", "gt_"))
            and not c.endswith("_sma_Fx")]


def with_rotation(meta: dict, rec) -> dict:
    """``meta`` with the contact run's sensor-to-base transform (4×4, or None), so the report can put a force back
    into the base axes (the authors left the Si measured-only forces there: ``forceest.report.tables.unrotated``)."""
    s2b = rec.sensor_to_base
    return {**meta, "sensor_to_base": None if s2b is None else np.asarray(s2b, dtype=float).tolist()}


def default_mode(frame: pd.DataFrame, where) -> str:
    """``sensor`` when the estimates carry an F/T sensor; without one the mode must be chosen."""
    if has_sensor(frame):
        return "sensor"
    raise ValueError(f"--mode: {where} carries no F/T sensor; choose --mode torque (a free-space run "
                     "estimated with --torques), reference --reference UNLOADED or known --known-force FX,FY,FZ")


def methods(frame: pd.DataFrame, meta: dict) -> list[str]:
    """The force columns to score: each method, and its SMA-filtered force where the file has it."""
    return [f"{m}{s}" for m in meta["methods"] for s in ("", "_sma") if f"{m}{s}_Fx" in frame.columns]


def force(frame: pd.DataFrame, col: str) -> np.ndarray:
    """The (n, 3) force of column prefix ``col`` [N]."""
    return frame[[f"{col}_{a}" for a in AXES]].to_numpy()


def force_rows(frame: pd.DataFrame, meta: dict, ref: np.ndarray, idx=slice(None)) -> list[dict]:
    """Per-axis RMSE of every force column (rows ``idx``) against ``ref``, and their mean ``ave`` [N]."""
    rows = []
    for col in methods(frame, meta):
        e = rmse(force(frame, col)[idx], ref)
        rows.append({"method": col, **dict(zip(AXES, e.tolist(), strict=True)), "ave": float(e.mean())})
    return rows


# --- the four modes --------------------------------------------------------------------------------

def evaluate_sensor(frame: pd.DataFrame, meta: dict, where) -> tuple[list[dict], dict]:
    """Against the F/T sensor; each row also as % of the sensor force's mean per-axis range."""
    if not has_sensor(frame):
        raise ValueError(f"--mode sensor: {where}: field 'truth_Fx': expected F/T sensor ground truth "
                         "(the recording had no Fx..Tz columns)")
    truth = force(frame, "truth")
    rng = force_range(truth)
    if not rng.mean() > 0:
        raise ValueError(f"--mode sensor: {where}: field 'truth_Fx': expected an F/T sensor force that varies (all "
                         "three axes are constant, a range of 0 N: was the sensor connected? choose --mode torque, "
                         "reference or known)")
    rows = force_rows(frame, meta, truth)
    for r in rows:
        r["pct_of_range"] = 100 * r["ave"] / float(rng.mean())
    return rows, {"range": dict(zip(AXES, rng.tolist(), strict=True))}


def evaluate_torque(frame: pd.DataFrame, meta: dict, where) -> tuple[list[dict], dict]:
    """τ̂ against the measured τ per joint on free space; ``ave_rot``: the mean over the rotary joints."""
    if not meta.get("torques"):
        raise ValueError(f"--mode torque: {where}: field 'tau_hat': expected τ̂ per joint "
                         "(run `forceest estimate --torques` on a free-space recording)")
    if has_sensor(frame) or meta.get("kind") == "contact":
        raise ValueError(f"--mode torque: {where} is a contact recording; torque RMSE is defined on "
                         "free space (no contact force in the measured τ)")
    tau = frame[schema.TAU].to_numpy()
    rows = []
    for m in meta["methods"]:
        e = rmse(frame[[f"{m}_tau_hat{j}" for j in schema.JOINTS]].to_numpy(), tau)
        rows.append({"method": m, **{f"joint{j}": float(x) for j, x in zip(schema.JOINTS, e, strict=True)},
                     "ave_rot": float(np.mean(e[[0, 1, 3, 4, 5]]))})
    return rows, {"std_tau": dict(zip(schema.TAU, tau.std(axis=0).tolist(), strict=True))}


def align_lag(q_a: np.ndarray, q_b: np.ndarray, max_lag: int) -> tuple[int, float]:
    """Lag L (samples) maximising the correlation of run a's q[t] with run b's q[t + L]: the Pearson
    correlation over the overlap, per joint, averaged over the joints that move; and that peak (1 = the same
    trajectory)."""
    best, best_c = 0, -np.inf
    for lag in range(-max_lag, max_lag + 1):
        a0, b0 = max(0, -lag), max(0, lag)
        n = min(len(q_a) - a0, len(q_b) - b0)
        if n < 10:
            continue
        a, b = q_a[a0:a0 + n], q_b[b0:b0 + n]
        a, b = a - a.mean(0), b - b.mean(0)
        sa, sb = np.sqrt((a ** 2).mean(0)), np.sqrt((b ** 2).mean(0))
        moving = (sa > 1e-12) & (sb > 1e-12)
        if not moving.any():
            continue
        c = float(np.mean((a * b).mean(0)[moving] / (sa * sb)[moving]))
        if c > best_c + 1e-12:
            best, best_c = lag, c
    return best, best_c


def align_runs(q_a: np.ndarray, q_b: np.ndarray, max_lag: int, where, reference) -> tuple[int, int, int, int, float]:
    """Where run a (``where``) and run b (``reference``) overlap once aligned: (a0, b0, n, lag, correlation);
    refused below :data:`MIN_ALIGNMENT_CORR` (not the same trajectory)."""
    lag, corr = align_lag(q_a, q_b, max_lag)
    if corr < MIN_ALIGNMENT_CORR:
        raise RecordingError(reference, "q1", f"the same trajectory as {where} (best alignment "
                             f"correlation {corr:.2f} at lag {lag}; expected ≥ {MIN_ALIGNMENT_CORR:g})")
    a0, b0 = max(0, -lag), max(0, lag)
    return a0, b0, min(len(q_a) - a0, len(q_b) - b0), lag, corr


def read_reference(reference, meta: dict, where) -> pd.DataFrame:
    """The unloaded run's estimates, refused unless they match the loaded run's robot, rate and frame."""
    other, ometa = io.read_frame(reference)
    check_estimates(other, ometa, reference, "estimate the unloaded run with the same model first")
    if Path(reference).resolve() == Path(where).resolve():
        raise ValueError("--reference: the same file as --estimates (expected the unloaded run)")
    for key in ("robot", "rate_hz", "frame"):
        if ometa.get(key) != meta.get(key):
            raise RecordingError(reference, f"meta.{key}", f"the same {key} as {where} "
                                 f"({meta.get(key)!r}); got {ometa.get(key)!r}")
    return other


def evaluate_reference(frame: pd.DataFrame, meta: dict, where, reference, max_lag_s: float
                       ) -> tuple[list[dict], dict]:
    """Against the loaded minus the unloaded run's measured-only force, over the overlap of the two aligned runs."""
    other = read_reference(reference, meta, where)
    for f_, name in ((frame, where), (other, reference)):
        if not all(c in f_.columns for c in schema.Q):
            raise RecordingError(name, "q1", "q1..q6 (estimates written by this forceest's `estimate`)")
        if "measured_only_Fx" not in f_.columns:
            raise RecordingError(name, "measured_only_Fx", "the measured_only forces, which --mode reference "
                                 f"subtracts (methods present: {_present(f_)}; "
                                 "estimate with measured_only in --methods)")
    q_a, q_b = frame[schema.Q].to_numpy(), other[schema.Q].to_numpy()
    a0, b0, n, lag, corr = align_runs(q_a, q_b, int(round(max_lag_s * meta["rate_hz"])), where, reference)
    ref = force(frame, "measured_only")[a0:a0 + n] - force(other, "measured_only")[b0:b0 + n]
    rows = force_rows(frame, meta, ref, slice(a0, a0 + n))
    q_err = float(np.sqrt(np.mean((q_a[a0:a0 + n] - q_b[b0:b0 + n]) ** 2)))
    return rows, dict(reference=str(reference), lag_samples=lag, lag_s=lag / meta["rate_hz"],
                      alignment_corr=corr, q_rms_difference=q_err, samples=n,
                      reference_force_mean=dict(zip(AXES, ref.mean(axis=0).tolist(), strict=True)))


def evaluate_known(frame: pd.DataFrame, meta: dict, where, known_force) -> tuple[list[dict], dict]:
    """Against a constant force of the tip on the load (base frame [N]) over every sample."""
    if not str(meta.get("frame", "")).startswith("base"):
        raise ValueError(f"--mode known: {where} is in the {meta.get('frame')} frame; --known-force "
                         "is in the base frame (estimate with forces.frame: base in --params)")
    ref = np.tile(np.asarray(known_force, dtype=float), (len(frame), 1))
    return force_rows(frame, meta, ref), {"known_force": list(known_force)}


def evaluate(frame: pd.DataFrame, meta: dict, mode: str, where, *, reference=None, max_lag_s: float = 2.0,
             known_force=None) -> tuple[dict, pd.DataFrame]:
    """Score the estimates ``frame`` (read from ``where``) in ``mode`` → (the JSON result, the table of rows)."""
    if mode == "sensor":
        rows, extra = evaluate_sensor(frame, meta, where)
    elif mode == "torque":
        rows, extra = evaluate_torque(frame, meta, where)
    elif mode == "reference":
        rows, extra = evaluate_reference(frame, meta, where, reference, max_lag_s)
    elif mode == "known":
        rows, extra = evaluate_known(frame, meta, where, known_force)
    else:
        raise ValueError(f"--mode: expected one of {MODES}, got {mode!r}")
    result: dict = {"mode": mode, "robot": meta.get("robot"), "frame": meta.get("frame"),
                    "estimates": str(where), "source": meta.get("source"), **extra}
    for r in rows:
        result[r["method"]] = {k: v for k, v in r.items() if k != "method"}
    return result, pd.DataFrame(rows)


# --- the pipeline without an F/T sensor: what stands in for it ------------------------------------------

#: the estimates' columns {name}_F{x,y,z} that stand in for the sensor: the reference run's force, the known load
STAND_INS = ("reference", "known")


def stand_in_columns(frame: pd.DataFrame, meta: dict, rec: schema.Recording, reference: tuple | None = None,
                     max_lag_s: float = 2.0) -> tuple[pd.DataFrame, dict]:
    """Add to the contact run's estimates ``frame`` what a run without a sensor is scored against.

    ``reference``: (the unloaded run's recording, its estimates with measured_only): ``reference_F*`` is the
    loaded minus the unloaded measured-only force, aligned in q, NaN outside the two runs' overlap.
    ``rec.meta["known_force"]`` (base frame [N]): ``known_F*``, the load in the estimates' frame."""
    out, meta = frame.copy(), dict(meta)
    if reference is not None:
        ref_rec, ref_frame = reference
        s2b = [None if r.sensor_to_base is None else np.asarray(r.sensor_to_base).tolist() for r in (rec, ref_rec)]
        if s2b[0] != s2b[1]:  # else the two runs' forces would be in different frames
            raise RecordingError(ref_rec.meta.get("origin", "reference"), "sensor_to_base",
                                 f"the contact run's sensor transform ({s2b[0]}), got {s2b[1]}")
        where, other = (", ".join(o) if isinstance(o, list) else str(o) for o in
                        (rec.meta.get("origin", "contact"), ref_rec.meta.get("origin", "reference")))
        a0, b0, n, lag, corr = align_runs(rec.array(schema.Q), ref_rec.array(schema.Q),
                                          int(round(max_lag_s * meta["rate_hz"])), where, other)
        target = np.full((len(frame), 3), np.nan)
        target[a0:a0 + n] = force(frame, "measured_only")[a0:a0 + n] - force(ref_frame, "measured_only")[b0:b0 + n]
        out[[f"reference_{a}" for a in AXES]] = target
        q_err = float(np.sqrt(np.mean((rec.array(schema.Q)[a0:a0 + n] - ref_rec.array(schema.Q)[b0:b0 + n]) ** 2)))
        meta["reference"] = {"files": other, "lag_samples": lag, "lag_s": lag / meta["rate_hz"],
                             "alignment_corr": corr, "q_rms_difference": q_err, "samples": n}
    known = rec.meta.get("known_force")
    if known is not None:
        f = np.asarray(known, dtype=float)
        in_frame = to_sensor_frame(f[None], rec.sensor_to_base)[0] if meta["frame"] == "sensor" else f
        out[[f"known_{a}" for a in AXES]] = np.tile(in_frame, (len(frame), 1))
        meta["known_force"] = {"base": f.tolist(), "in_frame": in_frame.tolist()}
    return out, meta


def stand_in_rows(frame: pd.DataFrame, meta: dict, name: str) -> list[dict]:
    """Every method (unfiltered and after the SMA) against stand-in ``name``, over the samples it covers."""
    if f"{name}_Fx" not in frame.columns:
        return []
    ref = force(frame, name)
    ok = np.isfinite(ref).all(axis=1)
    return force_rows(frame, meta, ref[ok], ok)


def markdown(table: pd.DataFrame) -> str:
    """A results table as Markdown (floats to four decimals)."""
    cols = list(table.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|---" * len(cols) + "|"]
    for row in table.itertuples(index=False):
        lines.append("| " + " | ".join(f"{v:.4f}" if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)
