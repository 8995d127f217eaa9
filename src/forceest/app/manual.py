"""The book's page "Command line" (``book/cli.md``), generated from the argparse definitions of :mod:`forceest.app.cli`.

    python -m forceest.app.manual > book/cli.md      # after changing a subcommand; a test fails while they differ

The page is committed (the book's stage reads it as it reads its templates), so the book never imports the
command line; ``tests/test_manual.py`` regenerates it and compares, so it cannot drift from ``forceest --help``.
"""

from __future__ import annotations

import argparse
import sys

from forceest.app.cli import build_parser
from forceest.base.text import md_code, md_text

#: one example per subcommand, as a lab would type it (every flag in it is checked against the parser by a test)
EXAMPLES = {
    "simulate": "forceest simulate --robot si --kind freespace --duration 60 --seed 1 --out si_free.parquet",
    "ingest": ("forceest ingest --format csv --robot classic --no-header --rate 200 --mapping map.yaml \\\n"
               "    --in run1.csv run2.csv --out fs.parquet --kind freespace"),
    "train": "forceest train --robot classic --freespace fs.parquet --out models/lab --epochs 100",
    "estimate": "forceest estimate --model models/lab --recording ct.parquet --out est.parquet --torques",
    "evaluate": "forceest evaluate --estimates est.parquet --mode known --known-force 0,0,2.5",
    "worker": "forceest worker tcp://node01:8786 --nworkers 16",
}

HEAD = """# Command line

The `forceest` console script (installed by `make setup` into `.venv/bin/`) runs the pipeline's steps on single
files: a lab's recordings in, a model folder, estimates and scores out. Every error from bad input exits with
status 2 and one line naming the argument, or the file and its field; outputs are written atomically, so a failed
run leaves no file behind. This page is generated from the command line's own definitions (`python -m
forceest.app.manual`), so it says what `forceest SUBCOMMAND --help` says. Walk-through: chapter
{doc}`generated/own_data`.
"""


def _cell(text: object) -> str:
    """A help string as Markdown: its `quoted` parts as code, the rest as inert text."""
    parts = " ".join(str(text).split()).split("`")
    return "".join(md_code(p) if i % 2 else md_text(p) for i, p in enumerate(parts) if p)


def _flags(action: argparse.Action) -> str:
    if not action.option_strings:  # a positional argument: its name alone
        return md_code(action.metavar or action.dest.upper())
    names = action.option_strings
    if action.nargs == 0:
        return ", ".join(md_code(n) for n in names)
    metavar = action.metavar or action.dest.upper()
    many = " …" if action.nargs in ("+", "*") else ""
    return ", ".join(md_code(f"{n} {metavar}{many}") for n in names)


def _options(parser: argparse.ArgumentParser) -> str:
    rows = ["| option | required | default | choices | what |", "|---|---|---|---|---|"]
    for a in parser._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        default = "" if a.default is None or a.default is False or a.required else md_code(a.default)
        choices = ", ".join(md_code(c) for c in a.choices) if a.choices else ""
        rows.append(f"| {_flags(a)} | {'yes' if a.required else ''} | {default} | {choices} | "
                    f"{_cell(a.help or '')} |")
    return "\n".join(rows)


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    return {name: (p, helps.get(name, "")) for name, p in sub.choices.items()}


def page() -> str:
    """The whole page, Markdown (MyST)."""
    parts = [HEAD]
    for name, (p, summary) in _subcommands(build_parser()).items():
        about = p.description or f"{summary[:1].upper()}{summary[1:]}."  # the longer of the two, once
        parts.append(f"## forceest {name}\n\n{_cell(about)}\n\n```bash\n{EXAMPLES[name]}\n```\n\n{_options(p)}\n")
        if p.epilog:
            epilog = p.epilog.split(" Manual: ")[0]
            if not epilog.startswith("Manual: "):
                parts.append(f"{_cell(epilog)}\n")
    return "\n".join(parts)


def main() -> int:
    sys.stdout.write(page())
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
