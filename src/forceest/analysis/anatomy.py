"""The error's anatomy: where each method's force error on the contact set lives, and what the SMA does to it
(the diagnostics stage writes these tables to ``results/diagnostics``; the report copies them, its figure draws them).

- **Bands** (``anatomy.csv``): the error e = F̂ − F_sensor of each method (Table II's column: the paper's protocol)
  split exactly, by Parseval, into a constant offset (its mean over the contact set), a slow part (< 1 Hz, the
  episodes' own offsets included), the stroke band (1–3 Hz, where the operator's strokes put the force) and a fast
  part (> 3 Hz). Each part's mean square sums to the error's: ``ms_*`` [N²] and ``share_*`` (of the total);
  ``rmse`` = √(total). Per axis, and ``xyz`` (the mean square over the three axes).
- **The SMA** (``sma_split.csv``): the filtered error SMA(F̂) − F = SMA(e) + (SMA(F) − F): ``smoothing_only`` is
  the RMSE of SMA(e) (the filter acting on the error alone, as if the force did not move), ``lag_only`` the RMSE of
  SMA(F) − F (what the filter's lag and smoothing do to the true force alone), ``cross`` the mean square left over
  (2·mean of their product: negative when the two cancel). ``raw`` and ``filtered`` are the methods' RMSE.
- **Joints** (``joints.csv``, simulated contact sets only: it needs the simulator's true external torque): each
  joint's share of the force error through J⁻ᵀ. A method's torque error e = τ_measured − τ̂ − τ_ext,true (its
  error on the free-space torque, measurement noise included) maps to the force error F̂ − F_true = J⁻ᵀ e, the sum
  over the joints of J⁻ᵀ[:, j] e_j; ``rms`` is the RMS of joint j's term [N] (mean over x, y, z; in the estimates'
  frame), ``torque_rms`` that of e_j [N·m; N], ``share`` its mean square over the sum of the six (the terms are
  not orthogonal: ``total_rms`` is the RMS of their sum). Unfiltered forces (every method before the SMA).
- **Quasi-static share** (``quasi_static.csv``): the fraction of samples at which every joint moves slower than the
  bias baseline's near-static thresholds (from its model), on the training free space and on the contact set.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from forceest.analysis.anatomy_design import EDGES_HZ, METHODS, PARTS
from forceest.base.names import AXES, source_label
from forceest.base.paper import protocol_column
from forceest.core.filters import sma
from forceest.core.metrics import xyz


def band_power(err: np.ndarray, episodes: np.ndarray, rate_hz: float, edges=EDGES_HZ) -> dict[str, np.ndarray]:
    """Mean square (per column of ``err`` (n, k)) of each part of :data:`PARTS`; they sum to mean(err²)."""
    err = np.asarray(err, dtype=float).reshape(len(err), -1)
    offset = err.mean(axis=0)
    out = {"offset": offset ** 2, **{p: np.zeros(err.shape[1]) for p in PARTS[1:]}}
    rest = err - offset
    n = len(err)
    for ep in pd.unique(episodes):
        x = rest[episodes == ep]
        m = len(x)
        spec = np.abs(np.fft.rfft(x, axis=0)) ** 2
        weight = np.full(len(spec), 2.0)
        weight[0] = 1.0
        if m % 2 == 0:
            weight[-1] = 1.0
        power = spec * weight[:, None] / m ** 2 * (m / n)  # this episode's share of the whole mean square
        f = np.fft.rfftfreq(m, 1.0 / rate_hz)
        out["slow"] += power[f < edges[0]].sum(axis=0)
        out["stroke"] += power[(f >= edges[0]) & (f < edges[1])].sum(axis=0)
        out["fast"] += power[f >= edges[1]].sum(axis=0)
    return out


def bands(frames: dict[str, pd.DataFrame], rate_hz: dict[str, float]) -> pd.DataFrame:
    """``anatomy.csv`` (see the module docstring) of every robot and method."""
    rows = []
    for robot, f in frames.items():
        truth, eps = xyz(f, "truth"), f["episode"].to_numpy()
        for m in METHODS:
            col = protocol_column(robot, m)
            if f"{col}_Fx" not in f:
                continue
            parts = band_power(xyz(f, col) - truth, eps, rate_hz[robot])
            for i, axis in enumerate((*AXES, "xyz")):
                ms = {p: float(v[i]) if i < 3 else float(v.mean()) for p, v in parts.items()}
                total = sum(ms.values())
                rows.append({"robot": robot, "method": m, "column": col, "axis": axis, "rmse": float(np.sqrt(total)),
                             **{f"ms_{p}": v for p, v in ms.items()},
                             **{f"share_{p}": v / total if total > 0 else float("nan") for p, v in ms.items()}})
    return pd.DataFrame(rows, columns=["robot", "method", "column", "axis", "rmse", *(f"ms_{p}" for p in PARTS),
                                       *(f"share_{p}" for p in PARTS)])


def sma_split(frames: dict[str, pd.DataFrame], k: int) -> pd.DataFrame:
    """``sma_split.csv`` (see the module docstring): each method's unfiltered column through the causal SMA."""
    rows = []
    for robot, f in frames.items():
        truth, eps = xyz(f, "truth"), f["episode"].to_numpy()
        lag = sma(truth, k, eps) - truth
        for m in METHODS:
            if f"{m}_Fx" not in f or f"{m}_sma_Fx" not in f:
                continue
            err = xyz(f, m) - truth
            smooth = sma(err, k, eps)
            filtered = xyz(f, f"{m}_sma") - truth
            cols = {"raw": err, "smoothing_only": smooth, "lag_only": lag, "filtered": filtered}
            ms = {name: np.mean(v ** 2, axis=0) for name, v in cols.items()}
            cross = ms["filtered"] - ms["smoothing_only"] - ms["lag_only"]
            for i, axis in enumerate((*AXES, "Ave")):
                pick = (lambda v, i=i: float(np.sqrt(v[i]))) if i < 3 else (lambda v: float(np.sqrt(v).mean()))
                rows.append({"robot": robot, "method": m, "axis": axis, "k": k, **{n: pick(v) for n, v in ms.items()},
                             "cross_ms": float(cross[i]) if i < 3 else float(cross.mean())})
    return pd.DataFrame(rows, columns=["robot", "method", "axis", "k", "raw", "smoothing_only", "lag_only", "filtered",
                                       "cross_ms"])


def quasi_static(train_qd: dict[str, np.ndarray], contact_qd: dict[str, np.ndarray],
                 thresholds: dict[str, list[float]]) -> pd.DataFrame:
    """``quasi_static.csv``: the share of samples with every |q̇_j| below the bias baseline's threshold j."""
    rows = []
    for robot, thr in thresholds.items():
        t = np.asarray(thr, dtype=float)
        share = {name: float(np.mean(np.all(np.abs(qd[robot]) < t, axis=1)))
                 for name, qd in (("train", train_qd), ("contact", contact_qd))}
        rows.append({"robot": robot, "train_share": share["train"], "contact_share": share["contact"],
                     "ratio": share["contact"] / share["train"] if share["train"] > 0 else float("nan"),
                     "thresholds": "; ".join(f"{x:.3g}" for x in t)})
    return pd.DataFrame(rows, columns=["robot", "train_share", "contact_share", "ratio", "thresholds"])


def joint_maps(rec, damping: float, cond_threshold: float) -> np.ndarray:
    """(n, 3, 6): column j is the base-frame force a unit torque error on joint j gives (J⁻ᵀ, damped as the
    estimates are: :func:`forceest.core.forces.wrench_from_residual`, linear in the residual)."""
    from forceest.core.forces import jacobians, wrench_from_residual

    jac = jacobians(rec)
    unit = np.zeros((len(jac), 6))
    cols = []
    for j in range(6):
        unit[:] = 0.0
        unit[:, j] = 1.0
        cols.append(wrench_from_residual(unit, jac, damping, cond_threshold)[:, :3])
    return np.stack(cols, axis=2)


def joints(params, root, robots: list[str]) -> pd.DataFrame:
    """``joints.csv`` (see the module docstring): re-predicts every method's τ̂ on each simulated contact set."""
    from forceest.core.estimation import load_estimators
    from forceest.data import schema

    rows = []
    for robot in robots:
        rec = schema.read_parquet(root / "data" / "prepared" / robot / "contact.parquet")
        if not rec.has("gt_tau_ext"):
            continue
        ests = load_estimators(root / "models" / robot, robot=rec.robot, rate_hz=rec.rate_hz, methods=list(METHODS))
        maps = joint_maps(rec, params.forces.damping, params.forces.cond_threshold)
        if params.forces.frame == "sensor" and rec.sensor_to_base is not None:  # the estimates' frame
            rot = np.asarray(rec.sensor_to_base, dtype=float)[:3, :3]
            maps = np.einsum("nij,ik->nkj", maps, rot)  # F_sensor = F_base · R, per joint column
        for m, est in ests.items():
            err = rec.array(schema.TAU) - est.predict_torque(rec) - rec.array(schema.GT_TAU_EXT)
            parts = maps * err[:, None, :]  # (n, 3, 6): joint j's force error
            ms = np.mean(parts ** 2, axis=(0, 1))
            total = float(np.sqrt(np.mean(parts.sum(axis=2) ** 2)))
            rows += [{"robot": robot, "method": m, "joint": j + 1, "rms": float(np.sqrt(ms[j])),
                      "torque_rms": float(np.sqrt(np.mean(err[:, j] ** 2))), "share": float(ms[j] / ms.sum()),
                      "total_rms": total} for j in range(6)]
    return pd.DataFrame(rows, columns=["robot", "method", "joint", "rms", "torque_rms", "share", "total_rms"])


def tables(params, root) -> dict[str, pd.DataFrame]:
    """The three tables of the module docstring from the report's inputs (no rows without an F/T sensor)."""
    import json
    from pathlib import Path

    from forceest.base import io
    from forceest.data import schema

    root = Path(root)
    frames, rates, sources, thresholds, train_qd, contact_qd = {}, {}, {}, {}, {}, {}
    for r in params.robots:
        f, meta = io.read_frame(root / "results" / "filtered" / f"{r}.parquet")
        if "truth_Fx" not in f:
            continue
        frames[r], rates[r], sources[r] = f, float(meta["rate_hz"]), source_label([meta.get("source")])
        bias = json.loads((root / "models" / r / "manifest.json").read_text())["summary"].get("bias", {})
        if "thresholds" in bias:
            thresholds[r] = bias["thresholds"]
            prepared = root / "data" / "prepared" / r
            train_qd[r], contact_qd[r] = (schema.read_parquet(prepared / f"{n}.parquet").array(schema.QD)
                                          for n in ("train", "contact"))
    anatomy = bands(frames, rates)
    return {"anatomy": anatomy.assign(source=[sources[r] for r in anatomy["robot"]]),
            "sma_split": sma_split(frames, params.filter.k),
            "quasi_static": quasi_static(train_qd, contact_qd, thresholds),
            "joints": joints(params, root, list(frames))}
