"""The reviewer's artifact: the stage runner is byte-stable, params are checked whole, the repo is citable."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from forceest.app import runner
from forceest.base.config import main as config_main

REPO = Path(__file__).resolve().parents[1]


def test_resolve_type_matches_papermill():
    assert runner.resolve_type("3") == 3 and runner.resolve_type("0.001") == 0.001
    assert runner.resolve_type("1e-4") == 1e-4 and runner.resolve_type("True") is True
    assert runner.resolve_type("None") is None and runner.resolve_type("flat") == "flat"


def _nb(tmp: Path) -> dict:
    return {"cells": [
        {"cell_type": "markdown", "metadata": {}, "id": "a", "source": "# 5 · Filter\n\nText."},
        {"cell_type": "code", "metadata": {"tags": ["injected-parameters"], "papermill": {"duration": 0.1}},
         "id": "random123", "execution_count": 1, "outputs": [], "source": "k = 3"},
        {"cell_type": "code", "metadata": {"execution": {"iopub.status.busy": "2026-01-01T00:00:00Z"}}, "id": "b",
         "execution_count": 2, "source": "print(1)",
         "outputs": [{"output_type": "stream", "name": "stdout", "text": [f"wrote {tmp}/results/x.csv\n"]}]},
    ], "metadata": {"papermill": {"start_time": "2026-01-01T00:00:00", "end_time": "2026-01-01T00:01:00",
                                  "duration": 60.0, "parameters": {"k": 3}, "input_path": "notebooks/05.ipynb",
                                  "environment_variables": {}, "exception": None, "version": "2.7.0"}},
        "nbformat": 4, "nbformat_minor": 5}


def test_clean_drops_everything_that_changes_between_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    nb = runner.clean(_nb(tmp_path), "results/notebooks/05_filter_si.ipynb", "filter@si", {"k": 3})
    pm = nb["metadata"]["papermill"]
    assert set(pm) <= set(runner.KEEP_PAPERMILL) and "start_time" not in pm and "duration" not in pm
    assert pm["output_path"] == "results/notebooks/05_filter_si.ipynb"
    assert all("papermill" not in c["metadata"] and "execution" not in c["metadata"] for c in nb["cells"])
    assert nb["cells"][1]["id"] == "injected-parameters"
    assert "".join(nb["cells"][2]["outputs"][0]["text"]) == "wrote results/x.csv\n"
    assert nb["cells"][0]["source"].startswith("# 5 · Filter — `filter@si`")
    again = runner.clean(_nb(tmp_path), "results/notebooks/05_filter_si.ipynb", "filter@si", {"k": 3})
    assert json.dumps(again, sort_keys=True) == json.dumps(nb, sort_keys=True)


def _write_nb(path: Path, code: str) -> Path:
    nb = {"cells": [{"cell_type": "code", "metadata": {"tags": ["parameters"]}, "id": "p", "execution_count": None,
                     "outputs": [], "source": "x = 1"},
                    {"cell_type": "code", "metadata": {}, "id": "c", "execution_count": None, "outputs": [],
                     "source": code}],
          "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}},
          "nbformat": 4, "nbformat_minor": 5}
    path.write_text(json.dumps(nb))
    return path


def test_runner_writes_the_same_bytes_twice_and_times_elsewhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # prints split by pauses longer than the kernel's flush interval, on both streams, and a path of this run:
    # the kernel chunks them differently each time; the runner must not let that reach the bytes
    code = ("import sys, time, os\nprint(x * 2)\ntime.sleep(0.3)\nprint('b')\nprint('warn', file=sys.stderr)\n"
            "time.sleep(0.3)\nprint(os.getcwd() + '/results/y.csv')")
    nb = _write_nb(tmp_path / "in.ipynb", code)
    outs = []
    for i in range(2):
        out = runner.run(nb, tmp_path / f"out{i}.ipynb", {"x": 21}, "demo", timings=tmp_path / "t")
        outs.append(json.loads(out.read_text()))
        assert json.loads((tmp_path / "t" / f"out{i}.json").read_text())["seconds"] > 0
    for o in outs:
        o["metadata"]["papermill"].pop("output_path")
    assert outs[0] == outs[1]
    streams = [o for o in outs[0]["cells"][-1]["outputs"] if o["output_type"] == "stream"]
    assert [o["name"] for o in streams] == ["stdout", "stderr", "stdout"]  # consecutive chunks merged
    assert "".join(streams[0]["text"]) == "42\nb\n" and "".join(streams[2]["text"]) == "results/y.csv\n"
    assert not [c for c in outs[0]["cells"] if runner.MODULES_TAG in c["metadata"].get("tags", [])]


def test_the_kernel_started_ahead_runs_the_notebook_counts_its_cpu_and_never_outlives_the_stage(tmp_path, monkeypatch):
    """The runner starts the kernel before it imports papermill (the two overlap): the notebook runs in that
    kernel, the kernel's CPU seconds are in the stage's record, and the kernel is gone when run() returns, after a
    failing notebook too."""
    import os

    monkeypatch.chdir(tmp_path)
    pids = []
    real = runner.start_kernel

    def spy():
        km = real()
        pids.append(km.provisioner.pid)
        return km

    monkeypatch.setattr(runner, "start_kernel", spy)
    busy = ("import os, time\nt = time.process_time() + 0.5\nwhile time.process_time() < t:\n    pass\n"
            "print(os.getpid())")
    out = runner.run(_write_nb(tmp_path / "in.ipynb", busy), tmp_path / "out.ipynb", {"x": 1}, "demo",
                     timings=tmp_path / "t")
    assert int("".join(json.loads(out.read_text())["cells"][-1]["outputs"][0]["text"])) == pids[0]
    assert json.loads((tmp_path / "t" / "out.json").read_text())["cpu_seconds"] >= 0.5
    with pytest.raises(Exception, match="boom"):
        runner.run(_write_nb(tmp_path / "bad.ipynb", "raise ValueError('boom')"), tmp_path / "bad_out.ipynb",
                   {"x": 1}, "demo", timings=tmp_path / "t")
    assert len(pids) == 2
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_a_stage_record_counts_its_worker_processes_cpu(tmp_path, monkeypatch):
    """Workers forked from the stage's forkserver are the server's children, and Jupyter ends a kernel without
    Python's exit handlers: the runner's last cell closes them and waits (forceest.base.compute.release), so the two
    workers' 2 × 1.5 CPU-s are in the record (before, about 1.5 CPU-s of the kernel alone were), and no server
    outlives the stage."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "burner.py").write_text("import time\n\ndef burn(s):\n    t = time.process_time() + s\n"
                                        "    while time.process_time() < t:\n        pass\n    return s\n")
    code = (f"import sys\nsys.path.insert(0, {str(tmp_path)!r})\nfrom burner import burn\n"
            "from forceest.base.compute import process_map\nprint(process_map(burn, [1.5, 1.5], workers=2))")
    runner.run(_write_nb(tmp_path / "in.ipynb", code), tmp_path / "out.ipynb", {"x": 1}, "demo", timings=tmp_path / "t")
    assert json.loads((tmp_path / "t" / "out.json").read_text())["cpu_seconds"] >= 3.0


def test_the_workers_of_a_study_are_forked_pinned_and_train_in_their_own_process():
    """process_map's workers start from the pinned forkserver: one thread and the kernel caps before torch loaded,
    so a unit's LSTM fit on one core runs in the unit's process (no pool of its own) on the workers' code path."""
    import os

    from forceest.base import compute

    keys = sorted(compute.pinned_env())
    assert compute.process_map(os.getenv, keys, workers=2) == [compute.pinned_env()[k] for k in keys]
    assert compute.process_map(compute.in_pinned_process, [1, 2], ["fp32", "fp32"], workers=2) == [True, False]
    assert compute.process_map(compute.in_pinned_process, [1, 1], ["fp32", "bf16"], workers=2) == [True, False]


def test_a_kernel_that_dies_mid_cell_fails_the_stage_at_once(tmp_path):
    """An out-of-memory kill or a segfault of the kernel: the stage fails within seconds (papermill's
    DeadKernelError), not a wait for a reply that never comes (the kernel started ahead once left it waiting)."""
    import subprocess
    import sys
    import time

    nb = _write_nb(tmp_path / "in.ipynb", "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "forceest.app.runner", str(nb), str(tmp_path / "out.ipynb"), "--stage",
                        "demo"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "DeadKernelError" in r.stderr, r.stderr[-2000:]
    assert time.perf_counter() - t0 < 60 and not (tmp_path / "out.ipynb").exists()
    assert not list(tmp_path.rglob("history.sqlite"))


def test_a_failing_notebook_leaves_no_output_but_a_failed_copy(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    nb = _write_nb(tmp_path / "in.ipynb", "raise ValueError('boom')")
    out = tmp_path / "results" / "out.ipynb"
    assert runner.main([str(nb), str(out), "--stage", "demo"]) == 1
    assert not out.exists() and (tmp_path / "results" / "out.failed.ipynb").is_file()
    assert "demo" in capsys.readouterr().err
    assert not list((tmp_path / "results").glob(".*partial*"))


@pytest.mark.parametrize(("text", "key"), [("filter: {k: 30, kk: 3}\n", "filter.kk"),
                                           ("lsmt: {hidden: 8}\n", "lsmt")])
def test_params_check_names_an_unknown_key(tmp_path, capsys, text, key):
    p = tmp_path / "params.yaml"
    p.write_text(text)
    stamp = tmp_path / "ok"
    assert config_main(["check", str(p), "--stamp", str(stamp)]) == 2
    err = capsys.readouterr().err
    assert f"{key}: unknown key" in err and not stamp.exists()
    if key == "lsmt":
        assert "did you mean 'lstm'" in err


def test_params_check_passes_the_committed_params_and_stamps_constant_bytes(tmp_path):
    stamps = []
    for name in ("params.yaml", "params/smoke.yaml", "params/curve.yaml", "params/paper.yaml", "params/seeds.yaml"):
        stamp = tmp_path / f"{Path(name).stem}.ok"
        assert config_main(["check", str(REPO / name), "--stamp", str(stamp)]) == 0
        stamps.append(stamp.read_bytes())
    assert len(set(stamps)) == 1


def test_license_and_citation_exist_and_cite_the_paper():
    assert "MIT License" in (REPO / "LICENSE").read_text()
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["license"] == "MIT"
    paper = cff["preferred-citation"]
    assert paper["year"] == 2024 and "dVRK" not in paper["title"] and "Si System" in paper["title"]
    assert any("2405.07453" in i["value"] for i in paper["identifiers"])
    bib = (REPO / "book" / "references.bib").read_text()
    for key in ("yang2024effectiveness", "kazanzides2014dvrk", "carpentier2019pinocchio", "johnson2021faiss",
                "wu2021force", "wang2019identification"):
        assert f"{{{key}," in bib
    # a reader can cite this version: the package's version and a release date, the same as pyproject's
    import tomllib

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert str(cff["version"]) == project["version"] and cff["date-released"] and cff["abstract"]


def test_no_page_or_notebook_names_the_projects_private_facts_file():
    """The book cites its sources (the paper, dVRK repositories); it never points a reader at FACTS.md, a
    file of this project's team that the artifact does not ship."""
    texts = [p.read_text() for p in (REPO / "book" / "templates").glob("*.md")]
    texts += [p.read_text() for p in (REPO / "notebooks").glob("*.ipynb")]
    from forceest.robots.sources import SOURCES

    texts += list(SOURCES.values())
    assert not [t for t in texts if "FACTS" in t]


def test_provenance_lists_package_versions_and_stage_times_in_natural_order(tmp_path):
    import json

    from forceest.book import provenance

    assert all(isinstance(d, str) and isinstance(v, str) for d, v in provenance.versions())
    timings = tmp_path / "results" / "timings"
    timings.mkdir(parents=True)
    for stage in ("fig10_transfer", "fig2_lstm", "data@si"):
        (timings / f"{stage}.json").write_text(json.dumps({"stage": stage, "seconds": 1.0,
                                                          "finished_utc": "2026-12-16T00:00:00Z"}))
    (timings / "fit_si.json").write_text(json.dumps({"lstm": 70.0}))  # not a stage's record
    assert [t["stage"] for t in provenance.timings(tmp_path)] == ["data@si", "fig2_lstm", "fig10_transfer"]
