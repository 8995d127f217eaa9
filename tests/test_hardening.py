"""Nothing partial gets out: atomic files and model folders, orphans of a kill cleaned, the umask kept,
model manifests, the ROS reader's single clock, the loopback check, and the import graph."""

from __future__ import annotations

import ast
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from forceest.base import io
from forceest.data import schema
from helpers import synthetic

SRC = Path(__file__).resolve().parents[1] / "src" / "forceest"


def test_a_killed_writer_leaves_an_orphan_that_the_next_write_removes(tmp_path):
    target = tmp_path / "x.parquet"
    code = ("import os, signal, sys; from forceest.base import io\n"
            f"with io.atomic({str(target)!r}) as tmp:\n"
            "    open(tmp, 'wb').write(b'half a file')\n"
            "    os.kill(os.getpid(), signal.SIGKILL)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True)
    assert r.returncode == -signal.SIGKILL
    orphans = list(tmp_path.glob(".x.parquet.*.tmp"))
    assert len(orphans) == 1 and not target.exists()
    io.write_frame(target, synthetic(10).frame)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.parquet"]


def test_a_live_writers_temp_file_is_left_alone(tmp_path):
    live = tmp_path / f".x.json.{os.getppid()}.abc.tmp"  # the parent (pytest's runner) is alive
    live.write_text("in progress")
    io.write_json(tmp_path / "x.json", {"a": 1})
    assert live.exists()


def test_outputs_follow_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        io.write_text(tmp_path / "a.txt", "x")
        with io.atomic_dir(tmp_path / "m") as tmp:
            (tmp / "sub").mkdir()
            (tmp / "sub" / "f").write_text("y")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o640
    assert (tmp_path / "m").stat().st_mode & 0o777 == 0o750
    assert (tmp_path / "m" / "sub").stat().st_mode & 0o777 == 0o750


def test_a_failed_folder_write_keeps_the_old_folder_whole(tmp_path):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), io.atomic_dir(tmp_path / "m") as tmp:
        (tmp / "new.txt").write_text("new")
        raise RuntimeError("killed half way")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == ["old.txt"]


def test_parquet_pages_carry_checksums_and_a_flipped_byte_is_refused(tmp_path):
    path = io.write_frame(tmp_path / "a.parquet", synthetic(5000).frame)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(schema.RecordingError, match="a page checksum does not match"):
        io.read_frame(path)


def test_train_that_fails_while_saving_leaves_the_old_model_whole(tmp_path, monkeypatch):
    """A failure after some estimators' files are written (inside the atomic folder) leaves the previous
    complete model byte for byte, and no temp folder beside it."""
    from forceest.base.config import params_from_dict
    from forceest.core.estimation import fit_estimators
    from forceest.estimators import lstm

    params = params_from_dict({"data": {"window": 100}, "lstm": {"hidden": 8, "head": 4, "epochs": 1}})
    model = tmp_path / "model"
    fit_estimators(params, synthetic(2000), synthetic(400, seed=1), model, progress=False)
    before = {p.relative_to(model): p.read_bytes() for p in sorted(model.rglob("*")) if p.is_file()}
    written = []
    save = lstm.LSTMEstimator.save

    def killed_after_writing(self, folder):
        save(self, folder)
        written.append(sorted(p.name for p in Path(folder).parent.iterdir()))
        raise RuntimeError("killed while saving the model")

    monkeypatch.setattr(lstm.LSTMEstimator, "save", killed_after_writing)
    with pytest.raises(RuntimeError, match="killed while saving"):
        fit_estimators(params, synthetic(2000, seed=3), synthetic(400, seed=4), model, progress=False)
    assert written and {"measured_only", "bias", "lstm"} <= set(written[0])  # files existed when it failed
    after = {p.relative_to(model): p.read_bytes() for p in sorted(model.rglob("*")) if p.is_file()}
    assert after == before
    assert [p.name for p in tmp_path.iterdir()] == ["model"]


def test_the_manifest_is_written_by_the_fitting_code_and_lists_every_file(tmp_path):
    from forceest.base.config import params_from_dict
    from forceest.core.estimation import fit_estimators
    from forceest.estimators.store import load_model

    params = params_from_dict({"data": {"window": 100}, "lstm": {"hidden": 8, "head": 4, "epochs": 1}})
    fit_estimators(params, synthetic(2000), synthetic(400, seed=1), tmp_path / "m", synthetic(400, seed=2),
                   progress=False)
    man = json.loads((tmp_path / "m" / "manifest.json").read_text())
    on_disk = {p.relative_to(tmp_path / "m").as_posix() for p in (tmp_path / "m").rglob("*") if p.is_file()}
    assert set(man["files"]) == on_disk - {"manifest.json"}
    assert man["robot"] == "si" and man["rate_hz"] == 200.0 and man["forceest"]
    assert set(man["methods"]) >= {"measured_only", "bias", "vector_search", "lstm"}
    rmse = man["summary"]["measured_only"]["test_torque_rmse"]  # the held-out split is read, per joint
    assert len(rmse) == 6 and rmse[0] > 0
    ests, _ = load_model(tmp_path / "m", robot="si", rate_hz=200.0)
    with pytest.raises(schema.RecordingError, match="rate_hz"):
        load_model(tmp_path / "m", robot="si", rate_hz=100.0)


# --- the ROS reader: one clock for every stream ---------------------------------------------------------

def _bag_with_jitter(path: Path, rec: schema.Recording, jitter_ns: int, wrench_delay: int = 0) -> None:
    """A bag written here (not with forceest's writer): header stamps differ from the receive stamps by
    ±jitter; the Jacobian (Float64MultiArray) has no header and is received with its joint sample."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    rng = np.random.default_rng(0)
    f = rec.frame
    t0 = 1_750_000_000_000_000_000
    with Writer(path, version=9) as w:
        cj = w.add_connection("/PSM1/measured_js", "sensor_msgs/msg/JointState", typestore=store)
        cJ = w.add_connection("/PSM1/spatial/jacobian", "std_msgs/msg/Float64MultiArray", typestore=store)
        cw = w.add_connection("/measured_cf", "geometry_msgs/msg/WrenchStamped", typestore=store)
        for i, row in enumerate(f.itertuples(index=False)):
            r = row._asdict()
            recv = t0 + int(round(r["t"] * 1e9))
            hdr = recv + int(rng.choice([-jitter_ns, jitter_ns]))
            stamp = T["builtin_interfaces/msg/Time"](sec=hdr // 10**9, nanosec=hdr % 10**9)
            header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="")
            js = T["sensor_msgs/msg/JointState"](header=header, name=[f"j{j}" for j in range(6)],
                                                 position=np.array([r[c] for c in schema.Q]),
                                                 velocity=np.array([r[c] for c in schema.QD]),
                                                 effort=np.array([r[c] for c in schema.TAU]))
            w.write(cj, recv, store.serialize_cdr(js, js.__msgtype__))
            layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
            jm = T["std_msgs/msg/Float64MultiArray"](layout=layout, data=np.array([r[c] for c in schema.JAC]))
            w.write(cJ, recv, store.serialize_cdr(jm, jm.__msgtype__))
            if i >= wrench_delay:
                V = T["geometry_msgs/msg/Vector3"]
                wr = T["geometry_msgs/msg/Wrench"](force=V(x=r["Fx"], y=r["Fy"], z=r["Fz"]),
                                                   torque=V(x=r["Tx"], y=r["Ty"], z=r["Tz"]))
                ws = T["geometry_msgs/msg/WrenchStamped"](header=header, wrench=wr)
                w.write(cw, recv, store.serialize_cdr(ws, ws.__msgtype__))


def test_rosbag_streams_share_one_clock_despite_header_jitter(tmp_path):
    from forceest.data.readers import read_rosbag
    from forceest.sim import simulate

    rec = simulate("si", "contact", 0.2, seed=4)
    _bag_with_jitter(tmp_path / "b", rec, jitter_ns=200, wrench_delay=20)
    back = read_rosbag(tmp_path / "b", "si")
    assert back.meta["clock"] == "bag"  # the Jacobian has no header: every stream on the receive stamps
    # each row's Jacobian is the one received with that joint sample (not the previous message)
    np.testing.assert_array_equal(back.array(schema.JAC), rec.frame[schema.JAC].to_numpy()[20:])
    np.testing.assert_array_equal(back.array(schema.Q), rec.frame[schema.Q].to_numpy()[20:])
    assert back.meta["trimmed_start_s"] == pytest.approx(20 / rec.rate_hz, abs=1e-9)
    assert back.meta["first_joint_stamp_ns"] == 1_750_000_000_000_000_000


def test_rosbag_with_headers_on_every_stream_uses_them(tmp_path):
    from forceest.data.readers import read_rosbag
    from forceest.sim import simulate

    rec = simulate("si", "contact", 0.1, seed=4)
    _bag_with_jitter(tmp_path / "b", rec, jitter_ns=200)
    back = read_rosbag(tmp_path / "b", "si", topics={"jacobian": None})
    assert back.meta["clock"] == "header"
    np.testing.assert_array_equal(back.array(schema.Q), rec.frame[schema.Q].to_numpy())


# --- the runner without loopback ------------------------------------------------------------------------

def test_without_loopback_the_runner_says_so(monkeypatch, tmp_path, capsys):
    import socket

    from forceest.app import runner

    def refuse(self, address):
        raise OSError(101, "Network is unreachable")

    monkeypatch.setattr(socket.socket, "bind", refuse)
    code = runner.main(["--stage", "x", str(tmp_path / "in.ipynb"), str(tmp_path / "out.ipynb")])
    err = capsys.readouterr().err
    assert code == 2 and "Jupyter kernels need the loopback interface" in err and "Network is unreachable" in err
    assert list(tmp_path.iterdir()) == []


# --- code health ----------------------------------------------------------------------------------------

def test_cli_does_not_swallow_import_errors():
    tree = ast.parse((SRC / "app" / "cli.py").read_text())
    caught = [ast.unparse(h.type) for h in ast.walk(tree) if isinstance(h, ast.ExceptHandler) and h.type]
    assert not any("ImportError" in c for c in caught)
    from forceest.app.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == {"simulate", "ingest", "train", "estimate", "evaluate", "worker"}


# --- a full disk ---------------------------------------------------------------------------------------

def test_simulate_on_a_full_disk_stops_before_simulating_and_names_the_file(tmp_path, monkeypatch, capsys):
    """`simulate` checks the free space first: no minutes of simulation before the write fails."""
    import shutil
    import time

    from forceest.app import cli

    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10**9, 10**9 - 10**5, 10**5))
    out = tmp_path / "fs.parquet"
    t0 = time.perf_counter()
    code = cli.main(["simulate", "--robot", "si", "--kind", "freespace", "--duration", "600", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and str(out) in err and "MB free" in err, err
    assert time.perf_counter() - t0 < 5 and list(tmp_path.iterdir()) == []


def test_train_when_the_disk_fills_while_saving_names_the_folder_and_keeps_the_old_model(tmp_path, monkeypatch):
    """torch.save on a full device raises a RuntimeError from deep inside PyTorch: it becomes one ModelError
    naming the model folder, the old model stays byte for byte, no temp folder is left."""
    from forceest.base.config import params_from_dict
    from forceest.base.errors import ModelError
    from forceest.core.estimation import fit_estimators
    from forceest.estimators import lstm

    params = params_from_dict({"data": {"window": 100}, "lstm": {"hidden": 8, "head": 4, "epochs": 1}})
    model = tmp_path / "model"
    fit_estimators(params, synthetic(2000), synthetic(400, seed=1), model, progress=False)
    before = {p.relative_to(model): p.read_bytes() for p in sorted(model.rglob("*")) if p.is_file()}

    def full(self, folder):
        raise RuntimeError("[enforce fail at inline_container.cc:664] . PytorchStreamWriter failed writing file "
                           "data/0: file write failed")

    monkeypatch.setattr(lstm.LSTMEstimator, "save", full)
    with pytest.raises(ModelError, match="disk is full") as info:
        fit_estimators(params, synthetic(2000, seed=3), synthetic(400, seed=4), model, progress=False)
    assert str(model) in str(info.value) and "\n" not in str(info.value)
    after = {p.relative_to(model): p.read_bytes() for p in sorted(model.rglob("*")) if p.is_file()}
    assert after == before and [p.name for p in tmp_path.iterdir()] == ["model"]


def test_a_write_error_that_is_not_a_full_disk_is_not_called_one():
    assert io.disk_full(OSError(28, "No space left on device"))
    assert not io.disk_full(OSError(13, "Permission denied"))
    assert not io.disk_full(RuntimeError("CUDA error"))


def _children(pid: int) -> dict[int, int]:
    """{pid: parent} of the live (not zombie) descendants of ``pid``, read from /proc."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            parents[int(stat.parent.name)] = int(fields[1])
    found, todo = {}, [pid]
    while todo:
        p = todo.pop()
        for child, parent in parents.items():
            if parent == p and child not in found:
                found[child] = parent
                todo.append(child)
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_killed_train_leaves_no_worker_behind(tmp_path):
    """issue 40, family 6: after a SIGKILL of `train`, its LSTM pool's workers (and multiprocessing's resource
    tracker) were alive 60 s later in 8 of 10 kills; each worker now exits when its parent's sentinel closes. The
    workers are forked by `train`'s forkserver (its children, `train`'s grandchildren): the server goes too."""
    import time

    from forceest.app.cli import main

    rec = tmp_path / "fs.parquet"
    assert main(["simulate", "--robot", "si", "--kind", "freespace", "--duration", "12", "--seed", "1",
                 "--out", str(rec)]) == 0
    (tmp_path / "p.yaml").write_text("data: {window: 100}\nlstm: {hidden: 8, head: 4, epochs: 100000, threads: 2}\n")
    proc = subprocess.Popen([sys.executable, "-m", "forceest.app.cli", "train", "--robot", "si", "--freespace",
                             str(rec), "--out", str(tmp_path / "m"), "--params", str(tmp_path / "p.yaml"), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, kids = time.monotonic() + 120, {}
    while time.monotonic() < deadline and sum(1 for p in kids.values() if p != proc.pid) < 2:
        time.sleep(0.5)
        kids = _children(proc.pid)  # the forkserver, the resource tracker and the server's two workers
    assert proc.poll() is None and len(kids) >= 4, kids
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and (alive := [p for p in kids if _alive(p)]):
        time.sleep(0.5)
    assert not alive, f"still running after the kill: {alive}"


def test_a_full_disk_while_writing_names_the_output(tmp_path, monkeypatch, capsys):
    """issue 40, family 7: an OSError without a file name ("[Errno 28] No space left on device") from a writer
    deep in pyarrow or the csv module becomes one line that names the output, whichever command writes."""
    from forceest.app import cli

    rec = tmp_path / "fs.parquet"  # 12 s: in the first seconds the wrist rests (a warning each from ingest)
    assert cli.main(["simulate", "--robot", "si", "--kind", "freespace", "--duration", "12", "--out", str(rec)]) == 0
    capsys.readouterr()

    def full(*_args, **_kw):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(io, "write_frame", full)
    out = tmp_path / "in.parquet"
    code = cli.main(["ingest", "--format", "parquet", "--robot", "si", "--in", str(rec), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and str(out) in err and "space" in err, err
    assert not out.exists()


def test_a_joint_that_never_moves_in_free_space_is_a_named_warning(tmp_path, capsys):
    """issue 40, family 3: a frozen joint is legal (a lab may lock one) but teaches its estimators nothing: train
    says so, naming the file and the joint, and goes on."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from forceest.app.cli import main

    rec = tmp_path / "fs.parquet"
    assert main(["simulate", "--robot", "si", "--kind", "freespace", "--duration", "12", "--seed", "1",
                 "--out", str(rec)]) == 0
    table = pq.read_table(rec)
    frame = table.to_pandas()
    frame["q2"], frame["qd2"] = frame["q2"].iloc[0], 0.0
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False).replace_schema_metadata(table.schema.metadata),
                   rec)
    (tmp_path / "p.yaml").write_text("data: {window: 100}\nlstm: {hidden: 8, head: 4, epochs: 1, threads: 1}\n")
    capsys.readouterr()
    assert main(["train", "--robot", "si", "--freespace", str(rec), "--out", str(tmp_path / "m"),
                 "--params", str(tmp_path / "p.yaml"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert f"forceest train: warning: {rec}: field 'q2': a joint that moves (it is " in err, err


@pytest.mark.parametrize("cells", [8, 64])  # 8 cells of 1000 vectors: every list full; 64 of 20: most empty (sparse)
def test_an_ivf_index_whose_lists_claim_more_than_the_file_holds_is_refused_before_faiss_reads_it(tmp_path, cells):
    """The IVF index (``baselines.vs_index: ivf``) is checked to its inverted lists' sizes, in both of the layouts
    FAISS writes them in, as the flat one is to its header: a list claiming 2^40 vectors is refused in words, and the
    index as FAISS wrote it passes and reads back."""
    import faiss

    from forceest.base.errors import ModelError
    from forceest.estimators import store

    d, n = 12, 1000 if cells == 8 else 20
    x = np.random.default_rng(0).random((n, d), dtype=np.float32)
    index = faiss.IndexIVFFlat(faiss.IndexFlatL2(d), d, cells)
    index.train(x if cells == 8 else np.random.default_rng(1).random((64 * 39, d), dtype=np.float32))
    index.add(x)
    path = tmp_path / "index.faiss"
    faiss.write_index(index, str(path))
    store._check_size(path, "vector_search/index.faiss")
    assert faiss.read_index(str(path)).ntotal == n
    raw = path.read_bytes()
    layout = raw.index(b"ilar") + 20  # 'ilar', nlist, code size, then 'full' or 'sprs' and the sizes' vector
    assert raw[layout:layout + 4] == (b"full" if cells == 8 else b"sprs")
    first = layout + 12 if cells == 8 else layout + 20  # the first list's size (sparse: after its list number)
    for value, said in ((2**40, "its inverted lists claim"), (2**62, "sizes")):
        bad = bytearray(raw)
        bad[first:first + 8] = value.to_bytes(8, "little")
        path.write_bytes(bytes(bad))
        with pytest.raises(ModelError, match="a flat or IVF-flat FAISS index whose header matches its size") as err:
            store._check_size(path, "vector_search/index.faiss")
        assert said in str(err.value) or "claim" in str(err.value)
    sizes_at = layout + 12  # the sizes' vector: its length, then nlist sizes (full) or (cell, size) pairs (sparse)
    count = int.from_bytes(raw[layout + 4:sizes_at], "little")
    sizes = np.frombuffer(raw[sizes_at:sizes_at + 8 * count], dtype="<u8")
    first = int(sizes[0] if cells == 8 else sizes[1])  # the first list's vectors: their codes (48 bytes), their ids
    ids_at = sizes_at + 8 * count + 48 * first
    for value in (2**40, -7):  # an id past the table (an IndexError in the search), a negative one (a wrong row)
        bad = bytearray(raw)
        bad[ids_at:ids_at + 8] = value.to_bytes(8, "little", signed=True)
        path.write_bytes(bytes(bad))
        with pytest.raises(ModelError, match=f"ids must be the table's rows 0 .. {n - 1}, each once"):
            store._check_size(path, "vector_search/index.faiss")
    if cells == 64:  # the sparse layout naming one cell twice, its sizes still adding up
        bad = bytearray(raw)
        bad[sizes_at + 16:sizes_at + 24] = raw[sizes_at:sizes_at + 8]
        path.write_bytes(bytes(bad))
        with pytest.raises(ModelError, match="name cells out of order, twice"):
            store._check_size(path, "vector_search/index.faiss")
    for cut in (layout + 2, 10):  # truncated in its lists, in its header
        path.write_bytes(raw[:cut])
        with pytest.raises(ModelError, match="claims|ends inside its header" if cut > 10 else "ends inside"):
            store._check_size(path, "vector_search/index.faiss")
    path.write_bytes(b"IHNf" + raw[4:])
    with pytest.raises(ModelError, match="which forceest does not write"):
        store._check_size(path, "vector_search/index.faiss")
