"""params.yaml loading: typed, documented, validated, with named errors."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from forceest.base.config import ConfigError, Params, field_docs, from_flat, load_params
from forceest.base.yamlio import MAX_YAML_DEPTH

REPO = Path(__file__).resolve().parents[1]


def test_committed_params_files_load():
    for path in ("params.yaml", "params/smoke.yaml", "params/curve.yaml", "params/paper.yaml", "params/seeds.yaml"):
        p = load_params(path)
        assert p.robots == ["classic", "si"] and p.data.source == "sim"
    assert load_params("params/paper.yaml").lstm.epochs == 1000
    lab = load_params("params/lab.yaml")  # the lab's files: one arm, no F/T sensor, a reference run and a load
    assert lab.robots == ["classic"] and lab.data.source == "files"
    assert set(lab.data.reference) == set(lab.data.known_force) == {"classic"}


@pytest.mark.parametrize("text, key", [
    ("sim: {freespace_s: -1}", "sim.freespace_s"),
    ("lstm: {epochs: 'ten'}", "lstm.epochs"),
    ("lstm: {hiden: 3}", "lstm.hiden"),
    ("robots: [ecm]", "robots"),
    ("filter: {k: 0}", "filter.k"),
    ("data: {source: ftp}", "data.source"),
    ("data: {window: 0}", "data.window"),
    ("lstm: {lr: -0.001}", "lstm.lr"),
    ("lstm: {lr: .nan}", "lstm.lr"),
    ("lstm: {threads: 0}", "lstm.threads"),
    ("lstm: {plateau_patience: -1}", "lstm.plateau_patience"),
    ("baselines: {vs_k: 0}", "baselines.vs_k"),
    ("baselines: {vs_nprobe: 0}", "baselines.vs_nprobe"),
    ("forces: {damping: -1.0e-4}", "forces.damping"),
    ("forces: {cond_threshold: 0.5}", "forces.cond_threshold"),
    ("seed: -3", "seed"),
    ("sim: {freespace_s: 1.0e+9}", "sim.freespace_s"),
    ("data: {val_frac: 0.7}", "data.val_frac"),
    ("data: {source: files, freespace: {ecm: a.parquet}}", "data.freespace"),
    ("lstm: {precision: fp16}", "lstm.precision"),
    ("data: {source: sim, reference: {classic: a.csv}}", "data.reference.classic"),  # a lab's stand-ins
    ("data: {source: files, known_force: {classic: [1, 2]}}", "data.known_force.classic"),
    ("data: {source: files, known_force: {classic: [1, .nan, 2]}}", "data.known_force.classic"),
    ("data: {source: files, reference: {ecm: a.csv}}", "data.reference"),
    # issue 40, family 4: what passed the checker and failed later (a C++ overflow, an endless run)
    ("robots: []", "robots: expected at least one arm"),
    ("sim: {freespace_s: .inf}", "sim.freespace_s: expected a number in (0, 100000) s, got inf"),
    ("forces: {cond_threshold: .inf}", "forces.cond_threshold: expected a number ≥ 1, got inf"),
    ("baselines: {bias_noise_multiple: .inf}", "baselines.bias_noise_multiple: expected a number > 0, got inf"),
    ("seed: 18446744073709551616", "seed: expected an integer in 0 .. 2,147,483,647, got 18446744073709551616"),
    ("lstm: {hidden: 1180591620717411303424}", "lstm.hidden: expected an integer in 1 .. 2,048, got"),
    ("data: {window: .inf}", "data.window: expected int, got inf"),
])
def test_bad_values_name_the_key(tmp_path, text, key):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(key)):
        load_params(path)


def test_every_key_is_documented():
    from forceest.base import config, world

    for cls in (config.SimParams, config.DataParams, config.LSTMParams, config.BaselineParams,
                config.ForceParams, config.FilterParams, world.WorldParams, world.TeleopParams,
                world.FrictionParams, world.DriveParams, world.MassParams, world.ContactParams):
        for key, _default, doc in field_docs(cls):
            assert doc, f"{cls.__name__}.{key} has no #: doc"


def test_from_flat_overrides_only_the_given_keys():
    p = from_flat({"sim.freespace_s": 12.0, "lstm.hidden": 7})
    assert p.sim.freespace_s == 12.0 and p.lstm.hidden == 7
    assert p.sim.contact_s == Params().sim.contact_s


def test_book_tables_escape_pipes_in_cells():
    import pandas as pd

    from forceest.book import _md

    text = _md(pd.DataFrame({"a": ["x | y"], "b": [1.0]}))
    assert text.splitlines()[-1].count("|") - text.splitlines()[-1].count("\\|") == 3  # 3 separators


def test_the_dataclass_defaults_are_the_committed_params_yaml():
    """One source of defaults: every key's default in config.py equals params.yaml (so `forceest train`
    without --params trains as the pipeline does), key for key."""
    import dataclasses
    from pathlib import Path

    committed = dataclasses.asdict(load_params(Path(__file__).resolve().parents[1] / "params.yaml"))
    differ = {}
    for section, values in dataclasses.asdict(Params()).items():
        pairs = values.items() if isinstance(values, dict) else [(None, values)]
        for key, default in pairs:
            got = committed[section] if key is None else committed[section][key]
            if got != default:
                differ[section if key is None else f"{section}.{key}"] = (default, got)
    assert differ == {}, f"config.py default ≠ params.yaml: {differ}"


def test_yaml_aliases_are_refused_before_anything_expands_them(tmp_path):
    """A 'billion laughs' params.yaml (nested aliases, 10⁹ elements in a few hundred bytes) is refused at
    once, naming the file and the line, instead of expanding for minutes and gigabytes."""
    import time

    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]
    lines += ["lstm:", "  hidden: *a8"]
    path = tmp_path / "params.yaml"
    path.write_text("\n".join(lines) + "\n")
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match=r"params.yaml: line 2: a YAML alias") as exc:
        load_params(path)
    assert time.perf_counter() - t0 < 5 and len(str(exc.value)) < 300


@pytest.mark.parametrize("reader", ["params", "mapping"])
def test_one_yaml_reader_refuses_duplicates_depth_aliases_and_pipes(tmp_path, reader):
    """Issue 40: params.yaml and a --mapping go through one reader (forceest.base.yamlio.read_yaml). A key given
    twice (the last would silently win), nesting 10 000 deep (a RecursionError), an alias bomb and a FIFO (a read that
    never returns) are each one line naming the file, the line and what was seen."""
    import os
    import threading

    from forceest.app.cliargs import mapping
    from forceest.base.errors import RecordingError

    read = load_params if reader == "params" else mapping
    refused = (ConfigError, RecordingError)
    path = tmp_path / "in.yaml"
    for text, said in (("lstm:\n  hidden: 8\nfilter: {k: 5}\nlstm:\n  epochs: 2\n",
                        "line 4: the key 'lstm' appears twice in one mapping (first at line 1)"),
                       ("q1: 1\nq1: 2\n", "line 2: the key 'q1' appears twice"),
                       ("a: " + "[" * 10_000 + "]" * 10_000 + "\n", f"nesting deeper than {MAX_YAML_DEPTH} levels"),
                       ("a: &x [1, 2]\nb: *x\n", "line 2: a YAML alias")):
        path.write_text(text)
        with pytest.raises(refused, match=re.escape(said)) as exc:
            read(str(path))
        assert str(path) in str(exc.value) and "\n" not in str(exc.value)
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    done = []
    worker = threading.Thread(target=lambda: done.append(pytest.raises(refused, read, str(fifo))), daemon=True)
    worker.start()
    worker.join(20)
    assert done and "a regular file (this is a FIFO (named pipe))" in str(done[0].value)


def test_a_huge_value_is_echoed_short(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("lstm:\n  precision: " + "x" * 900_000 + "\n")
    with pytest.raises(ConfigError, match="lstm.precision") as exc:
        load_params(path)
    assert len(str(exc.value)) < 400 and "characters)" in str(exc.value)
    path.write_text("lstm:\n  precision: " + "x" * 2_000_000 + "\n")
    with pytest.raises(ConfigError, match="expected a small YAML file"):
        load_params(path)


def test_bf16_on_a_cpu_without_avx512_and_no_gpu_stops_the_params_check(tmp_path, monkeypatch, capsys):
    """oneDNN has no bf16 LSTM below AVX-512: the first stage says so in one line, before anything trains."""
    from forceest.base import compute, config

    monkeypatch.setattr(compute, "has_avx512_core", lambda: False)
    monkeypatch.setattr(config, "_has_cuda", lambda: False)
    path, stamp = tmp_path / "params.yaml", tmp_path / "params.ok"
    path.write_text("lstm: {precision: bf16}\n")
    assert config.main(["check", str(path), "--stamp", str(stamp)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"params: {path}: {compute.BF16_REFUSED}" and "AVX-512" in err and "'fp32'" in err
    assert not stamp.exists()
    monkeypatch.setattr(config, "_has_cuda", lambda: True)  # a GPU trains bf16 whatever the CPU
    assert config.main(["check", str(path), "--stamp", str(stamp)]) == 0 and stamp.exists()
    path.write_text("lstm: {precision: fp32}\n")
    monkeypatch.setattr(config, "_has_cuda", lambda: False)
    assert config.main(["check", str(path)]) == 0


def _resolves(tree: dict, dotted: str) -> bool:
    node = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def _lab_variants() -> dict[str, dict]:
    import copy

    lab = yaml.safe_load((REPO / "params" / "lab.yaml").read_text())
    out = {}
    for name, drop in {"as committed": (), "no known load": ("known_force",), "no reference run": ("reference",),
                       "neither": ("known_force", "reference")}.items():
        p = copy.deepcopy(lab)
        for key in drop:
            del p["data"][key]
        out[name] = p
    empty = copy.deepcopy(lab)
    empty["data"]["known_force"], empty["data"]["reference"] = {}, {}
    out["empty maps"] = empty
    one = copy.deepcopy(lab)
    one["data"]["freespace"]["classic"] = one["data"]["freespace"]["classic"][0]  # one file, not a list
    out["one free-space file"] = one
    return out


@pytest.mark.parametrize("variant", list(_lab_variants()))
def test_every_documented_way_of_writing_a_labs_params_passes_the_checker_and_dvc(variant, tmp_path):
    """``params/lab.yaml`` says a lab leaves out what it does not have; DVC refuses a stage whose declared param
    is missing from params.yaml ("Parameters 'data.known_force' are missing"), so every param a stage declares
    and every ``${…}`` its command uses must resolve in each of these, and the checker must take them."""
    params = _lab_variants()[variant]
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params, sort_keys=False))
    load_params(path)
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    for name, st in stages.items():
        st = st.get("do", st)
        for entry in st.get("params", []):
            for key in entry if isinstance(entry, dict) else [entry]:
                assert _resolves(params, key), f"{variant}: stage {name} declares param {key}, missing"
        for key in re.findall(r"\$\{([\w.]+)\}", str(st.get("cmd", ""))):
            assert key == "item" or _resolves(params, key), f"{variant}: stage {name}'s command uses ${{{key}}}"


def test_config_check_that_cannot_write_its_stamp_says_so_in_one_line(tmp_path, capsys, monkeypatch):
    """Issue 40, family 6: a FIFO or device as --stamp is refused (a write would replace it with a file), and a
    write that fails (a full disk, a read-only folder) is one line naming the file, not a traceback."""
    import errno
    import os

    from forceest.base import config, io

    os.mkfifo(tmp_path / "pipe")
    assert config.main(["check", "params.yaml", "--stamp", str(tmp_path / "pipe")]) == 2
    err = capsys.readouterr().err
    assert "pipe: --stamp: a file path (this is a device, FIFO or socket" in err and len(err.splitlines()) == 1
    assert (tmp_path / "pipe").is_fifo()

    def full(path, text):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(io, "write_text", full)
    assert config.main(["check", "params.yaml", "--stamp", str(tmp_path / "ok")]) == 2
    err = capsys.readouterr().err
    assert err == f"params: {tmp_path / 'ok'}: cannot write it (No space left on device)\n"


def test_config_checks_bad_arguments_are_one_inert_line(capsys):
    """The params check's own arguments get the CLI's treatment: one line, no usage block, no raw ESC."""
    from forceest.base import config

    for argv, words in ((["chek"], "argument action: invalid choice: 'chek'"),
                        (["check", "params.yaml", "\x1b[2J\x1b]0;pwn\x07"], "unrecognized arguments: \\x1b[2J")):
        with pytest.raises(SystemExit) as exc:
            config.main(argv)
        err = capsys.readouterr().err
        assert exc.value.code == 2 and len(err.splitlines()) == 1 and words in err and "\x1b" not in err, err


def test_config_check_refuses_to_write_over_its_own_inputs(tmp_path, capsys, monkeypatch):
    """``--stamp params.yaml`` replaced the params file with the stamp's one line (and ``--pipeline dvc.yaml`` the
    pipeline): an output that is an input is refused before anything is written."""
    from forceest.base import config

    params = tmp_path / "p.yaml"
    params.write_text("seed: 3\n")
    (tmp_path / "dvc.yaml").write_text("stages: {}\n")
    monkeypatch.chdir(tmp_path)
    for flag, target, what in (("--stamp", params, "the params file it checks"),
                               ("--pipeline", tmp_path / "dvc.yaml", "dvc.yaml"),
                               ("--stamp", Path("dvc.yaml"), "dvc.yaml")):
        assert config.main(["check", str(params), flag, str(target)]) == 2
        err = capsys.readouterr().err
        assert f"{flag}: a file apart from the inputs (this is {what}" in err and len(err.splitlines()) == 1
    assert params.read_text() == "seed: 3\n" and (tmp_path / "dvc.yaml").read_text() == "stages: {}\n"
