"""Formatting helpers of the book and its chapters (a study's chapter included, below the book floor): Markdown
tables, short values, rounded numbers. No reading is made here."""

from __future__ import annotations

import dataclasses

import pandas as pd

from forceest.base.numbers import fixed, ratio, zero_if_rounds_to_zero  # noqa: F401 (ratio: used by chapters)

SIM_LABEL = "SIMULATED (forceest PSM simulator, Pinocchio)"


#: how a table header (or a method in a ``method`` column) reads in the book; other headers: "_" → " "
LABELS = {"measured_only": "measured only", "bias": "bias comp.", "vector_search": "vector search",
          "lstm": "NN (LSTM)", "lstm_sma": "NN + SMA", "vector_search_scaled": "vector search, scaled",
          "model_based": "model-based", "hybrid": "hybrid (model + NN)", "oracle": "oracle (floor)",
          "pct_of_range": "NN % of range", "ave_rotary": "ave. of rotary joints"}


def arm_label(robot) -> str:
    """``classic`` → Classic, ``si_b`` → Si b; anything else as it is."""
    if not isinstance(robot, str):
        return robot
    head, _, unit = robot.partition("_")
    arm = {"classic": "Classic", "si": "Si"}.get(head)
    return robot if arm is None else f"{arm} {unit}" if unit else arm


_FILTERS = {"sma": "SMA", "ema": "EMA", "one_euro": "one-euro", "kalman": "Kalman", "butter": "Butterworth"}


def filter_words(name) -> str:
    """A post-filter as the study names it (``one_euro fc=8,beta=0.1``) in words (``one-euro, fc = 8, β = 0.1``);
    a list of families (``ema, one_euro``) family by family."""
    if not isinstance(name, str):
        return name
    if "=" not in name:  # a family, or a list of them
        return ", ".join(_FILTERS.get(f.strip(), f.strip()) for f in name.split(","))
    family, _, setting = name.partition(" ")
    setting = ", ".join(kv.replace("=", " = ").replace("beta", "β") for kv in setting.split(",") if kv)
    return f"{_FILTERS.get(family, family)}{', ' + setting if setting else ''}"


def label(name) -> str:
    return LABELS.get(name, name.replace("_", " ")) if isinstance(name, str) and "`" not in name else name


def words(text) -> str:
    """A sentence with each method's code name as the tables head it (``Table II Fx Cls measured_only`` →
    ``Table II Fx Cls measured only``); other words unchanged."""
    return " ".join(LABELS.get(w, w) for w in str(text).split(" "))


def _md(df: pd.DataFrame, floatfmt: str = ".2f") -> str:
    """A Markdown table with readable headers (:data:`LABELS`); a '|' inside a cell is escaped so it cannot
    split the row; no "-0.00"."""
    digits = int(floatfmt[1:-1]) if floatfmt.endswith("f") else None
    df = df.copy()
    if "method" in df.columns:
        df["method"] = df["method"].map(lambda v: LABELS.get(v, v) if isinstance(v, str) else v)
    if "robot" in df.columns:  # an arm reads Classic / Si (a lab's unit: "Si a"), as the figures' titles write it
        df["robot"] = df["robot"].map(arm_label)
    df.columns = [label(c) for c in df.columns]
    df = df.apply(lambda col: col.map(lambda v: v.replace("|", "\\|") if isinstance(v, str) else v
                                      if digits is None else zero_if_rounds_to_zero(v, digits)))
    # a missing value (NaN, None) reads "—", never "nan": tabulate prints None as missingval and types a column
    # by its other cells
    df = df.astype(object).where(df.notna(), None)
    return df.to_markdown(index=False, floatfmt=floatfmt, missingval="—")


def natural(text: str) -> list:
    """A sort key that puts fig2 before fig10 (numbers compared as numbers)."""
    import re

    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(text))]


def _short(v, text=str) -> str:
    """A parameter's value in a few characters (a float to 4 digits, a tiny one as 0); ``text`` formats each
    string in it (:func:`forceest.base.text.md_text` for a value from ``params.yaml``: inert Markdown)."""
    if isinstance(v, float):
        return "0" if abs(v) < 1e-12 else f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        if v and dataclasses.is_dataclass(v[0]):
            return "; ".join(_short(x, text) for x in v)
        return "[" + ", ".join(_short(x, text) for x in v) + "]"
    if dataclasses.is_dataclass(v):
        return ", ".join(f"{f.name}={_short(getattr(v, f.name), text)}" for f in dataclasses.fields(v))
    if isinstance(v, dict):
        return "{" + ", ".join(f"{text(k)}: {_short(x, text)}" for k, x in v.items()) + "}" if v else "—"
    return text(v) if isinstance(v, str) else str(v)


num = fixed  #: the one number formatter (forceest.base.numbers), under the name the templates use
