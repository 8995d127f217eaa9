"""The pre-registered split of the paper's numbers: what calibration may read, what it is judged on."""

import pytest

from forceest import paper


def test_no_out_of_sample_number_is_a_calibration_target():
    names = set(paper.CALIBRATION_TARGETS)
    for forbidden in ("vector_search", "lstm", "pct_of_range", "Ave", "table1", "sma", "post", "pre-"):
        assert not [n for n in names if forbidden.lower() in n.lower()], forbidden
    sources = " ".join(t.source for t in paper.CALIBRATION_TARGETS.values())
    assert "Table I " not in sources and "vector_search" not in sources and "vector search" not in sources and "lstm" not in sources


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
