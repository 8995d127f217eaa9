"""The pipeline's stages as functions: the notebooks and the CLI call these.

Layout of the files they read and write (all under the repository root by default):

- ``data/raw/{robot}_{kind}.parquet``      recordings (simulated or ingested), 1 kHz
- ``data/prepared/{robot}/{train,val,test,contact}.parquet``  at ``data.rate_hz``
- ``models/{robot}/{estimator}/``          fitted estimators (JSON + arrays / state_dicts)
- ``results/estimates/{robot}.parquet``     forces of every method on the contact set
- ``results/filtered/{robot}.parquet``      the same after the causal SMA
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest import io
from forceest.config import Params
from forceest.data import preprocess as P
from forceest.data import schema as S

# The estimators (torch, FAISS), the filter and the force mapping are imported inside the functions that
# use them: importing this module loads only what every stage needs, so a stage's declared code in
# dvc.yaml (tests/test_stage_deps.py) is what it really runs.
KINDS_FOR_PIPELINE = ("freespace", "contact", "transient", "pid_step")


def raw_path(root: Path, robot: str, kind: str) -> Path:
    return Path(root) / "data" / "raw" / f"{robot}_{kind}.parquet"


# --- simulate / ingest ------------------------------------------------------------------------

def _record(params: Params, robot: str, kind: str, root: Path) -> Path:
    """Simulate one recording of the pipeline (seed = 10·seed + index of the kind) into data/raw."""
    from forceest.sim import SimConfig, SimOptions, simulate

    opts = SimOptions(gravity_feedforward=params.sim.gravity_feedforward, pwm_ripple=params.sim.pwm_ripple)
    durations = {"freespace": params.sim.freespace_s, "contact": params.sim.contact_s,
                 "transient": params.sim.transient_s, "pid_step": params.sim.pid_step_s}
    rec = simulate(robot, kind, durations[kind], seed=params.seed * 10 + KINDS_FOR_PIPELINE.index(kind),
                   options=opts, config=SimConfig(episode_s=params.sim.episode_s))
    path = raw_path(root, robot, kind)
    path.parent.mkdir(parents=True, exist_ok=True)
    return S.write_parquet(rec, path)


def simulate_robot(params: Params, robot: str, root: Path = Path(".")) -> list[Path]:
    """Record the four simulated datasets of one robot."""
    return [_record(params, robot, kind, Path(root)) for kind in KINDS_FOR_PIPELINE]


def ingest_robot(params: Params, robot: str, root: Path = Path(".")) -> list[Path]:
    """Copy a lab's own recordings (any supported format) into data/raw as canonical Parquet."""
    from forceest.data.readers import concat_episodes, read_any

    out = []
    for kind, table in (("freespace", params.data.freespace), ("contact", params.data.contact)):
        spec = table.get(robot)
        if spec is None:
            raise S.RecordingError("params.yaml", f"data.{kind}.{robot}",
                                   "a recording path or {path, format, …} (or, for free space, a list of "
                                   "them) for data.source: files")
        specs = spec if isinstance(spec, list) else [spec]
        if kind == "contact" and len(specs) != 1:
            raise S.RecordingError("params.yaml", f"data.contact.{robot}", "one contact recording")
        recs, paths = [], []
        for one in specs:
            one = {"path": one} if isinstance(one, str) else dict(one)
            path = one.pop("path", None)
            if path is None:
                raise S.RecordingError("params.yaml", f"data.{kind}.{robot}.path", "the recording's path")
            fmt = one.pop("format", "parquet")
            s2b = one.pop("sensor_to_base", None)
            recs.append(read_any(path, fmt, robot=robot, sensor_to_base=s2b, **one))
            paths.append(path)
        rec = concat_episodes(recs, paths)  # several free-space files: the episodes of one recording
        rec.meta["kind"] = kind
        dest = raw_path(root, robot, kind)
        dest.parent.mkdir(parents=True, exist_ok=True)
        out.append(S.write_parquet(rec, dest))
    out += [_record(params, robot, kind, Path(root)) for kind in ("transient", "pid_step")]  # stay simulated
    return out


# --- prepare ----------------------------------------------------------------------------------

def prepare_robot(params: Params, robot: str, root: Path = Path(".")) -> dict:
    """Resample free-space and contact data; split free space 80/10/10 in contiguous blocks."""
    out_dir = Path(root) / "data" / "prepared" / robot
    out_dir.mkdir(parents=True, exist_ok=True)
    fs = P.resample(S.read_parquet(raw_path(root, robot, "freespace")), params.data.rate_hz)
    ct = P.resample(S.read_parquet(raw_path(root, robot, "contact")), params.data.rate_hz)
    if not ct.has("wrench"):
        raise S.RecordingError(raw_path(root, robot, "contact"), "Fx",
                               "F/T sensor columns Fx..Tz in the contact recording (the pipeline scores Table II "
                               "against them; without a sensor use `forceest evaluate --mode torque|reference|known`)")
    parts = P.split(fs, split_fractions(params), params.data.window)
    summary = {}
    for name, rec in (("train", parts.train), ("val", parts.val), ("test", parts.test), ("contact", ct)):
        S.write_parquet(rec, out_dir / f"{name}.parquet")
        summary[name] = {"rows": len(rec.frame), "seconds": len(rec.frame) / rec.rate_hz}
    return summary


def split_fractions(params: Params) -> tuple[float, float, float]:
    d = params.data
    return (1.0 - d.val_frac - d.test_frac, d.val_frac, d.test_frac)


def load_prepared(root: Path, robot: str, name: str) -> S.Recording:
    return S.read_parquet(Path(root) / "data" / "prepared" / robot / f"{name}.parquet")


# --- train ------------------------------------------------------------------------------------

def make_estimators(params: Params, progress: bool = True) -> dict:
    from forceest.estimators import LSTMEstimator, MeasuredOnly, ScaledVectorSearch, VectorSearch
    from forceest.estimators.baselines import BiasCompensation
    from forceest.estimators.model_based import Hybrid, ModelBased

    b, lp, mb = params.baselines, params.lstm, params.model_based
    vs = dict(index=b.vs_index, k=b.vs_k, nlist=b.vs_nlist, nprobe=b.vs_nprobe, seed=params.seed)
    lstm = dict(hidden=lp.hidden, head=lp.head, epochs=lp.epochs, batch=lp.batch, lr=lp.lr, val_every=lp.val_every,
                patience=lp.patience, plateau_patience=lp.plateau_patience, window=params.data.window,
                seed=params.seed, threads=lp.threads, progress=progress, precision=lp.precision)
    model = dict(coulomb_velocity=mb.coulomb_velocity, accel_cutoff_hz=mb.accel_cutoff_hz)
    return {
        "measured_only": MeasuredOnly(),
        "bias": BiasCompensation(velocity_threshold=b.bias_velocity_threshold, noise_multiple=b.bias_noise_multiple),
        "vector_search": VectorSearch(**vs),
        "vector_search_scaled": ScaledVectorSearch(**vs),
        "lstm": LSTMEstimator(**lstm),
        # beyond the paper (table2_extended only): identified dynamics, and an LSTM on its residual
        "model_based": ModelBased(**model),
        "hybrid": Hybrid(model=model, lstm=dict(lstm, epochs=min(lp.epochs, mb.hybrid_epochs))),
    }


def torque_rmse(est, rec: S.Recording) -> list[float]:
    """Per-joint RMSE of τ̂ against the measured effort on a free-space recording [N·m | N]."""
    err = est.predict_torque(rec) - rec.array(S.TAU)
    return np.sqrt(np.mean(err ** 2, axis=0)).tolist()


def _vs_distances(fitted: dict, test: S.Recording) -> dict:
    """Median and 99th percentile of the held-out samples' distance to their nearest vector-search entry."""
    out = {}
    for name in ("vector_search", "vector_search_scaled"):
        if name in fitted:
            est = fitted[name]
            d = np.sqrt(np.maximum(est.search(est._features(test))[0][:, 0], 0.0))
            out[name] = {"median": float(np.median(d)), "p99": float(np.percentile(d, 99))}
    return out


def fit_estimators(params: Params, train: S.Recording, val: S.Recording, model_dir: Path,
                   test: S.Recording | None = None, progress: bool = True) -> dict:
    """Fit every estimator on free-space data and save them as one model folder (atomic, with a manifest).

    With ``test`` (the held-out free-space split), each method's per-joint torque RMSE on it goes into
    the manifest and the returned summary. Warnings go to stderr, the summary and the manifest.
    """
    import sys
    import time

    from forceest.estimators.baselines import BiasCompensation
    from forceest.estimators.store import save_model

    if params.baselines.vs_k > len(train.frame):  # before any fitting, not after the first methods
        raise ValueError(f"baselines.vs_k: expected at most the table size ({len(train.frame)} training samples), "
                         f"got {params.baselines.vs_k}")
    summary: dict = {"warnings": [], "fit_seconds": {}}
    fitted = {}
    for name, est in make_estimators(params, progress).items():
        t0 = time.perf_counter()
        est.fit(train, val)
        summary["fit_seconds"][name] = time.perf_counter() - t0
        summary[name] = {}
        for line in getattr(est, "warnings", []):
            print(f"warning: {line}", file=sys.stderr)
            summary["warnings"].append(line)
        if isinstance(est, BiasCompensation):
            summary[name].update(n_still=est.n_still, n_poses=est.n_poses,
                                 thresholds=est.thresholds.tolist())
        if test is not None:
            summary[name]["test_torque_rmse"] = torque_rmse(est, test)
        fitted[name] = est
    seen = train.array(S.Q) if val is None else np.vstack([train.array(S.Q), val.array(S.Q)])
    extra = {"source": train.meta.get("source"), "train_rows": len(train.frame),
             "test_rows": None if test is None else len(test.frame), "warnings": summary["warnings"],
             "summary": {k: v for k, v in summary.items() if k in fitted},
             # what `forceest estimate` compares a recording with: the q range the estimators saw, and how far
             # held-out free space lies from the vector-search tables (its nearest-neighbour distances)
             "train_range": {"q_min": seen.min(axis=0).tolist(), "q_max": seen.max(axis=0).tolist()},
             "vs_test_distance": {} if test is None else _vs_distances(fitted, test)}
    save_model(model_dir, fitted, robot=train.robot, rate_hz=train.rate_hz, extra=extra)
    return summary


def train_robot(params: Params, robot: str, root: Path = Path("."), progress: bool = True) -> dict:
    """Fit every estimator of one robot into models/{robot}; the fit times go to results/timings
    (not into the model folder, whose bytes must not change from run to run)."""
    train = load_prepared(root, robot, "train")
    val = load_prepared(root, robot, "val")
    test = load_prepared(root, robot, "test")
    summary = fit_estimators(params, train, val, Path(root) / "models" / robot, test, progress)
    io.write_json(Path(root) / "results" / "timings" / f"fit_{robot}.json",
                  {k: round(v, 2) for k, v in summary.pop("fit_seconds").items()})
    return summary


def load_estimators(model_dir: Path, robot: str | None = None, rate_hz: float | None = None,
                    methods: list[str] | None = None) -> dict:
    """The verified estimators of a model folder (see :mod:`forceest.estimators.store`)."""
    from forceest.estimators.store import load_model

    return load_model(model_dir, robot=robot, rate_hz=rate_hz, methods=methods)[0]


# --- estimate ---------------------------------------------------------------------------------

def estimate_forces(params: Params, rec: S.Recording, estimators: dict) -> tuple[pd.DataFrame, dict]:
    """Forces of every method on ``rec`` (in the sensor frame when asked and known).

    Columns: t, episode, truth_F{x,y,z} (the F/T sensor, when recorded), gt_F{x,y,z}
    (simulator truth, sim only), and {method}_F{x,y,z}.
    """
    from forceest.estimators import Oracle
    from forceest.forces import tip_forces, to_sensor_frame

    frame_name = params.forces.frame
    s2b = rec.sensor_to_base
    if frame_name == "sensor" and s2b is None:
        frame_name = "base"
    out = {"t": rec.frame["t"].to_numpy(), "episode": rec.frame["episode"].to_numpy()}

    def in_frame(f_base: np.ndarray) -> np.ndarray:
        return to_sensor_frame(f_base, s2b) if frame_name == "sensor" else f_base

    if rec.has("wrench"):
        f_sensor = rec.array(["Fx", "Fy", "Fz"])
        if frame_name == "sensor":
            truth = f_sensor
        elif s2b is not None:
            truth = f_sensor @ np.asarray(s2b, dtype=float)[:3, :3].T
        else:  # no sensor-to-base transform: the sensor axes are taken as the base axes
            truth, frame_name = f_sensor, "base (sensor axes assumed aligned: no sensor_to_base)"
        out.update({f"truth_{a}": truth[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))})
    if rec.has("gt_force"):
        gt = in_frame(rec.array(S.GT_F))
        out.update({f"gt_{a}": gt[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))})
    estimators = dict(estimators)
    if rec.has("gt_tau_free") and "oracle" not in estimators:
        estimators["oracle"] = Oracle().fit(rec)  # the simulator's noise floor (sim recordings only)
    for name, est in estimators.items():
        force = in_frame(tip_forces(rec, est.predict_torque(rec), damping=params.forces.damping,
                                    cond_threshold=params.forces.cond_threshold))
        out.update({f"{name}_{a}": force[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))})
    meta = {"robot": rec.robot, "source": rec.meta.get("source"), "frame": frame_name,
            "rate_hz": rec.rate_hz, "methods": list(estimators)}
    return pd.DataFrame(out), meta


def estimate_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    rec = load_prepared(root, robot, "contact")
    ests = load_estimators(Path(root) / "models" / robot, robot=rec.robot, rate_hz=rec.rate_hz)
    frame, meta = estimate_forces(params, rec, ests)
    return io.write_frame(Path(root) / "results" / "estimates" / f"{robot}.parquet", frame, meta)


# --- filter -----------------------------------------------------------------------------------

def filter_frame(frame: pd.DataFrame, meta: dict, k: int) -> tuple[pd.DataFrame, dict]:
    """Add {method}_sma_F{x,y,z}: the causal SMA of each method's force, per episode."""
    from forceest.filters import sma, sma_delay

    out = frame.copy()
    for m in meta["methods"]:
        cols = [f"{m}_{a}" for a in ("Fx", "Fy", "Fz")]
        filtered = sma(frame[cols].to_numpy(), k, frame["episode"].to_numpy())
        for i, a in enumerate(("Fx", "Fy", "Fz")):
            out[f"{m}_sma_{a}"] = filtered[:, i]
    return out, dict(meta, sma_k=k, sma_delay_s=sma_delay(k, meta["rate_hz"]))


def filter_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    frame, meta = io.read_frame(Path(root) / "results" / "estimates" / f"{robot}.parquet")
    frame, meta = filter_frame(frame, meta, params.filter.k)
    return io.write_frame(Path(root) / "results" / "filtered" / f"{robot}.parquet", frame, meta)


# --- analysis (transient, homing, ablation) ----------------------------------------------------

def analysis_stage(params: Params, root: Path = Path(".")) -> dict:
    """Claims 5–7: transient, PID homing and the Si noise ablation → results/analysis.json."""
    from forceest.analysis.ablation import run_ablation
    from forceest.analysis.transient import homing_response, transient_response

    root = Path(root)
    out: dict = {"transient": {}, "homing": {}}
    tr_recs, hm_recs = {}, {}
    for robot in params.robots:
        tr_recs[robot] = S.read_parquet(raw_path(root, robot, "transient"))
        hm_recs[robot] = S.read_parquet(raw_path(root, robot, "pid_step"))
        out["transient"][robot] = transient_response(tr_recs[robot]).as_dict()
        out["homing"][robot] = homing_response(hm_recs[robot]).as_dict()
    out["ablation"], out["ablation_effects"] = run_ablation(params.sim.ablation_s, params.seed)
    io.write_json(root / "results" / "analysis.json", out)
    return out


# --- sensitivity (why our Table II differs) ----------------------------------------------------

def sensitivity_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    """The one-factor-at-a-time sweep of one robot → results/sensitivity/{robot}.csv."""
    from forceest.analysis import sensitivity

    timings: dict = {}
    rows = sensitivity.run(params, robot, timings)
    io.write_json(Path(root) / "results" / "timings" / f"sensitivity_levels_{robot}.json", timings)
    return io.write_csv(Path(root) / "results" / "sensitivity" / f"{robot}.csv", rows)


# --- beyond the paper: the filter trade-off, unit-to-unit transfer ------------------------------

def tradeoff_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    """Every causal filter of the study on one robot's unfiltered estimates → results/tradeoff/{robot}.csv."""
    from forceest.analysis import tradeoff
    from forceest.report.claims import BASELINES

    root = Path(root)
    frames = {robot: io.read_frame(root / "results" / "estimates" / f"{robot}.parquet")}
    return io.write_csv(root / "results" / "tradeoff" / f"{robot}.csv",
                        tradeoff.study(frames, params.tradeoff.k_max, BASELINES))


def transfer_stage(params: Params, root: Path = Path(".")) -> Path:
    """Two simulated units of ``transfer.robot``: matched, transferred and fine-tuned → results/transfer/."""
    from forceest.analysis import transfer

    root = Path(root)
    timings: dict = {}
    df, factors = transfer.run(params, params.transfer.robot, timings)
    io.write_json(root / "results" / "timings" / "transfer_parts.json", timings)
    io.write_csv(root / "results" / "transfer" / "units.csv", factors)
    return io.write_csv(root / "results" / "transfer" / "unit_transfer.csv", df)


# --- report -----------------------------------------------------------------------------------

def report_stage(params: Params, root: Path = Path(".")) -> dict:
    """Tables I–III, the extended Table II, the claims, metrics.json and paper_comparison.csv."""
    import json

    from forceest.report import claims, tables

    root = Path(root)
    res, tab = root / "results", root / "results" / "tables"
    frames, metas = {}, {}
    for robot in params.robots:
        frames[robot], metas[robot] = io.read_frame(res / "filtered" / f"{robot}.parquet")
    analysis = json.loads((res / "analysis.json").read_text())
    t1, t2, t3 = tables.table1(frames), tables.table2(frames), tables.table3()
    ext = tables.table2_extended(frames, params.seed)
    src = {r: m.get("source") for r, m in metas.items()}
    tag = "simulated" if all(s == "sim" for s in src.values()) else "real"
    tables.write_table(t1, tab / "table1_filter", f"LSTM RMSE [N] before/after SMA k={params.filter.k} ({tag})")
    tables.write_table(t2, tab / "table2_benchmark", f"RMSE [N] per method, range [N], % of range ({tag})")
    tables.write_table(t3, tab / "table3_pid_gains", "PID gains, Classic / Si", floatfmt=".3g")
    io.write_csv(tab / "table2_extended.csv", ext)
    manifests = {r: json.loads((root / "models" / r / "manifest.json").read_text()) for r in params.robots}
    tables.write_table(tables.torque_space(manifests), tab / "torque_space",
                       f"held-out free-space torque RMSE per joint [N·m; joint 3 N] ({tag})", floatfmt=".4f")
    tables.write_table(tables.table2_extended_wide(ext), tab / "table2_extended_wide",
                       f"RMSE [N] of every method, unfiltered and after the SMA ({tag})")
    claim_list = claims.rmse_claims(frames, params.seed) + claims.experiment_claims(analysis)
    io.write_csv(res / "claims.csv", claims.claims_frame(claim_list))
    io.write_csv(res / "paper_comparison.csv", tables.paper_comparison(t1, t2, analysis))
    io.write_json(res / "metrics.json", tables.metrics(t1, t2, analysis, claim_list))
    # the sensitivity sweep: one table and its computed reading (Fig. 8 is its own stage)
    from forceest.report import sensitivity as sens

    sweep = pd.concat([pd.read_csv(res / "sensitivity" / f"{r}.csv") for r in params.robots], ignore_index=True)
    io.write_csv(tab / "sensitivity.csv", sweep[["factor", "level", "robot", "method", "axis", "rmse",
                                                  "contact_speed_rad_s", "meaning"]])
    io.write_csv(tab / "sensitivity_reading.csv", sens.reading(sweep))
    # beyond the paper: the filter study, unit-to-unit transfer, the model-based baseline's parameters
    from forceest.analysis import tradeoff
    from forceest.report import beyond

    filters = pd.concat([pd.read_csv(res / "tradeoff" / f"{r}.csv") for r in params.robots], ignore_index=True)
    io.write_csv(tab / "filters.csv", filters)
    io.write_csv(tab / "filters_reading.csv", tradeoff.reading(filters))
    io.write_csv(tab / "unit_transfer.csv", pd.read_csv(res / "transfer" / "unit_transfer.csv"))
    io.write_csv(tab / "transfer_units.csv", pd.read_csv(res / "transfer" / "units.csv"))
    ident = beyond.identified_parameters(root / "models", params.robots, src)
    io.write_csv(tab / "identified_parameters.csv", ident)
    io.write_csv(tab / "identified_summary.csv", beyond.parameter_summary(ident))
    io.write_csv(tab / "model_based_at_rest.csv", beyond.rest_split(root, params.robots))
    return {"table1": t1, "table2": t2, "claims": claim_list}


# --- figures: one stage each, so a reviewer can remake one alone --------------------------------

#: figure → (what it shows, the files it reads); dvc.yaml declares the same inputs per figure stage
FIGURES = {
    "fig1_setup": ("the arms at the contact pose", ("data/raw",)),
    "fig2_lstm": ("the per-joint LSTM and its validation curves", ("models", "data/raw")),
    "fig3_filter": ("the Si NN before and after the causal SMA", ("results/filtered",)),
    "fig4_methods": ("every method against the F/T sensor, both arms", ("results/filtered",)),
    "fig5_transient": ("the torque-step transient", ("data/raw", "results/analysis.json")),
    "fig6_pid_position": ("PID homing of joint 1", ("data/raw", "results/analysis.json")),
    "fig7_pid_structure": ("the servo loop and the Si noise ablation", ("results/analysis.json",)),
    "fig8_sensitivity": ("the sensitivity sweep", ("results/sensitivity",)),
    "fig9_filters": ("the post-filters' accuracy against latency, with the Pareto front",
                     ("results/tradeoff", "results/estimates")),
    "fig10_transfer": ("unit-to-unit transfer and the fine-tuning curve", ("results/transfer",)),
}


def figure_stage(params: Params, name: str, root: Path = Path(".")) -> list[Path]:
    """Remake one figure (PNG, SVG and the CSV of what it plots) from the files its stage declares."""
    import json

    from forceest.report import figures

    if name not in FIGURES:
        raise ValueError(f"figure: expected one of {sorted(FIGURES)}, got {name!r}")
    root = Path(root)
    res = root / "results"
    stem = res / "figures" / name
    robots = params.robots

    def frames():
        return {r: io.read_frame(res / "filtered" / f"{r}.parquet") for r in robots}

    if name == "fig1_setup":
        from forceest.robots import PSM

        contact_q, anchors, source = {}, {}, "sim"
        for r in robots:
            path = raw_path(root, r, "contact")
            meta = S.read_meta(path)
            source = source if meta.get("source") == "sim" else "real"
            contact_q[r] = io.read_frame(path, columns=S.Q)[0].iloc[0].to_numpy()  # only the pose
            if "anchor" in meta:
                anchors[r] = meta["anchor"]
        return figures.fig_setup({r: PSM.from_name(r) for r in robots}, contact_q, anchors, source, stem)
    if name == "fig2_lstm":
        configs = {r: json.loads((root / "models" / r / "lstm" / "config.json").read_text()) for r in robots}
        sources = {S.read_meta(raw_path(root, r, "freespace")).get("source") for r in robots}
        source = "sim" if sources == {"sim"} else "real" if sources == {"real"} else "mixed"
        return figures.fig_lstm({r: c["logs"] for r, c in configs.items()}, source, stem,
                                configs[robots[0]]["hp"])
    if name == "fig3_filter":
        main = "si" if "si" in robots else robots[0]
        frame, meta = io.read_frame(res / "filtered" / f"{main}.parquet")
        return figures.fig_filter(frame, meta, stem)
    if name == "fig4_methods":
        return figures.fig_methods(frames(), stem)
    if name in ("fig5_transient", "fig6_pid_position"):
        analysis = json.loads((res / "analysis.json").read_text())
        kind, key = ("transient", "transient") if name == "fig5_transient" else ("pid_step", "homing")
        recs = {r: S.read_parquet(raw_path(root, r, kind)) for r in robots}
        maker = figures.fig_transient if name == "fig5_transient" else figures.fig_pid_position
        return maker(recs, analysis[key], stem)
    if name == "fig7_pid_structure":
        from forceest.report import tables

        analysis = json.loads((res / "analysis.json").read_text())
        return figures.fig_pid_structure(tables.table3(), analysis["ablation"], stem)
    if name in ("fig9_filters", "fig10_transfer"):
        from forceest.report import beyond

        if name == "fig10_transfer":
            return beyond.fig_transfer(pd.read_csv(res / "transfer" / "unit_transfer.csv"), stem)
        sources = {io.read_frame(res / "estimates" / f"{r}.parquet")[1].get("source") for r in robots}
        filters = pd.concat([pd.read_csv(res / "tradeoff" / f"{r}.csv") for r in robots], ignore_index=True)
        return beyond.fig_filters(filters,
                                  "sim" if sources == {"sim"} else "real" if sources == {"real"} else "mixed", stem)
    from forceest.report import sensitivity as sens

    sweep = pd.concat([pd.read_csv(res / "sensitivity" / f"{r}.csv") for r in robots], ignore_index=True)
    return sens.fig_sensitivity(sweep, "sim", stem)
