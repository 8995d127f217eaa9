"""Subcommands of the estimation core: ingest, train, estimate, evaluate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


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

    from forceest.cli import _out_path
    from forceest.data.readers import read_any
    from forceest.data.schema import write_parquet

    out = _out_path(args.out)
    mapping = None
    if args.mapping:
        mp = Path(args.mapping)
        if not mp.is_file():
            raise FileNotFoundError(f"{mp}: expected a YAML mapping canonical column → your column")
        mapping = yaml.safe_load(mp.read_text()) or {}
        if not isinstance(mapping, dict):
            raise ValueError(f"{mp}: field 'mapping': expected a mapping of column names")
    rec = read_any(args.input, args.format, robot=args.robot, mapping=mapping, topics=_topics(args.topic),
                   sensor_to_base=_transform(args.sensor_to_base))
    if args.kind:
        rec.meta["kind"] = args.kind
    write_parquet(rec, out)
    print(f"wrote {out}: {len(rec.frame)} rows at {rec.rate_hz:g} Hz from {args.input} ({args.format})")
    return 0


def cmd_train(args) -> int:
    from forceest.data import preprocess as P
    from forceest.data.schema import read_parquet
    from forceest.pipeline import fit_estimators, split_fractions

    params = _params(args.params)
    rec = read_parquet(args.freespace)
    if rec.robot != args.robot:
        raise ValueError(f"--robot: {args.robot!r} but {args.freespace} was recorded on {rec.robot!r}")
    out = Path(args.out)
    if out.exists() and any(out.iterdir()) and not args.force:
        raise ValueError(f"--out: {out} exists and is not empty (pass --force to overwrite)")
    rec = P.resample(rec, params.data.rate_hz)
    parts = P.split(rec, split_fractions(params), params.data.window)
    summary = fit_estimators(params, parts.train, parts.val, out, progress=not args.quiet)
    (out / "prepare.json").write_text(json.dumps({"rate_hz": params.data.rate_hz, "robot": rec.robot,
                                                  "source": rec.meta.get("source")}, indent=2))
    print(json.dumps(summary, indent=2))
    return 0


def cmd_estimate(args) -> int:
    from forceest import io
    from forceest.cli import _out_path
    from forceest.data import preprocess as P
    from forceest.data.schema import read_parquet
    from forceest.pipeline import estimate_forces, filter_frame, load_estimators

    params = _params(args.params)
    out = _out_path(args.out)
    model = Path(args.model)
    if not model.is_dir():
        raise FileNotFoundError(f"--model: {model} is not a folder written by `forceest train`")
    prep = json.loads((model / "prepare.json").read_text()) if (model / "prepare.json").is_file() else {}
    rec = read_parquet(args.recording)
    if prep.get("robot") and prep["robot"] != rec.robot:
        raise ValueError(f"--recording: recorded on {rec.robot!r}, the model is for {prep['robot']!r}")
    rate = prep.get("rate_hz", params.data.rate_hz)
    if rec.rate_hz < rate - 1e-9:
        raise ValueError(f"--recording: field 'rate_hz': expected ≥ {rate:g} Hz (the model's rate), "
                         f"got {rec.rate_hz:g} Hz")
    rec = P.resample(rec, rate)
    frame, meta = estimate_forces(params, rec, load_estimators(model))
    frame, meta = filter_frame(frame, meta, args.k or params.filter.k)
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
    from forceest.data.readers import FORMATS
    from forceest.robots import ROBOTS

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
    p.add_argument("--force", action="store_true")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("estimate", help="tip forces of every estimator on a recording")
    p.add_argument("--model", required=True)
    p.add_argument("--recording", required=True)
    p.add_argument("--out", required=True, help="output .parquet")
    p.add_argument("--params", default=None)
    p.add_argument("--k", type=int, default=None, help="SMA window (default filter.k)")
    p.set_defaults(func=cmd_estimate)

    p = sub.add_parser("evaluate", help="Table II-style RMSE of an estimate file against its F/T sensor")
    p.add_argument("--estimates", required=True)
    p.add_argument("--out", default=None, help="write the JSON here too")
    p.set_defaults(func=cmd_evaluate)
