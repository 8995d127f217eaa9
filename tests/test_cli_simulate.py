"""`forceest simulate`: output, and bad input that exits non-zero leaving no file."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from forceest.data.schema import read_parquet


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forceest.app.cli", *args],
                          capture_output=True, text=True, timeout=120)


def test_simulate_writes_a_canonical_recording(tmp_path):
    out = tmp_path / "t.parquet"
    r = _run("simulate", "--robot", "si", "--kind", "transient", "--duration", "0.2",
             "--seed", "4", "--out", str(out))
    assert r.returncode == 0, r.stderr
    rec = read_parquet(out)
    assert rec.meta["robot"] == "si" and rec.meta["source"] == "sim"
    assert rec.meta["rate_hz"] == 100.0 and rec.meta["seed"] == 4
    assert len(rec.meta["params_hash"]) == 16
    assert list(tmp_path.iterdir()) == [out]  # no temp file left behind


@pytest.mark.parametrize("args, names", [
    (["--robot", "ecm", "--kind", "freespace", "--duration", "1"], "--robot"),
    (["--robot", "si", "--kind", "dance", "--duration", "1"], "--kind"),
    (["--robot", "si", "--kind", "freespace", "--duration", "0"], "--duration"),
    (["--robot", "si", "--kind", "freespace", "--duration", "-3"], "--duration"),
    (["--robot", "classic", "--kind", "contact", "--duration", "1",
      "--contact-q", "0 0 0.5 0 0 0"], "--contact-q"),
])
def test_bad_arguments_exit_nonzero_and_name_the_argument(tmp_path, args, names):
    out = tmp_path / "x.parquet"
    r = _run("simulate", *args, "--out", str(out))
    assert r.returncode != 0
    assert names in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_unwritable_output_is_refused_before_simulating(tmp_path):
    # /proc refuses new files even to root; a missing folder is refused by name
    for target in (tmp_path / "missing" / "x.parquet", "/proc/forceest-x.parquet"):
        r = _run("simulate", "--robot", "si", "--kind", "freespace", "--duration", "1",
                 "--out", str(target))
        assert r.returncode != 0
        assert "'out'" in r.stderr and str(os.path.dirname(target)) in r.stderr
        assert not os.path.exists(target)


def test_setpoint_outside_limits_is_refused(si):
    import numpy as np

    from forceest.sim import ClosedLoop

    sim = ClosedLoop(si, si.home, [np.random.default_rng(0)])
    bad = np.tile(si.home, (1, 10, 1))
    bad[0, 5, 1] = 2.0
    with pytest.raises(ValueError, match="setpoint: joint 2"):
        sim.run(bad)
