"""The package's floors hold: import-linter's contracts (pyproject.toml) pass on the code and fail on a
planted upward import, and no function or module outgrows the size a reader can follow."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src" / "forceest"
LINT = Path(sys.executable).with_name("lint-imports")


def _lint(src_root: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(src_root))
    return subprocess.run([str(LINT), "--no-cache", "--config", str(REPO / "pyproject.toml")], cwd=src_root,
                          env=env, capture_output=True, text=True, timeout=300)


def test_the_layer_contracts_hold():
    out = _lint(REPO / "src")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout


@pytest.mark.parametrize("module, planted, contract", [
    # the core reaching up into the pipeline, inside a function (the kind of import that hid the old cycle)
    ("core/metrics.py", "def _planted():\n    from forceest.app import pipeline  # noqa\n", "floors"),
    # a study reading the report
    ("analysis/transient.py", "def _planted():\n    from forceest.report import claims  # noqa\n", "core, studies"),
    # an estimator drawing a plot
    ("estimators/base.py", "def _planted():\n    import matplotlib  # noqa\n", "methods: no simulator, no plots"),
    # the report predicting again (report.anatomy loaded the estimators until the diagnostics stage took it over)
    ("report/anatomy.py", "def _planted():\n    from forceest.core.estimation import load_estimators  # noqa\n",
     "report, book: format what the stages computed"),
    # the book's Markdown helpers reaching into the simulator through a study that runs it
    ("report/fmt.py", "def _planted():\n    from forceest.studies.sensitivity import analysis as sensitivity  # noqa\n",
     "report, book: format what the stages computed"),
])
def test_a_planted_upward_import_breaks_a_contract(tmp_path, module, planted, contract):
    shutil.copytree(SRC, tmp_path / "forceest", ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / "forceest" / module
    target.write_text(target.read_text() + "\n\n" + planted)
    out = _lint(tmp_path)
    assert out.returncode != 0, out.stdout[-2000:]
    broken = [line for line in out.stdout.splitlines() if "BROKEN" in line]
    assert broken and any(contract in line for line in broken), out.stdout[-3000:]


def _sizes() -> tuple[list[tuple[str, int]], list[tuple[str, str, int]]]:
    modules, functions = [], []
    for path in sorted(SRC.rglob("*.py")):
        text = path.read_text()
        rel = path.relative_to(SRC).as_posix()
        modules.append((rel, len(text.splitlines())))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions.append((rel, node.name, node.end_lineno - node.lineno + 1))
    return modules, functions


def test_no_module_over_400_lines_and_no_function_over_60():
    modules, functions = _sizes()
    assert len(modules) > 30 and len(functions) > 300  # the walk saw the package
    assert [m for m in modules if m[1] > 400] == []
    assert [f for f in functions if f[2] > 60] == []


def _own_code(roots=("src/forceest", "tests", "benchmarks")):
    """(relative path, tree) of every Python file of the package, the tests and the benchmarks, but the modules a
    calibration measured (their code is hashed into the committed calibration: renaming there makes it stale, so they
    change with the next recalibration, issue 39)."""
    from forceest.analysis.calibration import measured_files

    measured = set(measured_files().values())
    for root in roots:
        for path in sorted((REPO / root).rglob("*.py")):
            rel = path.relative_to(REPO).as_posix()
            if path.resolve() not in measured and "__pycache__" not in rel:
                yield rel, ast.parse(path.read_text())


def test_no_short_alias_names_one_of_the_packages_own_modules():
    """``from forceest.data import schema as S`` let ``S`` mean one module here and another there (``C`` was the
    claims in four files and the calibration in four; ``R`` readings, factorial or readers)."""
    short = [f"{rel}:{node.lineno} {a.name} as {a.asname}" for rel, tree in _own_code() for node in ast.walk(tree)
             if isinstance(node, (ast.Import, ast.ImportFrom)) for a in node.names
             if a.asname and len(a.asname) < 3
             and ((node.module or a.name).startswith("forceest") if isinstance(node, ast.ImportFrom)
                  else a.name.startswith("forceest"))]
    assert short == []


def test_a_closed_set_of_names_is_said_once_in_names():
    """``data.source``, a recording's source, the arms and the methods are ``Literal`` types in forceest.base.names, and
    what reads them (the range table, the recording schema) takes their values from there."""
    from typing import get_args

    from forceest.base import names
    from forceest.base.ranges import RULES
    from forceest.data import schema

    assert RULES["data.source"].names == names.DATA_SOURCES == get_args(names.DataSource) == (names.SIM, names.FILES)
    assert schema.SOURCES == names.SOURCES == (names.SIM, names.REAL)
    assert get_args(names.SourceLabel) == (*names.SOURCES, names.MIXED)
    assert get_args(names.Method) == names.EXTENDED_METHODS and names.EXTENDED_METHODS[:4] == names.PAPER_METHODS
    assert names.ROBOTS == get_args(names.Robot) and names.BASELINES == get_args(names.Baseline)
    assert [names.source_label(s) for s in (["sim", "sim"], ["real"], ["sim", "real"], [None])] == [
        "sim", "real", "mixed", "real"]


def _source_side(node) -> bool:
    """``x.source``, ``x["source"]`` or ``x.get("source")``: a data source or a recording's."""
    if isinstance(node, ast.Attribute):
        return node.attr == "source"
    if isinstance(node, ast.Subscript):
        return isinstance(node.slice, ast.Constant) and node.slice.value == "source"
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get"
            and bool(node.args) and isinstance(node.args[0], ast.Constant) and node.args[0].value == "source")


def test_no_source_is_compared_with_a_bare_string():
    """A source is compared with ``names.SIM`` / ``FILES`` / ``REAL``, never with a string typed again (a typo
    there is a branch never taken, silently)."""
    words = {"sim", "files", "real", "mixed"}
    bare = []
    for rel, tree in _own_code(("src/forceest",)):
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare):
                sides = [node.left, *node.comparators]
                if any(_source_side(s) for s in sides) and any(
                        isinstance(s, ast.Constant) and s.value in words for s in sides):
                    bare.append(f"{rel}:{node.lineno}")
    assert bare == []
