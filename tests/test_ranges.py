"""One rule per value (issues 40 and 41): the params checker, the command line and the constructors read one range
table, so a value is allowed or refused, with the same words, wherever it is given."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from forceest.app.cli import main
from forceest.base import ranges
from forceest.base.config import ConfigError, Params, params_from_dict
from forceest.base.ranges import RULES, Choice, Range
from forceest.core.filters import StreamingSMA, sma
from forceest.estimators.lstm import LSTMEstimator

SIM = ["simulate", "--robot", "si", "--kind", "freespace", "--duration", "1", "--out", "x.parquet"]
SRC = Path(__file__).resolve().parents[1] / "src" / "forceest"


def _params_keys(node=Params(), prefix="") -> set[str]:
    import dataclasses

    out = set()
    for f in dataclasses.fields(node):
        value = getattr(node, f.name)
        key = f"{prefix}{f.name}"
        out |= _params_keys(value, f"{key}.") if dataclasses.is_dataclass(value) else {key}
    return out


def test_every_rule_names_a_params_key_or_a_command_lines_value():
    cli_only = {k for k in RULES if k.split(".")[0] in ("simulate", "evaluate")} | {"known_force",
                                                                                    "recording.rate_hz"}
    constructor_only = {"model_based.rcond"}
    assert set(RULES) - cli_only - constructor_only <= _params_keys()
    assert all(r.why for r in RULES.values()), [k for k, r in RULES.items() if not r.why]


def _constructors():
    """(params key, estimator class, keyword) for every keyword a constructor checks by its params key."""
    from forceest.estimators import ESTIMATORS, EXTRA_ESTIMATORS

    lstm = {"hidden": "lstm.hidden", "head": "lstm.head", "epochs": "lstm.epochs", "batch": "lstm.batch",
            "lr": "lstm.lr", "val_every": "lstm.val_every", "patience": "lstm.patience",
            "plateau_patience": "lstm.plateau_patience", "threads": "lstm.threads", "window": "data.window",
            "seed": "seed", "precision": "lstm.precision"}
    every = {**ESTIMATORS, **EXTRA_ESTIMATORS}
    out = [(key, every["lstm"], kw) for kw, key in lstm.items()]
    out += [("baselines.bias_velocity_threshold", every["bias"], "velocity_threshold"),
            ("baselines.bias_noise_multiple", every["bias"], "noise_multiple"),
            ("baselines.vs_nlist", every["vector_search"], "nlist"), ("baselines.vs_k", every["vector_search"], "k"),
            ("baselines.vs_nprobe", every["vector_search"], "nprobe"), ("seed", every["vector_search"], "seed"),
            ("model_based.coulomb_velocity", every["model_based"], "coulomb_velocity"),
            ("model_based.accel_cutoff_hz", every["model_based"], "accel_cutoff_hz"),
            ("model_based.rcond", every["model_based"], "rcond")]
    return out


def _outside(rule):
    """Values the rule refuses: just past each bound, a bool, and an integer of 400 digits."""
    if isinstance(rule, Choice):
        return ["nonesuch", 1]
    step = 1 if rule.kind is int else 1e-9
    bad = [True, 10**400 if rule.kind is float else -(10**400)]
    if rule.low is not None:
        bad.append(rule.low if rule.open_low else rule.low - step)
    if rule.high is not None:
        bad.append(rule.high if rule.open_high else rule.high + step)
    return bad


@pytest.mark.parametrize(("key", "cls", "keyword"), _constructors(), ids=lambda x: getattr(x, "__name__", str(x)))
def test_each_constructor_refuses_what_the_table_refuses_in_its_words(key, cls, keyword):
    """The estimators' keyword checks read the table by params key: a value past a bound is refused naming the key
    with the table's words, as the params checker and the command line refuse it."""
    rule = RULES[key]
    for value in _outside(rule):
        with pytest.raises(ValueError, match=f"^{re.escape(f'{key}: expected {rule.expected()}')}"):
            cls(**{keyword: value})


def test_every_params_key_a_constructor_names_is_in_the_table():
    """No constructor keeps a bound of its own: every params key it names in a check is the table's."""
    keys = set()
    for path in (SRC / "estimators").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("check_int", "check_float")
                    and node.args and isinstance(node.args[0], ast.Constant)):
                keys.add(node.args[0].value)
    keys -= {"epochs", "budget", "max_windows"}  # run-time arguments, not params
    assert keys and keys <= set(RULES), sorted(keys - set(RULES))
    assert keys <= {k for k, _c, _kw in _constructors()}, sorted(keys - {k for k, _c, _kw in _constructors()})


@pytest.mark.parametrize(("rule", "good", "bad"), [
    (Range(int, 1), [1, 2**31 - 1, np.int64(5)], [0, 2**31, 1.0, True, "3", None]),
    (Range(float, 0, 1, True, True), [0.5, 1e-9, 0.999], [0, 1, 1.0, float("inf"), float("nan"), True]),
    (Range(float, 0, 30, True, False, "s"), [30, 1e-3], [0, 30.000001, -1]),
    (Choice(("a", "b")), ["a", "b"], ["c", 1, None]),
])
def test_a_rule_allows_what_it_says_and_nothing_else(rule, good, bad):
    assert all(rule.holds(v) for v in good), [v for v in good if not rule.holds(v)]
    assert not any(rule.holds(v) for v in bad), [v for v in bad if rule.holds(v)]


def test_the_words_of_a_rule():
    assert ranges.expected("lstm.lr") == "a number in (0, 1)"
    assert ranges.expected("data.rate_hz") == "a number in (0, 1000] Hz"
    assert ranges.expected("filter.k") == "an integer in 1 .. 2,147,483,647 (samples)"
    assert ranges.expected("seed") == "an integer in 0 .. 2,147,483,647"
    assert ranges.expected("lstm.hidden") == "an integer in 1 .. 2,048"


def _params_error(key: str, value) -> str:
    section, _, name = key.rpartition(".")
    raw = {section: {name: value}} if section else {name: value}
    with pytest.raises(ConfigError) as exc:
        params_from_dict(raw, "p.yaml")
    return str(exc.value)


@pytest.mark.parametrize(("key", "value", "flag", "argv"), [
    ("filter.k", 0, "--k", ["estimate", "--model", "m", "--recording", "r.parquet", "--out", "e.parquet"]),
    ("lstm.epochs", 0, "--epochs", ["train", "--robot", "si", "--freespace", "f.parquet", "--out", "m"]),
    ("seed", -1, "--seed", SIM),
    ("seed", 2**31, "--seed", SIM),
])
def test_params_the_command_line_and_the_constructor_refuse_alike(key, value, flag, argv, capsys, tmp_path,
                                                                  monkeypatch):
    monkeypatch.chdir(tmp_path)
    words = f"expected {ranges.expected(key)}"
    assert f"p.yaml: {key}: {words}, got {value}" in _params_error(key, value)
    assert main([*argv, flag, str(value)]) == 2
    err = capsys.readouterr().err
    assert f"argument {flag}: {words}, got '{value}'" in err and len(err.strip().splitlines()) == 1, err
    with pytest.raises(ValueError, match=f"^{re.escape(f'{key}: {words}, got {value}')}"):
        if key == "filter.k":
            sma(np.zeros(4), k=value)
        else:
            LSTMEstimator(**({"seed": value} if key == "seed" else {"epochs": value}))
    assert list(tmp_path.iterdir()) == []


def test_the_filters_constructors_read_the_table():
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match="filter.k: expected an integer in 1 .. 2,147,483,647"):
            sma(np.zeros(4), k=bad)
        with pytest.raises(ValueError, match="filter.k: expected an integer in 1 .. 2,147,483,647"):
            StreamingSMA(bad, 3)
    assert sma(np.arange(4.0), k=np.int64(2))[-1] == 2.5


def test_a_size_the_curve_stage_cannot_split_is_refused_by_the_checker():
    """The checker and the curve stage agree (they disagreed: 6 windows passed the check and failed the stage)."""
    import pandas as pd

    from forceest.base.config import validate
    from forceest.base.study_params import curve_size_splits
    from forceest.data import preprocess, schema

    p = Params()
    p.data.window = 100  # 0.5 s at 200 Hz
    for minutes, ok in ((0.05, False), (0.1, True)):  # 6 and 12 windows
        assert curve_size_splits(p, minutes) is ok
        p.curve.minutes, p.curve.epoch_minutes = [minutes], minutes
        if ok:
            validate(p, "p.yaml")
        else:
            with pytest.raises(ConfigError, match="curve.minutes / data.window: expected sizes each large enough"):
                validate(p, "p.yaml")
    for source, episode_s in (("files", 60.0), ("sim", 60.0), ("files", 7.3), ("sim", 7.3)):
        p.data.source, p.sim.episode_s = source, episode_s  # the curve simulates its free space for a lab's run too
        per = int(round(episode_s * 200))
        for n in range(250, 4000, 23):  # the checker's verdict is the split's own, size by size
            rows = schema.Recording(pd.DataFrame({"episode": np.arange(n) // per}), {})
            try:
                parts = preprocess.split(rows, p.data.split_fractions, p.data.window)
                splits = bool(len(parts.val.frame) and len(parts.test.frame))
            except schema.RecordingError:
                splits = False
            assert curve_size_splits(p, n / 200 / 60) == splits, (source, episode_s, n)


def test_an_integer_of_hundreds_of_digits_is_refused_in_one_line(tmp_path, capsys):
    huge = "1" + "0" * 400
    for text, words in ((f"seed: {huge}", "seed: expected an integer in 0 .. 2,147,483,647"),
                        (f"forces: {{damping: {huge}}}", "forces.damping: expected a finite number"),
                        (f"lstm: {{hidden: {huge}}}", "lstm.hidden: expected an integer in 1 .. 2,048")):
        (tmp_path / "p.yaml").write_text(text)
        with pytest.raises(ConfigError, match=re.escape(words)):
            from forceest.base.config import load_params

            load_params(tmp_path / "p.yaml")
    assert main([*SIM, "--seed", huge]) == 2
    assert "argument --seed: expected an integer in 0 .. 2,147,483,647" in capsys.readouterr().err


def test_what_a_study_derives_from_its_keys_is_checked_by_the_same_rules():
    """Epoch budgets and replicate seeds a study computes pass the checker only if the stage can use them."""
    for raw, words in (({"curve": {"epochs": [10, 2_000_000]}}, "curve.epochs: expected epoch budgets of an integer "
                        "in 1 .. 1,000,000"),
                       ({"transfer": {"epochs": 2_000_000}}, "transfer.epochs"),
                       ({"lstm": {"epochs": 900_000}, "factorial": {"epochs_x": [1.0, 4.0]}},
                        "lstm.epochs × factorial.epochs_x"),
                       ({"seed": 2**31 - 10}, "seed: expected a seed whose replicates' run seeds")):
        with pytest.raises(ConfigError, match=re.escape(words)):
            params_from_dict(raw, "p.yaml")


def test_a_known_load_and_a_recordings_rate_mean_the_same_wherever_given():
    with pytest.raises(ConfigError, match=re.escape("data.known_force.si: expected [Fx, Fy, Fz] in the base frame, "
                                                    "each a number in [-1000, 1000] N")):
        params_from_dict({"data": {"source": "files", "known_force": {"si": [0, 0, 1e308]}}}, "p.yaml")
    assert ranges.expected("recording.rate_hz") == "a number in [10, 10000] Hz"
    from forceest.data import readers

    assert readers.RATE_FROM_T == (10, 10_000)


def test_a_float_in_exponent_form_is_a_number(tmp_path):
    """YAML 1.2 (and DVC) read 1e-3 as a number; PyYAML read it as a string, which the checker refused."""
    from forceest.base.config import load_params

    (tmp_path / "p.yaml").write_text("lstm: {lr: 1e-3}\nforces: {damping: -0}\nvariant: 1e3x\n")
    p = load_params(tmp_path / "p.yaml")
    assert p.lstm.lr == 0.001 and p.variant == "1e3x"


@pytest.mark.parametrize("window", [2000, 5000, 7000])
def test_a_window_too_long_for_a_study_names_data_window(window):
    """A long ``data.window`` (within its own range) that a study's sizes cannot hold is refused naming the window
    beside the study's key, not only a key the user never wrote (the catalogue's B27d/e: ``transfer.freespace_s``,
    ``curve.minutes``)."""
    from forceest.base.config import params_from_dict

    with pytest.raises(ConfigError, match=r"^[^:]*: [a-z_.]+ / data\.window: expected") as err:
        params_from_dict({"data": {"window": window}})
    assert f"data.window = {window:,} samples" in str(err.value)
