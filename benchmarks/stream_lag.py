"""What a time offset between the F/T sensor's stream and the robot's would add to each method's error (issue 39: the
Classic's missing contact error).

The paper's RMSE aligns the sensor and the estimates by row index on a 5 ms grid, with no lag search and no offset
removal (``../shared/FACTS.md`` §2b; the Classic's predictions were cut to the sensor's length). The simulator
records both on one clock, so no offset exists in our contact sets. This probe shifts the sensor truth of a
finished run's estimates (``results/estimates/{robot}.parquet``, unfiltered) by ``lag`` samples within each episode
— the sensor late by ``lag`` × 5 ms — and prints each method's RMSE per axis. Nothing is fitted: it says which
cells an offset alone could move and how far, not what the offset was.

    python benchmarks/stream_lag.py ROOT [--robots classic si] [--lags 0 2 4 8 12 20 40]
"""

from __future__ import annotations

import argparse
from pathlib import Path

METHODS = ("measured_only", "bias", "vector_search", "lstm")


def rmse_at_lag(frame, method: str, lag: int):
    """Per-axis RMSE of ``method`` against the F/T sensor (``truth_F…``, what Table II scores against) shifted
    ``lag`` samples later, episode by episode (``forceest.core.metrics``'s columns and RMSE)."""
    import numpy as np

    from forceest.core import metrics

    est, truth = [], []
    for _, g in frame.groupby("episode", sort=False):
        e, t = metrics.xyz(g, method), metrics.xyz(g, "truth")
        est.append(e[lag:] if lag else e)
        truth.append(t[:-lag] if lag else t)
    return metrics.rmse(np.vstack(est), np.vstack(truth))


def main() -> None:
    import pandas as pd

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--robots", nargs="+", default=["classic", "si"])
    ap.add_argument("--lags", nargs="+", type=int, default=[0, 2, 4, 8, 12, 20, 40])
    args = ap.parse_args()
    print("| robot | sensor late by | " + " | ".join(f"{m} x / y / z [N]" for m in METHODS) + " |")
    print("|---|---|" + "---|" * len(METHODS))
    for robot in args.robots:
        frame = pd.read_parquet(args.root / "results" / "estimates" / f"{robot}.parquet")
        step_ms = 1e3 * float(frame["t"].diff().median())
        for lag in args.lags:
            cells = [" / ".join(f"{v:.2f}" for v in rmse_at_lag(frame, m, lag)) for m in METHODS]
            print(f"| {robot} | {lag * step_ms:.0f} ms | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
