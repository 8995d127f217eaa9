"""``forceest worker``: the worker processes of a Dask cluster for the units of a stage (issue 43).

A study's independent units — factorial corners, replicate seeds, curve points, sensitivity levels, the
calibration check's seeds, a data stage's recordings — go to a Dask cluster when ``FORCEEST_SCHEDULER`` names its
scheduler (:func:`forceest.base.compute.cluster_map`); unset, to this machine's cores. Each unit is the function the
local path runs, so a worker gives the same bytes only if it starts as a local worker does: one thread, the
kernels pinned before numpy loads, this checkout's code, the client's folder on a shared file system. This
command starts Dask's own worker that way; each unit checks it, and names what differs.

    dask scheduler                                         # one machine: prints tcp://HOST:8786
    forceest worker tcp://HOST:8786 --nworkers 16          # every machine, in the same checkout (same path)
    FORCEEST_SCHEDULER=tcp://HOST:8786 dvc repro factorial@si
"""

from __future__ import annotations

import os
import re
import sys

#: a scheduler's address as Dask's workers take it: PROTOCOL://HOST:PORT, or HOST:PORT
ADDRESS = re.compile(r"^([a-z][a-z0-9+]*://)?[^\s:/]+(:\d+)$|^([a-z][a-z0-9+]*://)\[[0-9a-fA-F:]+\](:\d+)$")


def worker_command(address: str, nworkers: int, extra: list[str] | None = None) -> tuple[list[str], dict[str, str]]:
    """(argv, environment) of Dask's worker command for ``address``: ``nworkers`` processes of one thread each,
    started in :func:`forceest.base.compute.worker_env` (and never sending their own units to a cluster)."""
    from forceest.base import compute

    if not ADDRESS.match(address):
        raise ValueError(f"SCHEDULER: expected a Dask scheduler's address such as tcp://HOST:8786, got {address!r}")
    if nworkers < 1:
        raise ValueError(f"--nworkers: expected a whole number >= 1, got {nworkers}")
    env = {k: v for k, v in os.environ.items() if k != compute.SCHEDULER_ENV}
    env.update(compute.worker_env())
    argv = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
            "--nworkers", str(nworkers), "--no-dashboard", *(extra or [])]
    return argv, env


def cmd_worker(args) -> int:
    nworkers = (os.cpu_count() or 1) if args.nworkers is None else args.nworkers
    argv, env = worker_command(args.scheduler, nworkers, ["--name", args.name] if args.name else [])
    sys.stdout.flush()
    os.execve(argv[0], argv, env)  # the worker is this process: a signal to it reaches Dask's nanny
    return 0  # pragma: no cover - execve does not return


def register(sub) -> None:
    """Add ``worker`` to an argparse sub-parser collection."""
    p = sub.add_parser("worker", help="Dask worker processes for a stage's units, pinned as a local worker is",
                       description="Start Dask's worker for the scheduler at SCHEDULER with NWORKERS processes of "
                       "one thread each, in the environment a local worker has (the kernels pinned before numpy "
                       "loads), from this checkout; then `FORCEEST_SCHEDULER=SCHEDULER dvc repro STAGE` runs the "
                       "stage's units on the cluster with the same bytes as on this machine's cores. Every machine "
                       "needs the checkout at the same path (a shared file system) and the same commit.")
    p.add_argument("scheduler", metavar="SCHEDULER", help="the scheduler's address, as `dask scheduler` printed it (tcp://HOST:8786)")
    p.add_argument("--nworkers", type=int, default=None,
                   help="worker processes on this machine, a unit each at a time (default: one per core)")
    p.add_argument("--name", default=None, help="a name for this machine's workers in Dask's logs")
    p.set_defaults(func=cmd_worker)
