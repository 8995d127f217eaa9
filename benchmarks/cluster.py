"""A smoke study's units on a Dask cluster of this machine (a scheduler and two ``forceest worker`` processes on
the loopback address) against this machine's forked workers (``python benchmarks/run.py --only cluster``)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from stages import _median

ROOT = Path(__file__).resolve().parents[1]


def _start(tmp: Path) -> tuple[list[subprocess.Popen], str]:
    from distributed import Client

    file = tmp / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file", str(file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    deadline = time.monotonic() + 120
    while not file.is_file() or not file.read_text().strip():
        if procs[0].poll() is not None or time.monotonic() > deadline:
            procs[0].kill()
            raise RuntimeError("dask scheduler did not start")
        time.sleep(0.2)
    time.sleep(0.2)
    address = json.loads(file.read_text())["address"]
    procs.append(subprocess.Popen([sys.executable, "-m", "forceest.app.cli", "worker", address, "--nworkers", "2"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp))
    with Client(address, timeout="60s", set_as_default=False) as client:
        client.wait_for_workers(2, timeout=180)
    return procs, address


def bench_cluster(quick: bool) -> list[tuple]:
    from forceest.base import compute
    from forceest.base.config import load_params
    from forceest.studies.sensitivity import analysis as sensitivity

    params = load_params(ROOT / "params" / "smoke.yaml")
    repeats = 1 if quick else 3

    def study():
        return sensitivity.run(params, "classic").to_csv(index=False)

    def trivial():
        return compute.process_map(math.sqrt, [float(i) for i in range(20)])

    os.environ.pop(compute.SCHEDULER_ENV, None)
    local, here = _median(study, repeats)
    local_trivial, _ = _median(trivial, repeats)
    with tempfile.TemporaryDirectory() as tmp:
        procs, address = _start(Path(tmp))
        try:
            os.environ[compute.SCHEDULER_ENV] = address
            remote, there = _median(study, repeats)
            remote_trivial, _ = _median(trivial, repeats)
        finally:
            os.environ.pop(compute.SCHEDULER_ENV, None)
            for p in procs[::-1]:
                p.terminate()
                try:
                    p.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    p.kill()
    same = "the same CSV bytes" if here == there else "OTHER BYTES"
    return [("smoke sensitivity sweep (Classic), this machine's forked workers", f"{local:.1f} s",
             f"median of {repeats}"),
            ("smoke sensitivity sweep (Classic), local Dask cluster (2 workers)", f"{remote:.1f} s",
             f"cluster / local = {remote / local:.2f}×; {same}"),
            ("20 trivial units: forked workers / Dask cluster", f"{local_trivial:.2f} / {remote_trivial:.2f} s",
             "what a map costs before any work (the cluster: connect, pickle, schedule)")]
