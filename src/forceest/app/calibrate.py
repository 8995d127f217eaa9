"""Calibrate the simulated world, and check the committed calibration (``python -m forceest.app.calibrate``).

``run`` (``make calibrate``, the one command that re-runs it): Optuna's CMA-ES over
``forceest.analysis.calibration.SPACE`` in the unit cube (log-scaled where the space says so), started
at the current values (the first trial), a fixed budget of trials shared by ``--workers`` processes
through an Optuna journal file (``--storage``). It writes the result to ``src/forceest/base/calibration.json``
(the world's calibrated defaults are read from it, see ``forceest.base.world``) and the calibrated values into
``params.yaml``. Parallel workers make the trial order, hence the result, depend on timing: the committed
record, not a re-run, is the calibration.

``join`` (other machines): more workers for the study ``run`` started, through storage every machine reaches —
the journal file on a shared file system, or a database URL (``sqlite:///…`` on one machine, PostgreSQL or
MySQL with their driver for several). The budget counts every machine's trials; ``run``'s machine waits for the
trials still running elsewhere and alone writes the record. A joining machine needs the same commit and
``params.yaml``: the study's name is a hash of the calibration's inputs, the measured code's among them.

``check`` (the ``calibration`` stage of ``dvc repro``, never a re-run): fails when the record no longer
matches the calibration's inputs (targets, space, seeds, budget, the world's fixed parameters, the code
the measurement runs) or, in the default variant, when ``params.yaml``'s calibrated values differ from
it; then re-measures every calibration target on fresh seeds and writes the tables and the trace figure.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.analysis import calibration
from forceest.base import trials, world
from forceest.base.config import Params, load_params
from forceest.base.errors import OneLineParser, visible
from forceest.base.io import atomic_dir, write_csv, write_text

RESULT = world.CALIBRATION_FILE


def _to_values(u: dict[str, float]) -> dict[str, float]:
    out = {}
    for key, (lo, hi, log) in calibration.SPACE.items():
        x = float(np.clip(u[key], 0.0, 1.0))
        out[key] = float(np.exp(np.log(lo) + x * (np.log(hi) - np.log(lo)))) if log else lo + x * (hi - lo)
    return out


def _to_unit(values: dict[str, float]) -> dict[str, float]:
    out = {}
    for key, (lo, hi, log) in calibration.SPACE.items():
        v = values[key]
        out[key] = float((np.log(v) - np.log(lo)) / (np.log(hi) - np.log(lo)) if log else (v - lo) / (hi - lo))
    return out


#: a joining machine's workers are numbered from ``machine`` × this (the samplers' seeds differ from every other's)
MACHINE_STRIDE = 1000


def _study_name(digest: str) -> str:
    """The Optuna study of a calibration: named by the hash of its inputs (``calibration.inputs_hash``), so that
    ``run`` and every ``join`` on the same commit, params and budget meet in one study."""
    return f"world-{digest}"


def _evaluate(params: Params, budget: calibration.Budget, u: dict[str, float]) -> tuple[float, list[dict]]:
    trial_world = calibration.apply(params.world, _to_values(u))
    measured = [calibration.measure(params, trial_world, s, budget) for s in calibration.SEEDS]
    return calibration.objective(measured), measured


def _worker(params_path: str, storage: str, study: str, budget: calibration.Budget, index: int) -> int:
    import optuna

    from forceest.base.compute import THREAD_PINS, pin_process

    pin_process(dict(THREAD_PINS))  # one thread per worker: the workers are the parallelism
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    params = loop_params(load_params(params_path))
    sampler = trials.sampler(_to_unit(calibration.current(params.world)), budget.sampler_seed + index)
    st = optuna.load_study(study_name=study, storage=trials.storage(storage), sampler=sampler)

    def fn(trial) -> float:
        trial.set_user_attr("process", trials.process_name())  # a stopped worker's trial is found by it
        trial.set_user_attr("worker", index)
        u = {k: trial.suggest_float(k, 0.0, 1.0) for k in calibration.SPACE}
        value, measured = _evaluate(params, budget, u)
        trial.set_user_attr("measured", measured)
        return value

    if trials.counted(st) < budget.trials:  # a machine joining late starts no trial past the budget
        st.optimize(fn, callbacks=[trials.stop_at(budget.trials)])
    return index


def _workers(params_path: str, storage: str, study: str, budget: calibration.Budget, indices) -> None:
    ctx = get_context("spawn")
    indices = list(indices)
    with ProcessPoolExecutor(len(indices), mp_context=ctx) as pool:
        list(pool.map(_worker, *zip(*[(params_path, storage, study, budget, i) for i in indices], strict=True)))


def join(params_path: str, storage: str, workers: int, budget: calibration.Budget, machine: int,
         wait_s: float = 0.0) -> int:
    """``workers`` more workers, numbered from ``machine`` × :data:`MACHINE_STRIDE`, for the study ``run`` started
    in ``storage`` (waited for up to ``wait_s``); writes nothing. The trials this machine completed."""
    import optuna

    if machine < 1:
        raise ValueError(f"--machine: expected a whole number >= 1 (0 is the machine of `run`), got {machine}")
    name = _study_name(calibration.inputs_hash(loop_params(load_params(params_path)), budget))
    deadline = time.monotonic() + wait_s
    while name not in {s.study_name for s in optuna.get_all_study_summaries(trials.storage(storage))}:
        if time.monotonic() >= deadline:
            raise ValueError(f"{storage}: no study {name} (these params, this code, --trials {budget.trials}) to "
                             f"join; start it with `python -m forceest.app.calibrate run` on the same commit and "
                             f"params")
        time.sleep(1.0)
    first = machine * MACHINE_STRIDE
    trials.fail_orphans(optuna.load_study(study_name=name, storage=trials.storage(storage)))
    _workers(params_path, storage, name, budget, range(first, first + workers))
    st = optuna.load_study(study_name=name, storage=trials.storage(storage))
    return sum(1 for t in st.get_trials(deepcopy=False) if t.value is not None
               and first <= t.user_attrs.get("worker", -1) < first + MACHINE_STRIDE)


def run(params_path: str, storage: str, workers: int, budget: calibration.Budget, result: Path = RESULT,
        wait_s: float = 3600.0) -> dict:
    """Search, then write the record (``result``) and the calibrated values into ``params_path``. Trials other
    machines run for the same study (:func:`join`) are waited for up to ``wait_s`` before the record is written."""
    import cmaes
    import optuna

    params = loop_params(load_params(params_path))
    digest = calibration.inputs_hash(params, budget)
    name = _study_name(digest)
    st = optuna.create_study(study_name=name, storage=trials.storage(storage), direction="minimize",
                             load_if_exists=True)
    before = calibration.current(params.world)
    if st.trials and trials.fail_orphans(st):
        print("forceest calibrate run: resuming the stopped study: its unfinished trials are run again",
              file=sys.stderr)
    if not any(_is_start(t) for t in st.trials if t.number not in trials.stopped(st)):
        st.enqueue_trial(_to_unit(before))  # the first trial: the world as it stands (again, if it was stopped)
    _workers(params_path, storage, name, budget, range(workers))
    left = trials.settle(st, wait_s)
    if left:
        print(f"forceest calibrate run: {left} trial(s) still running elsewhere after {wait_s:g} s: not in the "
              f"record", file=sys.stderr)
    done = sorted((t for t in st.get_trials() if t.value is not None), key=lambda t: t.number)[: budget.trials]
    best_i = min(range(len(done)), key=lambda i: done[i].value)  # the budget's trials counted in order
    best, start = done[best_i], next((t for t in done if _is_start(t)), done[0])
    after = {k: float(f"{v:.8g}") for k, v in _to_values(best.params).items()}  # as params.yaml will hold them
    record = {
        "inputs_hash": digest, "study": name, "optimiser": "optuna CmaEsSampler",
        "versions": {"optuna": optuna.__version__, "cmaes": cmaes.__version__},
        "budget": dataclasses.asdict(budget), "seeds": list(calibration.SEEDS),
        "space": {k: list(v) for k, v in calibration.SPACE.items()},
        "before": before, "after": after, "best_trial": best_i,
        "objective_before": start.value, "objective_after": best.value,
        "trace": [[i, t.value] for i, t in enumerate(done)],  # a failed trial (a stopped worker's) takes no place
        "targets_before": calibration.residuals(start.user_attrs["measured"]),
        "targets_after": calibration.residuals(best.user_attrs["measured"]),
        "world_fixed": calibration.fixed_world(params.world),
    }
    write_text(result, json.dumps(record, indent=1, sort_keys=True) + "\n")
    write_params(params_path, after)
    return record


def _is_start(trial) -> bool:
    """Whether ``trial`` is the search's start, the world as it stands (enqueued: its params fixed)."""
    return "fixed_params" in trial.system_attrs


def write_params(path: str, values: dict[str, float]) -> None:
    """Set the calibrated values in ``params.yaml`` (comments and order kept: ruamel round trip)."""
    from io import StringIO

    from ruamel.yaml import YAML

    yaml = YAML()
    doc = yaml.load(Path(path).read_text())
    for key, v in values.items():
        parts = key.split(".")
        node = doc["world"]
        for p in parts[:-1]:
            node = node[int(p)] if p.isdigit() else node[p]
        last = parts[-1]
        node[int(last) if last.isdigit() else last] = float(v)
    buf = StringIO()
    yaml.dump(doc, buf)
    write_text(Path(path), _splice_world(Path(path).read_text(), buf.getvalue()))


def _world_block(lines: list[str]) -> tuple[int, int]:
    """(first, end) line indices of the top-level ``world:`` block."""
    first = next(i for i, line in enumerate(lines) if line.startswith("world:"))
    end = next((i for i in range(first + 1, len(lines)) if lines[i][:1] not in ("", " ", "#", "\n")), len(lines))
    return first, end


def _splice_world(original: str, dumped: str) -> str:
    """``original`` with its ``world:`` block taken from ``dumped`` (the round trip): the rest of the file keeps its
    own line breaks, which ruamel re-wraps in flow-style maps."""
    old, new = original.splitlines(keepends=True), dumped.splitlines(keepends=True)
    (a, b), (c, d) = _world_block(old), _world_block(new)
    return "".join(old[:a] + new[c:d] + old[b:])


# --- check -----------------------------------------------------------------------------------------

class CalibrationError(ValueError):
    """The committed calibration does not match this run's inputs."""


def loop_params(params: Params) -> Params:
    """What the calibration loop runs with: the default protocol (rates, baselines, forces, experiment
    lengths) in ``params``'s world, whatever the variant (a smoke run checks the same calibration)."""
    return Params(world=params.world)


def verify(params: Params, record: dict | None) -> list[str]:
    """Why the record does not apply to ``params`` (empty: it does)."""
    if record is None:
        return [f"{RESULT}: no calibration recorded; run `make calibrate`"]
    problems = []
    budget = calibration.Budget(**record["budget"])
    if record["inputs_hash"] != calibration.inputs_hash(loop_params(params), budget):
        changed = [k for k, v in calibration.fixed_world(params.world).items() if record["world_fixed"].get(k) != v]
        what = f" (world parameters changed: {', '.join(changed)})" if changed else \
            " (targets, space, seeds, budget or the measured code changed)"
        problems.append(f"{RESULT}: the calibration's inputs changed since it ran{what}; re-run `make calibrate`")
    ours = calibration.current(params.world)
    gone = [k for k in record["after"] if k not in ours]  # a record from before the search space changed
    if gone and not problems:
        problems.append(f"{RESULT}: the record calibrated {gone[0]}, which the search space no longer holds; re-run "
                        f"`make calibrate`")
    off = [k for k, v in record["after"].items() if k in ours and not np.isclose(ours[k], v, rtol=1e-5, atol=1e-9)]
    if off and params.variant == "default":
        problems.append(f"params.yaml: world.{off[0]}: expected the calibrated {record['after'][off[0]]:.6g} "
                        f"({RESULT.name}), got {ours[off[0]]:.6g}")
    return problems


def remeasure(params: Params, record: dict, seeds) -> pd.DataFrame:
    """Every calibration target re-measured on fresh seeds: ours and its 95 % t-interval over the seeds
    (:func:`seeds_summary`), reached."""
    from forceest.base import paper
    from forceest.base.compute import process_map

    budget, seeds = calibration.Budget(**record["budget"]), list(seeds)
    n = len(seeds)  # a seed per process: each seed's numbers are its own, the same in any process
    measured = process_map(calibration.measure, [loop_params(params)] * n, [params.world] * n, seeds, [budget] * n,
                           workers=params.lstm.threads)
    res = calibration.residuals(measured)
    rows = []
    for name, r in res.items():
        t = paper.calibration_target(name)
        ours, low, high = seeds_summary(np.array([m[name] for m in measured], dtype=float), t.kind)
        rows.append({"target": name, "group": t.group, "paper": t.value, "ours": ours, "ci_low": low,
                     "ci_high": high, "kind": t.kind, "tolerance": r["tolerance"], "reached": r["reached"],
                     "source": t.source})
    return pd.DataFrame(rows)


def seeds_summary(vals: np.ndarray, kind: str) -> tuple[float, float, float]:
    """(ours, 95 % t interval) over the seeds, on the scale the reached-test compares: for a positive ("log")
    target the geometric mean and an interval of the logs (``calibration.residuals`` tests the logs' mean against
    ×/÷ 1.2; the table showed the plain mean, which for table2_bias_si_Fy, 9.425 against the paper's 11.2, read as
    within ×/÷ 1.2 beside "not reached"), for a signed one the mean and its interval."""
    from scipy import stats

    x = np.log(np.maximum(vals, 1e-12)) if kind == "log" else vals
    half = float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")
    mid = float(x.mean())
    if kind == "log":
        return float(np.exp(mid)), float(np.exp(mid - half)), float(np.exp(mid + half))
    return mid, mid - half, mid + half


def parameter_table(record: dict) -> pd.DataFrame:
    rows = []
    for key, (lo, hi, log) in record["space"].items():
        src = world.RANGES.get(key, (0, 0, "calibrated"))[2] if not key.startswith("contact") else "calibrated"
        rows.append({"parameter": f"world.{key}", "low": lo, "high": hi, "log_scale": bool(log),
                     "before": record["before"][key], "after": record["after"][key],
                     "source": f"{src}: Optuna CMA-ES, {len(record['trace'])} trials on seeds "
                               f"{record['seeds']}, best trial {record['best_trial']}"})
    return pd.DataFrame(rows)


def check(params_path: str, out: Path) -> int:
    """Verify the record against ``params_path``, then write ``out``/ (atomically, as one folder):
    calibration.csv (parameters: bounds, before, after, source), calibration_targets.csv (re-measured on
    fresh seeds) and fig_calibration.{png,svg,csv} (the trace)."""
    from forceest.report.figures import fig_calibration

    params = load_params(params_path)
    record = world.calibration_record()
    problems = verify(params, record)
    if problems:
        raise CalibrationError("; ".join(problems))
    targets = remeasure(params, record, params.sim.calibration_seeds)
    trace = pd.DataFrame(record["trace"], columns=["trial", "objective"])
    trace["best_so_far"] = trace["objective"].cummin()
    with atomic_dir(out, replace=True) as tmp:
        write_csv(tmp / "calibration_targets.csv", targets)
        write_csv(tmp / "calibration.csv", parameter_table(record))
        fig_calibration(trace, tmp / "fig_calibration")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="python -m forceest.app.calibrate", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="search the calibrated parameters (minutes to an hour)")
    r.add_argument("--params", default="params.yaml")
    r.add_argument("--storage", default="params/calibration.journal",
                   help="Optuna journal file (on a shared file system for several machines) or database URL")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--trials", type=int, default=calibration.Budget.trials)
    j = sub.add_parser("join", help="more workers, on this machine, for the study `run` started elsewhere")
    j.add_argument("--params", default="params.yaml")
    j.add_argument("--storage", required=True, help="the storage `run` was given, as this machine reaches it")
    j.add_argument("--workers", type=int, default=2)
    j.add_argument("--trials", type=int, default=calibration.Budget.trials, help="the budget `run` was given")
    j.add_argument("--machine", type=int, required=True, help="this machine's number, 1, 2, … (0 is run's)")
    j.add_argument("--wait", type=float, default=600.0, help="seconds to wait for `run` to start the study")
    c = sub.add_parser("check", help="verify the committed calibration, re-measure its targets on fresh seeds")
    c.add_argument("--params", default="params.yaml")
    c.add_argument("--out", default="results/calibration")
    args = ap.parse_args(argv)
    try:
        if args.command == "join":
            n = join(args.params, args.storage, args.workers, calibration.Budget(trials=args.trials), args.machine,
                     args.wait)
            print(f"forceest calibrate join: {n} trial(s) completed here; the machine of `run` writes the record")
            return 0
        if args.command == "run":
            if "://" not in args.storage:  # a journal file's folder (a database URL is no path)
                Path(args.storage).parent.mkdir(parents=True, exist_ok=True)
            rec = run(args.params, args.storage, args.workers, calibration.Budget(trials=args.trials))
            for variant in sorted(Path(args.params).resolve().parent.glob("params/*.yaml")):
                write_params(str(variant), rec["after"])  # every committed variant runs the calibrated world
            print(f"objective {rec['objective_before']:.3f} -> {rec['objective_after']:.3f}; wrote {RESULT}")
            return 0
        return check(args.params, Path(args.out))
    except (CalibrationError, ValueError, OSError) as exc:
        print(visible(f"forceest calibrate {args.command}: error: {exc}"), file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
