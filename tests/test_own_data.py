"""A lab's recordings in the pipeline and the warnings that tell a user an estimate is out of its depth."""

from __future__ import annotations

import numpy as np
import pytest

from forceest.data import schema
from helpers import synthetic


def test_repeated_freespace_flags_accumulate_instead_of_keeping_the_last():
    from forceest.app.cli import build_parser

    args = build_parser().parse_args(["train", "--robot", "si", "--freespace", "a.parquet", "--freespace",
                                      "b.parquet", "c.parquet", "--out", "m", "--epochs", "5"])
    assert args.freespace == ["a.parquet", "b.parquet", "c.parquet"] and args.epochs == 5
    args = build_parser().parse_args(["ingest", "--in", "x.csv", "--in", "y.csv"])
    assert args.input == ["x.csv", "y.csv"]


def test_pipeline_ingests_a_list_of_freespace_files_as_episodes(tmp_path):
    from forceest.app.pipeline import ingest_robot, raw_path
    from forceest.base.config import params_from_dict

    a, b = synthetic(800, seed=1, episodes=2), synthetic(600, seed=2)
    schema.write_parquet(a, tmp_path / "a.parquet")
    schema.write_parquet(b, tmp_path / "b.parquet")
    c = synthetic(500, seed=3)
    f = c.frame
    for col, v in zip(schema.WRENCH, (1.0, 2.0, 3.0, 0.0, 0.0, 0.0), strict=True):
        f[col] = v
    schema.write_parquet(c, tmp_path / "c.parquet")
    params = params_from_dict({"robots": ["si"], "sim": {"transient_s": 0.1, "pid_step_s": 0.1},
                               "data": {"source": "files",
                                        "freespace": {"si": [str(tmp_path / "a.parquet"), str(tmp_path / "b.parquet")]},
                                        "contact": {"si": str(tmp_path / "c.parquet")}}})
    ingest_robot(params, "si", tmp_path)
    rec = schema.read_parquet(raw_path(tmp_path, "si", "freespace"))
    assert rec.frame.groupby("episode").size().tolist() == [400, 400, 600]
    np.testing.assert_array_equal(rec.array(schema.Q), np.vstack([a.array(schema.Q), b.array(schema.Q)]))
    assert [x["rows"] for x in rec.meta["files"]] == [800, 600]


def test_torque_space_table_reads_the_manifests():
    from forceest.report.tables import torque_space

    man = {"summary": {"lstm": {"test_torque_rmse": [1, 2, 3, 4, 5, 6]}, "bias": {"n_still": 3}}}
    t = torque_space({"si": man})
    assert t["method"].tolist() == ["lstm"] and t["joint3"].iloc[0] == 3
    assert t["ave_rotary"].iloc[0] == pytest.approx(np.mean([1, 2, 4, 5, 6]))


def test_estimate_warns_on_extrapolation_and_far_queries():
    from forceest.app.commands import estimate_warnings
    from forceest.estimators import VectorSearch

    train = synthetic(3000, seed=4)
    vs = VectorSearch().fit(train)
    q = train.array(schema.Q)
    man = {"train_range": {"q_min": q.min(0).tolist(), "q_max": q.max(0).tolist()},
           "vs_test_distance": {"vector_search": {"median": 0.01, "p99": 0.02}}}
    assert estimate_warnings(man, train, {"vector_search": vs}) == []  # the training data itself: no warning
    far = synthetic(3000, seed=4)
    far.frame["q2"] = far.frame["q2"] + 0.4  # shifted beyond the training range of q2
    lines = estimate_warnings(man, far, {"vector_search": vs})
    assert any(ln.startswith("extrapolation: q2 leaves the training range") for ln in lines)
    assert any("vector_search:" in ln and "farther from the table" in ln for ln in lines)


def test_the_book_lists_the_canonical_names_with_units():
    from forceest.book.methods_chapter import MethodsChapter

    md = MethodsChapter.canonical_md()
    for name, unit in (("tau3", "N"), ("tau1", "N·m"), ("qd3", "m/s"), ("q1", "rad"), ("Fx", "N")):
        assert any(line.split("|")[1].strip() == f"`{name}`" and unit in line for line in md.splitlines()[2:]), name


def test_units_are_named_by_kind_and_paired_only_within_it():
    from forceest.analysis.units import pairs
    from forceest.base.names import is_robot_name, kind

    assert [kind(r) for r in ("si", "si_b", "classic_lab2")] == ["si", "si", "classic"]
    assert all(map(is_robot_name, ("classic", "si_a", "si_2"))) and not any(
        map(is_robot_name, ("ecm", "si_", "si_B", "si_a-b", 3)))
    assert pairs(["classic", "si"]) == [] and pairs(["si_a", "classic", "si_b"]) == [
        ("si_a", "si_a"), ("si_a", "si_b"), ("si_b", "si_a"), ("si_b", "si_b")]


def test_a_unit_is_not_simulated(tmp_path):
    from forceest.app import pipeline
    from forceest.base.config import from_flat
    from forceest.base.errors import RecordingError

    with pytest.raises(RecordingError, match="robots.*data.source: files"):
        pipeline.simulate_robot(from_flat({"robots": ["si_b"]}), "si_b", tmp_path)
    assert not any(tmp_path.iterdir())


def test_a_second_unit_of_a_kind_does_not_rerun_its_kinds_simulated_studies(tmp_path, monkeypatch, capsys):
    """A lab's second Classic: its sweep and learning curve would be the Classic's again (the report reads the first
    unit's only), so its stages write the columns and no row and say whose file holds the study."""
    import pandas as pd

    from forceest.analysis import curve
    from forceest.app import pipeline
    from forceest.base.config import from_flat
    from forceest.report.studies import per_kind
    from forceest.studies.sensitivity import analysis as sensitivity

    def never(*args, **kwargs):
        raise AssertionError("the study ran for a second unit of its kind")

    monkeypatch.setattr(sensitivity, "run", never)
    monkeypatch.setattr(curve, "run", never)
    params = from_flat({"robots": ["classic", "si", "classic_b"]})
    for stage, study, module in ((pipeline.sensitivity_robot, "sensitivity", sensitivity),
                                 (pipeline.curve_robot, "curve", curve)):
        df = pd.read_csv(stage(params, "classic_b", tmp_path))
        assert df.empty and tuple(df.columns) == module.COLUMNS
        assert f"its simulated {'sensitivity sweep' if study == 'sensitivity' else 'learning curve'} is classic's " \
               f"({study}/classic.csv), not run again" in capsys.readouterr().out
    for first in ("classic", "si"):  # the first unit of each kind runs them
        assert not pipeline._run_by_another_unit(params, first, "sweep", tmp_path / f"{first}.csv")
    assert per_kind(params.robots) == ["si", "classic"]  # and the report reads exactly those units' files

def test_a_reference_run_in_another_sensor_frame_is_refused():
    import pandas as pd

    from forceest.base.errors import RecordingError
    from forceest.core.evaluation import stand_in_columns

    rec, ref = synthetic(n=400), synthetic(n=400)
    rec.meta["sensor_to_base"] = np.eye(4).tolist()  # the contact run's transform; the reference run has none
    frame = pd.DataFrame({f"measured_only_{a}": np.zeros(400) for a in ("Fx", "Fy", "Fz")})
    with pytest.raises(RecordingError, match="sensor_to_base"):
        stand_in_columns(frame, {"rate_hz": 200.0, "frame": "sensor"}, rec, (ref, frame))
    out, meta = stand_in_columns(frame, {"rate_hz": 200.0, "frame": "base"}, ref, (synthetic(n=400), frame))
    np.testing.assert_allclose(out["reference_Fx"], 0.0)  # the same run twice: no load, no lag
    assert meta["reference"]["lag_samples"] == 0
