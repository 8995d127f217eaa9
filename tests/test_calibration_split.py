"""The pre-registered split of the paper's numbers: what calibration may read, what it is judged on."""

import pytest

from forceest.base import paper


def test_no_out_of_sample_number_is_a_calibration_target():
    names = set(paper.CALIBRATION_TARGETS)
    for forbidden in ("vector_search", "lstm", "pct_of_range", "Ave", "table1", "sma", "post", "pre-"):
        assert not [n for n in names if forbidden.lower() in n.lower()], forbidden
    sources = " ".join(t.source for t in paper.CALIBRATION_TARGETS.values())
    for word in ("Table I ", "vector_search", "vector search", "lstm"):
        assert word not in sources, word


def test_every_table2_target_is_the_paper_number_of_its_cell():
    for name, target in paper.CALIBRATION_TARGETS.items():
        if not name.startswith("table2_"):
            continue
        _, col, robot, axis = name.split("_", 1)[0], *name[len("table2_"):].rsplit("_", 2)
        row = f"{axis} {paper.ROBOT_TAG[robot]}"
        assert target.value == paper.TABLE2[row][paper.TABLE2_COLUMNS.index(col)]
        assert col in ("measured_only", "bias", "range")


def test_the_door_refuses_an_out_of_sample_name():
    assert paper.calibration_target("bias_si_j2").value == 3.790
    with pytest.raises(KeyError, match="not a calibration target"):
        paper.calibration_target("table2_lstm_si_Fx")


def test_targets_are_well_formed():
    for name, t in paper.CALIBRATION_TARGETS.items():
        assert t.kind in ("log", "signed"), name
        assert t.kind == "signed" or t.value > 0, name
        assert t.floor >= 0 and t.source and t.group, name


# --- the calibration objective reads calibration targets only -------------------------------------------

def _fake_measurement(scale: float = 1.0) -> dict[str, float]:
    return {k: (t.value * scale if t.value else 0.01) for k, t in paper.CALIBRATION_TARGETS.items()}


def test_the_objective_module_names_no_out_of_sample_number():
    """Statically: the calibration code takes nothing from forceest.base.paper but the split's door and its
    tolerance."""
    import ast
    from pathlib import Path

    from forceest.analysis import calibration

    for path in (Path(calibration.__file__), Path(calibration.__file__).parents[1] / "app" / "calibrate.py"):
        tree = ast.parse(path.read_text())
        used = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
                and isinstance(n.value, ast.Name) and n.value.id == "paper"}
        assert used <= {"CALIBRATION_TARGETS", "calibration_target", "REACH"}, (path.name, used)
        imported = {a.name for n in ast.walk(tree)
                    if isinstance(n, ast.ImportFrom) and n.module == "forceest.base.paper" for a in n.names}
        assert not imported, (path.name, imported)


class _Poison:
    def __getattr__(self, name):
        raise AssertionError("the calibration objective read an out-of-sample number")

    __getitem__ = __iter__ = __len__ = items = values = keys = get = __contains__ = __getattr__


def test_the_objective_runs_with_every_out_of_sample_number_poisoned(monkeypatch):
    """Dynamically: with the paper's tables, claims' tolerances and SMA gains replaced by objects that fail on any
    read, the objective and the residuals still compute — and they do not move when those numbers change."""
    from forceest.analysis import calibration

    before = calibration.objective([_fake_measurement(1.1), _fake_measurement(0.95)])
    for name in ("TABLE1", "TABLE2", "SMA_REDUCTION_PCT", "TOLERANCE", "TRANSIENT", "HOMING", "SMA_IN_TABLE2"):
        monkeypatch.setattr(paper, name, _Poison())
    after = calibration.objective([_fake_measurement(1.1), _fake_measurement(0.95)])
    assert after == before
    res = calibration.residuals([_fake_measurement(1.0)] * 2)
    assert set(res) == set(paper.CALIBRATION_TARGETS) and all(r["reached"] for r in res.values())


def test_a_missed_target_costs_more_than_a_reached_one():
    from forceest.analysis import calibration

    ok = calibration.objective([_fake_measurement(1.05)] * 3)
    off = dict(_fake_measurement(1.05), repeatability_classic=0.59 * 3)
    assert calibration.objective([off] * 3) > ok + 1.0
    assert calibration.residuals([off] * 3)["repeatability_classic"]["reached"] is False
