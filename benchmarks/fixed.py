"""What a stage costs before and after its work, and where a whole run's time goes
(``python benchmarks/run.py --only fixed [--root DIR]``, ``--only run [--root DIR]``).

``fixed``: one trivial figure stage (``fig7_pid_structure``: it reads ``results/analysis.json`` and draws a block
diagram) forced with ``dvc repro --force --single-item`` in a checkout whose run has finished, timed whole, and split
into the part the runner records in ``results/timings`` (from the kernel's start to its exit: the kernel's imports
and the cells, and papermill's import where it overlaps the kernel's start) and the rest (DVC's start, its reads,
hashes and lock rewrite, and the runner process's own start). Beside it, each of those pieces timed alone in fresh
interpreters: the runner's imports, the kernel's imports, and ``dvc version`` (DVC's start). It re-runs that stage
in the checkout it is given (the same bytes; ``dvc.lock`` rewritten as it was). And what DVC pays on each stage for
``dvc.lock`` itself: a read (safe parse) and a rewrite (a round-trip parse and a dump, pure Python: DVC's
``modify_yaml``), timed with DVC's own functions on the checkout's lock and on the same lock with
``src/forceest/base`` folded into one folder entry per stage (a lever measured before it is built).

``run``: a finished run's ``results/timings/*.json`` summed: its notebook stages' wall and CPU seconds, the cores
they kept busy, and the stages that took the most.
"""

from __future__ import annotations

import copy
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from forceest.app import repro

ROOT = Path(__file__).resolve().parents[1]
TRIVIAL = "fig7_pid_structure"
#: what the runner imports before it starts the kernel, and what the figure notebook's kernel imports
RUNNER_IMPORTS = "import forceest.app.runner, papermill, nbformat, yaml"
KERNEL_IMPORTS = ("import ipykernel.kernelapp; from forceest.app import pipeline; "
                  "from forceest.base.config import from_flat; from forceest.report.makers import MAKERS; "
                  "import matplotlib.pyplot")


def _env() -> dict:
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}


def _wall(cmd: list[str], cwd: Path, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if r.returncode != 0:
            raise SystemExit(f"benchmarks: {' '.join(cmd)} failed in {cwd}:\n{(r.stdout + r.stderr)[-1500:]}")
    return times


def bench_fixed_cost(quick: bool, root: Path = ROOT) -> list[tuple]:
    """The trivial figure stage forced: the whole, the runner's papermill part, the rest; and the pieces alone."""
    root = Path(root)
    repeats = 1 if quick else 3
    record = root / "results" / "timings" / f"09_figure_{TRIVIAL}.json"
    if not (root / "results" / "analysis.json").is_file() or shutil.which("dvc", path=_env()["PATH"]) is None:
        return [(f"stage fixed cost ({TRIVIAL} forced)", "—", f"not run: no finished run in {root} (make repro)")]
    totals, inner = [], []
    for _ in range(repeats):
        totals += _wall(["dvc", "repro", "--force", "--single-item", TRIVIAL], root, 1)
        inner.append(json.loads(record.read_text())["seconds"])
    total, papermill = statistics.median(totals), statistics.median(inner)
    py = [sys.executable, "-c"]
    runner = statistics.median(_wall([*py, RUNNER_IMPORTS], root, repeats))
    kernel = statistics.median(_wall([*py, KERNEL_IMPORTS], root, repeats))
    dvc = statistics.median(_wall(["dvc", "version"], root, repeats))
    return [
        (f"stage fixed cost: `dvc repro --force --single-item {TRIVIAL}`", f"{total:.2f} s",
         f"median of {repeats}; the runner's record {papermill:.2f} s (from the kernel's start to its exit: its "
         f"imports, the cells), the rest {total - papermill:.2f} s (DVC, the runner's own start)"),
        ("  its pieces alone: the runner's imports (papermill, nbformat)", f"{runner:.2f} s",
         f"fresh interpreter, median of {repeats}"),
        ("  its pieces alone: the figure kernel's imports (ipykernel, pipeline, makers, pyplot)", f"{kernel:.2f} s",
         f"fresh interpreter, median of {repeats}"),
        ("  its pieces alone: DVC's start (`dvc version`)", f"{dvc:.2f} s", f"median of {repeats}"),
    ]


def _fold(lock: dict, folder: str) -> dict:
    """``lock`` with each stage's file deps under ``folder`` replaced by one folder entry (as DVC writes a folder
    dependency: its ``.dir`` hash, size and file count), the other entries as they are."""
    out = copy.deepcopy(lock)
    for stage in out["stages"].values():
        deps, folded = [], False
        for dep in stage.get("deps", []):
            if not dep["path"].startswith(folder + "/"):
                deps.append(dep)
            elif not folded:
                folded = True
                deps.append({"path": folder, "hash": "md5", "md5": "0" * 32 + ".dir", "size": 10**6, "nfiles": 20})
        stage["deps"] = deps
    return out


def _lock_costs(text: str, repeats: int) -> tuple[float, float]:
    """(read, write) seconds of one lock text by DVC's own functions: a read parses it safe (C-accelerated where
    ruamel's extension is installed); a stage's write parses it for update (round trip, pure Python) and dumps it."""
    from dvc.utils.serialize._yaml import _dump, parse_yaml, parse_yaml_for_update

    reads, writes = [], []
    _dump(parse_yaml_for_update(text, "dvc.lock"), io.StringIO())  # untimed: ruamel's first call builds its tables
    for _ in range(repeats):
        t0 = time.perf_counter()
        parse_yaml(text, "dvc.lock")
        t1 = time.perf_counter()
        _dump(parse_yaml_for_update(text, "dvc.lock"), io.StringIO())
        reads.append(t1 - t0)
        writes.append(time.perf_counter() - t1)
    return statistics.median(reads), statistics.median(writes)


def bench_lock(quick: bool, root: Path = ROOT) -> list[tuple]:
    """What DVC pays for ``dvc.lock`` on each stage: its read and its rewrite, timed with DVC's own YAML functions
    in this process on the checkout's lock, and on the same lock with ``src/forceest/base`` as one folder entry per
    stage (a lever of issue 38, measured before building it)."""
    from dvc.utils.serialize._yaml import dumps_yaml, parse_yaml

    path = Path(root) / "dvc.lock"
    if not path.is_file():
        return [("dvc.lock read and rewrite", "—", f"not run: no dvc.lock in {root}")]
    repeats = 3 if quick else 7
    text = path.read_text()
    lock = parse_yaml(text, str(path))
    folded = dumps_yaml(_fold(lock, "src/forceest/base"))
    rows = []
    for name, body in (("as committed", text), ("src/forceest/base as one folder entry", folded)):
        entries = sum(len(s.get("deps", [])) for s in parse_yaml(body, "dvc.lock")["stages"].values())
        read, write = _lock_costs(body, repeats)
        rows.append((f"dvc.lock {name}: a stage's rewrite (parse for update + dump)", f"{write:.2f} s",
                     f"{len(body) / 1024:.0f} KiB, {entries} deps entries; a read {read:.2f} s; median of {repeats}"))
    return rows


def run_timings(root: Path = ROOT) -> dict:
    """Wall and CPU seconds of a finished run's notebook stages, from the runner's records."""
    recs = [json.loads(p.read_text()) for p in sorted((Path(root) / "results" / "timings").glob("*.json"))
            if not p.name.endswith(".modules.json")]
    recs = [r for r in recs if isinstance(r, dict) and {"stage", "seconds", "cpu_seconds"} <= r.keys()]
    wall = sum(r["seconds"] for r in recs)
    cpu = sum(r["cpu_seconds"] for r in recs)
    return {"stages": len(recs), "seconds": wall, "cpu_seconds": cpu, "cores_busy": cpu / wall if wall else None,
            "top": sorted(recs, key=lambda r: r["cpu_seconds"], reverse=True)}


def projected_wall(recs: list[dict], cores: int, measured_on: int = 2) -> float:
    """Wall seconds of these stages on ``cores`` cores, by Amdahl's law per stage: the share ``f`` of a stage that
    ran in parallel follows from the cores it kept busy on ``measured_on`` cores (``busy = 1 / (1 - f + f / n)``),
    its one-core time is its CPU seconds; an upper bound on the speed-up (it ignores the limit of a study's units)."""
    wall = 0.0
    for r in recs:
        busy = min(max(r["cpu_seconds"] / r["seconds"], 1.0), measured_on) if r["seconds"] else 1.0
        f = (1 - 1 / busy) / (1 - 1 / measured_on)
        wall += r["cpu_seconds"] * ((1 - f) + f / cores)
    return wall


def lanes_projection(recs: list[dict], cores: int, per_stage: int = 2) -> float:
    """A lower bound on a lanes run's stage time on ``cores`` cores: the larger of the CPU-seconds spread over
    every core and the heaviest chain of dependent stages, each at ``per_stage`` cores (a stage's own parallelism:
    ``lstm.threads``), from the graph of ``dvc.yaml`` (``forceest.app.repro``)."""
    upstream, _, _ = repro.graph(ROOT)
    cpu = {r["stage"]: r["cpu_seconds"] for r in recs}
    chain = repro.remaining(upstream, {n: cpu.get(n, 0.0) / min(per_stage, cores) for n in upstream})
    return max(sum(cpu.values()) / cores, max(chain.values(), default=0.0))


def bench_run(quick: bool, root: Path = ROOT) -> list[tuple]:
    t = run_timings(root)
    if not t["stages"]:
        return [("a run's stages", "—", f"not run: no results/timings in {root} (make repro)")]
    rows = [(f"a run's {t['stages']} notebook stages: wall", f"{t['seconds']:.0f} s",
             f"CPU {t['cpu_seconds']:.0f} s, cores busy {t['cores_busy']:.2f} on average ({root})")]
    whole = Path(root) / "results" / "timings" / "run.json"
    if whole.is_file():  # written by `make repro` (forceest.app.repro): the whole run, DVC and every process in it
        w = json.loads(whole.read_text())
        rows.append((f"  the whole `make repro` ({w['jobs']} stages at once, {w['stages_run']} stages started)",
                     f"{w['seconds']:.0f} s", f"CPU {w['cpu_seconds']:.0f} s of every process it waited for, cores "
                     f"busy {w['cores_busy']} (finished {w['finished_utc']})"))
        rows += [(f"  lower bound of the lanes run's stages on {n} cores", f"{lanes_projection(t['top'], n):.0f} s",
                  "max(CPU-s / cores, the heaviest chain of stages at 2 cores each)") for n in (2, 4, 8)]
    rows += [(f"  projected wall of those stages on {n} cores", f"{projected_wall(t['top'], n):.0f} s",
              "Amdahl per stage from its cores busy here (2 cores); an upper bound on the speed-up") for n in (4, 8)]
    for r in t["top"][: 5 if quick else 12]:
        rows.append((f"  stage {r['stage']}", f"{r['cpu_seconds']:.0f} CPU-s",
                     f"wall {r['seconds']:.0f} s, cores busy {r['cores_busy']}"))
    return rows
