"""Independent replicates of the main run: the unit of inference of the claims.

A replicate is the main pipeline of one robot under another run seed (``replicates.count`` of them: replicate r
runs seed + 1000·r, :func:`forceest.base.config.replicate_seeds`): its own free-space and contact recordings (every
noise draw, the teleoperation, the contact strokes), its own splits, every estimator refitted (the LSTM initialised
from that seed), the contact set estimated — the same functions in the same order as the data, prepare, train and
estimate stages, each recording written and read back as they are — and, simulated beside them, the transient, the
homing step and (on the Si) the noise ablation that claims 5–7 read. Only the contact set's forces and those
analysis numbers are kept; the models are dropped.

:func:`read_filtered` filters each replicate as the filter stage does; the report scores it exactly as the main run
(:func:`forceest.report.claims.rmse_claims`, ``experiment_claims``) and reads every claim over the seeds
(:func:`forceest.report.seeds.over_seeds`).
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
import time
from pathlib import Path

import pandas as pd

from forceest.analysis.workers import over_cores
from forceest.base import io
from forceest.base.config import Params, replicate_seeds
from forceest.base.names import kind as arm_kind
from forceest.base.names import stream_seed
from forceest.data import preprocess, schema

#: the recordings of one replicate, as the data stage's
KINDS = ("freespace", "contact", "transient", "pid_step")


def _simulated(params: Params, robot: str, tmp: Path, arm=None, contact_speed: float = 1.0,
               kinds: tuple[str, ...] = KINDS) -> dict[str, schema.Recording]:
    """The data stage's recordings under ``params.seed`` (``kinds``: all four), each written and read back as the
    stage does; ``arm`` (a :class:`~forceest.robots.PSM`) and ``contact_speed`` change the arm and the operator's
    stroke rate in contact (the factorial design's corners; None and 1: the data stage's)."""
    from forceest.base.compute import process_map

    order = sorted(kinds, key=lambda k: k != "contact")  # the longest first: two processes finish together
    n = len(order)  # over the run's cores (one inside a replicate that has a core of its own: no process then)
    paths = dict(zip(order, process_map(_simulate_kind, [params] * n, [robot] * n, order, [tmp] * n, [arm] * n,
                                        [contact_speed] * n, workers=params.lstm.threads), strict=True))
    return {k: schema.read_parquet(paths[k]) for k in kinds}


def _simulate_kind(params: Params, robot: str, kind: str, tmp: Path, arm, contact_speed: float) -> Path:
    """One recording of :func:`_simulated`, written to ``tmp`` (in a worker process)."""
    from forceest.sim import SimConfig, SimOptions, simulate

    durations = {"freespace": params.sim.freespace_s, "contact": params.sim.contact_s,
                 "transient": params.sim.transient_s, "pid_step": params.sim.pid_step_s}
    cfg = SimConfig(episode_s=params.sim.episode_s, stroke_speed=contact_speed if kind == "contact" else 1.0)
    rec = simulate(arm_kind(robot) if arm is None else arm, kind, durations[kind], seed=stream_seed(params.seed, kind),
                   options=SimOptions.from_params(params.sim, params.world), config=cfg)
    return schema.write_parquet(rec, tmp / f"{kind}.parquet")


def _prepared(params: Params, raw: dict[str, schema.Recording], tmp: Path) -> dict[str, schema.Recording]:
    """The prepare stage: resampled, free space split in contiguous blocks, each part written and read back."""
    fs = preprocess.resample(raw["freespace"], params.data.rate_hz)
    ct = preprocess.resample(raw["contact"], params.data.rate_hz)
    parts = preprocess.split(fs, params.data.split_fractions, params.data.window)
    recs = {"train": parts.train, "val": parts.val, "test": parts.test, "contact": ct}
    return {n: schema.read_parquet(schema.write_parquet(r, tmp / f"prepared_{n}.parquet")) for n, r in recs.items()}


def _analysis(params: Params, robot: str, raw: dict[str, schema.Recording]) -> dict:
    """The analysis stage's numbers of this robot (its kind's): transient and homing; on the Si, the ablation."""
    from forceest.analysis.ablation import run_ablation
    from forceest.analysis.transient import homing_response, transient_response

    k = arm_kind(robot)
    out: dict = {"transient": {k: transient_response(raw["transient"]).as_dict()},
                 "homing": {k: homing_response(raw["pid_step"]).as_dict()}}
    if k == "si":  # the ablation is of the Si (the analysis stage runs it once per run)
        out["ablation"], out["ablation_effects"] = run_ablation(params.sim.ablation_s, params.seed,
                                                                world=params.world)
    return out


def run_seed(params: Params, robot: str, seed: int, timings: dict | None = None, arm=None,
             contact_speed: float = 1.0, analysis: bool = True) -> tuple[pd.DataFrame, dict, dict]:
    """One replicate of ``robot`` under run seed ``seed``: (the contact set's forces and their metadata, as
    ``results/estimates/{robot}.parquet``; a summary: the analysis numbers and what the LSTM training did). The
    report applies the SMA (``filter.k``), as the filter stage does to the main run's. ``arm``, ``contact_speed``:
    see :func:`_simulated`; ``analysis=False``: free space and contact only, no transient, homing or ablation."""
    from forceest.core.estimation import estimate_forces, fit_estimators, load_estimators
    from forceest.core.evaluation import with_rotation

    p = dataclasses.replace(params, seed=int(seed))
    timings = {} if timings is None else timings
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"replicate_{robot}_{seed}_") as d:
        tmp = Path(d)
        raw = _simulated(p, robot, tmp, arm, contact_speed, KINDS if analysis else KINDS[:2])
        t1 = time.perf_counter()
        rec = _prepared(p, raw, tmp)
        fit = fit_estimators(p, rec["train"], rec["val"], tmp / "models", rec["test"], progress=False)
        ests = load_estimators(tmp / "models", robot=rec["contact"].robot, rate_hz=rec["contact"].rate_hz)
        t2 = time.perf_counter()
        frame, meta = estimate_forces(p, rec["contact"], ests)
        meta = with_rotation(meta, rec["contact"])
        frame, meta = io.read_frame(io.write_frame(tmp / "estimates.parquet", frame, meta))
        training = _training(tmp / "models" / "lstm" / "config.json")
        numbers = _analysis(p, robot, raw) if analysis else {}
    timings[f"seed {seed}"] = {"simulate": round(t1 - t0, 2), "fit": round(t2 - t1, 2),
                               "estimate, analysis": round(time.perf_counter() - t2, 2)}
    return frame, meta, {"seed": int(seed), "robot": robot, "analysis": numbers, "lstm": training,
                         "test_torque_rmse": {m: v.get("test_torque_rmse") for m, v in fit.items()
                                              if isinstance(v, dict) and "test_torque_rmse" in v}}


def _seed_job(params: Params, robot: str, seed: int) -> tuple:
    """One replicate in a worker process: :func:`run_seed`'s three results and its timings."""
    timings: dict = {}
    return (*run_seed(params, robot, seed, timings), timings)


def _training(config: Path) -> list[dict]:
    """What the replicate's LSTM training did per joint: epochs run, best epoch, best validation RMSE."""
    logs = json.loads(config.read_text())["logs"]
    return [{k: log[k] for k in ("joint", "epochs_run", "best_epoch", "best_val_rmse")} for log in logs]


def write(params: Params, robot: str, root: Path = Path(".")) -> list[int]:
    """Every replicate of ``robot`` into ``results/replicates/{robot}`` (one folder, complete or not at all):
    ``seed{s}.parquet`` (the contact set's forces), ``seed{s}.json`` (the summary), ``seeds.json`` (the index,
    written with no replicate too: ``replicates.count: 0`` or a lab's own recordings); the time of each part to
    ``results/timings/replicate_{robot}.json``."""
    seeds = replicate_seeds(params)
    timings: dict = {}
    runs = over_cores(params, _seed_job, [(robot, s) for s in seeds])  # a seed per core
    with io.atomic_dir(Path(root) / "results" / "replicates" / robot) as tmp:
        for s, (frame, meta, summary, spent) in zip(seeds, runs, strict=True):
            timings.update(spent)
            io.write_frame(tmp / f"seed{s}.parquet", frame, meta)
            io.write_json(tmp / f"seed{s}.json", summary)
        io.write_json(tmp / "seeds.json", {"robot": robot, "main_seed": int(params.seed), "replicates": seeds})
    io.write_json(Path(root) / "results" / "timings" / f"replicate_{robot}.json", timings)  # not a stage output
    return seeds


def read(root: Path, robot: str) -> tuple[dict[int, tuple[pd.DataFrame, dict]], dict[int, dict]]:
    """The replicates of ``robot`` written by :func:`write`: seed → (the contact set's forces, their metadata),
    seed → summary."""
    folder = Path(root) / "results" / "replicates" / robot
    index = json.loads((folder / "seeds.json").read_text())
    frames = {int(s): io.read_frame(folder / f"seed{s}.parquet") for s in index["replicates"]}
    summaries = {int(s): json.loads((folder / f"seed{s}.json").read_text()) for s in index["replicates"]}
    return frames, summaries


def read_filtered(root: Path, robots: list[str], k: int) -> tuple[dict[int, dict], dict[int, dict]]:
    """Every replicate in ``results/replicates``: seed → {robot: its contact forces after the SMA of ``k`` samples,
    as the filter stage's}, seed → the analysis numbers of claims 5–7 (transient and homing per kind, the Si
    ablation), merged over the robots."""
    from forceest.core.estimation import filter_frame

    frames: dict[int, dict] = {}
    analyses: dict[int, dict] = {}
    for robot in robots:
        fr, summaries = read(root, robot)
        for seed, (frame, meta) in fr.items():
            frames.setdefault(seed, {})[robot] = filter_frame(frame, meta, k)[0]
            merged = analyses.setdefault(seed, {"transient": {}, "homing": {}})
            part = summaries[seed]["analysis"]
            for key in ("transient", "homing"):
                merged[key].update(part[key])
            merged.update({k: part[k] for k in ("ablation", "ablation_effects") if k in part})
    return frames, analyses
