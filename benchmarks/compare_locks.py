"""Which outputs two runs share, byte for byte: the ``outs`` of two ``dvc.lock`` files compared (md5, size, files).

Usage: ``python benchmarks/compare_locks.py BEFORE AFTER`` (e.g. ``git show HEAD~1:dvc.lock > /tmp/before.lock``).
Prints how many outputs are the same bytes, each that moved, those only one lock has, and the stages whose
declared deps differ (an edit to a module reaches exactly the stages that run it). Exit 0 whatever it finds: it
reports, the reader judges whether a moved output was meant to move.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml


def _refuse(why: str) -> None:
    print(f"compare_locks: {why}", file=sys.stderr)
    raise SystemExit(2)


def _stages(path: Path) -> dict:
    """The ``stages`` mapping of a ``dvc.lock``; a file that is not one ends the script with one line (exit 2)."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        _refuse(f"{path}: not a readable dvc.lock ({type(exc).__name__})")
    stages = data.get("stages") if isinstance(data, dict) else None
    if not isinstance(stages, dict) or not all(isinstance(s, dict) for s in stages.values()):
        _refuse(f"{path}: stages: expected a mapping of stage name → its lock entry")
    return stages


def _outs(stages: dict) -> dict[str, tuple]:
    return {o["path"]: (o.get("md5"), o.get("size"), o.get("nfiles"))
            for s in stages.values() for o in s.get("outs", [])}


def compare(before: Path, after: Path) -> dict:
    """Outputs the same / moved / only in one lock, and the stages whose deps differ."""
    a, b = _stages(before), _stages(after)
    oa, ob = _outs(a), _outs(b)
    return {"same": sorted(p for p in oa if ob.get(p) == oa[p]),
            "moved": sorted(p for p in oa if p in ob and ob[p] != oa[p]),
            "only_before": sorted(set(oa) - set(ob)), "only_after": sorted(set(ob) - set(oa)),
            "deps_differ": [n for n in a if n in b and a[n].get("deps") != b[n].get("deps")]}


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    r = compare(Path(argv[0]), Path(argv[1]))
    total = len(r["same"]) + len(r["moved"]) + len(r["only_before"])
    print(f"{len(r['same'])} of {total} outputs the same bytes")
    for key in ("moved", "only_before", "only_after", "deps_differ"):
        print(f"{key.replace('_', ' ')} ({len(r[key])}):" + "".join(f"\n  {p}" for p in r[key]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
