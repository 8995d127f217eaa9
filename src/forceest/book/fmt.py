"""Formatting helpers of the book: Markdown tables, short values, rounded numbers. No reading is made here."""

from __future__ import annotations

import dataclasses

import pandas as pd

from forceest.numbers import fixed, ratio, zero_if_rounds_to_zero  # noqa: F401 (ratio: used by chapters)

SIM_LABEL = "SIMULATED (forceest PSM simulator, Pinocchio)"


#: how a table header (or a method in a ``method`` column) reads in the book; other headers: "_" → " "
LABELS = {"measured_only": "measured only", "bias": "bias comp.", "vector_search": "vector search",
          "lstm": "NN (LSTM)", "lstm_sma": "NN + SMA", "vector_search_scaled": "vector search, scaled",
          "model_based": "model-based", "hybrid": "hybrid (model + NN)", "oracle": "oracle (floor)",
          "pct_of_range": "NN % of range", "ave_rotary": "ave. of rotary joints"}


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
    string in it (:func:`forceest.text.md_text` for a value from ``params.yaml``: inert Markdown)."""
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


num = fixed  #: the one number formatter (forceest.numbers), under the name the templates use
