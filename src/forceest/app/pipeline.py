"""The pipeline's stages as functions: the notebooks and the CLI call these.

Layout of the files they read and write (all under the repository root by default):

- ``data/raw/{robot}_{kind}.parquet``      recordings (simulated or ingested), 1 kHz
- ``data/prepared/{robot}/{train,val,test,contact}.parquet``  at ``data.rate_hz``
- ``models/{robot}/{estimator}/``          fitted estimators (JSON + arrays / state_dicts)
- ``results/estimates/{robot}.parquet``     forces of every method on the contact set
- ``results/filtered/{robot}.parquet``      the same after the causal SMA
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from forceest.base import io
from forceest.base.config import Params
from forceest.base.names import BASELINES, FILES, MIXED, REAL, SIM, raw_path, source_label, stands_for, stream_seed
from forceest.base.names import kind as arm_kind
from forceest.data import schema

# The core (estimators with torch and FAISS, the filter, the force mapping) is imported inside the functions
# that use it: importing this module loads only what every stage needs, so a stage's declared code in
# dvc.yaml (tests/test_stage_deps.py) is what it really runs.
KINDS_FOR_PIPELINE = ("freespace", "contact", "transient", "pid_step")
#: the order the data stage hands them to its processes (contact takes 2.4x free space's time at the defaults)
_LONGEST_FIRST = ("contact", "freespace", "transient", "pid_step")


# --- simulate / ingest ------------------------------------------------------------------------

def _record(params: Params, robot: str, kind: str, root: Path) -> Path:
    """Simulate one recording of the pipeline (the seed stream named after its kind) into data/raw."""
    from forceest.sim import SimConfig, SimOptions, simulate

    opts = SimOptions.from_params(params.sim, params.world)
    durations = {"freespace": params.sim.freespace_s, "contact": params.sim.contact_s,
                 "transient": params.sim.transient_s, "pid_step": params.sim.pid_step_s}
    rec = simulate(arm_kind(robot), kind, durations[kind], seed=stream_seed(params.seed, kind),
                   options=opts, config=SimConfig(episode_s=params.sim.episode_s))
    path = raw_path(root, robot, kind)
    path.parent.mkdir(parents=True, exist_ok=True)
    return schema.write_parquet(rec, path)


def simulate_robot(params: Params, robot: str, root: Path = Path(".")) -> list[Path]:
    """Record the four simulated datasets of one robot (a kind: two simulated units of one would be one arm)."""
    if robot != arm_kind(robot):
        raise schema.RecordingError("params.yaml", "robots", f"an arm kind with data.source: sim, got the unit "
                                    f"{robot!r} (units of one kind are a lab's recordings: data.source: files)")
    from forceest.base.compute import process_map

    kinds = sorted(KINDS_FOR_PIPELINE, key=_LONGEST_FIRST.index)  # the longest first: two processes finish together
    paths = dict(zip(kinds, process_map(_record, [params] * 4, [robot] * 4, kinds, [Path(root)] * 4,
                                          workers=params.lstm.threads), strict=True))
    return [paths[kind] for kind in KINDS_FOR_PIPELINE]


def ingest_robot(params: Params, robot: str, root: Path = Path(".")) -> list[Path]:
    """Copy a lab's own recordings (any supported format) into data/raw as canonical Parquet."""
    from forceest.data.ingest import read_entry

    out = []
    for kind in ("freespace", "contact"):
        dest = raw_path(root, robot, kind)
        dest.parent.mkdir(parents=True, exist_ok=True)
        out.append(schema.write_parquet(read_entry(params, kind, robot), dest))
    out += [_record(params, robot, kind, Path(root)) for kind in ("transient", "pid_step")]  # stay simulated
    return out


# --- prepare ----------------------------------------------------------------------------------

def prepare_robot(params: Params, robot: str, root: Path = Path(".")) -> dict:
    """Resample free-space and contact data; split free space 80/10/10 in contiguous blocks. A lab's contact run
    without an F/T sensor keeps its known load (``data.known_force``) in its metadata and its unloaded reference
    run (``data.reference``) goes beside it as ``reference.parquet``."""
    from forceest.data import preprocess  # scipy.signal: ~1 s that no other stage of this module needs

    out_dir = Path(root) / "data" / "prepared" / robot
    out_dir.mkdir(parents=True, exist_ok=True)
    fs = preprocess.resample(schema.read_parquet(raw_path(root, robot, "freespace")), params.data.rate_hz)
    ct = preprocess.resample(schema.read_parquet(raw_path(root, robot, "contact")), params.data.rate_hz)
    written = {"contact": ct}
    if params.data.source == FILES:  # a lab's contact run may have no F/T sensor: what stands in for it
        from forceest.data.ingest import read_entry

        if robot in params.data.known_force:
            ct.meta["known_force"] = [float(x) for x in params.data.known_force[robot]]
        ref = read_entry(params, "reference", robot)
        if ref is not None:
            written["reference"] = preprocess.resample(ref, params.data.rate_hz)
    parts = preprocess.split(fs, params.data.split_fractions, params.data.window)
    from forceest.data.plausible import check_splits

    check_splits(parts, params.data.window, raw_path(root, robot, "freespace"))
    summary = {}
    for name, rec in (("train", parts.train), ("val", parts.val), ("test", parts.test), *written.items()):
        schema.write_parquet(rec, out_dir / f"{name}.parquet")
        summary[name] = {"rows": len(rec.frame), "seconds": len(rec.frame) / rec.rate_hz}
    return summary


def load_prepared(root: Path, robot: str, name: str) -> schema.Recording:
    return schema.read_parquet(Path(root) / "data" / "prepared" / robot / f"{name}.parquet")


# --- train ------------------------------------------------------------------------------------

def train_robot(params: Params, robot: str, root: Path = Path("."), progress: bool = True) -> dict:
    """Fit every estimator of one robot into models/{robot}; the fit times go to results/timings
    (not into the model folder, whose bytes must not change from run to run)."""
    train = load_prepared(root, robot, "train")
    val = load_prepared(root, robot, "val")
    test = load_prepared(root, robot, "test")
    from forceest.core.estimation import fit_estimators
    from forceest.estimators.factory import project_training

    projected = project_training(params, train, robot)
    summary = fit_estimators(params, train, val, Path(root) / "models" / robot, test, progress)
    fit_s = {k: round(v, 2) for k, v in summary.pop("fit_seconds").items()}
    io.write_json(Path(root) / "results" / "timings" / f"fit_{robot}.json", fit_s)
    if projected is not None:  # the estimate beside what it estimated (timings: never a stage's output)
        io.write_json(Path(root) / "results" / "timings" / f"projection_{robot}.json",
                      {**projected, "actual_s": {k: fit_s.get(k) for k in ("lstm", "hybrid")}})
    return summary


def estimate_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    from forceest.core.estimation import estimate_forces, load_estimators

    rec = load_prepared(root, robot, "contact")
    ests = load_estimators(Path(root) / "models" / robot, robot=rec.robot, rate_hz=rec.rate_hz)
    from forceest.core.evaluation import with_rotation

    frame, meta = estimate_forces(params, rec, ests)
    meta = with_rotation(meta, rec)
    if not rec.has("wrench"):  # a lab's run without an F/T sensor: its reference run and known load stand in
        from forceest.core.evaluation import stand_in_columns

        ref_path = Path(root) / "data" / "prepared" / robot / "reference.parquet"
        ref = schema.read_parquet(ref_path) if ref_path.exists() else None
        ref = None if ref is None else (ref, estimate_forces(params, ref, {"measured_only": ests["measured_only"]})[0])
        frame, meta = stand_in_columns(frame, meta, rec, ref)
    return io.write_frame(Path(root) / "results" / "estimates" / f"{robot}.parquet", frame, meta)


# --- filter -----------------------------------------------------------------------------------

def filter_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    from forceest.core.estimation import filter_frame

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
        tr_recs[robot] = schema.read_parquet(raw_path(root, robot, "transient"))
        hm_recs[robot] = schema.read_parquet(raw_path(root, robot, "pid_step"))
        # simulated, so every unit of a kind gives its kind's numbers: keyed by the kind
        out["transient"][arm_kind(robot)] = transient_response(tr_recs[robot]).as_dict()
        out["homing"][arm_kind(robot)] = homing_response(hm_recs[robot]).as_dict()
    out["ablation"], out["ablation_effects"] = run_ablation(params.sim.ablation_s, params.seed, world=params.world)
    io.write_json(root / "results" / "analysis.json", out)
    return out


# --- sensitivity (why our Table II differs) ----------------------------------------------------

def sensitivity_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    """The one-factor-at-a-time sweep of one robot → results/sensitivity/{robot}.csv."""
    from forceest.studies.sensitivity import analysis as sensitivity

    out = Path(root) / "results" / "sensitivity" / f"{robot}.csv"
    if _run_by_another_unit(params, robot, "sensitivity sweep", out):
        return io.write_csv(out, pd.DataFrame(columns=list(sensitivity.COLUMNS)))
    timings: dict = {}
    # its base is the main run: this folder's when the main run is simulated, else a simulated one made in the stage
    rows = sensitivity.run(params, arm_kind(robot), timings, main=Path(root) if params.data.source == SIM else None)
    io.write_json(Path(root) / "results" / "timings" / f"sensitivity_levels_{robot}.json", timings)
    return io.write_csv(out, rows)


def _run_by_another_unit(params: Params, robot: str, study: str, out: Path) -> bool:
    """Whether ``robot``'s simulated study is an earlier unit's of its kind (a lab's second Classic): the same
    numbers, which the report reads from that unit's file only, so it is not computed twice; ``robot``'s file
    then holds the columns and no row, and the stage says whose file holds the study."""
    first = stands_for(params.robots, robot)
    if first != robot:
        print(f"{robot} is a unit of kind {arm_kind(robot)}: its simulated {study} is {first}'s "
              f"({out.parent.name}/{first}{out.suffix}), not run again; {out.name} has no row")
    return first != robot


# --- beyond the paper: the filter trade-off, unit-to-unit transfer ------------------------------

def tradeoff_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    """Every causal filter of the study on one robot's unfiltered estimates → results/tradeoff/{robot}.csv."""
    from forceest.analysis import tradeoff
    from forceest.core.metrics import has_sensor

    frames = {robot: io.read_frame(Path(root) / "results" / "estimates" / f"{robot}.parquet")}
    frames = {r: f for r, f in frames.items() if has_sensor(f[0])}  # scored against the sensor: none, no rows
    return io.write_csv(Path(root) / "results" / "tradeoff" / f"{robot}.csv",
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


def curve_robot(params: Params, robot: str, root: Path = Path(".")) -> Path:
    """The NN's learning curve of one robot, scored on its main contact set → results/curve/{robot}.csv."""
    from forceest.analysis import curve

    root = Path(root)
    out = root / "results" / "curve" / f"{robot}.csv"
    if _run_by_another_unit(params, robot, "learning curve", out):
        return io.write_csv(out, pd.DataFrame(columns=list(curve.COLUMNS)))
    timings: dict = {}
    df = curve.run(params, arm_kind(robot), load_prepared(root, robot, "contact"), timings)  # as the sweep
    io.write_json(root / "results" / "timings" / f"curve_points_{robot}.json", timings)
    return io.write_csv(out, df)


def units_stage(params: Params, root: Path = Path(".")) -> pd.DataFrame:
    """A lab's units of one kind, each one's estimators on the others → results/units/units.csv (no rows without
    two units of one kind)."""
    from forceest.analysis import units

    df = units.run(params, Path(root))
    io.write_csv(Path(root) / "results" / "units" / "units.csv", df)
    return df


def diagnostics_stage(params: Params, root: Path = Path(".")) -> dict[str, pd.DataFrame]:
    """Where each method's error lives (the anatomy) and what the model-based baseline identified →
    results/diagnostics/*.csv (:data:`DIAGNOSTICS`); the report stage copies them and computes none of them."""
    from forceest.analysis import anatomy, identified, learnable

    root = Path(root)
    src = {r: io.read_meta(root / "results" / "filtered" / f"{r}.parquet").get("source") for r in params.robots}
    ident = identified.identified_parameters(root / "models", params.robots, src)
    out = {**anatomy.tables(params, root), "identified_parameters": ident,
           "identified_summary": identified.parameter_summary(ident),
           "model_based_at_rest": identified.rest_split(root, params.robots),
           "learnable": learnable.table(params, root, src), "effort_bands": learnable.effort_bands(params, root)}
    assert tuple(out) == DIAGNOSTICS, tuple(out)
    for name, df in out.items():
        io.write_csv(root / "results" / "diagnostics" / f"{name}.csv", df)
    return out


#: the diagnostics stage's tables, in results/diagnostics and (copied by the report stage) results/tables
DIAGNOSTICS = ("anatomy", "sma_split", "quasi_static", "joints", "identified_parameters", "identified_summary",
               "model_based_at_rest", "learnable", "effort_bands")


# --- report -----------------------------------------------------------------------------------

def report_stage(params: Params, root: Path = Path(".")) -> dict:
    """Tables I–III, the extended Table II, the claims, metrics.json and paper_comparison.csv."""
    from forceest.report import tables

    root = Path(root)
    res, tab = root / "results", root / "results" / "tables"
    frames, metas = {}, {}
    for robot in params.robots:
        frames[robot], metas[robot] = io.read_frame(res / "filtered" / f"{robot}.parquet")
    analysis = json.loads((res / "analysis.json").read_text())
    from forceest.core.metrics import has_sensor

    # Tables I–II and claims 1–4 score against the F/T sensor: without one they are written empty (the book
    # says why) and the reference run and the known load stand in for it
    scored = frames if all(has_sensor(f) for f in frames.values()) else {}
    for name, df in tables.stand_ins(frames, metas).items():
        io.write_csv(tab / f"{name}.csv", df)
    t1, t2, t3 = tables.table1(scored), tables.table2(scored), tables.table3()
    ext = tables.table2_extended(scored, params.seed)
    src = {r: m.get("source") for r, m in metas.items()}
    tag = {SIM: "simulated", REAL: "real", MIXED: "mixed simulated and real"}[source_label(src.values())]
    tables.write_table(t1, tab / "table1_filter", f"LSTM RMSE [N] before/after SMA k={params.filter.k} ({tag})")
    tables.write_table(t2, tab / "table2_benchmark", f"RMSE [N] per method, range [N], % of range ({tag})")
    tables.write_table(t3, tab / "table3_pid_gains", "PID gains, Classic / Si", floatfmt=".3g")
    io.write_csv(tab / "table2_extended.csv", ext)
    manifests = {r: json.loads((root / "models" / r / "manifest.json").read_text()) for r in params.robots}
    tables.write_table(tables.torque_space(manifests), tab / "torque_space",
                       f"held-out free-space torque RMSE per joint [N·m; joint 3 N] ({tag})", floatfmt=".4f")
    tables.write_table(tables.table2_extended_wide(ext), tab / "table2_extended_wide",
                       f"RMSE [N] of every method, unfiltered and after the SMA ({tag})")
    from forceest.report.seeds import write_claims

    claim_list = write_claims(params, root, scored, analysis)  # over every seed, with results/replicates
    io.write_csv(tab / "unrotated.csv", tables.unrotated(scored, metas))
    io.write_csv(res / "paper_comparison.csv", tables.paper_comparison(t1, t2, analysis))
    seeds = pd.read_csv(tab / "table2_seeds.csv")  # Table II over the run seeds, as write_claims wrote it
    io.write_json(res / "metrics.json", tables.metrics(t1, t2, analysis, claim_list, seeds))
    from forceest.report.studies import write_tables

    write_tables(params, root, ext, src, DIAGNOSTICS)
    # the readings the book prints (every ratio, threshold and verdict), from the tables above as written
    from forceest.report import readings

    io.write_csv(tab / "readings.csv", readings.readings({n: pd.read_csv(tab / f"{n}.csv") for n in readings.INPUTS}))
    return {"table1": t1, "table2": t2, "claims": claim_list}


# --- figures: one stage each, so a reviewer can remake one alone (forceest.report.makers) ----------

def figure_stage(params: Params, name: str, root: Path = Path(".")) -> list[Path]:
    """Remake one figure (PNG, SVG and the CSV of what it plots) from the files its stage declares."""
    from forceest.report.makers import MAKERS
    from forceest.report.registry import figure

    fig = figure(name)
    return MAKERS[fig.id](params, Path(root), Path(root) / "results" / "figures" / fig.id)
