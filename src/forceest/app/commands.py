"""Subcommands: simulate, ingest, train, estimate, evaluate — each parses its arguments and calls the core.

The parser is :func:`register`'s; argparse types, the readers of the flags' files and the checks: :mod:`cliargs`."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from forceest.app import cliargs
from forceest.base.errors import RecordingError, visible
from forceest.core.evaluation import estimate_warnings


def cmd_simulate(args) -> int:
    from forceest.base import io
    from forceest.data.schema import write_parquet
    from forceest.robots import PSM
    from forceest.sim import SimConfig, SimOptions, simulate

    out = io.check_out(args.out)
    robot = PSM.from_name(args.robot)
    config = SimConfig()
    options = SimOptions(gravity_feedforward=args.gravity_feedforward, pwm_ripple=not args.no_pwm_ripple)
    cliargs.check_duration(args.duration, options.servo_rate, cliargs.MIN_DURATION[args.kind])
    if args.contact_q is not None:
        if not robot.within_limits(np.array(args.contact_q)):
            raise ValueError(f"--contact-q: {args.contact_q} is outside the {args.robot} "
                             f"joint limits {robot.lower.tolist()} .. {robot.upper.tolist()}")
        config = dataclasses.replace(config, contact_q=args.contact_q)
    # a simulated row is ~90 float64 columns; Parquet rarely compresses noisy floats below half
    io.check_space(out, 0.5 * 90 * 8 * args.duration * options.servo_rate + 5e6)
    rec = simulate(robot, args.kind, args.duration, args.seed, options, config)
    try:
        write_parquet(rec, out)
    except OSError as exc:
        if not io.disk_full(exc):
            raise
        raise RecordingError(out, "out", "room on its device to write the recording (the disk filled while "
                             "writing; nothing was left behind)") from None
    print(visible(f"wrote {out} ({len(rec.frame)} rows at {rec.rate_hz:g} Hz, {args.robot}, {args.kind})"))
    return 0


#: --kind of ingest: free space (training), contact (F/T sensor), payload (a known or reference load)
KIND_CHOICES = ("freespace", "contact", "payload", "transient", "pid_step")


def _check_ingest(args) -> Path:
    """The ingest arguments that go together, before anything is read; the output path."""
    from forceest.base import io

    missing = [flag for flag, v in (("--format", args.format), ("--robot", args.robot), ("--in", args.input),
                                    ("--out", args.out)) if not v]
    if missing:
        raise ValueError(f"{missing[0]}: required (missing: {', '.join(missing)}; or --mapping-template)")
    csv_only = [flag for flag, v in (("--no-header", args.no_header), ("--rate", args.rate),
                                     ("--delimiter", args.delimiter), ("--mapping", args.mapping)) if v]
    if csv_only and args.format != "csv":
        raise ValueError(f"{csv_only[0]}: only for --format csv (this is --format {args.format})")
    if args.no_header and not args.mapping:
        raise ValueError("--no-header: needs --mapping with 0-based column indices (see --mapping-template)")
    if args.topic and args.format != "rosbag":
        raise ValueError(f"--topic: only for --format rosbag (this is --format {args.format})")
    if args.sensor_to_base and args.format == "parquet":
        raise ValueError("--sensor-to-base: not for --format parquet (a forceest Parquet carries its own "
                         "meta.sensor_to_base); only for csv, authors-csv and rosbag")
    for i in args.input:
        cliargs.check_input(i, "--in")
    cliargs.check_input(args.out, "--out")
    cliargs.check_outputs([("--out", args.out)], [*(("--in", i) for i in args.input), ("--mapping", args.mapping)])
    return io.check_out(args.out)


def cmd_ingest(args) -> int:
    from forceest.data.readers import mapping_template, read_any
    from forceest.data.schema import write_parquet

    if args.mapping_template:
        print(mapping_template(), end="")
        return 0
    out = _check_ingest(args)
    inputs = args.input if len(args.input) > 1 else args.input[0]
    with cliargs.blaming_mapping(args.mapping):  # a fault of the mapping names the --mapping file, not the CSV
        rec = read_any(inputs, args.format, robot=args.robot, mapping=cliargs.mapping(args.mapping),
                       topics=cliargs.topics(args.topic), sensor_to_base=cliargs.transform(args.sensor_to_base),
                       header=not args.no_header, rate_hz=args.rate, delimiter=args.delimiter or ",")
    if args.format == "parquet" and rec.robot != args.robot:
        raise ValueError(f"--robot: {args.robot!r} but {args.input[0]} was recorded on {rec.robot!r}")
    if args.kind:
        rec.meta["kind"] = args.kind
    cliargs.check_recording(rec, ", ".join(map(str, args.input)), "ingest")
    write_parquet(rec, out)
    n_ep = rec.frame["episode"].nunique()
    print(visible(f"wrote {out}: {len(rec.frame)} rows at {rec.rate_hz:g} Hz, {n_ep} episode{'s' * (n_ep > 1)} "
                  f"from {len(args.input)} file{'s' * (len(args.input) > 1)} ({args.format})"))
    return 0


def _rmse_table(summary: dict) -> str:
    rows = [(m, v["test_torque_rmse"]) for m, v in summary.items()
            if isinstance(v, dict) and "test_torque_rmse" in v]
    if not rows:
        return ""
    head = "| method | " + " | ".join(f"joint {j}" for j in range(1, 7)) + " |"
    lines = ["held-out free-space torque RMSE per joint [N·m; joint 3 N]:", head, "|---" * 7 + "|"]
    lines += [f"| {m} | " + " | ".join(f"{x:.4f}" for x in r) + " |" for m, r in rows]
    return "\n".join(lines)


def _check_model_out(out: Path, force: bool) -> None:
    """A model goes into a new or empty folder, or replaces a model (never other files) with --force."""
    from forceest.base import io

    if out.exists() and not out.is_dir():
        raise RecordingError(out, "out", "a folder for the model (this is a file)")
    if out.is_dir() and any(out.iterdir()):
        from forceest.estimators.store import MANIFEST

        if not (out / MANIFEST).is_file():
            raise RecordingError(out, "out", "an empty or new folder, or a model folder to replace with --force "
                                 "(this one holds files and no manifest.json: not a model, so it is left alone)")
        if not force:
            raise RecordingError(out, "out", "an empty or new folder (it holds a model; pass --force to replace it)")
    io.check_out_dir(out)  # fail now, before training, when the folder cannot be written


def _read_freespace(paths: list[str], robot: str, rate: float) -> list:
    """The --freespace recordings, each once, of ``robot``, at ``rate`` or faster, none a contact recording."""
    from forceest.data.schema import read_parquet

    cliargs.distinct_files(paths, "--freespace")
    recs = []
    for path in paths:
        rec = read_parquet(path)
        if rec.robot != robot:
            raise ValueError(f"--robot: {robot!r} but {path} was recorded on {rec.robot!r}")
        if rec.rate_hz < rate - 1e-9:
            raise RecordingError(path, "rate_hz", f"at least data.rate_hz = {rate:g} Hz, the estimators' rate (this is "
                                 f"{rec.rate_hz:g} Hz: set a lower data.rate_hz in --params)")
        if rec.meta.get("kind") == "contact":
            raise RecordingError(path, "meta.kind", "a free-space recording (this one is a contact recording: "
                                 "the contact force would be learnt as free-space torque)")
        cliargs.check_recording(rec, path, "train")
        recs.append(rec)
    return recs


def cmd_train(args) -> int:
    from forceest.core.estimation import fit_estimators
    from forceest.data import preprocess
    from forceest.data.readers import concat_episodes

    params = cliargs.params(args.params)
    params.lstm = params.lstm if args.epochs is None else dataclasses.replace(params.lstm, epochs=args.epochs)
    out = Path(args.out)
    cliargs.check_outputs([("--out", out)], [*(("--freespace", f) for f in args.freespace), ("--params", args.params)])
    _check_model_out(out, args.force)
    from forceest.base import io

    io.check_space(out, 50e6)  # a default model folder is ~10 MB (the vector-search table and six networks)
    recs = _read_freespace(args.freespace, args.robot, params.data.rate_hz)
    rec = preprocess.resample(concat_episodes(recs, list(args.freespace)), params.data.rate_hz)
    if len(rec.frame) < 3 * params.data.window:
        raise RecordingError(", ".join(map(str, args.freespace)), "t", f"at least 3 × data.window = "
                             f"{3 * params.data.window} samples at {params.data.rate_hz:g} Hz to split train/val/test "
                             f"(got {len(rec.frame)}); record longer or lower data.window in --params")
    parts = preprocess.split(rec, params.data.split_fractions, params.data.window)
    from forceest.data.plausible import check_splits

    check_splits(parts, params.data.window, ", ".join(map(str, args.freespace)))
    summary = fit_estimators(params, parts.train, parts.val, out, parts.test, progress=not args.quiet,
                             replace=bool(args.force))
    summary.pop("fit_seconds")
    table = _rmse_table(summary)
    print(json.dumps(summary, indent=2))
    if table:
        print(visible(table, keep="\n"))
    print(visible(f"wrote {out} (manifest.json: robot {rec.robot}, {rec.rate_hz:g} Hz, {len(args.freespace)} "
                  f"file(s), {rec.frame['episode'].nunique()} episode(s))"))
    return 0


def _recording_for(path: str, rate: float, k: int, flag: str):
    """The --recording on the model's clock (≥ its rate, resampled to it); the SMA's k (--k or filter.k) within it."""
    from forceest.data import preprocess
    from forceest.data.schema import read_parquet

    rec = read_parquet(path)
    cliargs.check_recording(rec, path, "estimate")
    if rec.rate_hz < rate - 1e-9:
        raise ValueError(f"--recording: field 'rate_hz': expected ≥ {rate:g} Hz (the model's rate), "
                         f"got {rec.rate_hz:g} Hz")
    rec = preprocess.resample(rec, rate)
    longest = int(rec.frame.groupby("episode").size().max())
    if k > longest:
        raise ValueError(f"{flag}: expected at most the longest episode, {longest} samples at {rate:g} Hz "
                         f"(got {k}: {k / rate:g} s of delay)")
    return rec


def _with_torques(frame, meta: dict, rec, ests: dict):
    """The frame with tau1..6, and {method}_tau_hat{j} (τ̂) and {method}_tau_res{j} (τ − τ̂) of every method."""
    import pandas as pd

    from forceest.data import schema

    tau = rec.array(schema.TAU)
    cols = {c: tau[:, j] for j, c in enumerate(schema.TAU)}
    for name in meta["methods"]:
        est = ests.get(name)
        if est is None:  # the oracle added for simulated recordings
            from forceest.estimators import Oracle

            est = Oracle().fit(rec)
        hat = est.predict_torque(rec)
        for j in range(6):
            cols[f"{name}_tau_hat{j + 1}"] = hat[:, j]
            cols[f"{name}_tau_res{j + 1}"] = tau[:, j] - hat[:, j]
    meta["torques"] = True
    return pd.concat([frame, pd.DataFrame(cols, index=frame.index)], axis=1)  # at once: no fragmented frame


def cmd_estimate(args) -> int:

    from forceest.base import io
    from forceest.core.estimation import estimate_forces, filter_frame, load_estimators
    from forceest.data import schema
    from forceest.estimators.store import read_manifest

    params = cliargs.params(args.params)
    for flag, path in (("--model", args.model), ("--recording", args.recording), ("--out", args.out)):
        cliargs.check_input(path, flag)
    methods = cliargs.method_list(args.methods)
    ins = [("--recording", args.recording), ("--params", args.params)]
    cliargs.check_outputs([("--out", args.out)], ins, folders=[("--model", args.model)])
    out, model = io.check_out(args.out), Path(args.model)
    man = read_manifest(model)
    rate = float(man["rate_hz"])
    k, flag = (args.k, "--k") if args.k is not None else (params.filter.k, f"{args.params or 'default'}: filter.k")
    rec = _recording_for(args.recording, rate, k, flag)  # one rule for k, whichever gave it
    ests = load_estimators(model, robot=rec.robot, rate_hz=rec.rate_hz, methods=methods)
    frame, meta = estimate_forces(params, rec, ests)
    frame, meta = filter_frame(frame, meta, k)
    for c in schema.Q:  # the trajectory: what `evaluate --mode reference` aligns two runs on
        frame[c] = rec.frame[c].to_numpy()
    if args.torques:
        frame = _with_torques(frame, meta, rec, ests)
    warnings = estimate_warnings(man, rec, ests) + list(man.get("warnings", []))
    for line in warnings:
        cliargs.warn(f"forceest estimate: warning: {line}")
    meta.update(warnings=warnings, model=str(model), recording=str(args.recording),
                source=rec.meta.get("source"), kind=rec.meta.get("kind"))
    io.write_frame(out, frame, meta)
    print(visible(f"wrote {out}: {len(frame)} samples, methods {meta['methods']}, frame {meta['frame']}"
                  f"{', τ̂ and residuals per joint' if args.torques else ''}"))
    return 0


def cmd_evaluate(args) -> int:
    from forceest.base import io
    from forceest.core import evaluation
    for flag, path in (("--estimates", args.estimates), ("--reference", args.reference), ("--out", args.out)):
        if path:
            cliargs.check_input(path, flag)
    written = cliargs.eval_paths(args.estimates, args.mode or "sensor", args.out)
    cliargs.check_outputs([("--out" if args.out else "the results beside --estimates", p) for p in written],
                          [("--estimates", args.estimates), ("--reference", args.reference)])
    for path in written:
        io.check_out(path)  # before anything is written: a bad --out leaves nothing behind
    frame, meta = io.read_frame(args.estimates)
    evaluation.check_estimates(frame, meta, args.estimates)
    mode = args.mode or evaluation.default_mode(frame, args.estimates)
    cliargs.check_mode_arguments(args, mode)
    result, table = evaluation.evaluate(frame, meta, mode, args.estimates, reference=args.reference,
                                        max_lag_s=args.max_lag, known_force=args.known_force)
    csv_path, json_path = cliargs.eval_paths(args.estimates, mode, args.out)
    text = json.dumps(result, indent=2, sort_keys=True, default=float)
    with io.atomic(csv_path) as tcsv, io.atomic(json_path) as tjson:  # both or neither: a full disk leaves no half
        table.to_csv(tcsv, index=False)
        Path(tjson).write_text(text + "\n")
    print(text)  # JSON: ensure_ascii already writes every control character as an escape
    print(visible(evaluation.markdown(table), keep="\n"))
    print(visible(f"wrote {csv_path} and {json_path}"))
    return 0


# --- the parser ----------------------------------------------------------------------------------

def _add_simulate(sub) -> None:
    from forceest.robots import ROBOTS
    from forceest.sim import KINDS

    p = sub.add_parser("simulate", help="record a simulated dataset or experiment (Parquet)")
    p.add_argument("--robot", required=True, choices=ROBOTS, help="which arm")
    p.add_argument("--kind", required=True, choices=KINDS, help="a free-space or contact dataset, or an experiment")
    p.add_argument("--duration", required=True, type=cliargs.seconds, help="seconds")
    p.add_argument("--seed", type=cliargs.seed, default=0, help="random seed, a whole number ≥ 0")
    p.add_argument("--out", required=True, help="output .parquet file")
    p.add_argument("--contact-q", type=cliargs.six_numbers, default=None,
                   help="configuration where the shaft is mounted (contact kind)")
    p.add_argument("--gravity-feedforward", action="store_true", help="ablation switch")
    p.add_argument("--no-pwm-ripple", action="store_true", help="ablation switch")
    p.set_defaults(func=cmd_simulate)


def _add_ingest(sub) -> None:
    from forceest.data.readers import FORMATS, canonical_help
    from forceest.robots import ROBOTS

    epilog = ("canonical names (csv --mapping: canonical name → your column name, or its 0-based index with "
              f"--no-header): {canonical_help()}. `--mapping-template` prints a mapping to fill in.")
    p = sub.add_parser("ingest", help="convert a recording (CSV, authors' CSV, rosbag) to canonical Parquet",
                       description="Convert one or more recordings of one arm to canonical Parquet; several "
                       "--in files become the episodes of one recording.", epilog=epilog)
    p.add_argument("--format", choices=FORMATS, help="how the input is written (below: Formats)")
    p.add_argument("--robot", choices=ROBOTS, help="which arm recorded it (its limits check the values)")
    p.add_argument("--in", dest="input", nargs="+", action="extend", metavar="FILE",
                   help="file(s) to read (a folder for authors-csv and ROS 2 bags); several become episodes")
    p.add_argument("--out", help="output .parquet")
    p.add_argument("--kind", default=None, choices=KIND_CHOICES, help="what the recording is (metadata; "
                   "train refuses contact recordings)")
    p.add_argument("--mapping", default=None, help="YAML: canonical column → CSV column (csv format)")
    p.add_argument("--mapping-template", action="store_true", help="print a mapping with every canonical name "
                   "and its unit, and exit")
    p.add_argument("--no-header", action="store_true", help="csv: the file has no header row; the mapping's "
                   "values are 0-based column indices")
    p.add_argument("--rate", type=cliargs.rate, default=None, help="csv: sampling rate [Hz] (required without a time "
                   "column)")
    p.add_argument("--delimiter", type=cliargs.delimiter, default=None, help="csv: field separator (default ','; "
                   "tab, space, semicolon)")
    p.add_argument("--topic", action="append", help="KEY=/topic (joints, jacobian, wrench) for rosbag")
    p.add_argument("--sensor-to-base", default=None, help="4×4 transform file (CSV or JSON)")
    p.set_defaults(func=cmd_ingest)


def _add_train(sub) -> None:
    from forceest.robots import ROBOTS

    p = sub.add_parser("train", help="fit every estimator (the paper's four and ours) on free-space recordings")
    p.add_argument("--robot", required=True, choices=ROBOTS, help="which arm recorded the free space")
    p.add_argument("--freespace", required=True, nargs="+", action="extend", metavar="FILE",
                   help="canonical free-space .parquet file(s); each one or more episodes")
    p.add_argument("--out", required=True, help="model folder")
    p.add_argument("--params", default=None, help="params.yaml (defaults when omitted)")
    p.add_argument("--epochs", type=cliargs.epochs, default=None, help="LSTM epochs (default lstm.epochs)")
    p.add_argument("--force", action="store_true", help="replace a non-empty --out folder")
    p.add_argument("--quiet", action="store_true", help="no progress lines while fitting")
    p.set_defaults(func=cmd_train)


def _add_estimate(sub) -> None:
    p = sub.add_parser("estimate", help="tip forces of every estimator on a recording")
    p.add_argument("--model", required=True, help="model folder written by train")
    p.add_argument("--recording", required=True, help="canonical .parquet recording (ingest's output)")
    p.add_argument("--out", required=True, help="output .parquet")
    p.add_argument("--params", default=None, help="params.yaml (defaults when omitted)")
    p.add_argument("--k", type=cliargs.window_k, default=None, help="SMA window (default filter.k)")
    p.add_argument("--methods", default=None, help="comma-separated subset of the model's methods "
                   "(default: all; a model without the paper's four is refused unless a subset is named)")
    p.add_argument("--torques", action="store_true", help="also write τ̂ of every method per joint and the "
                   "residual τ − τ̂ (for `evaluate --mode torque`)")
    p.set_defaults(func=cmd_estimate)


def _add_evaluate(sub) -> None:
    from forceest.core.evaluation import MODES

    p = sub.add_parser("evaluate", help="RMSE of an estimate file: against its F/T sensor, the measured torque, "
                       "an unloaded reference run or a known load")
    p.add_argument("--estimates", required=True, help="estimate's output .parquet")
    p.add_argument("--mode", choices=MODES, default=None, help="sensor (default when the estimates carry an F/T "
                   "sensor), torque (τ̂ vs measured τ on free space; needs estimate --torques), reference "
                   "(minus an unloaded run of the same trajectory), known (a constant load)")
    p.add_argument("--reference", default=None, help="reference mode: estimates of the unloaded run")
    p.add_argument("--max-lag", type=cliargs.max_lag, default=2.0, help="reference mode: largest time shift searched "
                   "when aligning the two runs [s], at most 30")
    p.add_argument("--known-force", type=cliargs.force3, default=None, help="known mode: FX,FY,FZ [N], base frame")
    p.add_argument("--out", default=None, help="FILE.json: write the JSON here and the table beside it as "
                   "FILE.csv (default: beside the estimates, {stem}.eval_{mode}.json and .csv)")
    p.set_defaults(func=cmd_evaluate)


def register(sub) -> None:
    """Add every subcommand to an argparse sub-parser collection."""
    for add in (_add_simulate, _add_ingest, _add_train, _add_estimate, _add_evaluate):
        add(sub)
