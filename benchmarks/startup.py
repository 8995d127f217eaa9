"""What every process of a run pays before it works (``python benchmarks/run.py --only startup``): a stage's kernel
imports the package, the runner imports papermill, a unit's worker imports torch and the estimators, DVC starts.
Each is timed in a fresh interpreter twice in the same run: reading the bytecode the install compiled (``make setup``
passes ``--compile-bytecode`` to uv) against compiling every module from source, as an install without bytecode
does on a machine that sets ``PYTHONDONTWRITEBYTECODE`` (this project's machines and CI do; then nothing is ever
cached and every process compiles again). The second case is made by pointing ``PYTHONPYCACHEPREFIX`` at an empty
folder: Python looks for bytecode there only, finds none, and may not write any.

Then what DVC pays around every stage it runs (a profile of one ``dvc repro`` of three stages counted three reads
of the lock's contents and six of its stage files, and three rewrites): it reads ``dvc.lock`` and ``dvc.yaml`` with
ruamel.yaml's safe loader, timed here with the C parser of ``ruamel.yaml.clib`` against the pure-Python one
(ruamel.yaml 0.19.1 made the C parser an optional extra, ``oldlibyaml``, whose ``_ruamel_yaml`` module is the one
it imports; without it every safe load is pure Python), and rewrites the lock with the round-trip loader and
dumper, which are pure Python either way.
"""

from __future__ import annotations

import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: (row, the code a fresh interpreter runs): what each kind of process of a run imports first
PROCESSES = (
    ("a stage's kernel: import forceest.app.pipeline", "import forceest.app.pipeline"),
    ("the runner: import papermill", "import papermill"),
    ("a unit's worker: torch and the LSTM estimator", "import forceest.estimators.lstm"),
    ("a figure stage's imports: pipeline and pyplot", "import forceest.app.pipeline, matplotlib.pyplot"),
)


def _seconds(cmd: list[str], env: dict, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _compiled() -> bool:
    """Whether this environment holds bytecode for its packages (pandas stands for all of them)."""
    spec = importlib.util.find_spec("pandas")
    return bool(spec and spec.origin and Path(importlib.util.cache_from_source(spec.origin)).exists())


def bench_startup(quick: bool) -> list[tuple]:
    repeats = 1 if quick else 3
    base = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    rows = []
    if not _compiled():
        rows.append(("startup: this environment has no bytecode (installed without --compile-bytecode)", "—",
                     "both columns below compile from source"))
    with tempfile.TemporaryDirectory() as empty:
        source = {**base, "PYTHONPYCACHEPREFIX": empty}
        dvc = [str(Path(sys.executable).with_name("dvc")), "version"]
        for name, cmd in [*((n, [sys.executable, "-c", c]) for n, c in PROCESSES), ("DVC: dvc version", dvc)]:
            with_pyc, without = _seconds(cmd, base, repeats), _seconds(cmd, source, repeats)
            rows.append((f"startup, {name}", f"{with_pyc:.2f} s", f"from source {without:.2f} s: "
                         f"{without / with_pyc:.1f}× (median of {repeats})"))
    return rows + _dvc_yaml(repeats)


def _dvc_yaml(repeats: int) -> list[tuple]:
    """DVC's reads of this repository's dvc.lock and dvc.yaml (``dvc.utils.serialize.parse_yaml``, ``typ="safe"``):
    the C parser against pure Python, in this process; and the round-trip read + dump of the lock after a stage."""
    import io

    from ruamel.yaml import YAML
    from ruamel.yaml.main import CParser
    from stages import _median  # the stages' benchmarks' median-of-repeats timer

    root = Path(__file__).resolve().parents[1]
    rows, texts = [], {name: (root / name).read_text() for name in ("dvc.lock", "dvc.yaml")}
    for name, text in texts.items():
        YAML(typ="safe", pure=True).load(text)  # a warm-up: the first load imports and builds the resolver tables
        pure, _ = _median(lambda t=text: YAML(typ="safe", pure=True).load(t), repeats)
        what = f"DVC: safe load of {name} ({len(text) // 1024} KiB)"
        if CParser is None:
            rows.append((what, f"{pure:.3f} s", "pure Python: ruamel.yaml.clib is not installed here"))
            continue
        same = YAML(typ="safe").load(text) == YAML(typ="safe", pure=True).load(text)
        fast, _ = _median(lambda t=text: YAML(typ="safe").load(t), repeats)
        rows.append((what, f"{fast:.3f} s", f"C parser (ruamel.yaml.clib); pure Python {pure:.3f} s: "
                     f"{pure / fast:.1f}× (median of {repeats}; the same data: {same})"))
    text = texts["dvc.lock"]

    def rewrite():
        yaml = YAML()
        yaml.default_flow_style = False
        yaml.dump(yaml.load(text), io.StringIO())

    rt, _ = _median(rewrite, repeats)
    rows.append(("DVC: round-trip read + dump of dvc.lock (after each stage)", f"{rt:.3f} s",
                 f"pure Python with or without the C parser (median of {repeats})"))
    return rows
