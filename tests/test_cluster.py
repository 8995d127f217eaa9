"""Issue 43: a stage's units on a Dask cluster — a scheduler and two `forceest worker` processes on the loopback
address, as a lab starts them on its machines — give the bytes of this machine's cores; a worker started otherwise
is refused by name, and so is a scheduler that does not answer."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from forceest.app import cluster
from forceest.base import compute
from forceest.base.config import load_params

REPO = Path(__file__).resolve().parents[1]


def _scheduler(tmp: Path) -> tuple[subprocess.Popen, str]:
    """`dask scheduler` on 127.0.0.1 at a free port; its address once it has written it."""
    file = tmp / "scheduler.json"
    proc = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                             "--port", "0", "--no-dashboard", "--scheduler-file", str(file)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not file.is_file() or not file.read_text().strip():
        assert proc.poll() is None and time.monotonic() < deadline, "the scheduler did not start"
        time.sleep(0.2)
    time.sleep(0.2)  # the file is written whole before the scheduler listens; a moment more
    return proc, json.loads(file.read_text())["address"]


def _workers(address: str, n: int) -> None:
    from distributed import Client

    with Client(address, timeout="60s", set_as_default=False) as client:
        client.wait_for_workers(n, timeout=180)


def _executed(address: str) -> int:
    from distributed import Client

    with Client(address, timeout="60s", set_as_default=False) as client:
        return sum(client.run(lambda dask_worker: dask_worker.state.executed_count).values())


def _stop(*procs: subprocess.Popen) -> None:
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()


@pytest.fixture(scope="module")
def local_cluster(tmp_path_factory):
    """A scheduler and two worker processes, started as the book tells a lab: `forceest worker ADDRESS`."""
    tmp = tmp_path_factory.mktemp("cluster")
    scheduler, address = _scheduler(tmp)
    worker = subprocess.Popen([sys.executable, "-m", "forceest.app.cli", "worker", address, "--nworkers", "2"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp)
    try:
        _workers(address, 2)
        yield address
    finally:
        _stop(worker, scheduler)


def test_a_smoke_study_on_a_local_cluster_gives_the_bytes_of_this_machines_cores(local_cluster, monkeypatch):
    """The smoke variant's sensitivity sweep of the Classic (simulations and LSTM fits, several units): the same CSV
    bytes on the cluster's two workers as on this machine's forked workers, and the cluster did run the units."""
    from forceest.studies.sensitivity import analysis as sensitivity

    params = load_params(REPO / "params" / "smoke.yaml")
    monkeypatch.delenv(compute.SCHEDULER_ENV, raising=False)
    here = sensitivity.run(params, "classic").to_csv(index=False)
    before = _executed(local_cluster)
    monkeypatch.setenv(compute.SCHEDULER_ENV, local_cluster)
    there = sensitivity.run(params, "classic").to_csv(index=False)
    assert _executed(local_cluster) - before == 2  # both units of the sweep (the shared fit's levels, one level's own)
    assert there == here and len(here.splitlines()) > 10


def test_a_unit_error_comes_back_as_itself(local_cluster, monkeypatch):
    monkeypatch.setenv(compute.SCHEDULER_ENV, local_cluster)
    assert compute.process_map(math.sqrt, [1.0, 4.0, 9.0]) == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="math domain error"):
        compute.process_map(math.sqrt, [1.0, -1.0])


def test_a_worker_not_started_as_forceest_worker_is_refused_by_name(tmp_path, monkeypatch):
    """Dask's own `dask worker` with two threads and none of the pins: each unit names what differs and the
    command that starts a worker right, instead of numbers from other kernels."""
    scheduler, address = _scheduler(tmp_path)
    env = {k: v for k, v in os.environ.items() if k not in compute.worker_env()}
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "2",
                               "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _workers(address, 1)
        monkeypatch.setenv(compute.SCHEDULER_ENV, address)
        with pytest.raises(compute.ClusterError) as err:
            compute.process_map(math.sqrt, [1.0, 4.0])
    finally:
        _stop(worker, scheduler)
    text = str(err.value)
    assert text.startswith("Dask worker tcp://127.0.0.1:") and "its environment at start lacks" in text
    assert "--nthreads 1" in text and f"forceest worker {address}" in text
    if compute.has_avx2():
        assert "ONEDNN_MAX_CPU_ISA=AVX2" in text and "NPY_DISABLE_CPU_FEATURES" in text


def test_a_scheduler_that_does_not_answer_is_one_error_naming_the_variable(monkeypatch):
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setenv(compute.SCHEDULER_ENV, f"tcp://127.0.0.1:{port}")
    with pytest.raises(compute.ClusterError, match=f"FORCEEST_SCHEDULER=tcp://127.0.0.1:{port}: no Dask scheduler"):
        compute.cluster_map(f"tcp://127.0.0.1:{port}", math.sqrt, [(1.0,), (4.0,)], connect_s=2)
    monkeypatch.setenv(compute.SCHEDULER_ENV, "local")
    assert compute.process_map(math.sqrt, [1.0, 4.0], workers=1) == [1.0, 2.0]  # "local": this machine's cores


def test_units_asked_to_run_one_at_a_time_or_naming_a_folder_only_this_machine_sees_stay_here(tmp_path, monkeypatch):
    """`workers=1` (one core, or one GPU the units share) and a path outside the working folder (a temporary folder
    of this machine's) keep the units on this machine: no scheduler is asked (this one would not answer)."""
    monkeypatch.setenv(compute.SCHEDULER_ENV, "tcp://127.0.0.1:9")
    monkeypatch.chdir(tmp_path / "..")
    assert compute.process_map(math.sqrt, [1.0, 4.0], workers=1) == [1.0, 2.0]
    elsewhere = Path("/") if Path.cwd() != Path("/") else Path("/tmp")
    assert compute.process_map(os.fspath, [tmp_path, elsewhere]) == [str(tmp_path), str(elsewhere)]
    assert compute._outside([(elsewhere,)]) and not compute._outside([(tmp_path,), (Path("."),)])


@pytest.mark.parametrize(("args", "expected"), [
    (["foo"], "SCHEDULER: expected a Dask scheduler's address such as tcp://HOST:8786, got 'foo'"),
    (["tcp://127.0.0.1:8786", "--nworkers", "0"], "--nworkers: expected a whole number >= 1, got 0"),
])
def test_a_bad_worker_command_is_one_line(args, expected, capsys):
    from forceest.app import cli

    assert cli.main(["worker", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"forceest worker: error: {expected}"


def test_the_worker_command_starts_dask_pinned_and_never_forwards_its_units(monkeypatch):
    monkeypatch.setenv(compute.SCHEDULER_ENV, "tcp://127.0.0.1:8786")
    argv, env = cluster.worker_command("tcp://127.0.0.1:8786", 3)
    assert argv[1:] == ["-m", "distributed.cli.dask_worker", "tcp://127.0.0.1:8786", "--nthreads", "1",
                        "--nworkers", "3", "--no-dashboard"]
    assert compute.SCHEDULER_ENV not in env and env["OMP_NUM_THREADS"] == "1"
    assert env["DASK_DISTRIBUTED__WORKER__DAEMON"] == "False"
    assert all(env[k] == v for k, v in compute.worker_env().items())
