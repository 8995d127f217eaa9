"""``make repro`` in lanes: the pipeline's stages, each by ``dvc repro --single-item``, several at once.

    python -m forceest.app.repro [-j N] [STAGE ...]

``dvc repro`` runs one stage at a time, and most stages keep one core busy (a figure, the report, the book, a
study's tail); the studies need only the params check, so they can run beside the paper's own chain. DVC releases
its repository lock while a stage's command runs, so stages started from separate processes run at once (DVC's
parallel stage execution; ``--wait-for-lock`` queues each process for the moments it needs the repository lock:
reading the graph, hashing, writing ``dvc.lock``; the scheduler reads ``dvc.lock`` under that lock too). This
module is the scheduler DVC leaves to its user:

- the stages are those of DVC's own plan for ``dvc repro [STAGE ...]`` (``plan_repro`` on its active graph: frozen
  stages, groups and ``file:stage`` targets as DVC has them); a stage starts once every stage upstream of it in
  that plan has finished;
- what runs is what ``dvc repro`` would run: the stages ``dvc status`` lists, and a stage downstream of one whose
  outputs changed (their entries in ``dvc.lock`` before and after). DVC itself decides again when it is started,
  so a stage whose deps turn out unchanged is skipped by DVC as it would be in one ``dvc repro``;
- of the stages that may start, the one with the longest remaining chain of work goes first (its weight: a finished
  run's ``results/timings``, else :data:`WEIGHTS`, measured);
- a failed stage stops every start after it; the ones running finish (their outputs are whole), its output is
  shown, and the exit status is 1; however the scheduler ends (Ctrl-C, SIGTERM passed on, an error of its own), it
  waits for the stages it started;
- every stage's own numbers do not depend on what runs beside it (thread counts come from params.yaml, never from
  the load), so the outputs and ``dvc.lock`` are the bytes of one ``dvc repro`` (the end-to-end test runs both).

At the end it prints, and writes to ``results/timings/run.json``, the run's wall time and the CPU-seconds of all
the processes it waited for: their ratio is how many cores the run kept busy.
"""

from __future__ import annotations

import contextlib
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import yaml
import zc.lockfile
from dvc.exceptions import DvcException
from dvc.repo import Repo
from dvc.repo.reproduce import collect_stages, get_active_graph, plan_repro
from dvc.utils.serialize import modify_yaml
from ruamel.yaml.comments import CommentedMap

from forceest.base import io, yamlio
from forceest.base.errors import OneLineParser

#: CPU-seconds of a stage family (the name before ``@``) in a default run, from the runner's records at 90be53b
#: and 3007ec8 (CHANGELOG): only an order in which to start stages; a finished run's own records replace them
WEIGHTS = {"replicate": 500, "curve": 400, "sensitivity": 350, "transfer": 180, "train": 200, "calibration": 100,
           "data": 80, "units": 40, "analysis": 30, "report": 30, "book": 60, "factorial": 30,
           "diagnostics": 30}  # diagnostics: the report's share it took over (its anatomy and identified tables)
DEFAULT_WEIGHT = 10.0


#: the stage families that run their work over ``lstm.threads`` processes (the recordings, the calibration's
#: seeds, the joints, a study's units); every other stage keeps one core busy
PARALLEL = frozenset({"data", "calibration", "train", "estimate", "replicate", "curve", "sensitivity", "transfer",
                      "factorial", "units"})


def default_jobs() -> int:
    """As many stages at once as cores. Measured on two (CHANGELOG 2026-12-24): both data stages at once 102 s
    against 175 s one after the other (a data stage keeps 1.3 cores busy); both train stages 328 s at once against
    323 s one after the other (each keeps 1.6 busy): four processes on two cores cost nothing there, an idle core
    did."""
    return os.cpu_count() or 1


def threads(root: Path) -> int:
    """``lstm.threads`` of the checkout's params.yaml (1 where it cannot be read: the params stage says why)."""
    try:
        value = (yamlio.read_yaml(root / "params.yaml") or {}).get("lstm", {}).get("threads", 1)
        return value if isinstance(value, int) and value >= 1 else 1
    except (ValueError, AttributeError):
        return 1


def needs(names, per_stage: int) -> dict[str, int]:
    """The cores a stage keeps busy: ``per_stage`` for a family of :data:`PARALLEL`, else one."""
    return {n: per_stage if n.split("@")[0] in PARALLEL else 1 for n in names}


def _dvc(root: Path) -> list[str]:
    exe = Path(sys.executable).with_name("dvc")
    return [str(exe) if exe.exists() else "dvc", "--cd", str(root)]


def graph(root: Path, targets: list[str] | None = None) -> tuple[dict[str, set[str]], list[str], set[str]]:
    """The stages one ``dvc repro [targets]`` would take, in DVC's own plan (``plan_repro`` on its active graph:
    a frozen stage cut off from what is upstream of it, group and ``file:stage`` targets as DVC reads them), each
    with the stages of the plan directly upstream of it; the plan's order; its always-changed stages."""
    try:
        with contextlib.chdir(root), Repo(str(root)) as repo:  # a stage's address is relative to the cwd
            active = get_active_graph(repo.index.graph)
            plan = plan_repro(active, collect_stages(repo, targets or ["dvc.yaml"]))
            names = {s.addressing for s in plan}
            upstream = {s.addressing: {d.addressing for d in active.successors(s)} & names for s in plan}
            return upstream, [s.addressing for s in plan], {s.addressing for s in plan if s.always_changed}
    except DvcException as exc:
        raise SystemExit(f"forceest.app.repro: {exc} (in {root})") from None


def order_lock(root: Path, kept: list[str], order: list[str]) -> bool:
    """Put ``dvc.lock``'s stages in the order one ``dvc repro`` leaves them: the entries it had before in their
    order, then the new ones in DVC's plan (stages finishing in another order append theirs in another order).
    Rewritten by DVC's own YAML writer; whether anything moved."""
    path = root / "dvc.lock"
    if not path.is_file():
        return False
    with modify_yaml(str(path)) as data:
        stages = data.get("stages") or {}
        rank = {n: i for i, n in enumerate([*kept, *(n for n in order if n not in kept)])}
        want = sorted(stages, key=lambda n: (rank.get(n, len(rank)), n))
        if list(stages) == want:
            return False
        data["stages"] = CommentedMap((n, stages[n]) for n in want)
    return True


def changed(root: Path) -> set[str]:
    """The stages ``dvc status`` lists as changed (deps, params, outputs missing or modified)."""
    r = subprocess.run([*_dvc(root), "status", "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"forceest.app.repro: dvc status failed in {root}:\n{(r.stdout + r.stderr)[-3000:]}")
    return set(json.loads(r.stdout or "{}"))


def lock_outs(root: Path) -> dict[str, list]:
    """Each stage's ``outs`` entries in ``dvc.lock`` (empty where there is no lock yet)."""
    path = root / "dvc.lock"
    if not path.is_file():
        return {}
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    with _repo_lock(root):  # DVC rewrites dvc.lock in place, holding this lock
        text = path.read_text()
    stages = (yaml.load(text, Loader=loader) or {}).get("stages", {})
    return {name: entry.get("outs", []) for name, entry in stages.items()}


@contextlib.contextmanager
def _repo_lock(root: Path, poll_s: float = 0.05):
    """DVC's repository lock (``.dvc/tmp/lock``, a ``zc.lockfile`` as DVC takes it), waited for."""
    path = root / ".dvc" / "tmp" / "lock"
    if not path.parent.is_dir():
        yield
        return
    while True:
        try:
            lock = zc.lockfile.LockFile(str(path))
            break
        except zc.lockfile.LockError:
            time.sleep(poll_s)
    try:
        yield
    finally:
        lock.close()


def weights(root: Path, names) -> dict[str, float]:
    """A stage's expected CPU-seconds: its record from the last run here, else its family's in :data:`WEIGHTS`."""
    seen = {}
    for p in (root / "results" / "timings").glob("*.json"):
        try:
            rec = json.loads(p.read_text())
            seen[rec["stage"]] = float(rec["cpu_seconds"])
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return {n: seen.get(n, WEIGHTS.get(n.split("@")[0], DEFAULT_WEIGHT)) for n in names}


def remaining(upstream: dict[str, set[str]], weight: dict[str, float]) -> dict[str, float]:
    """A stage's weight plus the heaviest chain of stages downstream of it: the work that waits on it."""
    downstream = {n: set() for n in upstream}
    for n, ups in upstream.items():
        for u in ups:
            downstream[u].add(n)
    memo: dict[str, float] = {}

    def chain(n: str) -> float:
        if n not in memo:
            memo[n] = weight[n] + max((chain(d) for d in downstream[n]), default=0.0)
        return memo[n]

    return {n: chain(n) for n in upstream}


class Plan:
    """Which stage starts next, and which are settled; no processes (``run`` starts them)."""

    def __init__(self, upstream: dict[str, set[str]], to_run: set[str], priority: dict[str, float],
                 need: dict[str, int] | None = None, cores: int = 1 << 30):
        self.upstream, self.to_run, self.priority = upstream, set(to_run), priority
        self.need, self.cores = need or {}, cores
        self.pending = set(upstream)
        self.settled: set[str] = set()
        self.moved: set[str] = set()  # stages whose outputs changed: what is downstream of them runs
        self.skipped: list[str] = []

    def startable(self, running) -> list[str]:
        """The stages that may start now, most remaining work first; settles the ones with nothing to do."""
        while True:
            ready = [n for n in self.pending if n not in running and self.upstream[n] <= self.settled]
            idle = [n for n in ready if n not in self.to_run and not self.upstream[n] & self.moved]
            if not idle:
                return sorted(ready, key=lambda n: (-self.priority[n], n))
            for n in idle:
                self.pending.discard(n)
                self.settled.add(n)
                self.skipped.append(n)

    def fits(self, running, jobs: int) -> list[str]:
        """What to start now: in order of :meth:`startable`, at most ``jobs`` running, each stage whose cores fit
        beside those running where a core budget is set (a stage alone always starts)."""
        used = sum(self.need.get(n, 1) for n in running)
        out = []
        for n in self.startable(running):
            if len(running) + len(out) >= jobs:
                break
            need = self.need.get(n, 1)
            if used + need <= self.cores or not (running or out):
                out.append(n)
                used += need
        return out

    def finished(self, name: str, outs_moved: bool) -> None:
        self.pending.discard(name)
        self.settled.add(name)
        if outs_moved:
            self.moved.add(name)


def _start(root: Path, name: str, logs: Path):
    log = tempfile.TemporaryFile("w+b", dir=logs)  # noqa: SIM115 (closed when the stage ends)
    cmd = [*_dvc(root), "--wait-for-lock", "repro", "--single-item", name]
    # its own process group: a signal passed on reaches DVC and the command DVC runs (a SIGTERM to DVC alone
    # ended DVC and left its stage's runner and kernel running, orphans of init)
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True), log


def _wait_any(running: dict, poll_s: float = 0.25) -> tuple[str, int]:
    while True:
        for name, (proc, _log, _t0) in running.items():
            rc = proc.poll()
            if rc is not None:
                return name, rc
        time.sleep(poll_s)


#: what DVC prints after every stage it runs (one `dvc repro` prints it once, at its end): left out, said once
_HINTS = ("To track the changes with git", "git add ", "To enable auto staging", "dvc config core.autostage",
          "Use `dvc push` to send your updates")


def _quiet(text: str) -> str:
    lines = [ln for ln in text.splitlines() if not ln.strip().startswith(_HINTS)]
    return "\n".join(lines).strip("\n")


def _say(text: str) -> None:
    print(text, flush=True)  # as each stage ends, also when make's output goes to a file


def run(root: Path, jobs: int, targets: list[str], say: Callable[[str], None] = _say,
        cores: int | None = None) -> int:
    """Reproduce ``targets`` (every stage where none) with up to ``jobs`` stages at once, and, where ``cores`` is
    given, no more cores asked for than that (:func:`needs`); the exit status."""
    root = Path(root).resolve()
    t0, cpu0 = time.perf_counter(), _children_cpu()
    listed = changed(root)  # first: DVC's own words for a dvc.yaml it cannot read
    upstream, order, always = graph(root, targets)
    kept = list(lock_outs(root))
    plan = Plan(upstream, listed & set(upstream), remaining(upstream, weights(root, upstream)),
                needs(upstream, threads(root)), cores or 1 << 30)
    say(f"forceest.app.repro: {len(plan.to_run - always)} of {len(upstream)} stages changed"
        + (f" (and {', '.join(sorted(always))}, always run)" if always else "")
        + f", up to {jobs} at once" + (f" within {cores} cores" if cores else ""))
    with tempfile.TemporaryDirectory(prefix="forceest-repro-") as tmp:
        failed, ran = _loop(root, plan, jobs, Path(tmp), say)
    order_lock(root, kept, order)
    seconds, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    summary = {"jobs": jobs, "cores": cores, "stages_run": len(ran), "seconds": round(seconds, 1),
               "cpu_seconds": round(cpu, 1), "cores_busy": round(cpu / seconds, 2) if seconds > 0 else None,
               "failed": failed, "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if set(ran) - always:  # a run that only re-checked the params keeps the last run's record
        io.write_json(root / "results" / "timings" / "run.json", summary)
        say("forceest.app.repro: dvc.lock is where DVC keeps what ran (`git status` shows whether it changed)")
    stages = f"{len(ran)} stage{'' if len(ran) == 1 else 's'}"
    say(f"forceest.app.repro: {stages} started in {seconds:.0f} s, {cpu:.0f} CPU-s of the processes it waited for "
        f"({summary['cores_busy']} cores busy){'; failed: ' + ', '.join(failed) if failed else ''}")
    return 1 if failed else 0


_RUNNING: dict[str, tuple] = {}  #: the stages' processes, for a SIGTERM to reach


def _on_term(signum, _frame) -> None:
    """SIGTERM (a time-out, a cancelled job) or Ctrl-C: passed on to each running stage's process group (DVC and the
    command it runs), which the scheduler then waits for."""
    for proc, _log, _t in _RUNNING.values():
        try:
            os.killpg(proc.pid, signum)
        except ProcessLookupError:  # that stage has just ended
            pass
    raise SystemExit(128 + signum)


def _loop(root: Path, plan: Plan, jobs: int, logs: Path, say) -> tuple[list[str], list[str]]:
    running = _RUNNING
    running.clear()
    failed: list[str] = []
    ran: list[str] = []
    before = lock_outs(root)
    try:
        while True:
            for name in [] if failed else plan.fits(running, jobs):
                proc, log = _start(root, name, logs)
                running[name] = (proc, log, time.perf_counter())
                ran.append(name)
                say(f"forceest.app.repro: started {name} ({len(running)} running)")
            if not running:
                return failed, ran
            name, rc = _wait_any(running)
            proc, log, started = running.pop(name)
            log.seek(0)
            text = log.read().decode("utf-8", errors="replace")
            log.close()
            shown = _quiet(text)
            say(shown) if shown else None
            if rc != 0:
                failed.append(name)
                say(f"forceest.app.repro: {name} FAILED (exit {rc}); no stage starts after it, "
                    f"{len(running)} still running finish")
                continue
            after = lock_outs(root)
            plan.finished(name, after.get(name) != before.get(name))
            before[name] = after.get(name)
            say(f"forceest.app.repro: {name} done in {time.perf_counter() - started:.0f} s")
    finally:  # never an orphan: on a signal the stages got it too (_on_term); on any other way out they finish
        for proc, log, _t in running.values():
            proc.wait()
            log.close()


def _children_cpu() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="python -m forceest.app.repro", description=(
        "Reproduce the DVC pipeline with several stages at once: the same outputs and dvc.lock as `dvc repro`."))
    ap.add_argument("stages", nargs="*", help="stages to reproduce, with what they need (default: every stage)")
    ap.add_argument("-j", "--jobs", type=int, default=default_jobs(),
                    help=f"stages at once, at most (default: the cores, here {default_jobs()})")
    ap.add_argument("--cores", type=int, default=None,
                    help="a budget: the cores the stages running at once may ask for together, a stage of the "
                         "data, the calibration, training, estimation or a study counting lstm.threads (default: "
                         "none, --jobs alone; for a machine short of memory)")
    ap.add_argument("--root", type=Path, default=Path.cwd(), help="the checkout (default: the current folder)")
    args = ap.parse_args(argv)
    for name in ("jobs", "cores"):
        value = getattr(args, name)
        if value is not None and value < 1:
            ap.error(f"--{name}: expected a whole number >= 1, got {value}")
    for signum in (signal.SIGTERM, signal.SIGINT):  # the stages run in groups of their own: no terminal reaches them
        signal.signal(signum, _on_term)
    return run(args.root, args.jobs, args.stages, cores=args.cores)


if __name__ == "__main__":
    sys.exit(main())
