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


def _positive_number(what: str, upper: float = np.inf):
    """An argparse type: a finite number in (0, upper], the message naming ``what`` it is."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not np.isfinite(value) or not 0 < value <= upper:
            bound = f" (≤ {upper:g})" if np.isfinite(upper) else ""
            raise argparse.ArgumentTypeError(f"expected a positive {what.removeprefix('a ')}{bound}, got {text!r}")
        return value

    return parse


_positive = _positive_number("a number of seconds")
_rate = _positive_number("a sampling rate in Hz", upper=100_000)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}")
    return value


def _numbers(count: int, what: str):
    """An argparse type: ``count`` finite numbers separated by commas or spaces, else one clear line."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(x) for x in text.replace(",", " ").split())
        except ValueError:
            values = ()
        if len(values) != count or not np.isfinite(values).all():
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return values

    return parse


_six = _numbers(6, "six finite numbers (q1..q6)")
_force3 = _numbers(3, "three numbers FX,FY,FZ [N]")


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


def _mapping(path: str | None) -> dict | None:
    import yaml

    if not path:
        return None
    mp = Path(path)
    if not mp.is_file():
        raise RecordingError(mp, "mapping", "a YAML file: canonical column → your column (not found)")
    try:
        mapping = yaml.safe_load(mp.read_text()) or {}
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        first = " ".join(str(exc).split())[:160]
        raise RecordingError(mp, "mapping", f"valid YAML ({first})") from None
    if not isinstance(mapping, dict):
        raise RecordingError(mp, "mapping", "a mapping canonical column → your column name or 0-based index")
    for key, value in mapping.items():
        if value is not None and (isinstance(value, bool) or not isinstance(value, (str, int))):
            raise RecordingError(mp, f"mapping.{key}", f"a column name or a 0-based column index (got {value!r})")
    used: dict = {}
    for key, value in mapping.items():
        if value is not None and value in used:
            raise RecordingError(mp, f"mapping.{key}", f"a column of its own (column {value!r} is already "
                                 f"mapped to {used[value]!r})")
        used[value] = key
    return mapping


def _delimiter(text: str) -> str:
    named = {"tab": "\t", "\\t": "\t", "comma": ",", "space": " ", "semicolon": ";"}
    value = named.get(text, text)
    if len(value) != 1:
        raise argparse.ArgumentTypeError(f"expected one character (or tab, comma, space, semicolon), got {text!r}")
    return value


def cmd_ingest(args) -> int:
    from forceest import io
    from forceest.data.readers import mapping_template, read_any
    from forceest.data.schema import write_parquet

    if args.mapping_template:
        print(mapping_template(), end="")
        return 0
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
    out = io.check_out(args.out)
    if any(Path(i).resolve() == out.resolve() for i in args.input):
        raise ValueError(f"--out: {out} is also an --in file (write the Parquet elsewhere)")
    inputs = args.input if len(args.input) > 1 else args.input[0]
    rec = read_any(inputs, args.format, robot=args.robot, mapping=_mapping(args.mapping), topics=_topics(args.topic),
                   sensor_to_base=_transform(args.sensor_to_base), header=not args.no_header, rate_hz=args.rate,
                   delimiter=args.delimiter or ",")
    if args.format == "parquet" and rec.robot != args.robot:
        raise ValueError(f"--robot: {args.robot!r} but {args.input[0]} was recorded on {rec.robot!r}")
    if args.kind:
        rec.meta["kind"] = args.kind
    write_parquet(rec, out)
    n_ep = rec.frame["episode"].nunique()
    print(f"wrote {out}: {len(rec.frame)} rows at {rec.rate_hz:g} Hz, {n_ep} episode{'s' * (n_ep > 1)} from "
          f"{len(args.input)} file{'s' * (len(args.input) > 1)} ({args.format})")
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


def cmd_train(args) -> int:
    from forceest import io
    from forceest.data import preprocess as P
    from forceest.data.readers import concat_episodes
    from forceest.data.schema import read_parquet
    from forceest.pipeline import fit_estimators, split_fractions

    params = _params(args.params)
    if args.epochs is not None:
        from dataclasses import replace

        params.lstm = replace(params.lstm, epochs=args.epochs)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise RecordingError(out, "out", "a folder for the model (this is a file)")
    if out.is_dir() and any(out.iterdir()):
        from forceest.estimators.store import MANIFEST

        if not (out / MANIFEST).is_file():
            raise RecordingError(out, "out", "an empty or new folder, or a model folder to replace with --force "
                                 "(this one holds files and no manifest.json: not a model, so it is left alone)")
        if not args.force:
            raise RecordingError(out, "out", "an empty or new folder (it holds a model; pass --force to replace it)")
    io.check_out_dir(out)  # fail now, before training, when the folder cannot be written
    if len(set(args.freespace)) != len(args.freespace):
        dup = next(f for f in args.freespace if args.freespace.count(f) > 1)
        raise ValueError(f"--freespace: {dup} is given twice")
    recs = []
    for path in args.freespace:
        rec = read_parquet(path)
        if rec.robot != args.robot:
            raise ValueError(f"--robot: {args.robot!r} but {path} was recorded on {rec.robot!r}")
        if rec.meta.get("kind") == "contact":
            raise RecordingError(path, "meta.kind", "a free-space recording (this one is a contact recording: "
                                 "the contact force would be learnt as free-space torque)")
        recs.append(rec)
    rec = P.resample(concat_episodes(recs, list(args.freespace)), params.data.rate_hz)
    if len(rec.frame) < 3 * params.data.window:
        raise RecordingError(", ".join(map(str, args.freespace)), "t", f"at least 3 × data.window = "
                             f"{3 * params.data.window} samples at {params.data.rate_hz:g} Hz to split train/val/test "
                             f"(got {len(rec.frame)}); record longer or lower data.window in --params")
    parts = P.split(rec, split_fractions(params), params.data.window)
    summary = fit_estimators(params, parts.train, parts.val, out, parts.test, progress=not args.quiet)
    summary.pop("fit_seconds")
    table = _rmse_table(summary)
    print(json.dumps(summary, indent=2))
    if table:
        print(table)
    print(f"wrote {out} (manifest.json: robot {rec.robot}, {rec.rate_hz:g} Hz, {len(args.freespace)} file(s), "
          f"{rec.frame['episode'].nunique()} episode(s))")
    return 0


def estimate_warnings(man: dict, rec, ests: dict) -> list[str]:
    """What makes these estimates less trustworthy than the held-out numbers of the model."""
    from forceest.data import schema as S

    out = []
    rng = man.get("train_range")
    if rng:
        lo, hi = np.asarray(rng["q_min"]), np.asarray(rng["q_max"])
        q = rec.array(S.Q)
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
        dist = np.sqrt(np.maximum(est.search(est._features(rec))[0][:, 0], 0.0))
        far = float((dist > ref[name]["p99"]).mean())
        if far > 0.1:
            out.append(f"{name}: {100 * far:.0f} % of the recording lies farther from the table than 99 % of the "
                       f"held-out free-space samples did ({ref[name]['p99']:.3g}): the table is small for the "
                       "range it is queried on")
    return out


def cmd_estimate(args) -> int:
    import sys

    from forceest import io
    from forceest.data import preprocess as P
    from forceest.data import schema as S
    from forceest.data.schema import read_parquet
    from forceest.estimators.store import read_manifest
    from forceest.pipeline import estimate_forces, filter_frame, load_estimators

    params = _params(args.params)
    out = io.check_out(args.out)
    model = Path(args.model)
    if out.resolve() == Path(args.recording).resolve():
        raise ValueError(f"--out: {out} is the --recording itself (write the estimates elsewhere)")
    man = read_manifest(model)
    rec = read_parquet(args.recording)
    rate = float(man["rate_hz"])
    if rec.rate_hz < rate - 1e-9:
        raise ValueError(f"--recording: field 'rate_hz': expected ≥ {rate:g} Hz (the model's rate), "
                         f"got {rec.rate_hz:g} Hz")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()] if args.methods else None
    rec = P.resample(rec, rate)
    longest = int(rec.frame.groupby("episode").size().max())
    if args.k is not None and args.k > longest:
        raise ValueError(f"--k: expected at most the longest episode, {longest} samples at {rate:g} Hz "
                         f"(got {args.k}: {args.k / rate:g} s of delay)")
    ests = load_estimators(model, robot=rec.robot, rate_hz=rec.rate_hz, methods=methods)
    frame, meta = estimate_forces(params, rec, ests)
    frame, meta = filter_frame(frame, meta, args.k if args.k is not None else params.filter.k)
    for c in S.Q:  # the trajectory: what `evaluate --mode reference` aligns two runs on
        frame[c] = rec.frame[c].to_numpy()
    if args.torques:
        tau = rec.array(S.TAU)
        for j, c in enumerate(S.TAU):
            frame[c] = tau[:, j]
        for name in meta["methods"]:
            est = ests.get(name)
            if est is None:  # the oracle added for simulated recordings
                from forceest.estimators import Oracle

                est = Oracle().fit(rec)
            hat = est.predict_torque(rec)
            for j in range(6):
                frame[f"{name}_tau_hat{j + 1}"] = hat[:, j]
                frame[f"{name}_tau_res{j + 1}"] = tau[:, j] - hat[:, j]
        meta["torques"] = True
    warnings = estimate_warnings(man, rec, ests) + list(man.get("warnings", []))
    for line in warnings:
        print(f"warning: {line}", file=sys.stderr)
    meta.update(warnings=warnings, model=str(model), recording=str(args.recording),
                source=rec.meta.get("source"), kind=rec.meta.get("kind"))
    io.write_frame(out, frame, meta)
    print(f"wrote {out}: {len(frame)} samples, methods {meta['methods']}, frame {meta['frame']}"
          f"{', τ̂ and residuals per joint' if args.torques else ''}")
    return 0


MODES = ("sensor", "torque", "reference", "known")
#: --kind of ingest: free space (training), contact (F/T sensor), payload (a known or reference load)
KIND_CHOICES = ("freespace", "contact", "payload", "transient", "pid_step")


def _markdown(frame) -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|---" * len(cols) + "|"]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(f"{v:.4f}" if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)


def _methods(frame, meta) -> list[str]:
    return [f"{m}{s}" for m in meta["methods"] for s in ("", "_sma") if f"{m}{s}_Fx" in frame.columns]


def _force(frame, col: str) -> np.ndarray:
    return frame[[f"{col}_{a}" for a in ("Fx", "Fy", "Fz")]].to_numpy()


def _force_rows(frame, meta, ref: np.ndarray, idx=slice(None)) -> list[dict]:
    from forceest.metrics import AXES, rmse

    rows = []
    for col in _methods(frame, meta):
        e = rmse(_force(frame, col)[idx], ref)
        rows.append({"method": col, **dict(zip(AXES, e.tolist(), strict=True)), "ave": float(e.mean())})
    return rows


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


def cmd_evaluate(args) -> int:
    import pandas as pd

    from forceest import io
    from forceest.data import schema as S
    from forceest.metrics import AXES, force_range, rmse

    stem = Path(args.estimates)
    csv_path, json_path = (stem.with_name(f"{stem.stem}.eval_{args.mode or 'sensor'}.{x}") for x in ("csv", "json"))
    for path in (csv_path, json_path, *([args.out] if args.out else [])):
        io.check_out(path)  # before anything is written: a bad --out leaves nothing behind
    frame, meta = io.read_frame(args.estimates)
    if "methods" not in meta or "measured_only_Fx" not in frame.columns:
        raise RecordingError(args.estimates, "meta.methods", "an estimates file written by `forceest estimate` "
                             "(this is not one: estimate it first)")
    has_truth = all(f"truth_{a}" in frame.columns for a in AXES)
    mode = args.mode or ("sensor" if has_truth else None)
    if mode is None:
        raise ValueError(f"--mode: {args.estimates} carries no F/T sensor; choose --mode torque (a free-space run "
                         "estimated with --torques), reference --reference UNLOADED or known --known-force FX,FY,FZ")
    if args.reference and mode != "reference":
        raise ValueError(f"--reference: only with --mode reference (this is --mode {mode})")
    if args.known_force is not None and mode != "known":
        raise ValueError(f"--known-force: only with --mode known (this is --mode {mode})")
    result: dict = {"mode": mode, "robot": meta.get("robot"), "frame": meta.get("frame"),
                    "estimates": str(args.estimates), "source": meta.get("source")}
    if mode == "sensor":
        if not has_truth:
            raise ValueError(f"--mode sensor: {args.estimates}: field 'truth_Fx': expected F/T sensor ground truth "
                             "(the recording had no Fx..Tz columns)")
        truth = frame[[f"truth_{a}" for a in AXES]].to_numpy()
        rng = force_range(truth)
        result["range"] = dict(zip(AXES, rng.tolist(), strict=True))
        rows = _force_rows(frame, meta, truth)
        for r in rows:
            r["pct_of_range"] = 100 * r["ave"] / float(rng.mean())
            result[r["method"]] = {k: v for k, v in r.items() if k != "method"}
    elif mode == "torque":
        if not meta.get("torques"):
            raise ValueError(f"--mode torque: {args.estimates}: field 'tau_hat': expected τ̂ per joint "
                             "(run `forceest estimate --torques` on a free-space recording)")
        if has_truth or meta.get("kind") == "contact":
            raise ValueError(f"--mode torque: {args.estimates} is a contact recording; torque RMSE is defined on "
                             "free space (no contact force in the measured τ)")
        tau = frame[S.TAU].to_numpy()
        rows = []
        for m in meta["methods"]:
            e = rmse(frame[[f"{m}_tau_hat{j}" for j in S.JOINTS]].to_numpy(), tau)
            rows.append({"method": m, **{f"joint{j}": float(x) for j, x in zip(S.JOINTS, e, strict=True)},
                         "ave_rot": float(np.mean(e[[0, 1, 3, 4, 5]]))})
        result["std_tau"] = dict(zip(S.TAU, tau.std(axis=0).tolist(), strict=True))
    elif mode == "reference":
        if not args.reference:
            raise ValueError("--mode reference: needs --reference UNLOADED.parquet (estimates of the same trajectory "
                             "without the load)")
        other, ometa = io.read_frame(args.reference)
        if "methods" not in ometa or "measured_only_Fx" not in other.columns:
            raise RecordingError(args.reference, "meta.methods", "an estimates file written by `forceest estimate` "
                                 "(this is not one: estimate the unloaded run with the same model first)")
        if Path(args.reference).resolve() == Path(args.estimates).resolve():
            raise ValueError("--reference: the same file as --estimates (expected the unloaded run)")
        for key in ("robot", "rate_hz", "frame"):
            if ometa.get(key) != meta.get(key):
                raise RecordingError(args.reference, f"meta.{key}", f"the same {key} as {args.estimates} "
                                     f"({meta.get(key)!r}); got {ometa.get(key)!r}")
        for f_, name in ((frame, args.estimates), (other, args.reference)):
            if not all(c in f_.columns for c in S.Q) or "measured_only_Fx" not in f_.columns:
                raise RecordingError(name, "q1", "q1..q6 and measured_only forces (estimates written by this "
                                     "forceest's `estimate`)")
        max_lag = int(round(args.max_lag * meta["rate_hz"]))
        lag, corr = align_lag(frame[S.Q].to_numpy(), other[S.Q].to_numpy(), max_lag)
        if corr < 0.9:
            raise RecordingError(args.reference, "q1", f"the same trajectory as {args.estimates} (best alignment "
                                 f"correlation {corr:.2f} at lag {lag}; expected ≥ 0.9)")
        a0, b0 = max(0, -lag), max(0, lag)
        n = min(len(frame) - a0, len(other) - b0)
        ref = _force(frame, "measured_only")[a0:a0 + n] - _force(other, "measured_only")[b0:b0 + n]
        rows = _force_rows(frame, meta, ref, slice(a0, a0 + n))
        q_err = float(np.sqrt(np.mean((frame[S.Q].to_numpy()[a0:a0 + n] - other[S.Q].to_numpy()[b0:b0 + n]) ** 2)))
        result.update(reference=str(args.reference), lag_samples=lag, lag_s=lag / meta["rate_hz"],
                      alignment_corr=corr, q_rms_difference=q_err, samples=n,
                      reference_force_mean=dict(zip(AXES, ref.mean(axis=0).tolist(), strict=True)))
    else:
        if args.known_force is None:
            raise ValueError("--mode known: needs --known-force FX,FY,FZ (the constant force of the tip on the "
                             "load, base frame [N])")
        if not str(meta.get("frame", "")).startswith("base"):
            raise ValueError(f"--mode known: {args.estimates} is in the {meta.get('frame')} frame; --known-force "
                             "is in the base frame (estimate with forces.frame: base in --params)")
        ref = np.tile(np.asarray(args.known_force, dtype=float), (len(frame), 1))
        rows = _force_rows(frame, meta, ref)
        result["known_force"] = list(args.known_force)
    if mode != "sensor":
        for r in rows:
            result[r["method"]] = {k: v for k, v in r.items() if k != "method"}
    table = pd.DataFrame(rows)
    csv_path, json_path = (stem.with_name(f"{stem.stem}.eval_{mode}.{x}") for x in ("csv", "json"))
    text = json.dumps(result, indent=2, sort_keys=True, default=float)
    io.write_csv(csv_path, table)
    io.write_text(json_path, text + "\n")
    if args.out:
        io.write_text(args.out, text + "\n")
    print(text)
    print(_markdown(table))
    print(f"wrote {csv_path} and {json_path}")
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

    from forceest.data.readers import canonical_help

    epilog = ("canonical names (csv --mapping: canonical name → your column name, or its 0-based index with "
              f"--no-header): {canonical_help()}. `--mapping-template` prints a mapping to fill in.")
    p = sub.add_parser("ingest", help="convert a recording (CSV, authors' CSV, rosbag) to canonical Parquet",
                       description="Convert one or more recordings of one arm to canonical Parquet; several "
                       "--in files become the episodes of one recording.", epilog=epilog)
    p.add_argument("--format", choices=FORMATS)
    p.add_argument("--robot", choices=ROBOTS)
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
    p.add_argument("--rate", type=_rate, default=None, help="csv: sampling rate [Hz] (required without a time "
                   "column)")
    p.add_argument("--delimiter", type=_delimiter, default=None, help="csv: field separator (default ','; "
                   "tab, space, semicolon)")
    p.add_argument("--topic", action="append", help="KEY=/topic (joints, jacobian, wrench) for rosbag")
    p.add_argument("--sensor-to-base", default=None, help="4×4 transform file (CSV or JSON)")
    p.set_defaults(func=cmd_ingest)

    p = sub.add_parser("train", help="fit all four estimators on free-space recordings")
    p.add_argument("--robot", required=True, choices=ROBOTS)
    p.add_argument("--freespace", required=True, nargs="+", action="extend", metavar="FILE",
                   help="canonical free-space .parquet file(s); each one or more episodes")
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
    p.add_argument("--torques", action="store_true", help="also write τ̂ of every method per joint and the "
                   "residual τ − τ̂ (for `evaluate --mode torque`)")
    p.set_defaults(func=cmd_estimate)

    p = sub.add_parser("evaluate", help="RMSE of an estimate file: against its F/T sensor, the measured torque, "
                       "an unloaded reference run or a known load")
    p.add_argument("--estimates", required=True)
    p.add_argument("--mode", choices=MODES, default=None, help="sensor (default when the estimates carry an F/T "
                   "sensor), torque (τ̂ vs measured τ on free space; needs estimate --torques), reference "
                   "(minus an unloaded run of the same trajectory), known (a constant load)")
    p.add_argument("--reference", default=None, help="reference mode: estimates of the unloaded run")
    p.add_argument("--max-lag", type=_positive, default=2.0, help="reference mode: largest time shift searched "
                   "when aligning the two runs [s]")
    p.add_argument("--known-force", type=_force3, default=None, help="known mode: FX,FY,FZ [N], base frame")
    p.add_argument("--out", default=None, help="write the JSON here too")
    p.set_defaults(func=cmd_evaluate)
