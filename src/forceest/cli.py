"""The ``forceest`` console script: simulate, ingest, train, estimate, evaluate.

Every error from bad input exits with status 2 and one line naming the argument or the
file and field; outputs are written atomically, so a failed run leaves no file behind.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _six(text: str) -> tuple[float, ...]:
    parts = text.replace(",", " ").split()
    try:
        values = tuple(float(x) for x in parts)
    except ValueError:
        values = ()
    if len(values) != 6:
        raise argparse.ArgumentTypeError(f"expected six numbers (q1..q6), got {text!r}")
    return values


def _out_path(text: str) -> Path:
    from forceest.data.schema import atomic_path

    path = Path(text)
    tmp = atomic_path(path)  # raises a RecordingError naming the folder if unwritable
    tmp.unlink()
    return path


def cmd_simulate(args) -> int:
    from dataclasses import replace

    from forceest.data.schema import write_parquet
    from forceest.robots import PSM
    from forceest.sim import SimConfig, SimOptions, simulate

    out = _out_path(args.out)
    robot = PSM.from_name(args.robot)
    config = SimConfig()
    if args.contact_q is not None:
        import numpy as np

        if not robot.within_limits(np.array(args.contact_q)):
            raise ValueError(f"--contact-q: {args.contact_q} is outside the {args.robot} "
                             f"joint limits {robot.lower.tolist()} .. {robot.upper.tolist()}")
        config = replace(config, contact_q=args.contact_q)
    options = SimOptions(gravity_feedforward=args.gravity_feedforward,
                         pwm_ripple=not args.no_pwm_ripple)
    rec = simulate(robot, args.kind, args.duration, args.seed, options, config)
    write_parquet(rec, out)
    print(f"wrote {out} ({len(rec.frame)} rows at {rec.rate_hz:g} Hz, {args.robot}, {args.kind})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from forceest.robots import ROBOTS
    from forceest.sim import KINDS

    parser = argparse.ArgumentParser(prog="forceest", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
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
    _add_core_commands(sub)
    return parser


def _add_core_commands(sub) -> None:
    """Subcommands of the estimation core (ingest, train, estimate, evaluate)."""
    try:
        from forceest import commands
    except ImportError:  # pragma: no cover - during bootstrap only
        return
    commands.register(sub)


def main(argv: list[str] | None = None) -> int:
    from forceest.config import ConfigError
    from forceest.data.schema import RecordingError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (RecordingError, ConfigError, ValueError, FileNotFoundError) as exc:
        print(f"forceest {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
