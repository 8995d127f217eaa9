"""The ``forceest`` console script: simulate, ingest, train, estimate, evaluate.

Every error from bad input exits with status 2 and one line naming the argument or the
file and field; outputs are written atomically, so a failed run leaves no file behind.
"""

from __future__ import annotations

import argparse
import sys

from forceest import commands
from forceest.errors import visible


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="forceest", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    commands.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from forceest.config import ConfigError
    from forceest.errors import RecordingError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (RecordingError, ConfigError, ValueError, OSError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__  # one line, whatever the message held
        print(visible(f"forceest {args.command}: error: {text}"), file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
