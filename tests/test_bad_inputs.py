"""A hostile user's catalogue: every bad input exits 2 with one line naming the file, field or argument,
and leaves nothing behind (no output, no temp file, no half-written model folder)."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from forceest.app.cli import main
from forceest.base import io
from forceest.data import schema
from forceest.estimators.store import MANIFEST

TINY = {"data": {"window": 100}, "lstm": {"hidden": 8, "head": 4, "epochs": 1, "threads": 1}}


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    """Recordings and two tiny trained models (Si, Classic), made once through the CLI itself."""
    root = tmp_path_factory.mktemp("catalogue")
    (root / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    for robot in ("si", "classic"):
        assert main(["simulate", "--robot", robot, "--kind", "freespace", "--duration", "12", "--seed", "1",
                     "--out", str(root / f"{robot}_fs.parquet")]) == 0
        assert main(["train", "--robot", robot, "--freespace", str(root / f"{robot}_fs.parquet"),
                     "--out", str(root / f"model_{robot}"), "--params", str(root / "tiny.yaml"), "--quiet"]) == 0
    assert main(["simulate", "--robot", "si", "--kind", "contact", "--duration", "2", "--seed", "2",
                 "--out", str(root / "si_ct.parquet")]) == 0
    assert main(["estimate", "--model", str(root / "model_si"), "--recording", str(root / "si_ct.parquet"),
                 "--out", str(root / "est.parquet"), "--params", str(root / "tiny.yaml")]) == 0
    return root


@pytest.fixture
def ctx(base, tmp_path):
    """A private copy of the inputs (cases damage them) and an empty ``out`` folder."""
    work = tmp_path / "w"
    shutil.copytree(base, work)
    (work / "out").mkdir()
    return work


# --- helpers that damage an input --------------------------------------------------------------------------

def _corrupt(path: Path, nbytes: int = 4096) -> None:
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    data[mid:mid + nbytes] = np.random.default_rng(0).integers(0, 256, nbytes, dtype=np.uint8).tobytes()
    path.write_bytes(bytes(data))


def _rewrite(path: Path, edit) -> None:
    """Rewrite a recording with ``edit(frame, meta)`` applied, bypassing validation (as a foreign tool would)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    frame, meta = table.to_pandas(), json.loads(table.schema.metadata[b"forceest"])
    edit(frame, meta)
    out = pa.Table.from_pandas(frame, preserve_index=False)
    pq.write_table(out.replace_schema_metadata({b"forceest": json.dumps(meta).encode()}), path)


def _rehash(model: Path) -> None:
    """Update the manifest after tampering, so the loader's own checks (not the hash) are what is tested."""
    man = json.loads((model / MANIFEST).read_text())
    man["files"] = {rel: io.sha256(model / rel) for rel in man["files"] if (model / rel).exists()}
    (model / MANIFEST).write_text(json.dumps(man))


def _edit_json(path: Path, edit) -> None:
    cfg = json.loads(path.read_text())
    edit(cfg)
    path.write_text(json.dumps(cfg))


def _params(work: Path, **sections) -> str:
    raw = json.loads(json.dumps(TINY))
    for key, value in sections.items():
        sec, name = key.split("__")
        raw.setdefault(sec, {})[name] = value
    (work / "bad.yaml").write_text(yaml.safe_dump(raw))
    return str(work / "bad.yaml")


def _est(work, model="model_si", rec="si_ct.parquet", *extra):
    return ["estimate", "--model", str(work / model), "--recording", str(work / rec),
            "--out", str(work / "out" / "e.parquet"), *extra]


def _train(work, *extra, robot="si", fs="si_fs.parquet", out=None):
    return ["train", "--robot", robot, "--freespace", str(work / fs), "--out", str(out or work / "out" / "m"),
            "--quiet", *extra]


def _ingest(work, src, fmt="parquet", *extra):
    return ["ingest", "--format", fmt, "--robot", "si", "--in", str(src), "--out", str(work / "out" / "i.parquet"),
            *extra]


def _csv(work) -> Path:
    f = schema.read_parquet(work / "si_fs.parquet").frame.iloc[:400]
    path = work / "lab.csv"
    f[["t", *schema.Q, *schema.QD, *schema.TAU]].to_csv(path, index=False)
    return path


# issue 40, family 2: a small file that claims a large one is refused before the allocation or the recursion;
# family 3: a sample no arm produces is refused on every route (ingest of each format, train, estimate)

DEEP = "[" * 100_000 + "]" * 100_000  # 200 kB; Python's JSON decoder recursed once per level


def _patch(path: Path, offset: int, value: int, size: int = 8) -> None:
    data = bytearray(path.read_bytes())
    data[offset:offset + size] = value.to_bytes(size, "little")
    path.write_bytes(bytes(data))


def _case_npy_claims_huge(w):
    p = w / "model_si" / "vector_search" / "torques.npy"
    raw = p.read_bytes()
    end = raw.index(b"\n") + 1
    header = raw[:end].decode("latin1")
    rows = header.split("'shape': (")[1].split(",")[0]
    bigger = header.replace(f"'shape': ({rows},", f"'shape': ({10**12},").replace(" " * (len(str(10**12)) - len(rows))
                                                                                   + "\n", "\n")
    assert len(bigger) == len(header)
    p.write_bytes(bigger.encode("latin1") + raw[end:])
    _rehash(w / "model_si")
    return _est(w)


def _case_faiss_claims_huge(w):
    _patch(w / "model_si" / "vector_search" / "index.faiss", 8, 2**28)  # ntotal
    _rehash(w / "model_si")
    return _est(w)


def _case_faiss_codes_huge(w):
    _patch(w / "model_si" / "vector_search" / "index.faiss", 37, 2**40)  # the size of a flat index's code vector
    _rehash(w / "model_si")
    return _est(w)


def _case_hidden_huge(w):
    _edit_json(w / "model_si" / "lstm" / "config.json", lambda c: c["hp"].__setitem__("hidden", 12000))
    _rehash(w / "model_si")
    return _est(w)


def _case_hidden_other(w):
    _edit_json(w / "model_si" / "lstm" / "config.json", lambda c: c["hp"].__setitem__("hidden", 2000))
    _rehash(w / "model_si")
    return _est(w)


def _case_manifest_deep(w):
    p = w / "model_si" / MANIFEST
    p.write_text(p.read_text().rstrip()[:-1] + ', "deep": ' + DEEP + "}")
    return _est(w)


def _case_config_deep(w):
    (w / "model_si" / "bias" / "config.json").write_text(DEEP)
    _rehash(w / "model_si")
    return _est(w)


def _case_meta_deep(w):
    import pyarrow.parquet as pq

    table = pq.read_table(w / "si_ct.parquet")
    pq.write_table(table.replace_schema_metadata({b"forceest": DEEP.encode()}), w / "si_ct.parquet")
    return _est(w)


def _case_s2b_deep(w):
    (w / "T.json").write_text(DEEP)
    return _ingest(w, _csv(w), "csv", "--sensor-to-base", str(w / "T.json"))


def _case_eval_sensor_constant(w):
    frame, meta = io.read_frame(w / "est.parquet")
    frame[["truth_Fx", "truth_Fy", "truth_Fz"]] = 0.0  # an F/T sensor that was not connected
    io.write_frame(w / "est.parquet", frame, meta)
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--out", str(w / "out" / "r.json")]


def _spike(frame, _meta=None):
    frame.loc[100, "qd2"] = 1e300


def _case_qd_spike_ingest_parquet(w):
    _rewrite(w / "si_fs.parquet", _spike)
    return _ingest(w, w / "si_fs.parquet", "parquet")


def _case_qd_spike_ingest_csv(w):
    p = _csv(w)
    df = pd.read_csv(p)
    _spike(df)
    df.to_csv(p, index=False)
    return _ingest(w, p, "csv")


def _case_qd_spike_train(w):
    _rewrite(w / "si_fs.parquet", _spike)
    return _train(w)


def _case_qd_spike_estimate(w):
    _rewrite(w / "si_ct.parquet", _spike)
    return _est(w)



# issue 40, family 4: one rule per value, whichever route gives it (a params file or a flag)

def _case_params_k_huge(w):
    return _est(w, "model_si", "si_ct.parquet", "--params", _params(w, filter__k=10**7))


def _case_params_inf(w):
    return _est(w, "model_si", "si_ct.parquet", "--params", _params(w, forces__damping=float("inf")))


def _case_params_hidden_huge(w):
    return _train(w, "--params", _params(w, lstm__hidden=2**70))


def _case_params_seed_huge(w):
    (w / "bad.yaml").write_text(yaml.safe_dump({**TINY, "seed": 2**64}))
    return _train(w, "--params", str(w / "bad.yaml"))


# issue 40, family 7: a message names the file it is about

def _case_train_slower_than_params(w):
    from forceest.data import preprocess

    schema.write_parquet(preprocess.resample(schema.read_parquet(w / "si_fs.parquet"), 100.0), w / "slow.parquet")
    return _train(w, fs="slow.parquet")


# issue 40, family 3: what the schema allows but no arm records, on each route (ingest, train, estimate); and an
# output that is a device or a FIFO (a write would replace it with a regular file)

def _case_seed_huge(w):
    return ["simulate", "--robot", "si", "--kind", "freespace", "--duration", "2", "--seed", str(2**64),
            "--out", str(w / "out" / "s.parquet")]


def _zero_tau(frame, _meta=None):
    frame["tau4"] = 0.0


def _hole(frame, _meta=None):
    frame.loc[frame.index[len(frame) // 2]:, "t"] += 10.0  # ten seconds missing inside one episode


def _case_tau_zero_ingest(w):
    p = _csv(w)
    df = pd.read_csv(p)
    _zero_tau(df)
    df.to_csv(p, index=False)
    return _ingest(w, p, "csv")


def _case_tau_zero_train(w):
    _rewrite(w / "si_fs.parquet", _zero_tau)
    return _train(w)


def _case_hole_train(w):
    _rewrite(w / "si_fs.parquet", _hole)
    return _train(w)


def _case_hole_estimate(w):
    _rewrite(w / "si_ct.parquet", _hole)
    return _est(w)


def _case_hole_ingest(w):
    _rewrite(w / "si_fs.parquet", _hole)
    return _ingest(w, w / "si_fs.parquet", "parquet")


def _case_out_is_a_fifo(w):
    os.mkfifo(w / "out" / "pipe")
    return _est(w)[:-1] + [str(w / "out" / "pipe")]


# a catalogue's re-run (issue 40): a FIFO given as an input is named as one, not "not found"; an output name that
# is not UTF-8 (pyarrow's bare UnicodeEncodeError); a NaN in an estimates file (a NaN RMSE, and NaN in the JSON)

def _case_csv_in_fifo(w):
    os.mkfifo(w / "in.csv")
    return _ingest(w, w / "in.csv", "csv", "--rate", "200")


def _case_recording_fifo(w):
    os.mkfifo(w / "r.parquet")
    return _est(w, rec="r.parquet")


def _case_manifest_fifo(w):
    (w / "model_si" / "manifest.json").unlink()
    os.mkfifo(w / "model_si" / "manifest.json")
    return _est(w)


def _case_out_not_utf8(w):
    return _ingest(w, w / "si_fs.parquet")[:-1] + [os.fsdecode(bytes(w / "out") + b"/o\xff.parquet")]


def _case_estimates_nan(w):
    _rewrite(w / "est.parquet", lambda f, _m: f.__setitem__("bias_Fx", f["bias_Fx"].where(f.index != 10)))
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--out", str(w / "out" / "r.json")]


def _case_mapping_column_out_of_range(w):
    columns = {c: c for c in (*schema.Q, *schema.QD, *schema.TAU)}
    (w / "m.yaml").write_text(yaml.safe_dump({"t": "t", **columns, "q1": 99}))
    return _ingest(w, _csv(w), "csv", "--mapping", str(w / "m.yaml"))


# --- the catalogue: (id, make(work) → argv, what the one line must name) ----------------------------------

# issue 40, family 5: an output that would destroy an input is refused before any work

def _case_eval_out_is_estimates(w):
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--out", str(w / "est.parquet")]


def _case_estimate_out_in_model(w):
    return ["estimate", "--model", str(w / "model_si"), "--recording", str(w / "si_ct.parquet"),
            "--out", str(w / "model_si" / "manifest.json")]


def _case_train_out_holds_freespace(w):
    (w / "fs").mkdir()
    shutil.move(w / "si_fs.parquet", w / "fs" / "si_fs.parquet")
    return ["train", "--robot", "si", "--freespace", str(w / "fs" / "si_fs.parquet"), "--out", str(w / "fs"),
            "--force", "--quiet"]


def _case_ingest_out_is_in_through_a_link(w):
    (w / "alias.parquet").symlink_to(w / "si_fs.parquet")
    return ["ingest", "--format", "parquet", "--robot", "si", "--in", str(w / "alias.parquet"),
            "--out", str(w / "si_fs.parquet")]


def _case_known_force_huge(w):
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--mode", "known", "--known-force", "1e308,0,0",
            "--out", str(w / "out" / "k.json")]


def _case_max_lag_huge(w):
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--mode", "reference", "--reference",
            str(w / "est.parquet"), "--max-lag", "1e9", "--out", str(w / "out" / "r.json")]


def _case_corrupt_ingest(w):
    _corrupt(w / "si_fs.parquet")
    return _ingest(w, w / "si_fs.parquet")


def _case_corrupt_estimate(w):
    _corrupt(w / "si_ct.parquet")
    return _est(w)


def _case_truncated(w):
    p = w / "si_fs.parquet"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 3])
    return _ingest(w, p)


def _case_empty(w):
    (w / "e.parquet").write_bytes(b"")
    return _ingest(w, w / "e.parquet")


def _case_foreign_parquet(w):
    pd.DataFrame({"a": [1.0, 2.0]}).to_parquet(w / "f.parquet")
    return _ingest(w, w / "f.parquet")


def _case_degrees(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("q1", np.degrees(f["q1"]) + 120))
    return _ingest(w, w / "si_fs.parquet")


def _case_millinewton(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("tau2", f["tau2"] * 1000))
    return _ingest(w, w / "si_fs.parquet")


def _case_huge_values(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("tau5", np.where(f.index == 77, 9e307, f["tau5"])))
    return _train(w)


def _case_nan(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("qd3", np.where(f.index == 5, np.nan, f["qd3"])))
    return _train(w)


def _case_robot_meta(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: m.__setitem__("robot", "ecm"))
    return _ingest(w, w / "si_fs.parquet")


def _case_rate_meta(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: m.__setitem__("rate_hz", 200.0))
    return _ingest(w, w / "si_fs.parquet")


def _case_time_back(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("t", np.where(f.index == 10, 0.0, f["t"])))
    return _ingest(w, w / "si_fs.parquet")


def _case_mapping_yaml(w):
    (w / "m.yaml").write_text("t: [unclosed\nq1: {")
    return _ingest(w, _csv(w), "csv", "--mapping", str(w / "m.yaml"))


def _case_mapping_list(w):
    (w / "m.yaml").write_text("- t\n- q1\n")
    return _ingest(w, _csv(w), "csv", "--mapping", str(w / "m.yaml"))


def _case_mapping_missing(w):
    return _ingest(w, _csv(w), "csv", "--mapping", str(w / "nope.yaml"))


def _case_csv_column(w):
    (w / "m.yaml").write_text("t: time_s\n")
    return _ingest(w, _csv(w), "csv", "--mapping", str(w / "m.yaml"))


def _case_csv_text(w):
    p = _csv(w)
    df = pd.read_csv(p)
    df["q2"] = df["q2"].astype(object)
    df.loc[17, "q2"] = "n/a"
    df.to_csv(p, index=False)
    return _ingest(w, p, "csv")


def _bag(w) -> Path:
    from forceest.data.readers import write_rosbag

    rec = schema.read_parquet(w / "si_ct.parquet")
    rec = schema.Recording(rec.frame.iloc[:50].reset_index(drop=True), rec.meta)
    return write_rosbag(rec, w / "b_bag")


def _case_topic_type(w):
    return _ingest(w, _bag(w), "rosbag", "--topic", "joints=/PSM1/spatial/jacobian")


def _case_topic_missing(w):
    return _ingest(w, _bag(w), "rosbag", "--topic", "wrench=/atinetft/wrench")


def _case_not_a_bag(w):
    (w / "x.bag").write_bytes(b"#ROSBAG V2.0\n" + bytes(64))
    return _ingest(w, w / "x.bag", "rosbag")


def _case_topic_syntax(w):
    return _ingest(w, _bag(w), "rosbag", "--topic", "joints")


def _case_transform_shape(w):
    (w / "T.csv").write_text("1,0,0\n0,1,0\n0,0,1\n")
    return _ingest(w, _csv(w), "csv", "--sensor-to-base", str(w / "T.csv"))


def _case_transform_missing(w):
    return _ingest(w, _csv(w), "csv", "--sensor-to-base", str(w / "T.json"))


def _sim(w, duration, out=None):
    return ["simulate", "--robot", "si", "--kind", "freespace", "--duration", duration,
            "--out", str(out or w / "out" / "s.parquet")]


def _case_duration_tiny(w):
    return _sim(w, "1e-6")


def _case_duration_huge(w):
    return _sim(w, "1e9")


def _case_duration_nan(w):
    return _sim(w, "nan")


def _case_sim_out_missing(w):
    return _sim(w, "1", w / "out" / "no" / "s.parquet")


def _case_sim_out_folder(w):
    return _sim(w, "1", w / "out")


def _case_train_out_file(w):
    (w / "out" / "file").write_text("x")
    return _train(w, out=w / "out" / "file")


def _case_train_out_unwritable(w):
    return _train(w, out=Path("/proc/forceest-model"))


def _case_train_out_full(w):
    (w / "out" / "m").mkdir()
    (w / "out" / "m" / "keep.txt").write_text("mine")
    return _train(w)


def _case_train_robot(w):
    return _train(w, robot="classic")


def _case_vs_k_zero(w):
    return _train(w, "--params", _params(w, baselines__vs_k=0))


def _case_vs_k_table(w):
    return _train(w, "--params", _params(w, baselines__vs_k=10**7))


def _case_threads(w):
    return _train(w, "--params", _params(w, lstm__threads=0))


def _case_lr(w):
    return _train(w, "--params", _params(w, lstm__lr=-0.001))


def _case_window(w):
    return _train(w, "--params", _params(w, data__window=0))


def _case_window_leaves_a_split_empty(w):  # 3 windows fit 2,400 rows, but a tenth of them holds none
    return _train(w, "--params", _params(w, data__window=400))


def _case_window_leaves_one_test_row(w):
    return _train(w, "--params", _params(w, data__window=600))


def _case_damping(w):
    return _est(w, "model_si", "si_ct.parquet", "--params", _params(w, forces__damping=-1.0))


def _case_unknown_key(w):
    return _train(w, "--params", _params(w, lstm__hiden=8))


def _case_params_yaml(w):
    (w / "bad.yaml").write_text("lstm: {hidden: [1,\n")
    return _train(w, "--params", str(w / "bad.yaml"))


def _case_epochs_zero(w):
    return _train(w, "--epochs", "0")


def _case_no_manifest(w):
    (w / "model_si" / MANIFEST).unlink()
    return _est(w)


def _case_partial(w):
    shutil.rmtree(w / "model_si" / "lstm")
    _edit_json(w / "model_si" / MANIFEST, lambda m: m["methods"].remove("lstm"))
    _rehash(w / "model_si")
    return _est(w)


def _case_missing_file(w):
    (w / "model_si" / "lstm" / "joint4.pt").unlink()
    return _est(w)


def _case_pt_truncated(w):
    p = w / "model_si" / "lstm" / "joint1.pt"
    p.write_bytes(p.read_bytes()[:100])
    return _est(w)


def _case_faiss_random(w):
    _corrupt(w / "model_si" / "vector_search" / "index.faiss", 64)
    return _est(w)


def _case_pt_truncated_rehashed(w):
    p = w / "model_si" / "lstm" / "joint1.pt"
    p.write_bytes(p.read_bytes()[:100])
    _rehash(w / "model_si")
    return _est(w)


def _case_pt_random_rehashed(w):
    (w / "model_si" / "lstm" / "joint2.pt").write_bytes(os.urandom(2000))
    _rehash(w / "model_si")
    return _est(w)


def _case_faiss_rehashed(w):
    (w / "model_si" / "vector_search" / "index.faiss").write_bytes(np.random.default_rng(0).bytes(500))
    _rehash(w / "model_si")
    return _est(w)


def _case_hidden_rehashed(w):
    _edit_json(w / "model_si" / "lstm" / "config.json", lambda c: c["hp"].__setitem__("hidden", 16))
    _rehash(w / "model_si")
    return _est(w)


def _case_max_torque_missing(w):
    _edit_json(w / "model_si" / "lstm" / "config.json", lambda c: c.pop("max_torque"))
    _rehash(w / "model_si")
    return _est(w)


def _case_max_torque_edited(w):
    _edit_json(w / "model_si" / "lstm" / "config.json", lambda c: c["max_torque"].__setitem__(2, 99.0))
    _rehash(w / "model_si")
    return _est(w)


def _case_bias_text(w):
    _edit_json(w / "model_si" / "bias" / "config.json", lambda c: c.__setitem__("bias", "abc"))
    _rehash(w / "model_si")
    return _est(w)


def _case_config_not_json(w):
    (w / "model_si" / "measured_only" / "config.json").write_text("{name: measured")
    _rehash(w / "model_si")
    return _est(w)


def _case_extra_file(w):
    (w / "model_si" / "lstm" / "joint7.pt").write_bytes(b"")
    return _est(w)


def _case_wrong_robot(w):
    return _est(w, "model_classic")


def _case_k_zero(w):
    return _est(w, "model_si", "si_ct.parquet", "--k", "0")


def _case_methods_unknown(w):
    return _est(w, "model_si", "si_ct.parquet", "--methods", "lstm,kalman")


def _case_model_is_file(w):
    return _est(w, "si_fs.parquet")


def _case_low_rate(w):
    from forceest.data import preprocess

    rec = preprocess.resample(schema.read_parquet(w / "si_ct.parquet"), 100.0)
    schema.write_parquet(rec, w / "slow.parquet")
    return _est(w, "model_si", "slow.parquet")


def _case_eval_no_truth(w):
    frame, meta = io.read_frame(w / "est.parquet")
    io.write_frame(w / "est.parquet", frame.drop(columns=["truth_Fx", "truth_Fy", "truth_Fz"]), meta)
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--out", str(w / "out" / "r.json")]


def _case_eval_corrupt(w):
    _corrupt(w / "est.parquet", 2048)
    return ["evaluate", "--estimates", str(w / "est.parquet"), "--out", str(w / "out" / "r.json")]


def _case_in_symlink_loop(w):
    os.symlink(w / "loop_b", w / "loop_a")
    os.symlink(w / "loop_a", w / "loop_b")
    return _ingest(w, w / "loop_a")


def _lab_frame(w, rows=400):
    return schema.read_parquet(w / "si_fs.parquet").frame.iloc[:rows][["t", *schema.Q, *schema.QD, *schema.TAU]].copy()


def _case_csv_t_in_ms(w):
    f = _lab_frame(w)
    f["t"] = np.arange(len(f)) * 5.0  # a 200 Hz recording timed in milliseconds
    f.to_csv(w / "ms.csv", index=False)
    return _ingest(w, w / "ms.csv", "csv")


def _case_csv_one_row(w):
    _lab_frame(w, 1).to_csv(w / "one.csv", index=False)
    return _ingest(w, w / "one.csv", "csv")


def _case_csv_semicolons(w):
    _lab_frame(w).to_csv(w / "semi.csv", index=False, sep=";")
    return _ingest(w, w / "semi.csv", "csv")


def _case_csv_duplicate_column(w):
    f = _lab_frame(w)
    f.columns = [*f.columns[:-1], "tau5"]  # tau6's header says tau5 again
    f.to_csv(w / "dup.csv", index=False)
    return _ingest(w, w / "dup.csv", "csv")


def _case_parquet_int_angles(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("q4", f["q4"].round().astype("int64")))
    return _train(w)


def _case_s2b_with_parquet(w):
    (w / "T.csv").write_text("1,0,0,0\n0,1,0,0\n0,0,1,0\n0,0,0,1\n")
    return _ingest(w, w / "si_fs.parquet", "parquet", "--sensor-to-base", str(w / "T.csv"))


def _transform_case(name, edit):
    """A case maker for a --sensor-to-base transform: the identity with ``edit`` applied."""
    def make(w):
        T = np.eye(4)
        edit(T)
        (w / "T.json").write_text(json.dumps(T.tolist()))
        return _ingest(w, _csv(w), "csv", "--sensor-to-base", str(w / "T.json"))

    make.__name__ = name
    return make


_case_s2b_nan = _transform_case("_case_s2b_nan", lambda T: T.__setitem__((0, 3), np.nan))
_case_s2b_scaled = _transform_case("_case_s2b_scaled", lambda T: T.__setitem__((slice(0, 3), slice(0, 3)),
                                                                            1000 * np.eye(3)))
_case_s2b_reflection = _transform_case("_case_s2b_reflection", lambda T: T.__setitem__((2, 2), -1.0))
_case_s2b_last_row = _transform_case("_case_s2b_last_row", lambda T: T.__setitem__((3, 0), 0.5))


def _case_meta_s2b_scaled(w):
    def edit(f, m):
        T = np.array(m["sensor_to_base"])
        T[:3, :3] *= 1000  # a rotation in mm per m
        m["sensor_to_base"] = T.tolist()

    _rewrite(w / "si_ct.parquet", edit)
    return _est(w)


def _case_freespace_symlink(w):
    os.symlink(w / "si_fs.parquet", w / "alias.parquet")
    return _train(w, "--freespace", str(w / "alias.parquet"))


def _case_freespace_hardlink(w):
    os.link(w / "si_fs.parquet", w / "hard.parquet")
    return _train(w, "--freespace", str(w / "hard.parquet"))


def _case_eval_reference_no_measured_only(w):
    assert main(_est(w, "model_si", "si_ct.parquet", "--methods", "bias,lstm")) == 0
    shutil.move(w / "out" / "e.parquet", w / "bl.parquet")
    return ["evaluate", "--estimates", str(w / "bl.parquet"), "--mode", "reference", "--reference",
            str(w / "est.parquet"), "--out", str(w / "out" / "r.json")]


def _case_model_newer_version(w):
    _edit_json(w / "model_si" / MANIFEST, lambda m: m.__setitem__("forceest", "9.9.0"))
    return _est(w)


def _case_rate_tiny(w):
    return _ingest(w, _csv(w), "csv", "--rate", "1e-9")


def _case_methods_empty(w):
    return _est(w, "model_si", "si_ct.parquet", "--methods", "")


def _case_seed_negative(w):
    return [*_sim(w, "1"), "--seed", "-1"]


def _case_time_duplicated(w):
    _rewrite(w / "si_fs.parquet", lambda f, m: f.__setitem__("t", np.where(f.index == 10, f["t"][9], f["t"])))
    return _ingest(w, w / "si_fs.parquet")


CASES = [
    ("parquet-random-bytes-ingest", _case_corrupt_ingest, "page checksum"),
    ("parquet-random-bytes-estimate", _case_corrupt_estimate, "si_ct.parquet: field 'path': an intact"),
    ("parquet-truncated", _case_truncated, "si_fs.parquet: field 'path': a readable Parquet"),
    ("parquet-empty", _case_empty, "e.parquet: field 'path': a non-empty"),
    ("parquet-not-forceest", _case_foreign_parquet, "field 'meta'"),
    ("q-in-degrees", _case_degrees, "field 'q1': joint positions within the si limits"),
    ("tau-in-mNm", _case_millinewton, "field 'tau2': efforts within the si drives' range"),
    ("value-9e307", _case_huge_values, "field 'tau5'"),
    ("nan", _case_nan, "field 'qd3': finite numbers (NaN at row 5)"),
    ("robot-ecm", _case_robot_meta, "field 'meta.robot'"),
    ("rate-meta-wrong", _case_rate_meta, "field 't': samples every 1/rate_hz"),
    ("time-goes-back", _case_time_back, "field 't': strictly increasing time"),
    ("mapping-invalid-yaml", _case_mapping_yaml, "m.yaml: field 'mapping': valid YAML"),
    ("mapping-a-list", _case_mapping_list, "m.yaml: field 'mapping': a mapping"),
    ("mapping-missing", _case_mapping_missing, "nope.yaml: field 'mapping'"),
    ("csv-column-missing", _case_csv_column, "lab.csv: field 'time_s'"),
    ("csv-text-in-number", _case_csv_text, "lab.csv: field 'q2': finite numbers"),
    ("topic-wrong-type", _case_topic_type, "field 'topics.joints (/PSM1/spatial/jacobian)': a topic of type "
                                           "sensor_msgs/msg/JointState"),
    ("topic-not-in-bag", _case_topic_missing, "field 'topics.wrench'"),
    ("not-a-bag", _case_not_a_bag, "x.bag: field 'path': a readable ROS bag"),
    ("topic-syntax", _case_topic_syntax, "--topic: expected KEY=/topic/name"),
    ("transform-3x3", _case_transform_shape, "T.csv: field 'sensor_to_base': expected a 4×4"),
    ("transform-missing", _case_transform_missing, "T.json: expected a sensor-to-base transform"),
    ("duration-1e-6", _case_duration_tiny, "--duration: expected at least 1 s"),
    ("duration-1e9", _case_duration_huge, "--duration: 1e+09 s needs about"),
    ("duration-nan", _case_duration_nan, "--duration"),
    ("sim-out-no-folder", _case_sim_out_missing, "field 'out': an existing folder"),
    ("sim-out-is-folder", _case_sim_out_folder, "field 'out': a file path, not a folder"),
    ("train-out-is-file", _case_train_out_file, "field 'out': a folder for the model"),
    ("train-out-unwritable", _case_train_out_unwritable, "forceest-model: field 'out': a writable folder"),
    ("train-out-not-empty", _case_train_out_full, "no manifest.json: not a model, so it is left alone"),
    ("train-robot-mismatch", _case_train_robot, "--robot: 'classic' but"),
    ("vs_k-0", _case_vs_k_zero, "baselines.vs_k: expected an integer in 1 .. 2,147,483,647"),
    ("vs_k-above-table", _case_vs_k_table, "baselines.vs_k: expected at most the table size"),
    ("threads-0", _case_threads, "lstm.threads: expected an integer in 1 .. 512, got 0"),
    ("lr-negative", _case_lr, "lstm.lr: expected a number in (0, 1)"),
    ("window-0", _case_window, "data.window: expected an integer in 1 .. 100,000 (samples)"),
    ("window-leaves-a-split-empty", _case_window_leaves_a_split_empty, "field 'data.window': a window that leaves "
                                                                       "the validation split at least one window"),
    ("window-leaves-one-test-row", _case_window_leaves_one_test_row, "field 'data.window': a window that leaves the"),
    ("damping-negative", _case_damping, "forces.damping"),
    ("params-unknown-key", _case_unknown_key, "lstm.hiden: unknown key (did you mean 'hidden'?)"),
    ("params-invalid-yaml", _case_params_yaml, "bad.yaml: not valid YAML"),
    ("epochs-0", _case_epochs_zero, "--epochs"),
    ("model-no-manifest", _case_no_manifest, "manifest.json: field 'manifest'"),
    ("model-partial", _case_partial, "a partial model: ['lstm'] missing; pass --methods"),
    ("model-file-missing", _case_missing_file, "joint4.pt: field 'lstm/joint4.pt': the file the manifest lists"),
    ("model-pt-truncated", _case_pt_truncated, "joint1.pt: field 'lstm/joint1.pt': the bytes the manifest"),
    ("model-faiss-random", _case_faiss_random, "index.faiss: field 'vector_search/index.faiss': the bytes"),
    ("model-pt-truncated-rehashed", _case_pt_truncated_rehashed, "joint1.pt: field 'joint1.pt': a state_dict"),
    ("model-pt-random-rehashed", _case_pt_random_rehashed, "joint2.pt: field 'joint2.pt': a state_dict"),
    ("model-faiss-rehashed", _case_faiss_rehashed, "index.faiss: field 'vector_search/index.faiss': a flat or "
                                                   "IVF-flat FAISS index"),
    ("model-hidden-edited", _case_hidden_rehashed, "joint1.pt: field 'joint1.pt': a state_dict of "
                                                   "JointLSTM(hidden=16"),
    ("model-max_torque-missing", _case_max_torque_missing, "config.json: field 'max_torque': this key"),
    ("model-max_torque-edited", _case_max_torque_edited, "field 'max_torque': the scale the checkpoint"),
    ("model-bias-text", _case_bias_text, "bias/config.json: field 'bias': numbers of shape (6,)"),
    ("model-config-not-json", _case_config_not_json, "measured_only/config.json: field 'config.json': valid"),
    ("model-extra-file", _case_extra_file, "joint7.pt: field 'lstm/joint7.pt': only the files"),
    ("model-wrong-robot", _case_wrong_robot, "field 'robot': a model of the recording's robot 'si'"),
    ("k-0", _case_k_zero, "--k"),
    ("methods-unknown", _case_methods_unknown, "field 'methods': methods this model has"),
    ("model-is-a-file", _case_model_is_file, "field 'model': a model folder, not a file"),
    ("recording-slower-than-model", _case_low_rate, "field 'rate_hz': expected ≥ 200 Hz"),
    ("evaluate-no-sensor", _case_eval_no_truth, "carries no F/T sensor; choose --mode torque"),
    ("evaluate-corrupt", _case_eval_corrupt, "est.parquet: field 'path': an intact Parquet"),
    ("in-symlink-loop", _case_in_symlink_loop, "--in: "),
    ("csv-t-in-ms", _case_csv_t_in_ms, "ms.csv: field 't': time in seconds giving a sampling rate of 10 Hz .. 10 "
                                       "kHz (the median step 5 s gives 0.2 Hz: if t is in milliseconds, that is "
                                       "200 Hz"),
    ("csv-one-row", _case_csv_one_row, "one.csv: field 't': at least 2 rows (got 1): a sampling rate cannot"),
    ("csv-semicolons", _case_csv_semicolons, "semi.csv: field 'header': columns separated by 'comma' (the header "
                                             "is one column holding semicolons: pass --delimiter semicolon)"),
    ("csv-duplicate-column", _case_csv_duplicate_column, "dup.csv: field 'tau5': each column name once in the "
                                                         "header (the column 'tau5' appears 2 times)"),
    ("parquet-int-angles", _case_parquet_int_angles, "si_fs.parquet: field 'q4': floating-point values (got dtype "
                                                     "int64"),
    ("s2b-with-parquet", _case_s2b_with_parquet, "--sensor-to-base: not for --format parquet"),
    ("s2b-nan", _case_s2b_nan, "T.json: field 'sensor_to_base': a rigid transform of finite numbers"),
    ("s2b-scaled", _case_s2b_scaled, "T.json: field 'sensor_to_base': a rigid transform: an orthonormal rotation"),
    ("s2b-reflection", _case_s2b_reflection, "T.json: field 'sensor_to_base': a rigid transform: a rotation with "
                                             "det +1"),
    ("s2b-last-row", _case_s2b_last_row, "T.json: field 'sensor_to_base': a rigid transform whose last row is "
                                         "0 0 0 1"),
    ("meta-s2b-scaled", _case_meta_s2b_scaled, "si_ct.parquet: field 'meta.sensor_to_base': a rigid transform: "
                                               "an orthonormal"),
    ("freespace-symlink", _case_freespace_symlink, "alias.parquet is given twice (the same file as"),
    ("freespace-hardlink", _case_freespace_hardlink, "hard.parquet is given twice (the same file as"),
    ("eval-reference-no-measured-only", _case_eval_reference_no_measured_only,
     "bl.parquet: field 'measured_only_Fx': the measured_only forces, which --mode reference subtracts "
     "(methods present: ['bias', 'lstm', 'oracle']"),
    ("model-newer-version", _case_model_newer_version, "manifest.json: field 'forceest': a model written by "
                                                       "forceest 0.1.x or older (this one was written by "
                                                       "forceest 9.9.0"),
    ("rate-1e-9", _case_rate_tiny, "argument --rate: expected a number in [10, 10000] Hz"),
    ("methods-empty", _case_methods_empty, "--methods: expected a comma-separated list of method names"),
    ("seed-negative", _case_seed_negative, "argument --seed: expected an integer in 0 .. 2,147,483,647"),
    ("seed-2^64", _case_seed_huge, "argument --seed: expected an integer in 0 .. 2,147,483,647"),
    ("time-duplicated", _case_time_duplicated, "field 't': strictly increasing time (duplicated at row 10: "
                                               "0.009 then 0.009 s)"),
    ("evaluate-out-is-the-estimates", _case_eval_out_is_estimates, "est.parquet is the --estimates"),
    ("estimate-out-inside-the-model", _case_estimate_out_in_model, "manifest.json lies inside the --model"),
    ("train-out-holds-the-freespace", _case_train_out_holds_freespace, "fs holds the --freespace"),
    ("ingest-out-is-an-in-through-a-link", _case_ingest_out_is_in_through_a_link, "si_fs.parquet is the --in"),
    ("known-force-1e308", _case_known_force_huge, "argument --known-force: expected three numbers FX,FY,FZ, each a "
                                                  "number in [-1000, 1000] N"),
    ("npy-claims-1e12-rows", _case_npy_claims_huge, "torques.npy: field 'vector_search/torques.npy': a NumPy "
                                                    "array file whose header matches its size (shape (1000000000000"),
    ("faiss-claims-2^28-vectors", _case_faiss_claims_huge, "index.faiss: field 'vector_search/index.faiss': a flat "
                                                           "or IVF-flat FAISS index whose header matches its size (it "
                                                           "claims 268435456"),
    ("faiss-codes-2^40", _case_faiss_codes_huge, "index.faiss: field 'vector_search/index.faiss': a flat FAISS index "
                                                 "of"),
    ("model-hidden-12000", _case_hidden_huge, "config.json: field 'hp': the hyper-parameters forceest wrote "
                                              "(lstm.hidden: expected an integer in 1 .. 2,048, got 12000)"),
    ("model-hidden-other", _case_hidden_other, "joint1.pt: field 'joint1.pt': a state_dict of JointLSTM(hidden=2000, "
                                               "head=4) (the checkpoint holds hidden=8, head=4)"),
    ("manifest-nested-deep", _case_manifest_deep, "manifest.json: field 'manifest': JSON nested at most 64 levels"),
    ("config-nested-deep", _case_config_deep, "bias/config.json: field 'config.json': JSON nested at most 64"),
    ("meta-nested-deep", _case_meta_deep, "si_ct.parquet: field 'meta': JSON nested at most 64 levels"),
    ("s2b-nested-deep", _case_s2b_deep, "T.json: field 'sensor_to_base': JSON nested at most 64 levels"),
    ("evaluate-sensor-constant", _case_eval_sensor_constant, "est.parquet: field 'truth_Fx': expected an F/T sensor "
                                                             "force that varies"),
    ("qd-spike-ingest-parquet", _case_qd_spike_ingest_parquet, "si_fs.parquet: field 'qd2': joint velocities no PSM "
                                                               "exceeds, -100 .. 100 rad/s"),
    ("qd-spike-ingest-csv", _case_qd_spike_ingest_csv, "lab.csv: field 'qd2': joint velocities no PSM exceeds"),
    ("qd-spike-train", _case_qd_spike_train, "si_fs.parquet: field 'qd2': joint velocities no PSM exceeds"),
    ("qd-spike-estimate", _case_qd_spike_estimate, "si_ct.parquet: field 'qd2': joint velocities no PSM exceeds"),
    ("params-filter.k-1e7", _case_params_k_huge, "bad.yaml: filter.k: expected at most the longest episode"),
    ("params-inf", _case_params_inf, "bad.yaml: forces.damping: expected a number ≥ 0, got inf"),
    ("params-hidden-2^70", _case_params_hidden_huge, "bad.yaml: lstm.hidden: expected an integer in 1 .. 2,048, "
                                                     "got 1180591620717411303424"),
    ("params-seed-2^64", _case_params_seed_huge, "bad.yaml: seed: expected an integer in 0 .. 2,147,483,647, got"),
    ("train-100-Hz-file", _case_train_slower_than_params, "slow.parquet: field 'rate_hz': at least data.rate_hz = "
                                                          "200 Hz, the estimators' rate (this is 100 Hz"),
    ("tau-zero-ingest", _case_tau_zero_ingest, "lab.csv: field 'tau4': a measured joint effort (this column is 0 in "
                                               "every row"),
    ("tau-zero-train", _case_tau_zero_train, "si_fs.parquet: field 'tau4': a measured joint effort"),
    ("hole-train", _case_hole_train, "si_fs.parquet: field 't': samples without a hole inside an episode (episode"),
    ("hole-estimate", _case_hole_estimate, "si_ct.parquet: field 't': samples without a hole inside an episode"),
    ("hole-ingest", _case_hole_ingest, "si_fs.parquet: field 't': samples without a hole inside an episode"),
    ("out-is-a-fifo", _case_out_is_a_fifo, "pipe: field 'out': a file or folder path for --out (this is a device, "
                                           "FIFO or socket"),
    ("csv-in-fifo", _case_csv_in_fifo, "in.csv: field 'path': a regular CSV file (this is a FIFO (named pipe))"),
    ("recording-fifo", _case_recording_fifo, "r.parquet: field 'path': a regular Parquet file (this is a FIFO"),
    ("manifest-fifo", _case_manifest_fifo, "manifest.json: field 'manifest': the manifest that training writes last, a "
                                           "regular file (this is a FIFO"),
    ("out-not-utf8", _case_out_not_utf8, "field 'out': a file name in UTF-8 (this one holds bytes that are not"),
    ("mapping-column-99", _case_mapping_column_out_of_range, "m.yaml: field 'mapping.q1': "),
    ("estimates-nan", _case_estimates_nan, "est.parquet: field 'bias_Fx': finite numbers (nan at row 10"),
    ("max-lag-1e9", _case_max_lag_huge, "argument --max-lag: expected a number in (0, 30] s, got '1e9'"),
]


def _listing(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


@pytest.mark.parametrize(("make", "named"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_exits_2_with_one_line_and_leaves_nothing(ctx, capsys, make, named):
    argv = make(ctx)
    before = _listing(ctx)
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert named in err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]  # argparse's own refusals too: no usage block
    assert len(lines) == 1 and lines[0].startswith(f"forceest {argv[0]}: error: "), err
    assert "Traceback" not in err and "np.float64" not in err
    after = _listing(ctx)
    assert after == before, f"left behind: {sorted(after - before)}; removed: {sorted(before - after)}"


def test_every_case_written_is_in_the_catalogue_once():
    """A ``_case_*`` maker left out of ``CASES`` would never run; two entries with one id would hide one."""
    written = {name for name, f in globals().items() if name.startswith("_case_") and callable(f)}
    listed = [c[1].__name__ for c in CASES]
    assert sorted(written - set(listed)) == [] and len(listed) == len(set(listed))
    assert len({c[0] for c in CASES}) == len(CASES)


def test_a_subset_of_a_partial_model_is_used_when_asked(ctx, capsys):
    _case_partial(ctx)
    out = ctx / "out" / "e.parquet"
    assert main(_est(ctx, "model_si", "si_ct.parquet", "--methods", "bias,vector_search")) == 0
    _, meta = io.read_frame(out)
    assert meta["methods"][:2] == ["bias", "vector_search"]


def test_estimate_records_the_k_it_used(ctx):
    assert main(_est(ctx, "model_si", "si_ct.parquet", "--k", "7")) == 0
    assert io.read_frame(ctx / "out" / "e.parquet")[1]["sma_k"] == 7


def test_evaluate_scores_estimates_of_a_subset_of_methods(ctx, capsys):
    """Estimates without measured_only (``--methods bias,lstm``) are estimates: scored, not 'not one'."""
    assert main(_est(ctx, "model_si", "si_ct.parquet", "--methods", "bias,lstm")) == 0
    out = ctx / "out" / "r.json"
    assert main(["evaluate", "--estimates", str(ctx / "out" / "e.parquet"), "--out", str(out)]) == 0
    assert "not one" not in capsys.readouterr().err
    res = json.loads(out.read_text())
    assert {"bias", "lstm", "bias_sma", "lstm_sma"} <= set(res) and "measured_only" not in res


def test_float16_columns_are_widened_to_float64(ctx):
    """float16 joint values are read as float64 (silently: no value changes); integers are refused (catalogue)."""
    _rewrite(ctx / "si_fs.parquet", lambda f, m: f.__setitem__("qd2", f["qd2"].astype("float16")))
    import pyarrow.parquet as pq

    assert str(pq.read_schema(ctx / "si_fs.parquet").field("qd2").type) == "halffloat"
    rec = schema.read_parquet(ctx / "si_fs.parquet")
    assert rec.frame["qd2"].dtype == np.float64
    assert main(_ingest(ctx, ctx / "si_fs.parquet")) == 0
    assert schema.read_parquet(ctx / "out" / "i.parquet").frame["qd2"].dtype == np.float64


def test_evaluate_in_a_read_only_folder_names_it_and_writes_to_out(ctx, capsys, monkeypatch):
    """The default place, beside the estimates, refused when not writable; ``--out`` writes elsewhere instead."""
    real_access = os.access
    ro = ctx.resolve()
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if (mode & os.W_OK and Path(p).resolve() == ro)
                        else real_access(p, mode, **kw))  # as root a chmod would not stop the write
    before = _listing(ctx)
    assert main(["evaluate", "--estimates", str(ctx / "est.parquet")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--estimates: the results are written beside the estimates, and {ctx} is " \
        "not writable; pass --out FILE.json" in err
    assert _listing(ctx) == before
    assert main(["evaluate", "--estimates", str(ctx / "est.parquet"), "--out", str(ctx / "out" / "r.json")]) == 0
    assert sorted(_listing(ctx) - before) == ["out/r.csv", "out/r.json"]


def test_a_manifest_warning_with_control_characters_reaches_the_terminal_inert(ctx, capsys):
    """Issue 40: a model folder's ``warnings`` (covered by no hash) carry an ESC sequence that would clear the
    screen and forge a line; ``estimate`` prints them as visible escapes, never as controls."""
    man = ctx / "model_si" / MANIFEST
    data = json.loads(man.read_text())
    data["warnings"] = ["\x1b[2J\x1b]0;owned\x07\rforceest estimate: ok"]
    man.write_text(json.dumps(data))
    assert main(["estimate", "--model", str(ctx / "model_si"), "--recording", str(ctx / "si_ct.parquet"),
                 "--out", str(ctx / "out" / "e.parquet"), "--params", str(ctx / "tiny.yaml")]) == 0
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x07" not in err and "\r" not in err, repr(err)
    assert "warning: \\x1b[2J\\x1b]0;owned\\x07\\rforceest estimate: ok" in err, err


def test_a_refusal_after_a_warning_is_still_one_line(ctx, capsys, monkeypatch):
    """Warnings are shown once the command's outputs are written: a write that then fails (a full disk) leaves the
    refusal's one line alone on stderr, and nothing behind."""
    import errno

    from forceest.base import io as fio

    _rewrite(ctx / "si_fs.parquet", lambda f, _m: f.__setitem__(schema.TAU, f[schema.TAU] / 1000.0))  # a named warning
    assert main(_est(ctx, rec="si_fs.parquet")) == 0 and "warning: " in capsys.readouterr().err

    def full(path, frame, meta=None):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(fio, "write_frame", full)
    (ctx / "out" / "e.parquet").unlink()
    assert main(_est(ctx, rec="si_fs.parquet")) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "no space left on its device" in err, err


def test_evaluate_writes_its_table_and_its_json_both_or_neither(ctx, capsys, monkeypatch):
    import errno
    import pathlib

    real = pathlib.Path.write_text

    def full(self, *a, **k):
        if self.name.startswith(".r.json."):
            raise OSError(errno.ENOSPC, "No space left on device", str(self))
        return real(self, *a, **k)

    monkeypatch.setattr(pathlib.Path, "write_text", full)
    assert main(["evaluate", "--estimates", str(ctx / "est.parquet"), "--out", str(ctx / "out" / "r.json")]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1
    assert sorted(p.name for p in (ctx / "out").iterdir()) == []  # the CSV was left behind before
