"""Subcommands: simulate, ingest, train, estimate, evaluate (the parser is in :mod:`forceest.cli`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from forceest.errors import RecordingError

#: memory one simulated servo sample costs: the peak RSS of `forceest simulate` grows ≈ 1.8 kB per sample
#: for the contact kind (1.8 MB per second at 1 kHz; free space ≈ 0.7 kB), measured with /usr/bin/time
SIM_BYTES_PER_SAMPLE = 2000


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not np.isfinite(value) or not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}")
    return value


def _six(text: str) -> tuple[float, ...]:
    parts = text.replace(",", " ").split()
    try:
        values = tuple(float(x) for x in parts)
    except ValueError:
        values = ()
    if len(values) != 6 or not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"expected six finite numbers (q1..q6), got {text!r}")
    return values


def available_memory() -> int:
    """Bytes of memory available now (MemAvailable), or the physical memory where that is unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    import os

    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_duration(duration: float, rate_hz: float, minimum_s: float) -> None:
    """A simulated duration must hold a few samples and fit in memory; checked before allocating."""
    if duration < minimum_s:
        raise ValueError(f"--duration: expected at least {minimum_s:g} s for this kind, got {duration:g} s")
    need = duration * rate_hz * SIM_BYTES_PER_SAMPLE
    have = available_memory()
    if need > 0.8 * have:
        raise ValueError(f"--duration: {duration:g} s needs about {need / 2**30:,.1f} GiB; expected at most "
                         f"{0.8 * have / (rate_hz * SIM_BYTES_PER_SAMPLE):,.0f} s "
                         f"(80 % of the {have / 2**30:.1f} GiB available)")


#: the shortest duration each simulated kind is defined for [s]
MIN_DURATION = {"freespace": 1.0, "contact": 1.0, "transient": 0.05, "pid_step": 0.05}


def cmd_simulate(args) -> int:
    from dataclasses import replace

    from forceest import io
    from forceest.data.schema import write_parquet
    from forceest.robots import PSM
    from forceest.sim import SimConfig, SimOptions, simulate

    out = io.check_out(args.out)
    robot = PSM.from_name(args.robot)
    config = SimConfig()
    options = SimOptions(gravity_feedforward=args.gravity_feedforward, pwm_ripple=not args.no_pwm_ripple)
    check_duration(args.duration, options.servo_rate, MIN_DURATION[args.kind])
    if args.contact_q is not None:
        if not robot.within_limits(np.array(args.contact_q)):
            raise ValueError(f"--contact-q: {args.contact_q} is outside the {args.robot} "
                             f"joint limits {robot.lower.tolist()} .. {robot.upper.tolist()}")
        config = replace(config, contact_q=args.contact_q)
    rec = simulate(robot, args.kind, args.duration, args.seed, options, config)
    write_parquet(rec, out)
    print(f"wrote {out} ({len(rec.frame)} rows at {rec.rate_hz:g} Hz, {args.robot}, {args.kind})")
    return 0


def _params(path: str | None):
    from forceest.config import Params, load_params

    return load_params(path) if path else Params()


def _topics(items: list[str] | None) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--topic: expected KEY=/topic/name with KEY in joints, jacobian, wrench; got {item!r}")
        key, name = item.split("=", 1)
        if key not in ("joints", "jacobian", "wrench"):
            raise ValueError(f"--topic: unknown stream {key!r}; expected joints, jacobian or wrench")
        out[key] = name or None
    return out


def _transform(path: str | None):
    if path is None:
        return None
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: expected a sensor-to-base transform file (4×4, CSV or JSON)")
    text = p.read_text()
    try:
        arr = np.asarray(json.loads(text), dtype=float)
    except (json.JSONDecodeError, ValueError):
        arr = np.loadtxt(p, delimiter=",")
    if arr.shape != (4, 4):
        raise ValueError(f"{p}: field 'sensor_to_base': expected a 4×4 transform, got shape {arr.shape}")
    return arr


def cmd_ingest(args) -> int:
    import yaml

    from forceest import io
    from forceest.data.readers import read_any
    from forceest.data.schema import write_parquet

    out = io.check_out(args.out)
    mapping = None
    if args.mapping:
        mp = Path(args.mapping)
        if not mp.is_file():
            raise RecordingError(mp, "mapping", "a YAML file: canonical column → your column (not found)")
        try:
            mapping = yaml.safe_load(mp.read_text()) or {}
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            first = " ".join(str(exc).split())[:160]
            raise RecordingError(mp, "mapping", f"valid YAML ({first})") from None
        if not isinstance(mapping, dict) or not all(isinstance(v, (str, int)) for v in mapping.values()):
            raise RecordingError(mp, "mapping", "a mapping canonical column → your column name")
    rec = read_any(args.input, args.format, robot=args.robot, mapping=mapping, topics=_topics(args.topic),
                   sensor_to_base=_transform(args.sensor_to_base))
    if args.kind:
        rec.meta["kind"] = args.kind
    write_parquet(rec, out)
    print(f"wrote {out}: {len(rec.frame)} rows at {rec.rate_hz:g} Hz from {args.input} ({args.format})")
    return 0


def cmd_train(args) -> int:
    from forceest import io
    from forceest.data import preprocess as P
    from forceest.data.schema import read_parquet
    from forceest.pipeline import fit_estimators, split_fractions

    params = _params(args.params)
    if args.epochs is not None:
        from dataclasses import replace

        params.lstm = replace(params.lstm, epochs=args.epochs)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise RecordingError(out, "out", "a folder for the model (this is a file)")
    if out.is_dir() and any(out.iterdir()) and not args.force:
        raise RecordingError(out, "out", "an empty or new folder (it holds files; pass --force to replace it)")
    io.check_out_dir(out)  # fail now, before training, when the folder cannot be written
    rec = read_parquet(args.freespace)
    if rec.robot != args.robot:
        raise ValueError(f"--robot: {args.robot!r} but {args.freespace} was recorded on {rec.robot!r}")
    rec = P.resample(rec, params.data.rate_hz)
    parts = P.split(rec, split_fractions(params), params.data.window)
    summary = fit_estimators(params, parts.train, parts.val, out, parts.test, progress=not args.quiet)
    summary.pop("fit_seconds")
    print(json.dumps(summary, indent=2))
    print(f"wrote {out} (manifest.json: robot {rec.robot}, {rec.rate_hz:g} Hz)")
    return 0


def cmd_estimate(args) -> int:
    from forceest import io
    from forceest.data import preprocess as P
    from forceest.data.schema import read_parquet
    from forceest.estimators.store import read_manifest
    from forceest.pipeline import estimate_forces, filter_frame, load_estimators

    params = _params(args.params)
    out = io.check_out(args.out)
    model = Path(args.model)
    man = read_manifest(model)
    rec = read_parquet(args.recording)
    rate = float(man["rate_hz"])
    if rec.rate_hz < rate - 1e-9:
        raise ValueError(f"--recording: field 'rate_hz': expected ≥ {rate:g} Hz (the model's rate), "
                         f"got {rec.rate_hz:g} Hz")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()] if args.methods else None
    rec = P.resample(rec, rate)
    ests = load_estimators(model, robot=rec.robot, rate_hz=rec.rate_hz, methods=methods)
    frame, meta = estimate_forces(params, rec, ests)
    frame, meta = filter_frame(frame, meta, args.k if args.k is not None else params.filter.k)
    io.write_frame(out, frame, meta)
    print(f"wrote {out}: {len(frame)} samples, methods {meta['methods']}, frame {meta['frame']}")
    return 0


def cmd_evaluate(args) -> int:
    from forceest import io
    from forceest.metrics import AXES, force_range, rmse

    frame, meta = io.read_frame(args.estimates)
    truth_cols = [f"truth_{a}" for a in AXES]
    if not all(c in frame.columns for c in truth_cols):
        raise ValueError(f"{args.estimates}: field 'truth_Fx': expected F/T sensor ground truth "
                         "(the recording had no Fx..Tz columns)")
    truth = frame[truth_cols].to_numpy()
    rng = force_range(truth)
    result = {"robot": meta.get("robot"), "frame": meta.get("frame"), "range": dict(zip(AXES, rng.tolist(),
                                                                                          strict=True))}
    for m in meta["methods"]:
        for suffix in ("", "_sma"):
            col = f"{m}{suffix}"
            if f"{col}_Fx" in frame.columns:
                e = rmse(frame[[f"{col}_{a}" for a in AXES]].to_numpy(), truth)
                result[col] = {**dict(zip(AXES, e.tolist(), strict=True)), "ave": float(e.mean()),
                               "pct_of_range": float(100 * e.mean() / rng.mean())}
    text = json.dumps(result, indent=2, sort_keys=True)
    if args.out:
        io.write_text(args.out, text + "\n")
    print(text)
    return 0


def register(sub) -> None:
    """Add every subcommand to an argparse sub-parser collection."""
    from forceest.data.readers import FORMATS
    from forceest.robots import ROBOTS
    from forceest.sim import KINDS

    p = sub.add_parser("simulate", help="record a simulated dataset or experiment (Parquet)")
    p.add_argument("--robot", required=True, choices=ROBOTS)
    p.add_argument("--kind", required=True, choices=KINDS)
    p.add_argument("--duration", required=True, type=_positive, help="seconds")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="output .parquet file")
    p.add_argument("--contact-q", type=_six, default=None,
                   help="configuration where the shaft is mounted (contact kind)")
    p.add_argument("--gravity-feedforward", action="store_true", help="ablation switch")
    p.add_argument("--no-pwm-ripple", action="store_true", help="ablation switch")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("ingest", help="convert a recording (CSV, authors' CSV, rosbag) to canonical Parquet")
    p.add_argument("--format", required=True, choices=FORMATS)
    p.add_argument("--robot", required=True, choices=ROBOTS)
    p.add_argument("--in", dest="input", required=True, help="file or folder to read")
    p.add_argument("--out", required=True, help="output .parquet")
    p.add_argument("--kind", default=None, help="freespace or contact (metadata)")
    p.add_argument("--mapping", default=None, help="YAML: canonical column → CSV column (csv format)")
    p.add_argument("--topic", action="append", help="KEY=/topic (joints, jacobian, wrench) for rosbag")
    p.add_argument("--sensor-to-base", default=None, help="4×4 transform file (CSV or JSON)")
    p.set_defaults(func=cmd_ingest)

    p = sub.add_parser("train", help="fit all four estimators on a free-space recording")
    p.add_argument("--robot", required=True, choices=ROBOTS)
    p.add_argument("--freespace", required=True, help="canonical free-space .parquet")
    p.add_argument("--out", required=True, help="model folder")
    p.add_argument("--params", default=None, help="params.yaml (defaults when omitted)")
    p.add_argument("--epochs", type=_positive_int, default=None, help="LSTM epochs (default lstm.epochs)")
    p.add_argument("--force", action="store_true", help="replace a non-empty --out folder")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("estimate", help="tip forces of every estimator on a recording")
    p.add_argument("--model", required=True)
    p.add_argument("--recording", required=True)
    p.add_argument("--out", required=True, help="output .parquet")
    p.add_argument("--params", default=None)
    p.add_argument("--k", type=_positive_int, default=None, help="SMA window (default filter.k)")
    p.add_argument("--methods", default=None, help="comma-separated subset of the model's methods "
                   "(default: all; a model without the paper's four is refused unless a subset is named)")
    p.set_defaults(func=cmd_estimate)

    p = sub.add_parser("evaluate", help="Table II-style RMSE of an estimate file against its F/T sensor")
    p.add_argument("--estimates", required=True)
    p.add_argument("--out", default=None, help="write the JSON here too")
    p.set_defaults(func=cmd_evaluate)
