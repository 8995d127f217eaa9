"""Tables I–III, the extended Table II and the paper-vs-ours comparison, computed from results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import io, paper
from forceest.base.names import AXES, BASELINES, EXTENDED_METHODS
from forceest.base.names import kind as arm_kind
from forceest.base.paper import protocol_column
from forceest.core.metrics import column_rmse, force_range, interval
from forceest.core.metrics import xyz as _xyz
from forceest.report.claims import Replicates


def method_rmse(frame: pd.DataFrame, method: str, filtered: bool = False) -> np.ndarray:
    """Per-axis RMSE of a method against the F/T sensor [N]."""
    return column_rmse(frame, f"{method}_sma" if filtered else method)


def table2(results: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Table II as the paper computed it: the SMA on the Si NN and the Si vector search (``paper.SMA_IN_TABLE2``:
    the paper's Si NN row equals Table I's post-filtered row; the authors' vector-search script filters the Si's),
    everything else unfiltered; range of the sensor force; NN RMSE % of range."""
    rows = []
    for robot, frame in results.items():
        tag = paper.robot_tag(robot)
        errs = {m: method_rmse(frame, protocol_column(robot, m)) for m in (*BASELINES, "lstm")}
        rng = force_range(_xyz(frame, "truth"))
        for i, axis in enumerate(AXES):
            rows.append({"row": f"{axis} {tag}", **{m: errs[m][i] for m in errs}, "range": rng[i],
                         "pct_of_range": 100 * errs["lstm"][i] / rng[i]})
        ave = {m: float(np.mean(errs[m])) for m in errs}
        rows.append({"row": f"Ave {tag}", **ave, "range": float(np.mean(rng)),
                     "pct_of_range": 100 * ave["lstm"] / float(np.mean(rng))})
    return pd.DataFrame(rows, columns=["row", *paper.TABLE2_COLUMNS])


#: Methods of the extended table: the paper's four, our scaled vector search, the model-based baseline and
#: its hybrid with the LSTM (beyond the paper), the oracle.


def table2_extended(results: dict[str, pd.DataFrame], seed: int = 0) -> pd.DataFrame:
    """Every method, unfiltered and after the SMA, per row of Table II, in long form.

    Columns: row, robot, method, filtered, protocol ("paper" for the cell Table II shows, "ours"
    otherwise), rmse [N] with its 95 % moving-block bootstrap interval, and the ratio to the
    oracle's RMSE in the same row and filter state (the noise floor; sim only).
    """
    rows = []
    for robot, frame in results.items():
        tag, reps = paper.robot_tag(robot), Replicates(frame, seed)
        for method in EXTENDED_METHODS:
            for filtered in (False, True):
                col = f"{method}_sma" if filtered else method
                if f"{col}_Fx" not in frame:
                    continue
                err, rep = method_rmse(frame, col), reps.rmse(col)
                oracle_col = "oracle_sma" if filtered else "oracle"
                floor = method_rmse(frame, oracle_col) if f"{oracle_col}_Fx" in frame else None
                in_paper = method in (*BASELINES, "lstm") and protocol_column(robot, method) == col
                for i, axis in enumerate((*AXES, "Ave")):
                    value = float(err[i]) if i < 3 else float(np.mean(err))
                    lo, hi = interval(rep[:, i] if i < 3 else rep.mean(axis=1))
                    ref = None if floor is None else (float(floor[i]) if i < 3 else float(np.mean(floor)))
                    rows.append({"row": f"{axis} {tag}", "robot": robot, "method": method, "filtered": filtered,
                                 "protocol": "paper" if in_paper else "ours", "rmse": value, "ci_low": lo,
                                 "ci_high": hi, "ratio_to_oracle": None if not ref else value / ref})
    return pd.DataFrame(rows, columns=EXTENDED_COLUMNS)


EXTENDED_COLUMNS = ["row", "robot", "method", "filtered", "protocol", "rmse", "ci_low", "ci_high", "ratio_to_oracle"]


def table2_extended_wide(ext: pd.DataFrame) -> pd.DataFrame:
    """The extended table as one row per Table II row and one column per method/filter (RMSE [N])."""
    if not len(ext):
        return pd.DataFrame(columns=["row"])
    key = ext["method"] + np.where(ext["filtered"], " +SMA", "")
    wide = ext.assign(column=key).pivot(index="row", columns="column", values="rmse")
    order = [r for r in paper.ROWS if r in wide.index] + sorted(r for r in wide.index if r not in paper.ROWS)  # units
    cols = [f"{m}{f}" for m in EXTENDED_METHODS for f in ("", " +SMA") if f"{m}{f}" in wide.columns]
    return wide.loc[order, cols].reset_index()


def table1(results: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Table I: LSTM RMSE before/after the causal SMA, per robot (the paper shows the Si)."""
    rows = []
    for robot, frame in results.items():
        pre, post = method_rmse(frame, "lstm"), method_rmse(frame, "lstm", filtered=True)
        for label, v in (("pre-filtered", pre), ("post-filtered", post),
                         ("reduction %", 100 * (pre - post) / pre)):
            rows.append({"robot": robot, "row": label, **dict(zip(AXES, v, strict=True))})
    return pd.DataFrame(rows, columns=["robot", "row", *AXES])


def torque_space(manifests: dict[str, dict]) -> pd.DataFrame:
    """Each method's per-joint torque RMSE on the held-out free-space split, from the model manifests.

    What a lab without an F/T sensor can check: how well τ̂(q, q̇) predicts the measured free-space effort on
    data the estimators did not see. Joint 3 (insertion) in N, the others in N·m.
    """
    rows = []
    for robot, man in manifests.items():
        for method, info in man.get("summary", {}).items():
            rmse = info.get("test_torque_rmse")
            if rmse is None:
                continue
            rows.append({"robot": robot, "method": method, **{f"joint{j}": float(x) for j, x in enumerate(rmse, 1)},
                         "ave_rotary": float(np.mean([rmse[i] for i in (0, 1, 3, 4, 5)]))})
    return pd.DataFrame(rows)


#: the tables of a run without an F/T sensor: each method against the reference run, against the known load
STAND_IN_TABLES = {"reference": "reference_run", "known": "known_load"}
STAND_IN_COLUMNS = ["robot", "method", "filtered", *AXES, "ave", "samples"]


def stand_ins(frames: dict[str, pd.DataFrame], metas: dict[str, dict]) -> dict[str, pd.DataFrame]:
    """What a contact run without a sensor is scored against (``forceest.core.evaluation.stand_in_columns``): per
    robot, every method unfiltered and after the SMA [N], as ``reference_run`` and ``known_load``, and
    ``stand_ins``: how each stand-in was made (the runs' alignment, the reference's mean against the load)."""
    from forceest.core.evaluation import force, stand_in_rows

    out = {}
    for name, table in STAND_IN_TABLES.items():
        rows = []
        for robot, frame in frames.items():
            n = int(np.isfinite(force(frame, name)).all(axis=1).sum()) if f"{name}_Fx" in frame else 0
            for r in stand_in_rows(frame, metas[robot], name):
                method = r["method"]
                rows.append({"robot": robot, "method": method.removesuffix("_sma"), "filtered": method.endswith("_sma"),
                             **{a: r[a] for a in AXES}, "ave": r["ave"], "samples": n})
        out[table] = pd.DataFrame(rows, columns=STAND_IN_COLUMNS)
    info = []
    for robot, frame in frames.items():
        ref, known = metas[robot].get("reference"), metas[robot].get("known_force")
        row = {"robot": robot, "frame": metas[robot].get("frame"), "reference_files": None, "samples": None,
               "lag_s": None, "alignment_corr": None, "q_rms_difference": None}
        if ref is not None:
            f = force(frame, "reference")
            files = ref["files"]
            row.update(reference_files=", ".join(files) if isinstance(files, list) else str(files),
                       samples=ref["samples"], lag_s=ref["lag_s"], alignment_corr=ref["alignment_corr"],
                       q_rms_difference=ref["q_rms_difference"],
                       **{f"reference_mean_{a}": float(np.nanmean(f[:, i])) for i, a in enumerate(AXES)})
        if known is not None:
            row.update({f"known_{a}": v for a, v in zip(AXES, known["in_frame"], strict=True)})
        if ref is not None or known is not None:
            info.append(row)
    out["stand_ins"] = pd.DataFrame(info, columns=[
        "robot", "frame", "reference_files", "samples", "lag_s", "alignment_corr", "q_rms_difference",
        *(f"reference_mean_{a}" for a in AXES), *(f"known_{a}" for a in AXES)])
    return out


def unrotated(frames: dict[str, pd.DataFrame], metas: dict[str, dict]) -> pd.DataFrame:
    """The authors left the Si measured-only forces unrotated (base axes) against the sensor's axes: that RMSE
    [N] per axis beside ours (rotated into the sensor axes, as every method), with the paper's cell."""
    rows = []
    for robot, frame in frames.items():
        rot = metas[robot].get("sensor_to_base")
        if arm_kind(robot) != "si" or rot is None or metas[robot].get("frame") != "sensor" or "truth_Fx" not in frame:
            continue
        ours = _xyz(frame, "measured_only")
        base = ours @ np.asarray(rot)[:3, :3].T  # F_sensor = F_base · R (forceest.core.forces.to_sensor_frame)
        for axes, force in (("sensor (ours)", ours), ("base, unrotated (the authors')", base)):
            e = np.sqrt(np.mean((force - _xyz(frame, "truth")) ** 2, axis=0))
            rows.append({"robot": robot, "method": "measured_only", "axes": axes, **dict(zip(AXES, e, strict=True)),
                         "Ave": float(e.mean()), "paper_Ave": paper.TABLE2["Ave Si"][0]})
    return pd.DataFrame(rows, columns=["robot", "method", "axes", *AXES, "Ave", "paper_Ave"])


def table3() -> pd.DataFrame:
    """Table III: the PID gains the simulator runs with (read from the robot specs)."""
    from forceest.robots import spec_for

    rows = []
    c, s = spec_for("classic"), spec_for("si")
    for j, name in enumerate(("outer yaw", "outer pitch", "insertion", "roll", "wrist pitch", "wrist yaw")):
        src = "Table III (paper)" if j < 3 else "inferred (not in the paper)"
        if s.ki[j] or c.ki[j]:
            src += "; I calibrated (homing returns home, claim 6)"
        rows.append({"joint": j + 1, "name": name, "P Classic": c.kp[j], "P Si": s.kp[j],
                     "D Classic": c.kd[j], "D Si": s.kd[j], "I Classic": c.ki[j], "I Si": s.ki[j],
                     "source": src})
    return pd.DataFrame(rows)


def write_table(df: pd.DataFrame, stem: Path, caption: str, floatfmt: str = ".2f") -> list[Path]:
    """CSV (full precision), Markdown and LaTeX versions of one table."""
    stem = Path(stem)
    out = [io.write_csv(stem.with_suffix(".csv"), df)]
    out.append(io.write_text(stem.with_suffix(".md"), df.to_markdown(index=False, floatfmt=floatfmt) + "\n"))
    tex = df.to_latex(index=False, float_format=lambda x: format(x, floatfmt), caption=caption,
                      label=f"tab:{stem.name}")
    out.append(io.write_text(stem.with_suffix(".tex"), tex))
    return out


# --- the paper beside ours ----------------------------------------------------------------------

def _row(t2: pd.DataFrame, name: str) -> pd.Series | None:
    hit = t2[t2["row"] == name]
    return None if hit.empty else hit.iloc[0]


#: the role of the Ave row of a calibrated column: neither a target nor an out-of-sample check
AVE_OF_CALIBRATED = "derived (the mean of the calibrated axis cells above; not a target itself)"


def paper_comparison(t1: pd.DataFrame, t2: pd.DataFrame, analysis: dict | None = None) -> pd.DataFrame:
    """Every number of the paper that we measure, beside ours, with their ratio.

    The claims with their verdicts are in ``claims.csv``; Table III's gains are inputs of the
    simulator, not measurements, and are listed in Table III only.
    """
    rows = []

    def num(item, pv, ours, role):
        ratio = None if ours is None or pv == 0 else ours / pv
        rows.append({"item": item, "paper": pv, "ours": ours, "ratio": ratio, "role": role})

    for name, values in paper.TABLE2.items():
        r = _row(t2, name)
        for col, pv in zip(paper.TABLE2_COLUMNS, values, strict=True):
            ours = None if r is None else float(r[col])
            baseline = col in ("measured_only", "bias")
            role = (paper.ROLE["table2_range"] if col == "range" else AVE_OF_CALIBRATED
                    if baseline and name.startswith("Ave") else paper.ROLE["table2_baseline_rmse"]
                    if baseline else paper.ROLE["table2_rmse"])
            rows.append({"item": f"Table II {name} {col}", "paper": pv, "ours": ours,
                         "ratio": None if ours is None else ours / pv, "role": role})
    for label, values in paper.TABLE1.items():
        hit = t1[(t1["robot"] == "si") & (t1["row"] == label)]
        for axis, pv in zip(AXES, values, strict=True):
            ours = None if hit.empty else float(hit[axis].iloc[0])
            rows.append({"item": f"Table I {label} {axis}", "paper": pv, "ours": ours,
                         "ratio": None if ours is None else ours / pv, "role": paper.ROLE["table1"]})
    red = t1[(t1["robot"] == "si") & (t1["row"] == "reduction %")]
    for axis, pv in zip(AXES, paper.SMA_REDUCTION_PCT, strict=True):
        num(f"Claim 4 SMA reduction {axis} [%]", pv, None if red.empty else float(red[axis].iloc[0]),
            paper.ROLE["table1"])
    tr, hm = (analysis or {}).get("transient", {}), (analysis or {}).get("homing", {})
    get = lambda d, r, k: float(d[r][k]) if r in d else None  # noqa: E731
    num("Claim 5 Classic time to steady state [s]", paper.TRANSIENT["classic_settle_s"], get(tr, "classic", "t95"),
        paper.ROLE["transient"])
    num("Claim 5 Si time to steady state [s]", paper.TRANSIENT["si_settle_s"], get(tr, "si", "t95"),
        paper.ROLE["transient"])
    num("Claim 5 Si holding torque at home [N·m]", paper.TRANSIENT["si_hold_nm"], get(tr, "si", "hold_torque"),
        paper.ROLE["transient"])
    num("Claim 5 Classic holding torque at home [N·m]", paper.TRANSIENT["classic_hold_nm"],
        get(tr, "classic", "hold_torque"), paper.ROLE["transient"])
    num("Claim 6 Si homing overshoot [N·m]", paper.HOMING["si_overshoot_nm"], get(hm, "si", "overshoot"),
        paper.ROLE["homing"])
    num("Claim 6 Si homing settling time [s]", paper.HOMING["si_settle_s"], get(hm, "si", "settle_time"),
        paper.ROLE["homing"])
    return pd.DataFrame(rows, columns=["item", "paper", "ours", "ratio", "role"])


#: "within 1.5× of the paper, either way": 1 / FACTOR_BAND ≤ ours / paper ≤ FACTOR_BAND — symmetric in the factor, so
#: a cell at half the paper's number misses as one at double it does (the old band, ±50 %, let 0.5× pass, not 2×)
FACTOR_BAND = 1.5
#: Table II's method columns by their role in the pre-registered split (chapter world)
TABLE2_ROLES = {"calibration": ("measured_only", "bias"), "out_of_sample": ("vector_search", "lstm")}


def within_band(ratio: pd.Series) -> pd.Series:
    """Whether each ratio ours / paper lies within :data:`FACTOR_BAND` either way (NaN: no)."""
    return ratio.between(1 / FACTOR_BAND, FACTOR_BAND)


def table2_ratios(t2: pd.DataFrame) -> pd.DataFrame:
    """Table II's 24 cells (six axis rows × the paper's four methods, scored as the paper did) as ours / paper."""
    rows = []
    for name, values in paper.TABLE2.items():
        r = _row(t2, name)
        if r is None or name.startswith("Ave"):
            continue
        for col, pv in zip(paper.TABLE2_COLUMNS, values, strict=True):
            role = next((k for k, cols in TABLE2_ROLES.items() if col in cols), None)
            if role is not None:
                rows.append({"row": name, "method": col, "role": role, "ratio": float(r[col]) / pv})
    return pd.DataFrame(rows, columns=["row", "method", "role", "ratio"])


def _seed_ratios(seeds: pd.DataFrame) -> pd.DataFrame:
    """The same 24 cells from ``table2_seeds.csv``: the mean over the run seeds / paper."""
    axes = seeds[~seeds["row"].str.startswith("Ave") & seeds["row"].isin(list(paper.TABLE2))]
    role = {m: k for k, cols in TABLE2_ROLES.items() for m in cols}
    return pd.DataFrame({"row": axes["row"], "method": axes["method"], "role": axes["method"].map(role),
                         "ratio": axes["ratio_to_paper"]})


def table2_headline(t2: pd.DataFrame, seeds: pd.DataFrame | None = None) -> dict:
    """How close Table II came, per role and in all: cells within :data:`FACTOR_BAND` of the paper's either way and
    the median factor off, exp(median |ln(ours / paper)|) (1 = equal; 2 = half or double) — for the main run's
    Table II and, from ``seeds`` (``table2_seeds.csv``) where it has more than one seed, for the mean over them."""
    out: dict = {"table2_band": FACTOR_BAND}  # the book prints the band from here
    several = seeds is not None and not seeds.empty and int(seeds["seeds"].max()) > 1  # one seed: the main run again
    for prefix, cells in (("table2", table2_ratios(t2)),
                          ("table2_seed_mean", _seed_ratios(seeds) if several else None)):
        if cells is None:
            continue
        for role in ("all", *TABLE2_ROLES):
            r = cells["ratio"] if role == "all" else cells.loc[cells["role"] == role, "ratio"]
            out[f"{prefix}_{role}_cells"] = int(len(r))
            out[f"{prefix}_{role}_within_1_5x"] = int(within_band(r).sum())
            out[f"{prefix}_{role}_median_factor"] = (round(float(np.exp(np.median(np.abs(np.log(r))))), 4)
                                                     if len(r) else None)
    return out


def metrics(t1: pd.DataFrame, t2: pd.DataFrame, analysis: dict, claims: list,
            seeds: pd.DataFrame | None = None) -> dict:
    """The flat numbers DVC tracks (``dvc metrics show``); ``seeds``: ``table2_seeds.csv`` (Table II over the seeds)."""
    from forceest.report.claims import headline

    out: dict = {"table2": {}, "table1": {}, "claims": {c.id: c.verdict for c in claims},
                 "headline": {**headline(claims), **table2_headline(t2, seeds)}}
    for _, r in t2.iterrows():
        out["table2"][r["row"].replace(" ", "_")] = {c: round(float(r[c]), 4) for c in paper.TABLE2_COLUMNS}
    for _, r in t1.iterrows():
        out["table1"][f"{r['robot']}_{r['row'].replace(' ', '_').replace('%', 'pct')}"] = {
            a: round(float(r[a]), 4) for a in AXES}
    for key in ("transient", "homing"):
        for robot, vals in analysis.get(key, {}).items():
            out.setdefault(key, {})[robot] = {k: round(float(v), 4) for k, v in vals.items()}
    return out
