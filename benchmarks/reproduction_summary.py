"""How close a run's results are to the paper: Table II cells (the six axis rows × four methods) within 1.5× of the
paper's either way (``forceest.report.tables.FACTOR_BAND``), the median factor off, the same over the run seeds,
the out-of-sample claims, Tables I–II, the extended Ave rows, the bias samples at rest.

Usage: ``python benchmarks/reproduction_summary.py [ROOT]`` (ROOT: a checkout with results/ and models/; default .)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.report.tables import FACTOR_BAND


def main(root: Path) -> None:
    pc = pd.read_csv(root / "results" / "paper_comparison.csv")
    cells = pc[pc["item"].str.startswith("Table II") & ~pc["item"].str.contains("range|pct_of_range|Ave")]
    r = cells["ratio"].astype(float)
    within = int(r.between(1 / FACTOR_BAND, FACTOR_BAND).sum())
    factor = float(np.exp(np.median(np.abs(np.log(r)))))
    print(f"Table II cells within {FACTOR_BAND:g}× either way: {within} of {len(r)}; median factor off {factor:.2f}×")
    for col in ("measured_only", "bias", "vector_search", "lstm"):
        rr = cells[cells["item"].str.endswith(col)]["ratio"].astype(float)
        print(f"  {col:14s} within {FACTOR_BAND:g}×: {int(rr.between(1 / FACTOR_BAND, FACTOR_BAND).sum())}/{len(rr)}, "
              f"median ratio {np.median(rr):.2f}")
    seeds = pd.read_csv(root / "results" / "tables" / "table2_seeds.csv")
    if "within_1_5x" in seeds and len(seeds) and int(seeds["seeds"].max()) > 1:  # the same cells, mean over seeds
        axes = seeds[~seeds["row"].str.startswith("Ave") & seeds["paper"].notna()]  # a unit (si_b) has no paper cell
        print(f"over {int(axes['seeds'].max())} run seeds (mean): {int(axes['within_1_5x'].sum())} of {len(axes)} "
              f"within {FACTOR_BAND:g}×; median factor off "
              f"{float(np.exp(np.median(np.abs(np.log(axes['ratio_to_paper']))))):.2f}×")
        nn = seeds[(seeds["row"] == "Ave Si") & (seeds["method"] == "lstm")]
        if len(nn):
            print(f"Si NN (Ave) between-seed SD {float(nn['between_sd'].iloc[0]):.2f} N, "
                  f"within-recording (bootstrap) SD {float(nn['within_sd'].iloc[0]):.2f} N")
    claims = pd.read_csv(root / "results" / "claims.csv")
    oos = claims[claims["role"] == "out_of_sample"]
    print(f"out-of-sample claims holding: {int((oos['verdict'] == 'holds').sum())} of {len(oos)}")
    print(oos[["id", "ours_text", "verdict"]].to_string(index=False))
    tables = root / "results" / "tables"
    print(pd.read_csv(tables / "table2_benchmark.csv").round(2).to_string(index=False))
    print(pd.read_csv(tables / "table1_filter.csv").round(2).to_string(index=False))
    ext = pd.read_csv(tables / "table2_extended.csv")
    ave = ext[ext["row"].str.startswith("Ave") & ~ext["filtered"].astype(bool)]
    print(ave.pivot_table(index="row", columns="method", values="rmse").round(3).to_string())
    for robot in ("classic", "si"):
        cfg = json.loads((root / "models" / robot / "bias" / "config.json").read_text())
        print(f"bias compensation, {robot}: {cfg['n_still']} samples at rest at {cfg['n_poses']} poses")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "."))
