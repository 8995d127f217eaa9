"""The calibration: an Optuna CMA-ES search shared by two local workers through one journal file, or by the
workers of two machines through a database, its record, and the check the default pipeline runs instead of
re-running it."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from forceest.analysis import calibration
from forceest.app import calibrate
from forceest.base.config import Params, load_params

REPO = Path(__file__).resolve().parents[1]
TINY = calibration.Budget(trials=2, freespace_s=4.0, contact_s=2.0, repeat_s=2.0)  # one trial per worker, at once


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("calibration")
    shutil.copy(REPO / "params.yaml", d / "params.yaml")
    record = calibrate.run(str(d / "params.yaml"), str(d / "journal.log"), 2, TINY, result=d / "calibration.json")
    return d, record


def test_two_workers_share_the_budget_through_one_journal(tiny_run):
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    d, record = tiny_run
    storage = JournalStorage(JournalFileBackend(str(d / "journal.log")))
    study = optuna.load_study(study_name=record["study"], storage=storage)
    done = [t for t in study.get_trials() if t.value is not None]
    assert len(done) >= TINY.trials  # the fixed budget, counted over both workers
    starts = sorted(t.datetime_start for t in done[:2])
    assert starts[1] < min(t.datetime_complete for t in done[:2])  # the first two ran at the same time
    assert record["objective_after"] == min(v for _, v in record["trace"])
    assert record["trace"][0][0] == 0
    assert record["before"] == calibration.current(load_params(REPO / "params.yaml").world)


def test_a_second_machine_joins_the_study_and_the_first_alone_writes_the_record(tmp_path):
    """Issue 43: `calibrate join` (here a second process, as another machine would run it) adds its workers to the
    study `run` started, through a database URL (SQLite: one machine; PostgreSQL for several); the budget counts
    both machines' trials, `run`'s machine waits for the other's and alone writes the record."""
    import optuna

    budget = dataclasses.replace(TINY, trials=3)
    params = tmp_path / "params.yaml"
    shutil.copy(REPO / "params.yaml", params)
    url = f"sqlite:///{tmp_path / 'study.db'}"
    # `calibrate join --machine 1`, at the test's short budget (the command line sets only the trials: its other
    # lengths are the defaults, which name another study)
    code = ("import sys; from forceest.app import calibrate; from forceest.analysis import calibration; "
            f"n = calibrate.join({str(params)!r}, {url!r}, 1, calibration.{budget!r}, 1, wait_s=300); "
            "print(f'{n} trial(s) completed here')")
    joiner = subprocess.Popen([sys.executable, "-c", code], cwd=tmp_path, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        record = calibrate.run(str(params), url, 1, budget, result=tmp_path / "calibration.json", wait_s=600)
        out, err = joiner.communicate(timeout=600)
    finally:
        joiner.kill()
    assert joiner.returncode == 0, err[-2000:]
    study = optuna.load_study(study_name=record["study"], storage=url)
    done = [t for t in study.get_trials() if t.value is not None]
    mine = sum(t.user_attrs["worker"] == calibrate.MACHINE_STRIDE for t in done)
    assert {t.user_attrs["worker"] for t in done} == {0, calibrate.MACHINE_STRIDE} and mine >= 1
    assert f"{mine} trial(s) completed here" in out
    assert [n for n, _ in record["trace"]] == [0, 1, 2]  # the budget's trials, whichever machine ran each
    assert record["objective_after"] == min(v for _, v in record["trace"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["calibration.json", "params.yaml", "study.db"]


def _kill_when_running(params: str, journal: str, result: str, budget, complete: int) -> None:
    """`calibrate run` with one worker in a process group of its own, killed by SIGKILL (as a machine going down
    would stop it) once ``complete`` trials are complete and the next one is being measured (its worker named,
    its numbers drawn)."""
    import optuna
    from optuna.trial import TrialState

    code = (f"from pathlib import Path; from forceest.app import calibrate; from forceest.analysis import calibration; "
            f"calibrate.run({params!r}, {journal!r}, 1, calibration.{budget!r}, result=Path({result!r}))")
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    name = calibrate._study_name(calibration.inputs_hash(calibrate.loop_params(load_params(params)), budget))
    try:
        while True:
            assert proc.poll() is None, "the calibration ended before it could be killed"
            if Path(journal).exists() and name in {s.study_name for s in optuna.get_all_study_summaries(
                    calibrate.trials.storage(journal))}:
                got = optuna.load_study(study_name=name, storage=calibrate.trials.storage(journal)).get_trials()
                if [t.state for t in got].count(TrialState.COMPLETE) == complete and any(
                        t.state == TrialState.RUNNING and "process" in t.user_attrs and len(t.params) == len(
                            calibration.SPACE) for t in got):
                    return
            time.sleep(0.1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_a_calibration_killed_part_way_resumes_its_unfinished_trials_and_writes_the_same_record(tmp_path):
    """Issue 43: one worker, two trials (the world as it stands, then CMA-ES's first ask), killed by SIGKILL in its
    first trial, run again and killed in its second, run again to the end: each run marks the stopped worker's
    trial failed and stopped, asks it again with the same numbers (the start enqueued again; CMA-ES's draws follow
    the trial's place, not the process or its number), computes only what is missing, and the record and
    params.yaml are the bytes an uninterrupted run writes."""
    import optuna
    from optuna.trial import TrialState

    budget = dataclasses.replace(TINY, trials=2)
    runs = {}
    for name in ("whole", "killed"):
        (tmp_path / name).mkdir()
        shutil.copy(REPO / "params.yaml", tmp_path / name / "params.yaml")
        runs[name] = [str(tmp_path / name / f) for f in ("params.yaml", "journal.log", "calibration.json")]
    calibrate.run(*runs["whole"][:2], 1, budget, result=Path(runs["whole"][2]))
    params, journal, result = runs["killed"]
    _kill_when_running(params, journal, result, budget, complete=0)
    _kill_when_running(params, journal, result, budget, complete=1)
    assert not Path(result).exists()
    calibrate.run(params, journal, 1, budget, result=Path(result))
    assert Path(result).read_bytes() == Path(runs["whole"][2]).read_bytes()
    assert Path(params).read_bytes() == Path(runs["whole"][0]).read_bytes()
    study = optuna.load_study(study_name=calibrate._study_name(json.loads(Path(result).read_text())["inputs_hash"]),
                              storage=calibrate.trials.storage(journal))
    failed = [t for t in study.trials if t.state == TrialState.FAIL]
    complete = [t for t in study.trials if t.state == TrialState.COMPLETE]
    assert [t.number for t in failed] == [0, 2] and [t.number for t in complete] == [1, 3]  # each stopped one again
    assert calibrate.trials.stopped(study) == {0, 2} and calibrate.trials.counted(study) == 2
    assert [t.params for t in failed] == [t.params for t in complete]


def test_a_stopped_workers_trials_are_failed_and_no_other(monkeypatch):
    """Of the running trials: this machine's whose process is gone (or killed and not yet reaped, or whose id a
    later process has), and one that never named its process, are failed and named stopped; a live process's and
    another machine's are left running."""
    import socket

    import optuna
    from optuna.trial import TrialState

    study = optuna.create_study()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    zombie = subprocess.Popen([sys.executable, "-c", "pass"])  # exited, not yet reaped: a killed worker's state
    while Path(f"/proc/{zombie.pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
        time.sleep(0.05)
    here = socket.gethostname()
    names = {"dead": f"{here}:{dead.stdout.strip()}:1", "zombie": calibrate.trials.process_name(zombie.pid),
             "live": calibrate.trials.process_name(), "reused id": f"{here}:{os.getpid()}:1",
             "other machine": "elsewhere.example:1:1"}
    made = {what: study.ask() for what in (*names, "unnamed")}
    for what, process in names.items():
        made[what].set_user_attr("process", process)
    assert calibrate.trials.fail_orphans(study, grace_s=0.0) == 4
    zombie.wait()
    state = {what: study.trials[t.number].state for what, t in made.items()}
    assert state == {"dead": TrialState.FAIL, "zombie": TrialState.FAIL, "live": TrialState.RUNNING,
                     "reused id": TrialState.FAIL, "other machine": TrialState.RUNNING, "unnamed": TrialState.FAIL}
    assert calibrate.trials.stopped(study) == {made[w].number for w in ("dead", "zombie", "reused id", "unnamed")}


def test_a_failed_objective_counts_so_the_search_ends():
    """A trial whose objective is not a number fails by itself (not a stopped worker's): it counts, so a search
    whose every trial fails ends at its budget instead of asking the same trial again for ever."""
    import optuna

    study = optuna.create_study(sampler=calibrate.trials.sampler({"x": 0.5}, 0))
    study.optimize(lambda t: float("nan") if t.suggest_float("x", 0, 1) >= 0 else 0.0,
                   callbacks=[calibrate.trials.stop_at(4)])
    assert len(study.trials) == 4 and calibrate.trials.counted(study) == 4


def test_joining_a_study_nobody_started_or_as_machine_0_is_one_line(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'empty.db'}"
    args = ["join", "--params", str(REPO / "params.yaml"), "--storage", url, "--wait", "0"]
    assert calibrate.main([*args, "--machine", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"forceest calibrate join: error: {url}: no study world-") and "\n" not in err
    assert "calibrate run` on the same commit and params" in err
    assert calibrate.main([*args, "--machine", "0"]) == 2
    assert "--machine: expected a whole number >= 1" in capsys.readouterr().err


def test_the_record_is_written_into_params_yaml_and_checks_clean(tiny_run):
    d, record = tiny_run
    p = load_params(d / "params.yaml")
    assert calibration.current(p.world) == pytest.approx(record["after"], rel=1e-5)
    assert calibrate.verify(p, record) == []


def test_the_check_stops_when_an_input_of_the_calibration_changed(tiny_run):
    d, record = tiny_run
    p = load_params(d / "params.yaml")
    moved = dataclasses.replace(p, world=dataclasses.replace(
        p.world, teleop=dataclasses.replace(p.world.teleop, rest_fraction=0.5)))
    problems = calibrate.verify(moved, record)
    assert problems and "teleop.rest_fraction" in problems[0] and "make calibrate" in problems[0]
    stale = dict(record, inputs_hash="0" * 16)
    assert "inputs changed" in calibrate.verify(p, stale)[0]


def test_the_default_variant_must_run_the_calibrated_values(tiny_run):
    d, record = tiny_run
    p = load_params(d / "params.yaml")
    key = "friction.drift_std_si"
    other = dataclasses.replace(p, world=dataclasses.replace(
        p.world, friction=dataclasses.replace(p.world.friction, drift_std_si=record["after"][key] / 2)))
    assert any(f"world.{key}" in x for x in calibrate.verify(other, record))
    assert not [x for x in calibrate.verify(dataclasses.replace(other, variant="smoke"), record) if "world." in x]


def test_no_record_says_how_to_make_one():
    assert "make calibrate" in calibrate.verify(Params(), None)[0]


def test_unit_cube_round_trip_and_bounds():
    values = calibration.current(Params().world)
    back = calibrate._to_values(calibrate._to_unit(values))
    assert back == pytest.approx(values, rel=1e-9)
    for key, (lo, hi, _) in calibration.SPACE.items():
        assert calibrate._to_values({k: 0.0 for k in calibration.SPACE})[key] == pytest.approx(lo)
        assert calibrate._to_values({k: 1.0 for k in calibration.SPACE})[key] == pytest.approx(hi)


def test_the_committed_record_matches_this_checkout():
    """The calibration the repository ships is the one its code and params.yaml would check against."""
    from forceest.base import world

    record = world.calibration_record()
    assert record is not None, "src/forceest/base/calibration.json missing: run `make calibrate`"
    assert calibrate.verify(load_params(REPO / "params.yaml"), record) == []
    for variant in ("smoke", "curve", "paper", "lab"):  # every committed variant runs the calibrated world
        p = load_params(REPO / "params" / f"{variant}.yaml")
        assert calibrate.verify(dataclasses.replace(p, variant="default"), record) == [], variant
    assert json.loads(world.CALIBRATION_FILE.read_text())["after"] == record["after"]


@pytest.mark.parametrize("kind", ["log", "signed"])
def test_the_targets_table_shows_the_statistic_the_reached_test_compares(kind):
    """The re-measured targets' table shows, for a positive target, the seeds' geometric mean (the reached-test
    compares the logs' mean with ×/÷ 1.2), so that "ours" inside the band and "reached" agree: the seeds 7.953
    and 10.896 against 11.2 are the smoke run's table2_bias_si_Fy (plain mean 9.42, inside ×/÷ 1.2; geometric mean
    9.31, outside, as the test found)."""
    import numpy as np

    from forceest.app.calibrate import seeds_summary
    from forceest.base import paper

    vals, target = np.array([7.953, 10.896]), 11.2
    ours, low, high = seeds_summary(vals, kind)
    assert low < ours < high
    if kind == "signed":
        assert ours == pytest.approx(vals.mean())
        return
    assert ours == pytest.approx(np.sqrt(vals.prod())) and low > 0
    tol = np.log1p(paper.REACH)  # calibration.residuals' band for a positive target
    reached = abs(np.log(vals).mean() - np.log(target)) <= tol
    assert not reached and reached == (abs(np.log(ours / target)) <= tol)
    assert abs(np.log(vals.mean() / target)) <= tol  # the plain mean would have read as inside


@pytest.mark.parametrize("robot", ["classic", "si"])
def test_each_table2_target_is_measured_as_the_report_scores_table2(robot):
    """The calibration's Table II cells (its measured-only, bias and range targets) from one contact set's forces
    equal the report's Table II cells from the same forces: one scoring, the paper's protocol per method."""
    import numpy as np
    import pandas as pd

    from forceest.base import paper
    from forceest.base.names import AXES
    from forceest.report.tables import table2

    rng = np.random.default_rng(3)
    n = 600
    cols = {f"truth_{a}": rng.normal(0, 8, n) for a in AXES}
    for m in ("measured_only", "bias", "vector_search", "lstm"):
        for suffix in ("", "_sma"):
            cols.update({f"{m}{suffix}_{a}": cols[f"truth_{a}"] + rng.normal(0, 2, n) for a in AXES})
    frame = pd.DataFrame(cols)
    ours = calibration.table2_cells(frame, robot)
    t2 = table2({robot: frame}).set_index("row")
    tag = paper.robot_tag(robot)
    names = [k for k in paper.CALIBRATION_TARGETS if k.startswith("table2_") and k.split("_")[-2] == robot]
    assert sorted(ours) == sorted(names) and len(names) == 9
    for key in names:
        col, axis = key.removeprefix("table2_").removesuffix(f"_{robot}_{key[-2:]}"), key[-2:]
        assert ours[key] == pytest.approx(t2.loc[f"{axis} {tag}", col], rel=1e-12), key


def test_the_calibration_scores_a_contact_set_as_long_as_table2s():
    """Ranges grow with a recording's length (20 s gave 1/1.46 and 1/1.74 of 150 s's): the calibration's contact
    set is the pipeline's duration, the paper's 150 s."""
    assert calibration.Budget().contact_s == Params().sim.contact_s == 150.0


def test_a_measured_module_moved_to_another_subpackage_keeps_the_calibration(tmp_path):
    """The measured code is hashed by module name and without the package paths of its imports: the same module
    elsewhere in the package is the same code; an edit of what runs is not."""
    src = calibration.measured_files()["friction"]
    here, moved, edited = tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"
    text = src.read_text()
    here.write_text(text)
    # moved: the imports' subpackage paths change and the sorting that follows reorders them
    moved.write_text(text.replace("from forceest.robots.psm import PSM\nfrom forceest.sim import kernels\n",
                                  "from forceest.core.sim import kernels\nfrom forceest.zz.robots.psm import PSM\n"))
    edited.write_text(text.replace("0.05", "0.06"))
    assert moved.read_text() != text and edited.read_text() != text
    assert calibration._code_only(here) == calibration._code_only(moved) != calibration._code_only(edited)
    assert sorted(calibration.measured_files()) == sorted(calibration.MEASURED_CODE)


def test_writing_the_calibrated_values_changes_only_their_lines(tmp_path):
    """A variant's flow-style maps keep their own line breaks (ruamel re-wraps them): the diff is the values."""
    src = Path("params/lab.yaml")
    dst = tmp_path / "lab.yaml"
    shutil.copy(src, dst)
    values = calibration.current(load_params(src).world)
    calibrate.write_params(str(dst), {k: v * 1.5 for k, v in values.items()})
    before, after = src.read_text().splitlines(), dst.read_text().splitlines()
    assert len(before) == len(after)
    changed = [(a, b) for a, b in zip(before, after, strict=True) if a != b]
    assert 0 < len(changed) <= len(values)
    assert all(a.split(":")[0] == b.split(":")[0] for a, b in changed)
