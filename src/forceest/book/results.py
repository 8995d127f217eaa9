"""What the book reads: every file of ``results/`` (and the data's source), read once, and the readings.

The ratios and verdicts the chapters print are not computed here: they are rows of
``results/tables/readings.csv`` (:mod:`forceest.report.readings`), looked up by :class:`Readings`.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq

from forceest.base.names import REAL, SIM
from forceest.book.graph import StageGraph
from forceest.data import schema
from forceest.report import readings
from forceest.report.fmt import SIM_LABEL


class Readings:
    """``readings.csv`` looked up by reading and key (the key built as the report stage builds it)."""

    def __init__(self, df: pd.DataFrame):
        self.df = df
        self._index = {(r, k): i for i, (r, k) in enumerate(zip(df["reading"], df["key"], strict=True))}

    def _get(self, reading: str, column: str, parts: dict):
        i = self._index.get((reading, readings.key(**parts)))
        return None if i is None else self.df[column].iloc[i]

    def has(self, reading: str, **parts) -> bool:
        return (reading, readings.key(**parts)) in self._index

    def value(self, reading: str, **parts) -> float:
        """The reading's number; NaN where there is none."""
        v = self._get(reading, "value", parts)
        return float("nan") if v is None else float(v)

    def result(self, reading: str, **parts) -> str | None:
        """The reading's verdict (its words, or yes / no); None where there is none."""
        v = self._get(reading, "result", parts)
        return None if v is None or pd.isna(v) else str(v)

    def keys(self, reading: str, result: str | None = None) -> list[dict[str, str]]:
        """The keys of ``reading`` (those with ``result`` only, if given), in file order, as dicts."""
        rows = self.df[self.df["reading"] == reading]
        if result is not None:
            rows = rows[rows["result"] == result]
        return [dict(p.split("=", 1) for p in k.split("; ")) for k in rows["key"]]


class Results:
    """Everything the chapter templates can use from ``results/``, ``models/`` and the raw data's metadata."""

    def __init__(self, root: Path, params, params_file: Path = Path("params.yaml")):
        from forceest.base import yamlio

        self.root, self.params = Path(root), params
        self._tables: dict[str, pd.DataFrame] = {}
        res = self.root / "results"
        self.metrics = json.loads((res / "metrics.json").read_text())
        self.analysis = json.loads((res / "analysis.json").read_text())
        self.comparison = pd.read_csv(res / "paper_comparison.csv")
        self.claims = pd.read_csv(res / "claims.csv")
        self.t1, self.t2, self.t3 = (self.tab(n) for n in ("table1_filter", "table2_benchmark", "table3_pid_gains"))
        self.t2x, self.t2x_long = self.tab("table2_extended_wide"), self.tab("table2_extended")
        self.torque, self.sens = self.tab("torque_space"), self.tab("sensitivity_reading")
        self.readings = Readings(self.tab("readings"))
        self.headline = self.metrics["headline"]
        # the one strict reader of the params (aliases, duplicate keys and depth refused), as the params stage read it
        self.graph = StageGraph(res / "pipeline.yaml", yamlio.read_yaml(params_file, what="params"))
        metas = {(r, k): schema.read_meta(self.root / "data" / "raw" / f"{r}_{k}.parquet")
                 for r in params.robots for k in ("freespace", "contact")}
        sources = {m.get("source") for m in metas.values()}  # free space and contact: a mix is MIXED
        #: minutes of each recording as recorded (its metadata's duration), per (robot, kind)
        self.minutes = {(r, k): float(m["duration_s"]) / 60 if "duration_s" in m else  # a lab's file: rows / rate
                        pq.read_metadata(self.root / "data" / "raw" / f"{r}_{k}.parquet").num_rows / m["rate_hz"] / 60
                        for (r, k), m in metas.items()}
        self.simulated = sources == {SIM}
        self.source_label = (SIM_LABEL if self.simulated
                             else "REAL recordings" if sources == {REAL} else "MIXED simulated and real")
        #: whether every contact recording carries an F/T sensor (Tables I–II, claims 1–4, Figs 3, 4, 9 need it)
        self.sensor = all("Fx" in pq.read_schema(self.root / "data" / "raw" / f"{r}_contact.parquet").names
                          for r in params.robots)
        #: the files each recording was read from (data.source: files), per (robot, kind)
        self.files = {rk: [str(f) for f in m.get("origin", [])] if isinstance(m.get("origin"), list)
                      else [str(m["origin"])] if m.get("origin") else [] for rk, m in metas.items()}
        for _, row in self.tab("stand_ins").dropna(subset=["reference_files"]).iterrows():
            self.files[(row["robot"], "reference")] = str(row["reference_files"]).split(", ")

    def tab(self, name: str) -> pd.DataFrame:
        """``results/tables/{name}.csv``, read once (a copy: the caller may change it)."""
        if name not in self._tables:
            self._tables[name] = pd.read_csv(self.root / "results" / "tables" / f"{name}.csv")
        return self._tables[name].copy()

    def model_config(self, robot: str, method: str) -> dict:
        return json.loads((self.root / "models" / robot / method / "config.json").read_text())


class Chapter:
    """A chapter's text, formatted from the results it is given (``self.r``): it reads no file itself."""

    def __init__(self, r: Results):
        self.r = r
