"""One rule per value (issues 40 and 41): the params checker, the command line and the constructors read one range
table, so a value is allowed or refused, with the same words, wherever it is given."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from forceest import ranges
from forceest.cli import main
from forceest.config import ConfigError, Params, params_from_dict
from forceest.estimators.lstm import LSTMEstimator
from forceest.filters import StreamingSMA, sma
from forceest.ranges import RULES, Choice, Range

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
    cli_only = {k for k in RULES if k.split(".")[0] in ("simulate", "ingest", "evaluate")}
    constructor_only = {"model_based.rcond"}
    assert set(RULES) - cli_only - constructor_only <= _params_keys()
    assert all(r.why for r in RULES.values()), [k for k, r in RULES.items() if not r.why]


def test_every_params_key_a_constructor_checks_is_in_the_table():
    """The estimators name the params key of each keyword they check (check_int / check_float): each of those keys
    has its rule in the table, so no constructor keeps a bound of its own for a params value."""
    keys = set()
    for path in (SRC / "estimators").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("check_int", "check_float")
                    and node.args and isinstance(node.args[0], ast.Constant)):
                keys.add(node.args[0].value)
            if isinstance(node, ast.JoinedStr) and isinstance(node.values[0], ast.Constant):
                pass
    keys.discard("epochs"), keys.discard("budget"), keys.discard("max_windows")  # run-time arguments, not params
    assert keys and keys <= set(RULES), sorted(keys - set(RULES))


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
    assert ranges.expected("filter.k") == "an integer ≥ 1 (samples)"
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
        with pytest.raises(ValueError, match="filter.k: expected an integer ≥ 1"):
            sma(np.zeros(4), k=bad)
        with pytest.raises(ValueError, match="filter.k: expected an integer ≥ 1"):
            StreamingSMA(bad, 3)
    assert sma(np.arange(4.0), k=np.int64(2))[-1] == 2.5


def test_a_size_the_curve_stage_cannot_split_is_refused_by_the_checker():
    """The checker and the curve stage agree (they disagreed: 6 windows passed the check and failed the stage)."""
    import pandas as pd

    from forceest.config import validate
    from forceest.data import preprocess as P
    from forceest.data import schema as S
    from forceest.study_params import curve_size_splits

    p = Params()
    p.data.window = 100  # 0.5 s at 200 Hz
    for minutes, ok in ((0.05, False), (0.1, True)):  # 6 and 12 windows
        assert curve_size_splits(p, minutes) is ok
        p.curve.minutes, p.curve.epoch_minutes = [minutes], minutes
        if ok:
            validate(p, "p.yaml")
        else:
            with pytest.raises(ConfigError, match="curve.minutes: expected a non-empty list of sizes"):
                validate(p, "p.yaml")
    for source, episode_s in (("files", 60.0), ("sim", 60.0), ("sim", 7.3)):  # one episode; the simulator's
        p.data.source, p.sim.episode_s = source, episode_s
        per = int(round(episode_s * 200)) if source == "sim" else 10**9
        for n in range(250, 4000, 23):  # the checker's verdict is the split's own, size by size
            rows = S.Recording(pd.DataFrame({"episode": np.arange(n) // per}), {})
            try:
                parts = P.split(rows, p.data.split_fractions, p.data.window)
                splits = bool(len(parts.val.frame) and len(parts.test.frame))
            except S.RecordingError:
                splits = False
            assert curve_size_splits(p, n / 200 / 60) == splits, (source, episode_s, n)
