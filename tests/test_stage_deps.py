"""Every DVC stage declares every forceest source file it runs (found from the code, not by hand)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from stage_deps import REPO, files, notebook_closure, stage_entry_modules


def _stages(root: Path = REPO) -> dict[str, dict]:
    """dvc.yaml's stages with ``foreach`` expanded over the robots of ``root``'s params.yaml (the book's
    stage graph, so the tests read dvc.yaml exactly as the reproduce boxes do)."""
    from forceest.book import StageGraph

    return StageGraph(root / "dvc.yaml", yaml.safe_load((root / "params.yaml").read_text())).stages


def _deps(st: dict) -> list[str]:
    return [next(iter(d)) if isinstance(d, dict) else d for d in st.get("deps", [])]


def _covered(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d.rstrip("/") + "/") for d in deps)


def stages_running(module: str, root: Path = REPO) -> set[str]:
    """The stages whose code includes ``module`` (a path like src/forceest/core/metrics.py)."""
    return {name for name, st in _stages(root).items() if module in files(stage_entry_modules(st["cmd"]))}


@pytest.mark.parametrize("stage", sorted(_stages()))
def test_stage_declares_every_module_it_runs(stage):
    st = _stages()[stage]
    needed = files(stage_entry_modules(st["cmd"]))
    assert needed, f"{stage}: found no forceest code in {st['cmd']!r}"
    missing = sorted(f for f in needed if not _covered(f, _deps(st)))
    assert not missing, f"dvc.yaml: stage {stage} runs {missing} but does not declare them as deps"
    # and nothing more: a declared source file the stage never runs would re-run it for nothing
    declared = {p.relative_to(REPO).as_posix() for d in _deps(st) if d.startswith("src/")
                for p in ([REPO / d] if (REPO / d).is_file() else (REPO / d).rglob("*.py"))}
    extra = sorted(declared - needed)
    assert not extra, f"dvc.yaml: stage {stage} declares {extra}, which it does not run " \
                      "(python tests/stage_deps.py prints dvc.yaml with the exact lists)"


def test_every_notebook_in_dvc_yaml_is_a_dep_of_its_stage():
    for name, st in _stages().items():
        for nb in (w for w in st["cmd"].split() if w.startswith("notebooks/")):
            assert nb in _deps(st), f"{name}: runs {nb} without declaring it"


def test_the_analysis_follows_lazy_imports_and_pipeline_functions():
    """Known facts the graph must find (so a broken analysis cannot pass the test above vacuously)."""
    data = files(notebook_closure(REPO / "notebooks" / "01_data.ipynb"))
    assert "src/forceest/sim/plant.py" in data  # imported inside pipeline._record
    assert "src/forceest/estimators/lstm.py" not in data  # the data stage never trains
    prepare = files(notebook_closure(REPO / "notebooks" / "02_prepare.ipynb"))
    assert "src/forceest/data/preprocess.py" in prepare
    report = files(notebook_closure(REPO / "notebooks" / "07_report.ipynb"))
    assert {"src/forceest/core/metrics.py", "src/forceest/report/claims.py", "src/forceest/base/io.py"} <= report
    assert "src/forceest/app/runner.py" in files(stage_entry_modules("python -m forceest.app.runner --stage x"))


def test_stages_running_a_module():
    assert {"report", "estimate@si", "filter@classic"} <= stages_running("src/forceest/core/metrics.py")
    assert "data@si" not in stages_running("src/forceest/core/metrics.py")
    assert stages_running("src/forceest/data/preprocess.py") >= {"prepare@si", "train@classic", "analysis"}
    assert "book" not in stages_running("src/forceest/sim/plant.py")


def test_a_figure_stage_runs_only_its_own_maker():
    """A figure stage declares what its maker (``MAKERS[name]``) runs, not every figure's: an edit to the curve's
    report re-runs the report and the curve's figure, not the setup, filter, servo-loop or anatomy figures."""
    curve = stages_running("src/forceest/report/curve.py")
    assert {"report", "fig11_curve"} <= curve
    assert not {"fig1_setup", "fig3_filter", "fig7_pid_structure", "fig12_anatomy"} & curve, curve
    assert "fig7_pid_structure" in stages_running("src/forceest/report/tables.py")  # its maker reads table3
    assert "fig7_pid_structure" not in stages_running("src/forceest/estimators/lstm.py")


def test_each_figure_stage_is_the_registry_entry():
    """One registry of figures: every registered figure has its stage, reading exactly the registry's inputs and
    writing its PNG, SVG and CSV; every figure stage is registered."""
    from forceest.report.registry import FIGURES

    stages = _stages()
    assert {s for s in stages if s.startswith("fig")} == set(FIGURES)
    for fig in FIGURES.values():
        st = stages[fig.id]
        data_deps = [d for d in _deps(st) if not d.startswith(("src/", "notebooks/", "results/params.ok"))]
        assert sorted(data_deps) == sorted(fig.inputs), fig.id
        outs = {next(iter(o)) if isinstance(o, dict) else o for o in st.get("outs", []) + st.get("plots", [])}
        assert {f"results/figures/{fig.id}.{ext}" for ext in ("png", "svg", "csv")} <= outs, fig.id


def test_every_study_sections_template_is_declared_for_the_stage_that_runs_its_chapter():
    """A study's ``chapter.md`` is read by the book, not imported: each chapter module names its template, the deps
    generator maps the module to it, and the book stage in dvc.yaml lists it."""
    import importlib

    from stage_deps import MODULE_DATA

    chapters = sorted((REPO / "src" / "forceest" / "studies").glob("*/chapter.py"))
    assert len(chapters) >= 2
    book = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]["book"]["deps"]
    for path in chapters:
        name = f"forceest.studies.{path.parent.name}.chapter"
        template = importlib.import_module(name).TEMPLATE
        declared = MODULE_DATA.get(name)
        assert declared == template.relative_to(REPO).as_posix(), (name, declared)
        assert declared in book or any(declared.startswith(d + "/") for d in book), declared
