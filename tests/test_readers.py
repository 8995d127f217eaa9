"""Readers round-trip; bad input names the file and the field and writes nothing."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from forceest.data import readers, schema


@pytest.fixture(scope="module")
def contact():
    from forceest.sim import simulate

    return simulate("si", "contact", 0.25, seed=2)


def _same(a: schema.Recording, b: schema.Recording, groups=("Q", "QD", "TAU")):
    for g in groups:
        cols = getattr(schema, g)
        np.testing.assert_allclose(a.array(cols), b.array(cols), atol=1e-9, err_msg=g)
    np.testing.assert_allclose(a.frame["t"], b.frame["t"], atol=1e-9)


def test_parquet_round_trip(tmp_path, contact):
    path = schema.write_parquet(contact, tmp_path / "c.parquet")
    back = schema.read_parquet(path)
    pd.testing.assert_frame_equal(back.frame, contact.frame)
    assert back.meta["params_hash"] == contact.meta["params_hash"]
    assert np.allclose(back.sensor_to_base, contact.sensor_to_base)


def _write_authors(folder, rec: schema.Recording, header=False):
    f = rec.frame
    folder.mkdir()
    f[["t", *schema.Q, *schema.QD, *schema.TAU]].to_csv(folder / "joints.csv", index=False, header=header)
    f[["t", *schema.JAC]].to_csv(folder / "jacobian.csv", index=False, header=header)
    f[["t", *schema.WRENCH]].to_csv(folder / "sensor.csv", index=False, header=header)


@pytest.mark.parametrize("header", [False, True])
def test_authors_csv_round_trip(tmp_path, contact, header):
    _write_authors(tmp_path / "bag", contact, header)
    back = readers.read_authors_csv(tmp_path / "bag", "si", sensor_to_base=contact.sensor_to_base)
    _same(back, contact, ("Q", "QD", "TAU", "WRENCH", "JAC"))
    assert back.meta["source"] == "real" and back.rate_hz == 1000.0


def test_generic_csv_with_a_mapping(tmp_path, contact):
    f = contact.frame
    mine = pd.DataFrame({"time_s": f["t"]})
    for j in range(1, 7):
        mine[f"pos_{j}"], mine[f"vel_{j}"], mine[f"eff_{j}"] = f[f"q{j}"], f[f"qd{j}"], f[f"tau{j}"]
    mine.to_csv(tmp_path / "mine.csv", index=False)
    mapping = {"t": "time_s", **{f"q{j}": f"pos_{j}" for j in range(1, 7)},
               **{f"qd{j}": f"vel_{j}" for j in range(1, 7)}, **{f"tau{j}": f"eff_{j}" for j in range(1, 7)}}
    back = readers.read_generic_csv(tmp_path / "mine.csv", "si", mapping)
    _same(back, contact)
    assert not back.has("wrench")


@pytest.mark.parametrize("version", [1, 2])
def test_rosbag_round_trip_with_rosbags_writer(tmp_path, contact, version):
    path = tmp_path / ("c.bag" if version == 1 else "c_bag")
    readers.write_rosbag(contact, path, version=version)
    back = readers.read_rosbag(path, "si")
    _same(back, contact, ("Q", "QD", "TAU", "WRENCH", "JAC"))
    renamed = tmp_path / ("r.bag" if version == 1 else "r_bag")
    readers.write_rosbag(contact, renamed, version=version, topics={"joints": "/PSM2/measured_js"})
    back2 = readers.read_rosbag(renamed, "si", topics={"joints": "/PSM2/measured_js"})
    _same(back2, contact)


def test_unknown_topic_is_named(tmp_path, contact):
    path = tmp_path / "c_bag"
    readers.write_rosbag(contact, path)
    with pytest.raises(schema.RecordingError, match=r"topics\.joints.*'/PSM3/measured_js'"):
        readers.read_rosbag(path, "si", topics={"joints": "/PSM3/measured_js"})
    with pytest.raises(schema.RecordingError, match=r"topics\.wrench"):
        readers.read_rosbag(path, "si", topics={"wrench": "/atinetft/wrench"})


def _ingest(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forceest.app.cli", "ingest", *args], capture_output=True,
                          text=True, timeout=120)


def _bad_authors(tmp_path, contact, mutate):
    folder = tmp_path / "bag"
    _write_authors(folder, contact)
    mutate(folder)
    return folder


@pytest.mark.parametrize("case, field", [
    ("missing_column", "joints"),
    ("nan", "joints[column 8]"),
    ("non_monotonic", "'t'"),
    ("duplicated", "duplicated"),
    ("empty", "empty"),
    ("jacobian_shape", "jacobian"),
])
def test_bad_authors_csv_names_file_and_field_and_writes_nothing(tmp_path, contact, case, field):
    def mutate(folder):
        jp = folder / "joints.csv"
        df = pd.read_csv(jp, header=None)
        if case == "missing_column":
            df.drop(columns=[5]).to_csv(jp, index=False, header=False)
        elif case == "nan":
            df.iloc[10, 7] = np.nan
            df.to_csv(jp, index=False, header=False)
        elif case == "non_monotonic":
            df.iloc[20, 0] = df.iloc[5, 0]
            df.to_csv(jp, index=False, header=False)
        elif case == "duplicated":
            df.iloc[21, 0] = df.iloc[20, 0]
            df.to_csv(jp, index=False, header=False)
        elif case == "empty":
            jp.write_text("")
        elif case == "jacobian_shape":
            jac = pd.read_csv(folder / "jacobian.csv", header=None)
            jac.iloc[:, :30].to_csv(folder / "jacobian.csv", index=False, header=False)

    folder = _bad_authors(tmp_path, contact, mutate)
    out = tmp_path / "out.parquet"
    r = _ingest("--format", "authors-csv", "--robot", "si", "--in", str(folder), "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert field in r.stderr and str(folder) in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists() and not list(tmp_path.glob(".out.parquet*"))


def test_wrong_rate_is_named(tmp_path, contact):
    from forceest.data.schema import RecordingError, validate

    rec = schema.Recording(contact.frame.copy(), dict(contact.meta, rate_hz=200.0))
    with pytest.raises(RecordingError, match=r"'t'.*1/rate_hz"):
        validate(rec, tmp_path / "x.parquet")


def test_missing_required_column_in_parquet_is_named(tmp_path, contact):
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(contact.frame.drop(columns=["qd3"]), preserve_index=False)
    table = table.replace_schema_metadata({b"forceest": json.dumps(contact.meta).encode()})
    pq.write_table(table, tmp_path / "bad.parquet")
    with pytest.raises(schema.RecordingError, match=r"bad\.parquet: field 'qd3'"):
        schema.read_parquet(tmp_path / "bad.parquet")
    (tmp_path / "empty.parquet").write_bytes(b"")
    with pytest.raises(schema.RecordingError, match="empty"):
        schema.read_parquet(tmp_path / "empty.parquet")


def test_generic_csv_missing_mapped_column_is_named(tmp_path):
    (tmp_path / "x.csv").write_text("a,b\n1,2\n")
    out = tmp_path / "o.parquet"
    r = _ingest("--format", "csv", "--robot", "si", "--in", str(tmp_path / "x.csv"), "--out", str(out))
    assert r.returncode == 2 and "'t'" in r.stderr and "x.csv" in r.stderr
    assert not out.exists()


def test_ingest_cli_round_trip(tmp_path, contact):
    bag = tmp_path / "c_bag"
    readers.write_rosbag(contact, bag)
    s2b = tmp_path / "s2b.json"
    s2b.write_text(__import__("json").dumps(contact.sensor_to_base.tolist()))
    out = tmp_path / "c.parquet"
    r = _ingest("--format", "rosbag", "--robot", "si", "--in", str(bag), "--out", str(out), "--kind", "contact",
                "--sensor-to-base", str(s2b))
    assert r.returncode == 0, r.stderr
    back = schema.read_parquet(out)
    assert back.meta["kind"] == "contact" and np.allclose(back.sensor_to_base, contact.sensor_to_base)


def _mine(contact) -> tuple[pd.DataFrame, dict]:
    f = contact.frame
    mine = pd.DataFrame({"time_s": f["t"]})
    for j in range(1, 7):
        mine[f"pos_{j}"], mine[f"vel_{j}"], mine[f"eff_{j}"] = f[f"q{j}"], f[f"qd{j}"], f[f"tau{j}"]
    mapping = {"t": "time_s", **{f"q{j}": f"pos_{j}" for j in range(1, 7)},
               **{f"qd{j}": f"vel_{j}" for j in range(1, 7)}, **{f"tau{j}": f"eff_{j}" for j in range(1, 7)}}
    return mine, mapping


def test_a_loggers_comment_lines_and_a_delimiter_ending_every_row_are_read_as_meant(tmp_path, contact):
    mine, mapping = _mine(contact)
    text = mine.to_csv(index=False)
    head, *rows = text.splitlines()
    (tmp_path / "a.csv").write_text("# logger v2\n# arm PSM1\n" + head + "\n" + "\n".join(r + "," for r in rows))
    _same(readers.read_generic_csv(tmp_path / "a.csv", "si", mapping), contact)
    import gzip

    with gzip.open(tmp_path / "b.csv.gz", "wt") as fh:  # the same, compressed: the look ahead reads through gzip
        fh.write("# logger v2\n" + text)
    _same(readers.read_generic_csv(tmp_path / "b.csv.gz", "si", mapping), contact)


@pytest.mark.parametrize("case, field, said", [
    ("one row wider", "line 3", "as many fields as the header's 19 fields (this line has 20)"),
    ("a megabyte line", "line 2", "lines of at most 65536 bytes"),
    ("decimal commas", "line 2", "decimal comma"),
    ("a short row", "line 4", "this line has 18"),
])
def test_a_csv_pandas_would_misread_is_refused_naming_the_line(tmp_path, contact, case, field, said):
    import time

    mine, mapping = _mine(contact)
    head, *rows = mine.to_csv(index=False, sep=";" if case == "decimal commas" else ",").splitlines()
    if case == "one row wider":
        rows[1] += ",7"
    elif case == "a megabyte line":
        rows[0] += "," + ",".join(["1"] * 600_000)
    elif case == "decimal commas":
        rows[0] = rows[0].replace(".", ",")
    else:
        rows[2] = rows[2].rsplit(",", 1)[0]
    (tmp_path / "x.csv").write_text("\n".join([head, *rows]) + "\n")
    start = time.perf_counter()
    with pytest.raises(schema.RecordingError) as err:
        readers.read_generic_csv(tmp_path / "x.csv", "si", mapping, delimiter=";" if case == "decimal commas" else ",")
    assert time.perf_counter() - start < 5, "the refusal comes before the work, not after it"
    assert err.value.field == field and said in str(err.value), str(err.value)


@pytest.mark.parametrize("factor, unit", [(1e3, "milliseconds"), (1e6, "microseconds"), (1e9, "nanoseconds"),
                                          (1 / 60, "minutes")])
def test_a_time_column_in_another_unit_is_named_with_the_rate_it_would_give(tmp_path, contact, factor, unit):
    mine, mapping = _mine(contact)
    mine["time_s"] = mine["time_s"] * factor
    mine.to_csv(tmp_path / "t.csv", index=False)
    with pytest.raises(schema.RecordingError, match=rf"if t is in {unit}, that is 1000 Hz"):
        readers.read_generic_csv(tmp_path / "t.csv", "si", mapping)


def test_a_look_alike_mapping_key_is_shown_with_its_escapes(tmp_path, contact):
    mine, mapping = _mine(contact)
    mine.to_csv(tmp_path / "m.csv", index=False)
    mapping["t\u0430u1"] = mapping.pop("tau1")  # a Cyrillic а in place of the Latin a
    with pytest.raises(schema.RecordingError, match=r"written 't\\u0430u1', with letters outside ASCII"):
        readers.read_generic_csv(tmp_path / "m.csv", "si", mapping)
