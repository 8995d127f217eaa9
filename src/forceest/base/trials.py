"""The Optuna study a calibration runs in (``python -m forceest.app.calibrate``): its storage, its sampler, the trials
its budget counts, and the trials a stopped worker left running — so that a calibration stopped part-way (a killed
process, a machine that went down) runs again from where it stood, recomputing only its unfinished trials.

A stopped worker's trial is marked failed and named in the study (a user attribute ``stopped:N``): it takes no
place in the budget, and it is asked again with the numbers it had (:func:`sampler`). Any other failed trial (an
objective that was not a number) counts, so a search cannot ask the same failing trial for ever.
"""

from __future__ import annotations

import time
from pathlib import Path

#: the Optuna whose CMA-ES draws :class:`_Draws` stands in for (``CmaEsSampler.sample_relative``)
OPTUNA_DRAWS = "5.0.0"


def storage(url: str):
    """Optuna storage for ``url``: a journal file on one machine, or a database URL for several."""
    if "://" in url:
        return url  # an RDB URL: workers on several machines
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    return JournalStorage(JournalFileBackend(url))


def stopped(st) -> set[int]:
    """The numbers of the trials a stopped worker left (marked by :func:`fail_orphans`)."""
    return {int(k.split(":", 1)[1]) for k in st.user_attrs if k.startswith("stopped:")}


def counted(st) -> int:
    """The trials of ``st`` its budget counts: every one but a stopped worker's."""
    return len(st.get_trials(deepcopy=False)) - len(stopped(st))


def stop_at(budget: int):
    """An ``optimize`` callback: stop once the budget's trials are counted (:func:`counted`)."""
    def callback(study, _trial) -> None:
        if counted(study) >= budget:
            study.stop()
    return callback


class _Draws:
    """The random draws CMA-ES makes for one trial, from a generator seeded by the sampler's seed and the trial's
    place ``k`` (its number less the stopped trials before it). Optuna seeds each ask with a draw plus the trial's
    number; ``shift`` (number − k) is taken off that draw, so the ask's seed follows the place alone: a trial asked
    again after a stopped worker's (a later number, the same place) gets the numbers the stopped one got."""

    ASK_HIGH = 2**16  # Optuna's draw for an ask's seed: ``randint(1, 2**16) + trial.number``

    def __init__(self, seed: int, k: int, shift: int):
        import numpy as np

        self.rng, self._draws, self._shift = self, np.random.RandomState([seed, k]), shift

    def randint(self, low: int, high: int) -> int:
        draw = int(self._draws.randint(low, high))
        return draw - self._shift if high == self.ASK_HIGH else draw


def sampler(x0: dict[str, float], seed: int):
    """Optuna's CMA-ES whose draws for a trial follow ``seed`` and the trial's place (:class:`_Draws`), not the
    process (Optuna's own generator starts again in every process, and each ask adds the trial's number): a
    calibration stopped part-way and run again with one worker asks its unfinished trials with the same numbers,
    and writes the record of an uninterrupted run. With another Optuna than :data:`OPTUNA_DRAWS`, its own sampler
    (a resumed run then asks other trials: said once)."""
    import sys

    import optuna
    from optuna.samplers import CmaEsSampler

    if optuna.__version__ != OPTUNA_DRAWS:
        print(f"forceest calibrate: optuna {optuna.__version__}, not {OPTUNA_DRAWS}: a calibration resumed after "
              f"a stop asks other trials than an uninterrupted one", file=sys.stderr)
        return CmaEsSampler(x0=x0, sigma0=0.2, seed=seed)

    class Resumable(CmaEsSampler):
        def sample_relative(self, study, trial, search_space):
            k = trial.number - sum(n < trial.number for n in stopped(study))
            self._cma_rng = _Draws(seed, k, trial.number - k)  # noqa: SLF001 - the draws this trial makes
            return super().sample_relative(study, trial, search_space)

    return Resumable(x0=x0, sigma0=0.2, seed=seed)


def process_name(pid: int | None = None) -> str:
    """A worker process as its trials name it: host, process id and the process's start (Linux: clock ticks since
    boot, so a process id used again is another name)."""
    import os
    import socket

    pid = os.getpid() if pid is None else pid
    return f"{socket.gethostname()}:{pid}:{_started(pid)}"


def _started(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return ""


def _gone(name: str) -> bool:
    """Whether the worker process ``name`` (:func:`process_name`) of this machine has ended (or was killed and is
    not yet reaped: a zombie answers the signal too). Another machine's: never (its own `join` looks)."""
    import os
    import socket

    host, pid, start = (name.split(":") + ["", ""])[:3]
    if host != socket.gethostname() or not pid.isdigit():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state == "Z" or (bool(start) and _started(int(pid)) not in ("", start))


def fail_orphans(st, grace_s: float = 30.0) -> int:
    """Mark failed, and name as stopped, the trials a stopped worker of this machine left running, so that they are
    asked again: its process gone, or (stopped before it could name itself) no process named ``grace_s`` after the
    trial started — waited for here, as a worker names itself at once. The number marked."""
    import datetime

    from optuna.trial import TrialState

    running = st.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    unnamed = [t for t in running if "process" not in t.user_attrs and t.datetime_start is not None]
    if unnamed:
        age = (datetime.datetime.now() - max(t.datetime_start for t in unnamed)).total_seconds()
        time.sleep(min(grace_s, max(0.0, grace_s - age)))
        named = {t.number for t in st.get_trials(deepcopy=False) if "process" in t.user_attrs}
        unnamed = [t for t in unnamed if t.number not in named]
    orphans = [t for t in running if "process" in t.user_attrs and _gone(t.user_attrs["process"])] + unnamed
    for t in orphans:
        st.set_user_attr(f"stopped:{t.number}", True)  # one key a trial: no machine overwrites another's
        st.tell(t.number, state=TrialState.FAIL, skip_if_finished=True)
    return len(orphans)


def settle(st, wait_s: float, poll_s: float = 1.0) -> int:
    """Wait up to ``wait_s`` for the trials other machines still run (a budget counts them as they start); the
    number still running then."""
    from optuna.trial import TrialState

    deadline = time.monotonic() + wait_s
    while True:
        running = len(st.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))
        if not running or time.monotonic() >= deadline:
            return running
        time.sleep(poll_s)
