"""The factorial sensitivity design: its resolution, its corners' levels, its analysis recovering known effects,
and the claims computed from a corner's cells exactly as from a contact set."""

from __future__ import annotations

import dataclasses
import itertools
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from forceest.base.config import ConfigError, Params, load_params
from forceest.studies.factorial import analysis as factorial
from forceest.studies.factorial import tables as report_factorial


def test_the_design_is_a_resolution_vi_half_fraction_whose_first_corner_is_the_main_run():
    d = factorial.design()
    assert d.shape == (32, 6) and len({tuple(r) for r in d}) == 32
    assert (d[0] == -1).all()  # every factor at the main run's level
    assert (d.prod(axis=1) == 1).all()  # I = ABCDEF: every word of the defining relation has length 6
    # six mains and fifteen two-factor columns: mutually orthogonal, none aliased
    x = report_factorial.model_matrix(d)[:, 1:]
    assert np.allclose(x.T @ x, 32 * np.eye(21))
    for i, j, k in itertools.combinations(range(6), 3):  # a three-factor column is aliased with its complement
        rest = [m for m in range(6) if m not in (i, j, k)]
        assert (d[:, [i, j, k]].prod(axis=1) == d[:, rest].prod(axis=1)).all()


def test_a_corner_sets_its_levels_and_the_base_corner_changes_nothing():
    p = Params()
    base = factorial.levels(p, factorial.design()[0])
    assert factorial.corner_params(p, base) is p and factorial.corner_arm(p, "si", base) is None
    lv = factorial.levels(p, np.ones(6, dtype=int))
    assert lv == {"friction": 2.0, "effort_noise": 2.0, "rests": False, "contact_speed": 0.25, "mass_scale": 1.2,
                  "epochs_x": 0.25}
    q = factorial.corner_params(p, lv)
    assert q.lstm.epochs == p.lstm.epochs // 4 and not q.world.teleop.rest and not q.world.teleop.contact_hold
    from forceest.robots import PSM

    ref, arm = PSM.from_name("classic", p.world).spec, factorial.corner_arm(p, "classic", lv).spec
    assert np.allclose(arm.coulomb[:3], 2 * np.asarray(ref.coulomb[:3])) and arm.coulomb[3:] == ref.coulomb[3:]
    assert np.allclose(arm.sense_noise, 2 * np.asarray(ref.sense_noise))
    assert [b.mass for b in arm.bodies] == pytest.approx([1.2 * b.mass for b in ref.bodies])
    assert arm.counter_bodies[1].mass == pytest.approx(1.2 * ref.counter_bodies[1].mass)


def _synthetic(replicates: int, seed: int = 3, shift: float = 0.1):
    """log RMSE = 0.5 + 0.4·friction − 0.2·rests·epochs_x + a shift per replicate (SD ``shift``, the seed's) + noise
    (SD 0.02), effects 2·b; returns the codes, y and each run's replicate."""
    rng = np.random.default_rng(seed)
    d = np.vstack([factorial.design()] * replicates)
    block = np.repeat(np.arange(replicates), 32)
    i = {f: k for k, f in enumerate(factorial.FACTORS)}
    y = (0.5 + 0.4 * d[:, i["friction"]] - 0.2 * d[:, i["rests"]] * d[:, i["epochs_x"]]
         + rng.normal(0, shift, replicates)[block] + rng.normal(0, 0.02, len(d)))
    return d, y, block


@pytest.mark.parametrize("replicates", [1, 2, 3])
def test_the_effects_recover_a_known_model_and_its_interaction_with_intervals(replicates):
    d, y, block = _synthetic(replicates)
    e = report_factorial.effects(d, y, block).set_index("term")
    assert e["dof"].iloc[0] == 32 * replicates - 22 - (replicates - 1)  # one shift per replicate after the first
    assert e.loc["friction", "low"] <= 0.8 <= e.loc["friction", "high"]
    assert e.loc["rests:epochs_x", "low"] <= -0.4 <= e.loc["rests:epochs_x", "high"]
    assert e.loc["friction", "moves"] and e.loc["rests:epochs_x", "moves"]
    assert (e["high"] - e["low"]).max() < 0.1  # the replicates' shifts (SD 0.1) are not in the error


def test_without_the_replicate_shift_the_seed_would_widen_every_interval():
    d, y, block = _synthetic(3)
    with_block, without = report_factorial.effects(d, y, block), report_factorial.effects(d, y)
    assert np.allclose(with_block["effect"], without["effect"])  # every replicate holds the whole fraction
    assert (without["high"] - without["low"]).min() > 2 * (with_block["high"] - with_block["low"]).max()


@pytest.mark.parametrize("replicates", [1, 2])
def test_the_intervals_cover_the_true_effects_95_times_in_100(replicates):
    """Over 300 synthetic designs, each of the 21 intervals covers its true effect (0.8, −0.4 or 0) at close to
    the nominal 95 %: the residual's degrees of freedom are counted right."""
    truth = {"friction": 0.8, "rests:epochs_x": -0.4}
    covered, any_false = [], []
    for seed in range(300):
        e = report_factorial.effects(*_synthetic(replicates, seed))
        true = e["term"].map(truth).fillna(0.0)
        covered.append(((e["low"] <= true) & (true <= e["high"])).to_numpy())
        any_false.append(bool(e[true == 0]["moves"].any()))
    assert 0.93 <= np.mean(covered) <= 0.97, np.mean(covered)
    assert np.mean(any_false) <= 0.08  # Holm: the chance that any of 19 null terms moves stays near 5 %


def test_holm_adjusts_step_down():
    assert report_factorial.holm(np.array([0.01, 0.04, 0.03, 0.5])).tolist() == pytest.approx([0.04, 0.09, 0.09, 0.5])


def test_a_response_the_factors_determine_exactly_gets_no_false_movement():
    e = report_factorial.effects(factorial.design(), np.full(32, 2.5))
    assert not e["moves"].any() and (e["se"] == 0).all()
    d = factorial.design()
    e = report_factorial.effects(d, 1.0 + 0.3 * d[:, 0]).set_index("term")  # exact, no noise: only friction moves it
    assert e["moves"].sum() == 1 and e.loc["friction", "effect"] == pytest.approx(0.6)


def test_a_non_finite_response_is_refused():
    y = np.zeros(32)
    y[5] = np.nan
    with pytest.raises(ValueError, match="1 of 32 responses are not finite"):
        report_factorial.effects(factorial.design(), y)


def test_too_few_runs_for_the_model_are_refused():
    with pytest.raises(ValueError, match="cannot fit 22 terms"):
        report_factorial.effects(factorial.design()[:20], np.zeros(20))


def written_tables(tmp_path, monkeypatch) -> tuple[Params, dict[str, pd.DataFrame]]:
    """write → read → the report's tables, two replicates of both arms, each corner's cells from a known model (no
    simulation): friction × e^0.8 on every cell and a rests:epochs_x interaction (:func:`_synthetic`)."""
    p = dataclasses.replace(Params(), factorial=dataclasses.replace(Params().factorial, replicates=2),
                            lstm=dataclasses.replace(Params().lstm, threads=1))  # one core: no worker process
    d, y, _ = _synthetic(2)

    def fake(params, robot, corner, replicate, timings=None):
        rm = float(np.exp(y[replicate * 32 + corner])) * (2.0 if robot == "si" else 1.0)
        head = {"corner": corner, "replicate": replicate, "seed": 1000 * replicate,
                **dict(zip(factorial.FACTORS, factorial.design()[corner].tolist(), strict=True))}
        rows = [{"quantity": "range", "column": "truth", "axis": a, "value": 50.0} for a in ("Fx", "Fy", "Fz")]
        for m, scale in (("measured_only", 3.0), ("bias", 2.0), ("vector_search", 1.5), ("lstm", 1.0)):
            for col in (m, f"{m}_sma"):
                rows += [{"quantity": "rmse", "column": col, "axis": a, "value": scale * rm * (0.9 if "sma" in col
                                                                                            else 1.0)}
                         for a in ("Fx", "Fy", "Fz")]
                rows.append({"quantity": "max_abs", "column": col, "axis": "Fx", "value": 4 * scale * rm})
        return [{**head, **r} for r in rows]

    monkeypatch.setattr(factorial, "run_corner", fake)
    for robot in ("classic", "si"):
        assert len(factorial.write(p, robot, tmp_path)) == 64 * 35  # 35 rows per corner (4 methods), 64 corners
    (tmp_path / "results" / "tables").mkdir(parents=True, exist_ok=True)
    cells = report_factorial.table2_cells({r: factorial.read(tmp_path, r)[0] for r in ("classic", "si")})
    main = cells[(cells["corner"] == 0) & (cells["replicate"] == 0)].pivot(index="robot", columns="method",
                                                                             values="rmse")
    main.index = ["Ave Cls" if r == "classic" else "Ave Si" for r in main.index]
    main.rename_axis("row").reset_index().to_csv(tmp_path / "results" / "tables" / "table2_benchmark.csv", index=False)
    return p, report_factorial.tables(["classic", "si"], tmp_path)


def test_the_written_design_is_read_back_and_analysed(tmp_path, monkeypatch):
    """write → read → the report's tables, with each corner's cells from a known model (no simulation)."""
    _, t = written_tables(tmp_path, monkeypatch)
    eff = t["factorial_effects"].set_index(["response", "term"])
    for resp in ("classic lstm", "si bias"):  # log RMSE: the same effects whatever the cell's scale
        assert eff.loc[(resp, "friction"), "ratio_low"] <= np.exp(0.8) <= eff.loc[(resp, "friction"), "ratio_high"]
    assert eff.loc[("2a", "friction"), "moves"] == False  # noqa: E712 (a ratio of two cells moving together)
    claims = t["factorial_claims"]
    assert len(claims) == 64 * len(report_factorial.RULES) and claims.query("claim == '1a_classic'")["holds"].all()
    con = t["factorial_conclusion"].set_index("response")
    assert con.loc["classic lstm", "largest"].startswith("`friction` ×2.2")
    assert con.loc["1a_si", "holds_runs"] == 64 and con.loc["1a_si", "base_runs"] == 2
    assert len(t["factorial_base"]) == 8 and (t["factorial_base"]["difference"] == 0).all()
    terms = t["factorial_terms"].set_index("term")
    assert terms.loc["friction", "cells_moved"] == 8 and terms.loc["rests:epochs_x", "cells_moved"] == 8
    assert terms.loc["friction", "ratio_min"] == pytest.approx(np.exp(0.8), rel=0.05)
    false_alarms = terms.drop(["friction", "rests:epochs_x"])
    assert (false_alarms["cells_moved"] > 0).sum() <= 3  # of 19 null terms at 5 % each (one draw moves all 8 cells)


def test_a_base_corner_that_is_not_the_main_run_is_refused():
    t2 = pd.DataFrame({"robot": ["si"], "corner": [0], "replicate": [0], "method": ["lstm"], "rmse": [6.5]})
    table2 = pd.DataFrame({"row": ["Ave Si"], "lstm": [6.4]})
    with pytest.raises(ValueError, match="corner 0 of replicate 0 is not the main run: si lstm 6.5 N"):
        report_factorial.base_check(t2, table2)
    same = report_factorial.base_check(t2, pd.DataFrame({"row": ["Ave Si"], "lstm": [6.5]}))
    assert same["difference"].tolist() == [0.0]


def test_every_factor_of_a_corner_reaches_the_simulation_and_the_fit(monkeypatch):
    """The all-other corner: the simulator gets the scaled arm, the world without rests and the slower strokes,
    and the fit gets the smaller budget (both stopped before any work)."""
    from forceest import sim
    from forceest.analysis import replicates

    seen = []

    def fake_simulate(robot, kind, duration, seed=0, options=None, config=None):
        seen.append((robot, kind, options.world.teleop, config.stroke_speed))
        raise RuntimeError("stop")

    monkeypatch.setattr(sim, "simulate", fake_simulate)
    p = dataclasses.replace(Params(), lstm=dataclasses.replace(Params().lstm, threads=1))  # in this process
    with pytest.raises(RuntimeError, match="stop"):
        factorial.run_corner(p, "si", 31, 1)
    arm, kind, teleop, speed = seen[0]  # the contact set first (the longest recording: see replicates._simulated)
    assert kind == "contact" and speed == 0.25 and not teleop.rest and not teleop.contact_hold
    from forceest.robots import PSM

    base = PSM.from_name("si", p.world).spec
    assert np.allclose(arm.spec.coulomb[:3], 2 * np.asarray(base.coulomb[:3]))
    assert np.allclose(arm.spec.sense_noise, 2 * np.asarray(base.sense_noise))
    seen.clear()
    monkeypatch.setattr(replicates, "KINDS", ("freespace",) * 4)  # free space only: its stroke rate is the main's
    with pytest.raises(RuntimeError, match="stop"):
        factorial.run_corner(p, "si", 31, 1)
    assert seen[0][1] == "freespace" and seen[0][3] == 1.0 and not seen[0][2].rest

    budgets = []

    def fake_run_seed(params, robot, seed, timings=None, arm=None, contact_speed=1.0, analysis=True):
        budgets.append((params.lstm.epochs, seed, contact_speed, analysis))
        raise RuntimeError("stop")

    monkeypatch.setattr(replicates, "run_seed", fake_run_seed)
    with pytest.raises(RuntimeError, match="stop"):
        factorial.run_corner(p, "si", 31, 1)
    assert budgets == [(15, 1000, 0.25, False)]


def test_the_units_of_a_study_share_the_cores_and_give_the_numbers_of_one_at_a_time():
    """Two jobs on two cores: a process each, every fit on one core; one job: the fits get both; a GPU: one at a
    time. And the jobs' results come back in order, whichever process finished first."""
    from forceest.base.compute import process_map, split_cores

    assert split_cores(2, 2) == (2, 1) and split_cores(6, 2) == (2, 1) and split_cores(1, 2) == (1, 2)
    assert split_cores(2, 4) == (2, 2) and split_cores(3, 1) == (1, 1) and split_cores(4, 2, gpu=True) == (1, 2)
    assert process_map(divmod, [7, 9, 11], [2, 4, 3], workers=2) == [(3, 1), (2, 1), (3, 2)]
    assert process_map(divmod, [], [], workers=2) == []


def test_no_replicate_writes_the_design_with_no_row_and_the_report_has_empty_tables(tmp_path):
    for robot in ("classic", "si"):
        assert len(factorial.write(Params(), robot, tmp_path)) == 0
    (tmp_path / "results" / "tables").mkdir(parents=True)
    pd.DataFrame({"row": ["Ave Cls"], "lstm": [0.0]}).to_csv(tmp_path / "results" / "tables" / "table2_benchmark.csv")
    t = report_factorial.tables(["classic", "si"], tmp_path)
    assert all(len(df) == 0 for df in t.values()) and "ratio" in t["factorial_effects"].columns


@pytest.mark.parametrize("text, key", [
    ("factorial: {replicates: -1}", "factorial.replicates"),
    ("factorial: {replicates: 1}", "factorial.replicates"),
    ("factorial: {friction: [2.0, 1.0]}", "factorial.friction"),
    ("factorial: {mass_scale: [1.0]}", "factorial.mass_scale"),
    ("factorial: {rests: [false, true]}", "factorial.rests"),
    ("factorial: {contact_speed: [1.0, 0.0]}", "factorial.contact_speed"),
    ("factorial: {levels: 2}", "factorial.levels"),
])
def test_bad_factorial_params_name_the_key(tmp_path, text, key):
    f = tmp_path / "params.yaml"
    f.write_text(text + "\n")
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_params(f)


def test_the_variant_runs_two_replicates_of_the_default_run():
    default, variant = load_params("params.yaml"), load_params("params/factorial.yaml")
    assert default.factorial.replicates == 0 and variant.factorial.replicates == 2
    assert dataclasses.replace(variant, factorial=default.factorial, variant=default.variant) == default


def test_a_study_worker_with_an_lstm_pool_of_its_own_exits(tmp_path):
    """A unit's fits start a pool of pinned workers inside the unit's process; when the unit's process exits, the
    pool is closed first (before, multiprocessing joined the pool's idle workers at exit and the stage hung)."""
    script = tmp_path / "units.py"
    script.write_text(
        "def job(x):\n"
        "    from forceest.estimators.lstm import _pool\n"
        "    return _pool(1).submit(abs, -x).result()\n\n"
        "if __name__ == '__main__':\n"
        "    import sys\n"
        f"    sys.path.insert(0, {str(tmp_path)!r})\n"
        "    from forceest.base.compute import process_map\n"
        "    from units import job\n"
        "    print(process_map(job, [3, 4, 5], workers=2))\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=180)
    assert r.returncode == 0 and r.stdout.strip() == "[3, 4, 5]", r.stderr[-2000:]


def _counting_corner(calls: list, stop_at: int | None = None):
    """A stand-in for :func:`factorial.run_corner` (no simulation) that records its calls and fails at ``stop_at``."""
    def fake(params, robot, corner, replicate, timings=None):
        calls.append((replicate, corner))
        if len(calls) == stop_at:
            raise RuntimeError("stopped")
        return [{"corner": corner, "replicate": replicate, "seed": 1000 * replicate,
                 **dict(zip(factorial.FACTORS, factorial.design()[corner].tolist(), strict=True)), "quantity": "rmse",
                 "column": "lstm", "axis": "Fx", "value": 0.1 + corner / 7 + replicate / 3 + params.filter.k}]
    return fake


def _small(p=None):
    return dataclasses.replace(p or Params(), factorial=dataclasses.replace(Params().factorial, replicates=2),
                               lstm=dataclasses.replace(Params().lstm, threads=1))  # one core: no worker process


def test_a_stopped_factorial_resumes_at_its_first_missing_corner_with_the_same_bytes(tmp_path, monkeypatch):
    """A run stopped after 39 of 64 corners keeps them; the next run computes only the other 25 and writes what an
    uninterrupted run writes; a checkpoint under another key is neither used nor removed; a damaged one is run
    again; none of this run's is left afterwards."""
    p = _small()
    whole = []
    monkeypatch.setattr(factorial, "run_corner", _counting_corner(whole))
    factorial.write(p, "si", tmp_path / "whole")
    assert len(whole) == 64 and not (tmp_path / "whole" / ".cache").exists()
    calls = []
    monkeypatch.setattr(factorial, "run_corner", _counting_corner(calls, stop_at=40))
    with pytest.raises(RuntimeError, match="stopped"):
        factorial.write(p, "si", tmp_path / "resumed")
    kept = tmp_path / "resumed" / factorial.CHECKPOINTS / "si"
    assert len(list(kept.glob("*.json"))) == 39 and not (tmp_path / "resumed" / "results" / "factorial").exists()
    other = dataclasses.replace(p, filter=dataclasses.replace(p.filter, k=p.filter.k + 1))
    stale = kept / f"{factorial.checkpoint_key(other, 'si', 0, 0)}.json"
    stale.write_text('{"rows": [], "seconds": 1.0}')  # another filter.k's corner 0: not this run's
    (kept / f"{factorial.checkpoint_key(p, 'si', 5, 0)}.json").write_text('{"rows": [')  # damaged: corner 5 runs again
    calls.clear()
    monkeypatch.setattr(factorial, "run_corner", _counting_corner(calls))
    factorial.write(p, "si", tmp_path / "resumed")
    assert calls == [(0, 5), *whole[39:]] and list(kept.glob("*")) == [stale]
    for name in ("cells.csv", "design.json"):
        assert ((tmp_path / "resumed" / "results" / "factorial" / "si" / name).read_bytes()
                == (tmp_path / "whole" / "results" / "factorial" / "si" / name).read_bytes())


#: a factorial run in a process of its own whose corners are stand-ins that take a moment and log each call
KILLABLE = """
import dataclasses, sys, time
from pathlib import Path
from forceest.studies.factorial import analysis as factorial
from forceest.base.config import Params

def corner(params, robot, c, r, timings=None):
    time.sleep(0.05)
    with open(sys.argv[2], "a") as log:
        log.write(f"{r} {c}\\n")
    return [{"corner": c, "replicate": r, "seed": 1000 * r, **dict(zip(factorial.FACTORS,
             factorial.design()[c].tolist(), strict=True)), "quantity": "rmse", "column": "lstm", "axis": "Fx",
             "value": 0.1 + c / 7 + r / 3}]

factorial.run_corner = corner
p = Params()
p = dataclasses.replace(p, factorial=dataclasses.replace(p.factorial, replicates=2),
                        lstm=dataclasses.replace(p.lstm, threads=1))
factorial.write(p, "si", Path(sys.argv[1]))
"""


def test_a_factorial_killed_mid_way_recomputes_only_its_missing_corners(tmp_path):
    """Issue 43, a study killed as a machine going down would kill it (SIGKILL, no clean-up): the corners it had
    finished are kept whole, the next run computes only the others — the one it was killed in among them — and
    writes the bytes of an uninterrupted run."""
    script = tmp_path / "killable.py"
    script.write_text(KILLABLE)
    whole = subprocess.run([sys.executable, str(script), str(tmp_path / "whole"), str(tmp_path / "whole.log")],
                           capture_output=True, text=True, timeout=600)
    assert whole.returncode == 0, whole.stderr[-2000:]
    kept = tmp_path / "killed" / factorial.CHECKPOINTS / "si"
    proc = subprocess.Popen([sys.executable, str(script), str(tmp_path / "killed"), str(tmp_path / "first.log")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        while len(list(kept.glob("*.json"))) < 20:
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done = len(list(kept.glob("*.json")))
    assert 20 <= done < 64 and not (tmp_path / "killed" / "results" / "factorial").exists()
    again = subprocess.run([sys.executable, str(script), str(tmp_path / "killed"), str(tmp_path / "again.log")],
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"{done} of 64 corner runs kept from a stopped run" in again.stdout
    first, second = ((tmp_path / f).read_text().split("\n")[:-1] for f in ("first.log", "again.log"))
    assert len(second) == 64 - done  # only the corners with no checkpoint: the one it was killed in among them
    assert len(set(first + second)) == 64
    for name in ("cells.csv", "design.json"):
        assert ((tmp_path / "killed" / "results" / "factorial" / "si" / name).read_bytes()
                == (tmp_path / "whole" / "results" / "factorial" / "si" / name).read_bytes())
    assert not (tmp_path / "killed" / ".cache").exists()


def test_the_checkpoints_stay_until_the_outputs_are_written(tmp_path, monkeypatch):
    """Every corner done, then the outputs' write fails: all 64 checkpoints stay, and the next run computes none."""
    p = _small()
    calls = []
    monkeypatch.setattr(factorial, "run_corner", _counting_corner(calls))
    real = factorial.io.write_csv

    def full_disk(path, frame):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(factorial.io, "write_csv", full_disk)
    with pytest.raises(OSError, match="No space"):
        factorial.write(p, "classic", tmp_path)
    assert len(calls) == 64 and len(list((tmp_path / factorial.CHECKPOINTS / "classic").glob("*.json"))) == 64
    monkeypatch.setattr(factorial.io, "write_csv", real)
    factorial.write(p, "classic", tmp_path)
    assert len(calls) == 64 and not (tmp_path / ".cache").exists()


def test_a_checkpoint_that_cannot_be_written_is_a_warning(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(factorial, "run_corner", _counting_corner([]))

    def full_disk(path, text):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(factorial.io, "write_text", full_disk)
    rows, _ = factorial._corner_job(_small(), "si", 3, 1, tmp_path / "k.json")
    assert rows[0]["corner"] == 3 and "corner 3 not kept" in capsys.readouterr().out


def test_a_checkpoint_key_moves_with_the_code_params_corner_and_environment(monkeypatch):
    import importlib.metadata
    import os
    from pathlib import Path

    import torch

    import forceest
    from forceest.base import compute
    from forceest.estimators import lstm

    p = Params()
    key = factorial.checkpoint_key(p, "classic", 3, 1)
    assert key == factorial.checkpoint_key(p, "classic", 3, 1) and len(key) == 64
    assert len({key, factorial.checkpoint_key(p, "si", 3, 1), factorial.checkpoint_key(p, "classic", 4, 1),
                factorial.checkpoint_key(p, "classic", 3, 0),
                factorial.checkpoint_key(dataclasses.replace(p, seed=1), "classic", 3, 1)}) == 5
    pinned = os.environ.get("OPENBLAS_CORETYPE")
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Sandybridge")
    assert factorial.checkpoint_key(p, "classic", 3, 1) != key
    if pinned is None:
        monkeypatch.delenv("OPENBLAS_CORETYPE")
    else:
        monkeypatch.setenv("OPENBLAS_CORETYPE", pinned)
    assert factorial.checkpoint_key(p, "classic", 3, 1) == key
    changes = [  # each alone moves the key, and undone restores it
        (compute, "cpu_flags", lambda: frozenset({"avx2", "avx512f"})),
        (importlib.metadata, "version", lambda m: "0.0"),
        (lstm, "device", lambda name=None: torch.device("cuda")),
    ]
    real_read = Path.read_bytes
    edited = Path(forceest.__file__).parent / "core" / "metrics.py"
    changes.append((Path, "read_bytes", lambda f: real_read(f) + (b"# edited" if f == edited else b"")))
    for owner, name, fake in changes:
        with monkeypatch.context() as m:
            m.setattr(owner, name, fake)
            if owner is lstm:
                m.setattr(torch.cuda, "get_device_name", lambda i=0: "a GPU")
                m.setattr(torch.backends.cudnn, "version", lambda: 90000)
            assert factorial.checkpoint_key(p, "classic", 3, 1) != key, name
        assert factorial.checkpoint_key(p, "classic", 3, 1) == key, name
