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
    ("metrics.py", "def _planted():\n    from forceest import pipeline  # noqa\n", "floors"),
    # a study reading the report
    ("analysis/transient.py", "def _planted():\n    from forceest.report import claims  # noqa\n", "core, studies"),
    # an estimator drawing a plot
    ("estimators/base.py", "def _planted():\n    import matplotlib  # noqa\n", "methods: no simulator, no plots"),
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
