"""The Optuna study a calibration runs in (``python -m forceest.calibrate``): its storage, its sampler, the trials
its budget counts, and the trials a stopped worker left running — so that a calibration stopped part-way (a killed
process, a machine that went down) runs again from where it stood, recomputing only its unfinished trials."""

from __future__ import annotations

import time
from pathlib import Path


def storage(url: str):
    """Optuna storage for ``url``: a journal file on one machine, or a database URL for several."""
    if "://" in url:
        return url  # an RDB URL: workers on several machines
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    return JournalStorage(JournalFileBackend(url))


class _Draws:
    """The random draws CMA-ES makes for one trial, from a generator seeded by the sampler's seed and the number of
    trials complete. Optuna seeds each ask with a draw plus the trial's number; ``shift`` (that number less the
    trials complete) is taken off that draw, so the ask's seed follows the trials complete alone: a trial asked
    again after a stopped worker's (a later number) gets the numbers the stopped one got."""

    ASK_HIGH = 2**16  # Optuna's draw for an ask's seed: ``randint(1, 2**16) + trial.number``

    def __init__(self, seed: int, shift: int):
        import numpy as np

        self.rng, self._draws, self._shift = self, np.random.RandomState(seed), shift

    def randint(self, low: int, high: int) -> int:
        draw = int(self._draws.randint(low, high))
        return draw - self._shift if high == self.ASK_HIGH else draw


def sampler(x0: dict[str, float], seed: int):
    """Optuna's CMA-ES whose draws for a trial follow ``seed`` and the trials complete (:class:`_Draws`), not the
    process (Optuna's own generator starts again in every process, and each ask adds the trial's number): a
    calibration stopped part-way and run again asks its unfinished trials with the same numbers, so one worker's
    record is the bytes of an uninterrupted run."""
    from optuna.samplers import CmaEsSampler
    from optuna.trial import TrialState

    class Resumable(CmaEsSampler):
        def sample_relative(self, study, trial, search_space):
            done = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
            self._cma_rng = _Draws(seed * 100_003 + done, trial.number - done)  # noqa: SLF001 - a trial's draws
            return super().sample_relative(study, trial, search_space)

    return Resumable(x0=x0, sigma0=0.2, seed=seed)


#: the trials that count towards the budget: every one not failed (a failed one is a stopped worker's, run again)
COUNTED = ("COMPLETE", "RUNNING", "WAITING")


def counted_states() -> tuple:
    from optuna.trial import TrialState

    return tuple(TrialState[n] for n in COUNTED)


def counted(st) -> int:
    """The trials of ``st`` its budget counts."""
    return len(st.get_trials(deepcopy=False, states=counted_states()))


def fail_orphans(st, grace_s: float = 30.0) -> int:
    """Mark failed the trials a stopped worker of this machine left running, so that they are asked again: its
    process gone, or (stopped before it could name itself) no process named ``grace_s`` after the trial started —
    waited for here, as a worker names itself at once. Another machine's are its own `join`'s to mark. The number
    marked."""
    import datetime
    import os
    import socket

    from optuna.trial import TrialState

    def gone(t) -> bool:
        host, _, pid = str(t.user_attrs.get("process", "")).rpartition(":")
        if host != socket.gethostname():
            return False
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        try:  # a killed worker not yet reaped (a zombie) answers the signal too
            return Path(f"/proc/{int(pid)}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
        except (OSError, IndexError):
            return False

    running = st.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    unnamed = [t for t in running if "process" not in t.user_attrs and t.datetime_start is not None]
    if unnamed:
        age = (datetime.datetime.now() - max(t.datetime_start for t in unnamed)).total_seconds()
        time.sleep(max(0.0, grace_s - age))
        named = {t.number for t in st.get_trials(deepcopy=False) if "process" in t.user_attrs}
        unnamed = [t for t in unnamed if t.number not in named]
    stopped = [t for t in running if "process" in t.user_attrs and gone(t)] + unnamed
    for t in stopped:
        st.tell(t.number, state=TrialState.FAIL)
    return len(stopped)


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
