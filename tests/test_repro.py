"""`make repro`'s lanes (forceest.app.repro): the order it starts stages in, and, on a four-stage DVC pipeline of its
own, that two stages run at once, that it runs what `dvc repro` would run and leaves the same dvc.lock, and that a
failed stage stops what depends on it with the stage named."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from forceest.app import repro

MAKER = '''import sys, time, pathlib
name, *inputs = sys.argv[1:]
t0 = time.time()
time.sleep(float(pathlib.Path("sleep.txt").read_text()) if name in ("b", "c") else 0)
text = "".join(pathlib.Path(f"{i}.txt").read_text() for i in inputs) + pathlib.Path(f"{name}.src").read_text()
pathlib.Path(f"{name}.txt").write_text(text)
pathlib.Path("times").mkdir(exist_ok=True)
pathlib.Path(f"times/{name}").write_text(f"{t0} {time.time()}")
'''
PIPELINE = {"a": [], "b": ["a"], "c": ["a"], "d": ["b", "c"]}


def _env() -> dict:
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}


def _dvc_yaml() -> str:
    lines = ["stages:"]
    for name, inputs in PIPELINE.items():
        slow = ["sleep.txt"] if name in ("b", "c") else []
        deps = ", ".join(["mk.py", *slow, f"{name}.src", *(f"{i}.txt" for i in inputs)])
        lines += [f"  {name}:", f"    cmd: python mk.py {name} {' '.join(inputs)}".rstrip(),
                  f"    deps: [{deps}]", f"    outs: [{name}.txt]"]
    return "\n".join(lines) + "\n"


@pytest.fixture
def tiny(tmp_path) -> Path:
    root = tmp_path / "tiny"
    root.mkdir()
    (root / "mk.py").write_text(MAKER)
    (root / "sleep.txt").write_text("1.5")
    for name in PIPELINE:
        (root / f"{name}.src").write_text(f"{name}\n")
    (root / "dvc.yaml").write_text(_dvc_yaml())
    subprocess.run(["dvc", "init", "-q", "--no-scm"], cwd=root, env=_env(), check=True)
    subprocess.run(["dvc", "config", "core.analytics", "false"], cwd=root, env=_env(), check=True)
    return root


def _lanes(root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forceest.app.repro", "--root", str(root), *args], env=_env(),
                          capture_output=True, text=True, timeout=600)


def _ran(out: str) -> set[str]:
    return {ln.split("'")[1] for ln in out.splitlines() if ln.startswith("Running stage '")}


def _span(root: Path, name: str) -> tuple[float, float]:
    t0, t1 = (root / "times" / name).read_text().split()
    return float(t0), float(t1)


def test_the_longest_remaining_work_starts_first_and_idle_stages_settle():
    up = {"p": set(), "study": {"p"}, "data": {"p"}, "train": {"data"}, "fig": {"train"}, "book": {"fig", "study"}}
    w = {"p": 1, "study": 50, "data": 10, "train": 30, "fig": 1, "book": 5}
    prio = repro.remaining(up, w)
    assert prio["data"] == 10 + 30 + 1 + 5 and prio["study"] == 55 and prio["p"] == 1 + 55
    plan = repro.Plan(up, set(up), prio)
    assert plan.startable({}) == ["p"]
    plan.finished("p", outs_moved=False)
    assert plan.startable({}) == ["study", "data"]  # both need only p; the study's 55 before data's 46
    # an incremental run: only "train" listed by dvc status; its outputs did not move, so nothing after it runs
    plan = repro.Plan(up, {"train"}, prio)
    assert plan.startable({}) == ["train"] and set(plan.skipped) == {"p", "study", "data"}
    plan.finished("train", outs_moved=False)
    assert plan.startable({}) == [] and set(plan.skipped) == set(up) - {"train"}
    plan = repro.Plan(up, {"train"}, prio)
    plan.startable({})
    plan.finished("train", outs_moved=True)
    assert plan.startable({}) == ["fig"]  # what its changed outputs reach


def test_stages_start_only_while_their_cores_fit_and_a_big_one_alone():
    up = {"p": set(), "replicate@si": {"p"}, "replicate@classic": {"p"}, "fig1": {"p"}, "fig2": {"p"}}
    need = repro.needs(up, 2)
    assert need == {"p": 1, "replicate@si": 2, "replicate@classic": 2, "fig1": 1, "fig2": 1}
    prio = repro.remaining(up, {"p": 1, "replicate@si": 50, "replicate@classic": 40, "fig1": 2, "fig2": 1})
    plan = repro.Plan(up, set(up), prio, need, cores=2)
    plan.finished("p", outs_moved=False)
    assert plan.fits({}, jobs=4) == ["replicate@si"]  # two cores: the two-core study alone
    assert plan.fits({"replicate@si": None}, jobs=4) == []  # nothing fits beside it, not even a figure
    plan.finished("replicate@si", outs_moved=False)
    assert plan.fits({}, jobs=4) == ["replicate@classic"]
    assert plan.fits({"fig1": None}, jobs=4) == ["fig2"]  # the study waits, the other one-core stage fills in
    assert repro.Plan(up, set(up), prio, need, cores=1).fits({}, jobs=4) == ["p"]
    big = repro.Plan({"x": set()}, {"x"}, {"x": 1}, {"x": 8}, cores=2)
    assert big.fits({}, jobs=2) == ["x"]  # more than the machine has: it runs, alone
    wide = repro.Plan(up, set(up), prio, need, cores=8)
    wide.finished("p", outs_moved=False)
    assert wide.fits({}, jobs=3) == ["replicate@si", "replicate@classic", "fig1"]  # jobs caps the count


def test_weights_come_from_the_last_runs_records_else_the_measured_table(tmp_path):
    (tmp_path / "results" / "timings").mkdir(parents=True)
    (tmp_path / "results" / "timings" / "03_train_si.json").write_text(json.dumps(
        {"stage": "train@si", "cpu_seconds": 12.5, "seconds": 10}))
    (tmp_path / "results" / "timings" / "broken.json").write_text("{")
    w = repro.weights(tmp_path, ["train@si", "train@classic", "fig3_filter"])
    assert w == {"train@si": 12.5, "train@classic": repro.WEIGHTS["train"], "fig3_filter": repro.DEFAULT_WEIGHT}


@pytest.mark.slow
def test_two_at_once_the_same_lock_as_dvc_repro_and_only_what_must_rerun(tiny, tmp_path):
    plain = tmp_path / "plain"
    shutil.copytree(tiny, plain)
    r = _lanes(tiny, "-j", "2", "--cores", "2")  # one core each: both fit on two, whatever this machine has
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert _ran(r.stdout) == set(PIPELINE)
    (b0, b1), (c0, c1) = _span(tiny, "b"), _span(tiny, "c")
    assert max(b0, c0) < min(b1, c1), "b and c (each needs only a) did not run at the same time"
    assert (tiny / "d.txt").read_text() == "a\nb\na\nc\nd\n"
    summary = json.loads((tiny / "results" / "timings" / "run.json").read_text())
    assert summary["stages_run"] == 4 and summary["failed"] == [] and summary["cpu_seconds"] > 0
    subprocess.run(["dvc", "repro", "-q"], cwd=plain, env=_env(), check=True, capture_output=True)
    assert (tiny / "dvc.lock").read_bytes() == (plain / "dvc.lock").read_bytes()

    r = _lanes(tiny)  # nothing changed: nothing starts
    assert r.returncode == 0 and _ran(r.stdout) == set() and "0 of 4 stages changed" in r.stdout, r.stdout
    (tiny / "sleep.txt").write_text("0.0")  # b's and c's deps change, their outputs do not: d does not run
    r = _lanes(tiny)
    assert r.returncode == 0 and _ran(r.stdout) == {"b", "c"}, r.stdout
    (tiny / "b.src").write_text("B\n")  # b's output changes: d runs after it, c and a do not
    r = _lanes(tiny)
    assert r.returncode == 0 and _ran(r.stdout) == {"b", "d"}, r.stdout
    assert (tiny / "d.txt").read_text() == "a\nB\na\nc\nd\n"
    (plain / "sleep.txt").write_text("0.0")
    (plain / "b.src").write_text("B\n")
    subprocess.run(["dvc", "repro", "-q"], cwd=plain, env=_env(), check=True, capture_output=True)
    assert (tiny / "dvc.lock").read_bytes() == (plain / "dvc.lock").read_bytes()
    (tiny / "c.src").write_text("C\n")  # a target as DVC names it: that stage and what it needs, not what follows
    r = _lanes(tiny, "dvc.yaml:c")
    assert r.returncode == 0 and _ran(r.stdout) == {"c"}, r.stdout


@pytest.mark.slow
def test_a_failed_stage_is_named_and_what_depends_on_it_never_starts(tiny):
    text = (tiny / "dvc.yaml").read_text().replace("cmd: python mk.py c a", 'cmd: python -c "raise SystemExit(3)"')
    (tiny / "dvc.yaml").write_text(text)
    r = _lanes(tiny, "-j", "2")
    assert r.returncode == 1
    assert "c FAILED" in r.stdout and "failed: c" in r.stdout, r.stdout
    assert _ran(r.stdout) == {"a", "b", "c"} and not (tiny / "d.txt").exists()


def test_an_unknown_stage_or_a_dvc_yaml_dvc_cannot_read_is_one_message(tiny):
    r = _lanes(tiny, "nosuch")
    assert r.returncode == 1 and "Stage 'nosuch' not found inside 'dvc.yaml'" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    (tiny / "dvc.yaml").write_text(_dvc_yaml().replace("cmd: python mk.py a", "cmd: false"))
    r = _lanes(tiny)
    assert r.returncode == 1 and "dvc status failed" in r.stderr and "cmd" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    r = _lanes(tiny, "-j", "0")
    assert r.returncode == 2 and "--jobs: expected a whole number >= 1" in r.stderr
    r = _lanes(tiny, "--cores", "-1")
    assert r.returncode == 2 and "--cores: expected a whole number >= 1" in r.stderr


@pytest.mark.parametrize("signum", ["SIGTERM", "SIGINT"])
def test_a_signal_to_the_scheduler_reaches_the_command_each_stage_runs(tiny, signum):
    """A SIGTERM (a time-out, a cancelled job) or Ctrl-C to ``forceest.app.repro`` ends every stage's command as well as
    DVC: passed to DVC alone, it ended DVC and left the stage's runner and kernel running as orphans of init."""
    import signal
    import time

    (tiny / "mk.py").write_text("import os, pathlib, sys, time\n"
                                "pathlib.Path(f'pid_{sys.argv[1]}').write_text(str(os.getpid()))\n"
                                "time.sleep(300)\n")
    proc = subprocess.Popen([sys.executable, "-m", "forceest.app.repro", "--root", str(tiny), "-j", "2"], env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    pidfile = tiny / "pid_a"
    for _ in range(600):
        if pidfile.exists() and pidfile.read_text():
            break
        time.sleep(0.1)
    child = int(pidfile.read_text())
    proc.send_signal(getattr(signal, signum))
    assert proc.wait(timeout=60) != 0
    for _ in range(100):
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(child, signal.SIGKILL)
        pytest.fail(f"the stage's command (pid {child}) outlived the scheduler")
