"""A lab's own files through the CLI alone: header-less CSVs (21 columns: q, q̇, τ of six joints and the jaw,
no time column) → ingest (several runs as episodes) → train on two files → estimate --torques → evaluate in
torque, reference and known modes. The fixture is simulated, so every number has a known answer."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from forceest.base import io
from forceest.data import schema
from helpers import LAB_MAPPING, lab_csv

LOAD = (0.8, -0.5, 2.0)  # force of the tip on the payload, base frame [N]
DROP = 37  # the loaded run starts 37 samples later along the same trajectory


def cli(*args: str, ok: bool = True) -> subprocess.CompletedProcess:
    """The console script in a process of its own (the end-to-end fixture uses nothing else)."""
    r = subprocess.run([sys.executable, "-m", "forceest.app.cli", *map(str, args)], capture_output=True, text=True,
                       timeout=600)
    if ok:
        assert r.returncode == 0, r.stderr[-2000:]
    return r


def inproc(*args, ok: bool = True) -> subprocess.CompletedProcess:
    """The same entry point in this process (for the many small refusal checks: no interpreter start-up)."""
    import contextlib
    import io as _io

    from forceest.app.cli import main

    out, err = _io.StringIO(), _io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])  # argparse's refusals too: main returns their status
    r = subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())
    if ok:
        assert code == 0, r.stderr[-2000:]
    return r


@pytest.fixture(scope="module")
def lab(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("lab")
    lab_csv(d / "run_a.csv", seed=1, seconds=12.0)
    lab_csv(d / "run_c.csv", seed=3, seconds=12.0)
    lab_csv(d / "run_b.csv", seed=2, seconds=12.0)
    lab_csv(d / "run_b_load.csv", seed=2, seconds=12.0, payload=LOAD, drop=DROP)
    (d / "map.yaml").write_text(yaml.safe_dump(LAB_MAPPING))
    (d / "tiny.yaml").write_text(yaml.safe_dump({"data": {"window": 200}, "forces": {"frame": "base"},
                                                 "lstm": {"hidden": 16, "head": 8, "epochs": 3, "threads": 1}}))
    ingest = ["ingest", "--format", "csv", "--robot", "classic", "--no-header", "--rate", "200",
              "--mapping", d / "map.yaml"]
    cli(*ingest, "--in", d / "run_a.csv", d / "run_c.csv", "--out", d / "train.parquet", "--kind", "freespace")
    cli(*ingest, "--in", d / "run_a.csv", "--out", d / "a.parquet", "--kind", "freespace")
    cli(*ingest, "--in", d / "run_c.csv", "--out", d / "c.parquet", "--kind", "freespace")
    cli(*ingest, "--in", d / "run_b.csv", "--out", d / "b.parquet", "--kind", "freespace")
    cli(*ingest, "--in", d / "run_b_load.csv", "--out", d / "b_load.parquet", "--kind", "payload")
    r = cli("train", "--robot", "classic", "--freespace", d / "a.parquet", d / "c.parquet", "--out", d / "model",
            "--params", d / "tiny.yaml", "--epochs", "2", "--quiet")
    (d / "train.log").write_text(r.stdout + r.stderr)
    for name in ("b", "b_load"):
        r = cli("estimate", "--model", d / "model", "--recording", d / f"{name}.parquet", "--out",
                d / f"est_{name}.parquet", "--params", d / "tiny.yaml", "--torques")
        (d / f"est_{name}.log").write_text(r.stdout + r.stderr)
    return d


def test_several_header_less_files_become_episodes_of_one_recording(lab):
    rec = schema.read_parquet(lab / "train.parquet")
    a = np.loadtxt(lab / "run_a.csv", delimiter=",")
    c = np.loadtxt(lab / "run_c.csv", delimiter=",")
    assert rec.rate_hz == 200.0 and rec.meta["source"] == "real"
    assert rec.frame.groupby("episode").size().tolist() == [len(a), len(c)]
    np.testing.assert_array_equal(rec.array(schema.Q), np.vstack([a, c])[:, 0:6])  # the jaw (col 6) is skipped
    np.testing.assert_array_equal(rec.array(schema.QD), np.vstack([a, c])[:, 7:13])
    np.testing.assert_array_equal(rec.array(schema.TAU), np.vstack([a, c])[:, 14:20])
    assert np.all(np.diff(rec.frame["t"]) > 0) and rec.frame["t"].iloc[len(a)] == pytest.approx(len(a) / 200)


def test_train_on_two_files_keeps_the_held_out_torque_rmse(lab):
    man = json.loads((lab / "model" / "manifest.json").read_text())
    assert man["robot"] == "classic" and man["rate_hz"] == 200.0 and man["source"] == "real"
    rmse = man["summary"]["lstm"]["test_torque_rmse"]
    assert len(rmse) == 6 and all(x > 0 for x in rmse)
    log = (lab / "train.log").read_text()
    assert "held-out free-space torque RMSE per joint" in log and "| lstm |" in log
    # --epochs 2 wins over the params file's lstm.epochs (3): the saved hyper-parameters and what each joint ran
    assert yaml.safe_load((lab / "tiny.yaml").read_text())["lstm"]["epochs"] == 3
    cfg = json.loads((lab / "model" / "lstm" / "config.json").read_text())
    assert cfg["hp"]["epochs"] == 2
    assert [lg["joint"] for lg in cfg["logs"]] == list(schema.JOINTS)
    for lg in cfg["logs"]:  # no early stop before the second epoch: the best of epoch 1 is always kept
        assert lg["epochs_run"] == 2 and [e for e, _ in lg["train_curve"]] == [1, 2], lg


def test_estimate_torques_writes_tau_hat_and_the_residual(lab):
    from forceest.core.estimation import load_estimators

    frame, meta = io.read_frame(lab / "est_b.parquet")
    assert meta["torques"] and meta["frame"] == "base"
    # independently of the command: the efforts as the lab's file holds them, and τ̂ of the model loaded here
    tau = np.loadtxt(lab / "run_b.csv", delimiter=",")[:, 14:20]
    rec = schema.read_parquet(lab / "b.parquet")  # at the model's 200 Hz: estimate used it as it is
    ests = load_estimators(lab / "model", robot="classic", rate_hz=rec.rate_hz)
    assert len(frame) == len(tau) == len(rec.frame)
    for m in ("measured_only", "bias", "vector_search", "lstm"):
        hat = frame[[f"{m}_tau_hat{j}" for j in schema.JOINTS]].to_numpy()
        res = frame[[f"{m}_tau_res{j}" for j in schema.JOINTS]].to_numpy()
        expected = ests[m].predict_torque(rec)
        np.testing.assert_allclose(hat, expected, rtol=1e-5, atol=1e-6, err_msg=m)
        np.testing.assert_allclose(res, tau - expected, rtol=1e-5, atol=1e-6, err_msg=m)
    # measured only predicts τ̂ = 0: its residual is the measured effort itself, column for column
    assert (frame[[f"measured_only_tau_hat{j}" for j in schema.JOINTS]].to_numpy() == 0).all()
    np.testing.assert_array_equal(frame[[f"measured_only_tau_res{j}" for j in schema.JOINTS]].to_numpy(), tau)


def test_evaluate_torque_mode_on_a_held_out_free_space_run(lab):
    r = cli("evaluate", "--estimates", lab / "est_b.parquet", "--mode", "torque")
    res = json.loads((lab / "est_b.eval_torque.json").read_text())
    assert (lab / "est_b.eval_torque.csv").is_file() and "| lstm |" in r.stdout
    tau = np.loadtxt(lab / "run_b.csv", delimiter=",")[:, 14:20]
    rms = np.sqrt(np.mean(tau ** 2, axis=0))  # measured only predicts τ̂ = 0: its RMSE is the RMS of τ
    np.testing.assert_allclose([res["measured_only"][f"joint{j}"] for j in schema.JOINTS], rms, rtol=1e-9)


def test_evaluate_reference_mode_aligns_the_runs_and_recovers_the_load(lab):
    cli("evaluate", "--estimates", lab / "est_b_load.parquet", "--mode", "reference", "--reference",
        lab / "est_b.parquet")
    res = json.loads((lab / "est_b_load.eval_reference.json").read_text())
    assert res["lag_samples"] == DROP and res["alignment_corr"] > 0.999 and res["q_rms_difference"] < 1e-12
    # the measured-torque difference of the two runs is Jᵀ·[F, 0]: mapped back it is the load, every sample
    np.testing.assert_allclose([res["reference_force_mean"][a] for a in ("Fx", "Fy", "Fz")], LOAD, atol=1e-6)


def test_evaluate_known_mode_agrees_with_the_reference_mode(lab):
    cli("evaluate", "--estimates", lab / "est_b_load.parquet", "--mode", "known", "--known-force",
        ",".join(map(str, LOAD)))
    known = json.loads((lab / "est_b_load.eval_known.json").read_text())
    if not (lab / "est_b_load.eval_reference.json").exists():  # the reference test did not run first
        inproc("evaluate", "--estimates", lab / "est_b_load.parquet", "--mode", "reference", "--reference",
               lab / "est_b.parquet")
    ref = json.loads((lab / "est_b_load.eval_reference.json").read_text())
    for m in ("measured_only", "bias", "vector_search", "lstm"):
        # the reference covers the overlap only; the same error over nearly the same samples
        assert known[m]["ave"] == pytest.approx(ref[m]["ave"], rel=0.05), m
    assert known["measured_only"]["ave"] > 0


@pytest.mark.parametrize(("argv", "named"), [
    (["ingest", "--format", "csv", "--robot", "si", "--in", "X", "--out", "O", "--no-header"], "--no-header: needs"),
    (["ingest", "--format", "rosbag", "--robot", "si", "--in", "X", "--out", "O", "--rate", "200"],
     "--rate: only for --format csv"),
    (["ingest", "--format", "csv", "--robot", "si", "--in", "X"], "--out: required"),
    (["ingest", "--format", "parquet", "--robot", "si", "--in", "X", "--out", "O", "--topic", "joints=/a"],
     "--topic: only for --format rosbag"),
    (["evaluate", "--estimates", "EST_B", "--mode", "reference"], "needs --reference"),
    (["evaluate", "--estimates", "EST_B", "--mode", "torque", "--reference", "EST_B"], "--reference: only with"),
    (["evaluate", "--estimates", "EST_B", "--mode", "known"], "needs --known-force"),
    (["evaluate", "--estimates", "EST_B", "--known-force", "1,2,3", "--mode", "torque"], "--known-force: only"),
    (["evaluate", "--estimates", "EST_B"], "--mode: "),
    (["evaluate", "--estimates", "EST_B", "--mode", "sensor"], "field 'truth_Fx'"),
    (["evaluate", "--estimates", "EST_B", "--mode", "reference", "--reference", "EST_A"], "the same trajectory"),
])
def test_bad_combinations_exit_2_with_one_line(lab, tmp_path, argv, named):
    if not (lab / "est_a.parquet").exists():
        inproc("estimate", "--model", lab / "model", "--recording", lab / "a.parquet", "--out", lab / "est_a.parquet",
            "--params", lab / "tiny.yaml")
    subs = {"X": lab / "run_a.csv", "O": tmp_path / "o.parquet", "EST_B": lab / "est_b.parquet",
            "EST_A": lab / "est_a.parquet"}
    r = inproc(*[subs.get(a, a) for a in argv], ok=False)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and named in r.stderr and len(lines) == 1, r.stderr
    assert not (tmp_path / "o.parquet").exists()


def test_mapping_template_lists_every_canonical_name_with_its_unit(tmp_path):
    r = inproc("ingest", "--mapping-template")
    template = yaml.safe_load(r.stdout)
    assert set(template) >= {"t", *schema.Q, *schema.QD, *schema.TAU, *schema.WRENCH, *schema.JAC}
    assert "# [N·m]" in r.stdout and "q3: null    # [m]" in r.stdout
    filled = dict(LAB_MAPPING)
    (tmp_path / "m.yaml").write_text(r.stdout)  # an unfilled template is refused by its first required name
    lab_csv(tmp_path / "x.csv", seconds=2.0)
    bad = inproc("ingest", "--format", "csv", "--robot", "classic", "--no-header", "--rate", "200", "--mapping",
              tmp_path / "m.yaml", "--in", tmp_path / "x.csv", "--out", tmp_path / "x.parquet", ok=False)
    assert bad.returncode == 2 and "'q1'" in bad.stderr
    text = r.stdout
    for name, col in filled.items():
        text = text.replace(f"\n{name}: null ", f"\n{name}: {col} ")
    (tmp_path / "m.yaml").write_text(text)
    inproc("ingest", "--format", "csv", "--robot", "classic", "--no-header", "--rate", "200", "--mapping",
        tmp_path / "m.yaml", "--in", tmp_path / "x.csv", "--out", tmp_path / "x.parquet")


def test_delimiter_and_a_header_with_a_time_column(tmp_path):
    _, table = lab_csv(tmp_path / "x.csv", seconds=2.0)
    t = np.arange(len(table)) / 200.0
    names = [f"c{i}" for i in range(21)]
    with open(tmp_path / "y.tsv", "w") as fh:
        fh.write("\t".join(["time", *names]) + "\n")
        np.savetxt(fh, np.column_stack([t, table]), delimiter="\t", fmt="%.17g")
    mapping = {"t": "time", **{k: f"c{v}" for k, v in LAB_MAPPING.items()}}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(mapping))
    inproc("ingest", "--format", "csv", "--robot", "classic", "--delimiter", "tab", "--mapping", tmp_path / "m.yaml",
        "--in", tmp_path / "y.tsv", "--out", tmp_path / "y.parquet")
    rec = schema.read_parquet(tmp_path / "y.parquet")
    np.testing.assert_array_equal(rec.array(schema.TAU), table[:, 14:20])
    assert rec.rate_hz == 200.0


def test_a_misspelt_mapping_key_and_a_text_index_are_named(tmp_path):
    lab_csv(tmp_path / "x.csv", seconds=2.0)
    base = ["ingest", "--format", "csv", "--robot", "classic", "--no-header", "--rate", "200", "--in",
            tmp_path / "x.csv", "--out", tmp_path / "x.parquet", "--mapping", tmp_path / "m.yaml"]
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({**LAB_MAPPING, "tua1": 20}))
    r = inproc(*base, ok=False)
    assert r.returncode == 2 and "mapping.tua1" in r.stderr and "did you mean 'tau1'" in r.stderr
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({**LAB_MAPPING, "q1": "pos1"}))
    r = inproc(*base, ok=False)
    assert r.returncode == 2 and "mapping.q1" in r.stderr and "0-based column index" in r.stderr
    assert not (tmp_path / "x.parquet").exists()


def test_what_a_stranger_tried_is_refused_before_anything_is_written(lab, tmp_path):
    """Found by an outside review: each is exit 2, one line, and nothing written or overwritten."""
    rec = lab / "b.parquet"
    before = rec.read_bytes()
    r = inproc("estimate", "--model", lab / "model", "--recording", rec, "--out", rec, ok=False)
    assert r.returncode == 2 and "b.parquet is the --recording" in r.stderr and rec.read_bytes() == before
    keep = tmp_path / "notes"
    keep.mkdir()
    (keep / "mine.txt").write_text("mine")
    r = inproc("train", "--robot", "classic", "--freespace", lab / "a.parquet", "--out", keep, "--force", ok=False)
    assert r.returncode == 2 and "no manifest.json" in r.stderr and (keep / "mine.txt").exists()
    r = inproc("evaluate", "--estimates", lab / "est_b.parquet", "--mode", "torque", "--out", tmp_path, ok=False)
    assert r.returncode == 2 and "a file path, not a folder" in r.stderr
    r = inproc("estimate", "--model", lab / "model", "--recording", rec, "--out", tmp_path / "e.parquet", "--k",
               "100000", ok=False)
    assert r.returncode == 2 and "--k: expected at most the longest episode" in r.stderr
    r = inproc("evaluate", "--estimates", rec, "--mode", "known", "--known-force", "0,0,1", ok=False)
    assert r.returncode == 2 and "not one: estimate it first" in r.stderr
    r = inproc("ingest", "--format", "parquet", "--robot", "si", "--in", rec, "--out", tmp_path / "x.parquet", ok=False)
    assert r.returncode == 2 and "--robot: 'si' but" in r.stderr
    (tmp_path / "dup.yaml").write_text(yaml.safe_dump({**LAB_MAPPING, "q2": 0}))
    r = inproc("ingest", "--format", "csv", "--robot", "classic", "--no-header", "--rate", "200", "--mapping",
               tmp_path / "dup.yaml", "--in", lab / "run_a.csv", "--out", tmp_path / "x.parquet", ok=False)
    assert r.returncode == 2 and "mapping.q2" in r.stderr and "already mapped to 'q1'" in r.stderr
    r = inproc("ingest", "--format", "csv", "--robot", "classic", "--no-header", "--rate", "0", "--mapping",
               tmp_path / "dup.yaml", "--in", lab / "run_a.csv", "--out", tmp_path / "x.parquet", ok=False)
    assert r.returncode == 2 and "argument --rate: expected a number in [10, 10000] Hz" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dup.yaml", "notes"]
