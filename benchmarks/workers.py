"""What a pool of worker processes costs before its first result (``python benchmarks/run.py --only workers``).

A study's unit (a curve point, a sensitivity level, a replicate seed) runs in a worker process, and its LSTM fits
ran in a pool of their own inside it; the train and estimate stages keep a pool of two. Each spawned worker is a
new interpreter that imports torch, scipy.signal and the package (~4 s on these machines) before it does any work.
Here, each in a fresh interpreter (a forkserver is per process), two workers are asked for one trivial job each
(``forceest.estimators.lstm.device``: unpickling it imports the LSTM module, as a fit's job does), timed to the
results and counted in CPU seconds of every process involved:

- spawned in the pinned environment (the previous code: ``multiprocessing.get_context("spawn")``);
- forked from the pinned forkserver (``forceest.base.compute.executor``): the first pool of a process (the server starts
  and imports :data:`forceest.base.compute.PRELOAD` once) and a second pool of the same process (a fork only);
- a study's unit with one fit before: a spawned unit worker that starts a one-worker LSTM pool of its own, against
  now: a unit forked from the server, whose fit runs in its own process
  (:func:`forceest.base.compute.in_pinned_process`).
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

SCRIPT = textwrap.dedent("""
    import json, resource, sys, time
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing
    from forceest.base import compute
    from forceest.estimators import lstm  # the caller has it loaded in every case (the kernel of a stage)

    def cpu():
        c, s = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
        return c.ru_utime + c.ru_stime + s.ru_utime + s.ru_stime

    case, out = sys.argv[1], {}
    c0, t0 = cpu(), time.perf_counter()
    if case == "spawned":
        with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"), initializer=compute.pin_process,
                                 initargs=(compute.pinned_env(),)) as pool:
            list(pool.map(lstm.device, ["cpu", "cpu"]))
    elif case == "forked":
        with compute.executor(2) as pool:
            list(pool.map(lstm.device, ["cpu", "cpu"]))
        out["first"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        with compute.executor(2) as pool:
            list(pool.map(lstm.device, ["cpu", "cpu"]))
        out["second"] = time.perf_counter() - t1
    elif case == "unit_before":
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=compute.pin_process,
                                 initargs=({},)) as pool:
            pool.submit(_unit_before).result()
    elif case == "unit_now":
        with compute.executor(1) as pool:
            pool.submit(_unit_now).result()
    compute.release()
    out["seconds"], out["cpu"] = time.perf_counter() - t0, cpu() - c0
    print(json.dumps(out))
""")

UNITS = textwrap.dedent("""
    def _unit_before():  # a spawned unit: its own spawned one-worker pool (what a fit on one core did)
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        from forceest.base import compute
        from forceest.estimators import lstm
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=compute.pin_process,
                                 initargs=(compute.pinned_env(),)) as pool:
            return pool.submit(lstm.device, "cpu").result()

    def _unit_now():  # a forked unit: the fit runs here
        from forceest.base import compute
        from forceest.estimators import lstm
        assert compute.in_pinned_process(1)
        return lstm.device("cpu")
""")


def _case(case: str, folder) -> dict:
    mod = Path(folder) / "unit_jobs.py"
    mod.write_text(UNITS)
    code = f"import sys\nsys.path.insert(0, {str(folder)!r})\nfrom unit_jobs import _unit_before, _unit_now\n" + SCRIPT
    script = Path(folder) / "case.py"
    script.write_text("if __name__ == '__main__':\n" + textwrap.indent(code, "    "))
    r = subprocess.run([sys.executable, str(script), case], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        raise SystemExit(f"benchmarks: workers case {case} failed:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def bench_workers(quick: bool) -> list[tuple]:
    repeats = 1 if quick else 3
    with tempfile.TemporaryDirectory() as folder:
        runs = {c: [_case(c, folder) for _ in range(repeats)] for c in ("spawned", "forked", "unit_before",
                                                                         "unit_now")}

    def med(case: str, key: str) -> float:
        return statistics.median(r[key] for r in runs[case])

    sp, fk = med("spawned", "seconds"), med("forked", "first")
    ub, un = med("unit_before", "seconds"), med("unit_now", "seconds")
    note = f"median of {repeats}, each in a fresh interpreter; CPU of every process"
    return [
        ("two workers to their first results: spawned (before)", f"{sp:.2f} s",
         f"{note}: {med('spawned', 'cpu'):.1f} CPU-s"),
        ("  forked from the pinned server: a process's first pool", f"{fk:.2f} s",
         f"{sp / fk:.2f}× faster; the server's imports once (with the second pool below: "
         f"{med('forked', 'cpu'):.1f} CPU-s for both)"),
        ("  forked from the pinned server: a later pool", f"{med('forked', 'second'):.3f} s",
         f"{sp / med('forked', 'second'):.0f}× faster: a fork, nothing imported"),
        ("a study's unit with one fit: spawned, its own one-worker pool (before)", f"{ub:.2f} s",
         f"{note}: {med('unit_before', 'cpu'):.1f} CPU-s"),
        ("  forked, the fit in the unit's process", f"{un:.2f} s",
         f"{ub / un:.2f}× faster, {med('unit_now', 'cpu'):.1f} CPU-s"),
    ]
