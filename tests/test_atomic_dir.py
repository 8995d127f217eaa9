"""Folder outputs (model folders) under kills and a second writer: the old or the new complete folder, always."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from forceest.base import io
from forceest.base.errors import RecordingError

#: a child process that replaces ``target`` with a folder holding ``new.txt``, and dies (os._exit) at the
#: n-th call of one of the primitives the replacement uses
CHILD = textwrap.dedent("""
    import os, shutil, sys
    from pathlib import Path
    from forceest.base import io
    target, step, use_exchange = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1"
    calls = [0]
    def die_at(fn):
        def wrapped(*a, **k):
            calls[0] += 1
            if calls[0] == step:
                os._exit(9)
            return fn(*a, **k)
        return wrapped
    if not use_exchange:
        io._renameat2 = lambda *a: False
    else:
        io._renameat2 = die_at(io._renameat2)
    os.replace = die_at(os.replace)
    shutil.rmtree = die_at(shutil.rmtree)
    with io.atomic_dir(target) as tmp:
        (tmp / "part").mkdir()
        (tmp / "part" / "new.txt").write_text("new")
    sys.exit(0)
""")


def _content(folder: Path) -> str | None:
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    return {("part/old.txt",): "old", ("part/new.txt",): "new"}.get(tuple(files)) if folder.is_dir() else None


@pytest.mark.parametrize("use_exchange", [True, False], ids=["exchange", "move-aside"])
@pytest.mark.parametrize("step", [1, 2, 3, 4, 99])
def test_a_kill_at_any_step_of_a_replacement_leaves_a_complete_folder(tmp_path, step, use_exchange):
    target = tmp_path / "model"
    (target / "part").mkdir(parents=True)
    (target / "part" / "old.txt").write_text("old")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    r = subprocess.run([sys.executable, "-c", CHILD, str(target), str(step), "1" if use_exchange else "0"],
                       env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode in (0, 9), r.stderr
    # a reader after the kill: the old or the new complete folder (move-aside: once the next writer ran)
    if not use_exchange and _content(target) is None:
        io.clean_orphans(target)  # what the next write to the path does first
    assert _content(target) in ("old", "new"), (step, sorted(p.name for p in tmp_path.iterdir()))
    if r.returncode == 0:
        assert _content(target) == "new"
    # and the next write cleans every leftover of the killed one
    with io.atomic_dir(target) as tmp:
        (tmp / "part").mkdir()
        (tmp / "part" / "new.txt").write_text("new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model"] and _content(target) == "new"


def test_without_replace_a_folder_that_appeared_meanwhile_is_refused(tmp_path):
    target = tmp_path / "model"
    with pytest.raises(RecordingError, match="another process wrote one here"):
        with io.atomic_dir(target, replace=False) as tmp:
            (tmp / "mine.txt").write_text("second writer")
            target.mkdir()  # the first writer finished while this one worked
            (target / "theirs.txt").write_text("first writer")
    assert sorted(p.name for p in target.iterdir()) == ["theirs.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model"]
    target.joinpath("theirs.txt").unlink()  # an empty folder is taken
    with io.atomic_dir(target, replace=False) as tmp:
        (tmp / "mine.txt").write_text("x")
    assert sorted(p.name for p in target.iterdir()) == ["mine.txt"]


def test_train_without_force_refuses_a_model_another_writer_made_meanwhile(tmp_path):
    """`forceest train` without --force checks --out at start-up; a model written there by a second `train` while
    this one fitted is refused at rename time (save_model(replace=False)), and left as it is."""
    from forceest.estimators import MeasuredOnly
    from forceest.estimators.store import save_model
    from helpers import synthetic

    est = MeasuredOnly().fit(synthetic(500))
    out = tmp_path / "model"
    save_model(out, {"measured_only": est}, robot="si", rate_hz=200.0)  # the first writer finished
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    with pytest.raises(RecordingError, match="another process wrote one here"):
        save_model(out, {"measured_only": est}, robot="si", rate_hz=200.0, replace=False)
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
    assert [p.name for p in tmp_path.iterdir()] == ["model"]
