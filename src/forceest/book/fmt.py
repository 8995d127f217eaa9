"""Formatting helpers of the book: Markdown tables, short values, rounded numbers. No reading is made here."""

from __future__ import annotations

import dataclasses

import pandas as pd

SIM_LABEL = "SIMULATED (forceest PSM simulator, Pinocchio)"


def _md(df: pd.DataFrame, floatfmt: str = ".2f") -> str:
    """A Markdown table; a '|' inside a cell is escaped so it cannot split the row."""
    df = df.apply(lambda col: col.map(lambda v: v.replace("|", "\\|") if isinstance(v, str) else v))
    return df.to_markdown(index=False, floatfmt=floatfmt)


def _short(v) -> str:
    """A parameter's value in a few characters (a float to 4 digits, a tiny one as 0)."""
    if isinstance(v, float):
        return "0" if abs(v) < 1e-12 else f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        if v and dataclasses.is_dataclass(v[0]):
            return "; ".join(_short(x) for x in v)
        return "[" + ", ".join(_short(x) for x in v) + "]"
    if dataclasses.is_dataclass(v):
        return ", ".join(f"{f.name}={_short(getattr(v, f.name))}" for f in dataclasses.fields(v))
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_short(x)}" for k, x in v.items()) + "}" if v else "—"
    return str(v)


def num(x: float, digits: int = 3) -> str:
    """A number rounded to ``digits`` decimals, never "-0.000"."""
    v = round(float(x), digits)
    return f"{(0.0 if v == 0 else v):.{digits}f}"


def ratio(x: float, digits: int = 2) -> str:
    """A ratio as ``1.23×``; "—" where there is none (a missing reading)."""
    return "—" if pd.isna(x) else f"{x:.{digits}f}×"
