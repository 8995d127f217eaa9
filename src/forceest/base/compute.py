"""Where the numbers are computed: the CPU code path every torch computation of forceest is pinned to.

The same params and seed must give the same bytes on any machine, idle or loaded. Two things break that
for the LSTM on a CPU: a reduction split across threads (its order depends on the thread count and, with
dynamic scheduling, on the load), and kernels chosen for the processor (oneDNN's LSTM, MKL's GEMM and
ATen's vector code each pick AVX-512 or AVX2 at run time). So every training runs one thread per process,
and on every x86-64 CPU with AVX2 the kernels are capped at AVX2 (``ISA_PINS``; the LSTM's predictions run
in the same pinned worker processes, so inference follows the same path whatever the caller's environment):
the code path of almost any x86 machine of the last decade, measured 1.2–1.4× slower per thread than
AVX-512 here, which eats most of what running the joints in two processes gains (train stage 176 s against
179 s before on 2 cores). A CPU without AVX2 (or another architecture) keeps its own kernels: its numbers
are close, not the same bytes.

numpy, OpenBLAS (numpy's, scipy's and FAISS's linear algebra) and FAISS choose their kernels for the processor
too, and the choice changes the simulator's recordings (measured on an AVX2 CPU: numpy without its X86_V3 targets,
or OpenBLAS's Sandybridge kernels instead of its Haswell ones, each gave another free-space recording). They are
capped at the same AVX2 level (``LIBRARY_PINS``) by ``import forceest`` itself: the runner, the calibration check
and the command line import it before numpy, and their kernels and workers inherit the variables. A process that
loaded numpy first (a notebook opened by hand that imports pandas first) keeps numpy's own choice.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: the variables a process reads at start (torch, MKL, oneDNN read them once, when loaded): the kernels …
ISA_PINS = {"ONEDNN_MAX_CPU_ISA": "AVX2", "MKL_CBWR": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"}
#: … and one thread
THREAD_PINS = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: numpy's dispatch targets above X86_V3 (AVX-512) off, OpenBLAS's Haswell (AVX2) kernels, FAISS's AVX2 level
LIBRARY_PINS = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR", "OPENBLAS_CORETYPE": "Haswell",
                "FAISS_SIMD_LEVEL": "AVX2"}
#: OpenBLAS's threads (numpy's and scipy's): one, on every CPU. By default it starts one per core (or
#: ``OMP_NUM_THREADS``), and its least squares split their sums by the thread count: the model-based baseline's
#: identified parameters (``numpy.linalg.lstsq``) were other bytes with one thread than with two (measured on the
#: same machine), so a machine with other cores than the one that wrote ``dvc.lock`` would not have reproduced it
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1"}
#: a variable of the user's that rules a pin out
CONFLICTS = {"NPY_DISABLE_CPU_FEATURES": "NPY_ENABLE_CPU_FEATURES"}
#: what oneDNN's bf16 LSTM needs of a CPU
AVX512_CORE = frozenset({"avx512f", "avx512bw", "avx512vl", "avx512dq"})


def cpu_flags() -> frozenset[str]:
    """This CPU's feature flags (x86-64 Linux: /proc/cpuinfo; elsewhere none, so no pin)."""
    try:
        flags = next((line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("flags")),
                     "")
    except OSError:
        return frozenset()
    return frozenset(flags.split(":", 1)[-1].split())


def has_avx2() -> bool:
    """Whether this CPU offers AVX2."""
    return "avx2" in cpu_flags()


def has_avx512_core() -> bool:
    """Whether this CPU offers the AVX-512 that oneDNN's bf16 LSTM needs."""
    return AVX512_CORE <= cpu_flags()


def pin_libraries() -> None:
    """Set ``LIBRARY_PINS`` where they are unset, on a CPU with AVX2, and ``BLAS_THREADS`` on any (``import
    forceest`` calls this). A library reads its variable once, when it loads: a process that loaded numpy before
    forceest keeps numpy's own choice, but every process it starts gets the pins."""
    for key, value in BLAS_THREADS.items():
        os.environ.setdefault(key, value)
    if has_avx2():
        for key, value in LIBRARY_PINS.items():
            if not os.environ.get(CONFLICTS.get(key, "")):  # numpy refuses both of its variables at once
                os.environ.setdefault(key, value)


BF16_REFUSED = ("lstm.precision: 'bf16' needs a GPU or a CPU with AVX-512 (avx512f, bw, vl, dq: oneDNN has no bf16 "
                "LSTM below it); this CPU lacks them — use 'fp32'")


def bf16_env() -> dict[str, str]:
    """The environment a bf16 training worker starts with: one thread and this CPU's own kernels (the AVX2 cap
    would leave oneDNN no bf16 LSTM). Refused up front on a CPU without AVX-512, where each worker's fit died with
    oneDNN's "could not create a primitive descriptor"."""
    if not has_avx512_core():
        raise ValueError(BF16_REFUSED)
    return dict(THREAD_PINS)


def isa_env() -> dict[str, str]:
    """The kernel pins for this CPU: AVX2 where it is offered, none elsewhere."""
    return dict(ISA_PINS) if has_avx2() else {}


def pinned_env() -> dict[str, str]:
    """The environment a training process starts with: one thread, and the kernel pins of :func:`isa_env`."""
    return {**THREAD_PINS, **isa_env()}


def _quit(signum: int, _frame) -> None:
    os._exit(128 + signum)


def pin_process(values: dict[str, str]) -> None:
    """Set ``values`` in this process's environment: a worker's first act, before it loads torch. On SIGINT
    (Ctrl-C, or a Jupyter kernel's shutdown) a worker exits at once and quietly: its job is its parent's to
    report; before, each worker printed a KeyboardInterrupt traceback at the end of every train stage."""
    import multiprocessing
    import signal
    import threading

    signal.signal(signal.SIGINT, _quit)
    os.environ.update(values)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()


def _exit_with(parent) -> None:
    """A worker's exit as soon as its parent is gone: a SIGKILL of `train` left its pool workers (and with them
    multiprocessing's resource tracker) running for ever. ``join`` waits on the parent's sentinel pipe."""
    parent.join()
    os._exit(1)


#: what a worker needs loaded, imported once by the process every worker is forked from (see :func:`executor`)
PRELOAD = ("forceest.estimators.lstm", "forceest.sim", "pandas")
#: whether this process's torch, if any, loads pinned (:func:`pinned_env`): a worker forked from the pinned
#: server, or a process started in that environment; there an LSTM fit on one core needs no worker of its own
PINNED = "torch" not in sys.modules and all(os.environ.get(k) == v for k, v in pinned_env().items())


def executor(workers: int, env: dict[str, str] | None = None):
    """A ProcessPoolExecutor of ``workers`` processes in the pinned environment (:func:`pinned_env`) forked from
    this process's forkserver, which starts once, in that environment, and imports :data:`PRELOAD` once: a worker
    costs a fork, not a new interpreter's imports (~4 s of torch, scipy.signal and the package each before). For
    another ``env`` (bf16's), spawned workers started in it, as before."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if env is not None and env != pinned_env():
        return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=pin_process,
                                   initargs=(env,))
    return ProcessPoolExecutor(workers, mp_context=_forkserver(), initializer=pin_process, initargs=({},))


def _forkserver():
    """multiprocessing's forkserver context, its server started here in the pinned environment (the variables set
    for its start only) and stopped, and waited for, at this process's exit (its workers' CPU time is then this
    process's children's, as a spawned worker's was)."""
    import multiprocessing
    import multiprocessing.forkserver as fs
    import multiprocessing.util

    ctx = multiprocessing.get_context("forkserver")
    if fs._forkserver._forkserver_pid is None:  # noqa: SLF001 - the stdlib's server: started once per process
        ctx.set_forkserver_preload(list(PRELOAD))
        saved = {k: os.environ.get(k) for k in pinned_env()}
        os.environ.update(pinned_env())
        try:
            fs.ensure_running()
        finally:
            for k, v in saved.items():
                os.environ.pop(k) if v is None else os.environ.__setitem__(k, v)
        multiprocessing.util.Finalize(None, release, exitpriority=50)  # after the pools' own finalizers
    return ctx


#: what closes this process's kept worker pools (the LSTM's), run by :func:`release`
_CLOSERS: list = []


def on_release(close) -> None:
    """Have :func:`release` call ``close`` (once) before it stops the forkserver."""
    if close not in _CLOSERS:
        _CLOSERS.append(close)


def release() -> None:
    """Close the kept pools and stop the forkserver, waiting for each, so that every worker's CPU time is this
    process's children's. At a script's exit by itself; a stage's kernel, which Jupyter ends without Python's exit
    handlers, calls it in the runner's last cell (:func:`forceest.app.runner.modules_cell`)."""
    import multiprocessing.forkserver as fs

    while _CLOSERS:
        _CLOSERS.pop()()
    if fs._forkserver._forkserver_pid is not None:  # noqa: SLF001 - the stdlib's server, stopped as its tests do
        fs._forkserver._stop()  # noqa: SLF001


def in_pinned_process(workers: int, precision: str = "fp32") -> bool:
    """Whether a CPU fit or prediction on one worker runs in this process: one already pinned (a study's unit,
    forked from the pinned server) runs the same code on the same single pinned thread a worker would."""
    return workers == 1 and precision == "fp32" and PINNED


def process_map(fn, *iterables, workers: int | None = None) -> list:
    """``list(map(fn, *iterables))`` over up to ``workers`` worker processes (default: one per CPU; forked, in the
    pinned environment: :func:`executor`), results in order; in this process when one job or one CPU leaves
    nothing to share; on a Dask cluster's workers when :data:`SCHEDULER_ENV` names one (:func:`cluster_map`),
    unless the caller asks for one process (``workers=1``: one core, or one GPU shared) or a job names a path
    outside this folder (a temporary folder only this machine sees).
    For the simulator's and the calibration's numpy work, which seeds its own random numbers per
    job: the same numbers in any process, the stage's second core busy instead of idle. ``fn`` must be a
    module-level function (a worker imports it)."""
    jobs = list(zip(*iterables, strict=True))
    n = min(len(jobs), workers or os.cpu_count() or 1)
    address = scheduler()
    if address is not None and len(jobs) > 1 and workers != 1 and not _outside(jobs):
        return cluster_map(address, fn, jobs)
    if n <= 1:
        return [fn(*job) for job in jobs]
    with executor(n) as pool:
        return list(pool.map(fn, *zip(*jobs, strict=True)))


def split_cores(jobs: int, cores: int, gpu: bool = False) -> tuple[int, int]:
    """(processes, cores each) for a study's ``jobs`` independent units (seeds, levels, points) given ``cores``
    (``lstm.threads``): one unit per core while every core has one, its LSTM fits on that core alone, so no core
    waits on another's single-core work (simulation, estimation) or on a joint that trains longer; else the fits
    get the cores. An LSTM's numbers do not depend on how many processes train it (each joint trains on one
    pinned thread), so the split changes the time, not a byte. On a GPU: one unit at a time (the GPU is shared)."""
    if gpu or jobs <= 1 or cores <= 1:
        return 1, max(1, cores)
    outer = min(jobs, cores)
    return outer, max(1, cores // outer)


# --- a Dask cluster for the units ------------------------------------------------------------------

#: the variable that sends every :func:`process_map` of two or more units to a Dask cluster: its scheduler's address
#: (``tcp://host:8786``); unset, empty or ``local``: this machine's cores
SCHEDULER_ENV = "FORCEEST_SCHEDULER"
#: a Dask worker that may start processes of its own (a unit's LSTM pool, a unit's own units): not daemonic
DASK_WORKER_ENV = {"DASK_DISTRIBUTED__WORKER__DAEMON": "False"}


class ClusterError(RuntimeError):
    """The cluster cannot give this checkout's numbers: no scheduler answers, or a worker is not started as one."""


def scheduler() -> str | None:
    """The Dask scheduler's address :data:`SCHEDULER_ENV` gives, or None (this machine's cores)."""
    value = os.environ.get(SCHEDULER_ENV, "").strip()
    return None if value in ("", "local") else value


def worker_env() -> dict[str, str]:
    """What a cluster's worker process must start with (``forceest worker`` starts it so): a local worker's pins
    (:func:`pinned_env`) and the numeric libraries' (``LIBRARY_PINS``, ``BLAS_THREADS``), which cannot wait for
    ``import forceest`` there — ``distributed`` loads numpy before any unit — and :data:`DASK_WORKER_ENV`."""
    env = {k: os.environ.get(k, v) for k, v in BLAS_THREADS.items()}  # as this process's own workers inherit them
    env.update({**pinned_env(), **DASK_WORKER_ENV})
    if has_avx2():
        env.update({k: os.environ.get(k, v) for k, v in LIBRARY_PINS.items()
                    if not os.environ.get(CONFLICTS.get(k, ""))})
    return env


def _outside(jobs: list[tuple]) -> bool:
    """Whether an argument of a job is a path outside this folder (the folder a cluster's workers share)."""
    here = Path.cwd().resolve()
    for job in jobs:
        for arg in job:
            if isinstance(arg, os.PathLike):
                path = (here / arg).resolve()  # an absolute path stays itself
                if path != here and here not in path.parents:
                    return True
    return False


def _machine() -> dict:
    """What, besides the code and the pins, decides a unit's numbers on this machine: the architecture, AVX2, the
    numeric libraries' versions, and whether torch sees a GPU (its fits then run there)."""
    import platform
    from importlib.metadata import version

    import torch

    return {"machine": platform.machine(), "avx2": has_avx2(), "gpu": torch.cuda.is_available(),
            "versions": {m: version(m) for m in ("numpy", "numba", "scipy", "pandas", "torch", "pin", "faiss-cpu")}}


def package_digest() -> str:
    """sha256 over the package's source files (``.py``, ``.json``): the code a unit runs."""
    import hashlib

    package = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for f in sorted(package.rglob("*")):
        if f.suffix in (".py", ".json") and "__pycache__" not in f.parts:
            h.update(f.relative_to(package).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def _start_env() -> dict[str, str]:
    """The environment this process started with (Linux: /proc/self/environ; elsewhere its present one): what its
    libraries read as they loaded."""
    try:
        raw = Path("/proc/self/environ").read_bytes().decode(errors="replace")
    except OSError:
        return dict(os.environ)
    return dict(item.split("=", 1) for item in raw.split("\0") if "=" in item)


def _refusals(where: dict, nthreads: int) -> list[str]:
    """Why this worker process would not give the client's numbers (empty: it would)."""
    start = _start_env()
    wrong = [f"{k}={v}" for k, v in sorted(where["env"].items()) if start.get(k) != v]
    problems = [f"its environment at start lacks {', '.join(wrong)}"] if wrong else []
    ours = _machine()
    problems += [f"its {key} {ours[key]} is not the client's {where['machine'][key]}" for key in ours
                 if ours[key] != where["machine"][key]]
    if package_digest() != where["code"]:
        problems.append("it runs other forceest code (another commit or checkout)")
    if nthreads != 1:
        problems.append(f"it runs {nthreads} units at once (one thread: --nthreads 1)")
    if not Path(where["cwd"]).is_dir():
        problems.append(f"it does not see the client's folder {where['cwd']} (a file system both share)")
    return problems


def _unit(payload: bytes, where: dict):
    """One unit on a cluster's worker, in the client's folder, once :func:`_refusals` finds nothing. Its own units
    stay on its worker's cores."""
    import pickle

    from distributed import get_worker

    worker = get_worker()
    problems = _refusals(where, worker.state.nthreads)
    if problems:
        raise ClusterError(f"Dask worker {worker.address}: {'; '.join(problems)} — start each worker in this "
                           f"checkout with `forceest worker {where['scheduler']}`")
    os.environ.pop(SCHEDULER_ENV, None)
    fn, job = pickle.loads(payload)
    here = os.getcwd()
    os.chdir(where["cwd"])
    try:
        return fn(*job)
    finally:
        os.chdir(here)


def cluster_map(address: str, fn, jobs: list[tuple], connect_s: float = 10.0, wait_s: float = 60.0) -> list:
    """``[fn(*job) for job in jobs]`` on the workers of the Dask cluster at ``address``, results in order: the same
    functions, each seeding its own random numbers, in processes started as a local worker is (checked by each
    unit: :func:`_refusals`), so the same bytes as :func:`process_map` on this machine. A unit's error comes back
    as itself. Each unit goes as one pickle (a module-level ``fn`` by name, its arguments by value)."""
    import pickle
    import warnings

    from distributed import Client

    where = {"env": worker_env(), "machine": _machine(), "code": package_digest(), "cwd": os.getcwd(),
             "scheduler": address}
    try:
        client = Client(address, timeout=f"{connect_s:g}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(f"{SCHEDULER_ENV}={address}: no Dask scheduler answered ({exc}); start one (`dask "
                           f"scheduler`) and its workers (`forceest worker ADDRESS`), or unset {SCHEDULER_ENV} to "
                           f"use this machine's cores") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=wait_s)
        except TimeoutError:
            raise ClusterError(f"{SCHEDULER_ENV}={address}: the scheduler has no worker after {wait_s:g} s; start "
                               f"some with `forceest worker {address}`") from None
        with warnings.catch_warnings():  # a stage's printed output must not tell where its units ran
            warnings.filterwarnings("ignore", message="Sending large graph", category=UserWarning)
            futures = client.map(_unit, [pickle.dumps((fn, job)) for job in jobs], where=where, pure=False)
        _wait(client, futures, address)
        return client.gather(futures)


def _wait(client, futures, address: str, poll_s: float = 30.0) -> None:
    """Until every unit is done; refused when the cluster has lost every worker (its units would wait for ever)."""
    import time

    checked = time.monotonic()
    while not all(f.done() for f in futures):
        time.sleep(0.05)
        if time.monotonic() - checked >= poll_s:
            if not client.scheduler_info().get("workers"):
                raise ClusterError(f"{SCHEDULER_ENV}={address}: the cluster has no worker left and "
                                   f"{sum(not f.done() for f in futures)} unit(s) to run; start workers with "
                                   f"`forceest worker {address}`")
            checked = time.monotonic()
