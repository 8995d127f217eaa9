"""How long the LSTM's validation error keeps improving: the early-stopping patience measured, not guessed (issue 39,
item 7).

Trains the main run's LSTM of each arm on its prepared free space (a finished checkout's ``data/prepared``) with
``--epochs`` and no early stop (patience = every validation), the rest of ``params.yaml``'s schedule as it is
(reduce-on-plateau, validation every ``lstm.val_every`` epochs), and prints per joint: the best validation RMSE
and its epoch, the best at the default's stop (the first run of ``lstm.patience`` validations without a new best),
and the longest run of validations without a new best (by at least ``--min-gain``) before the last new best — the
patience that would not have stopped before it.

    python benchmarks/patience.py ROOT [--epochs 300] [--robots classic si] [--min-gain 0.001]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path


def _runs(curve: list, min_gain: float) -> tuple[int, int, float]:
    """(last epoch with a new best, longest run of validations without one before it, best value)."""
    best, last, gap, longest = float("inf"), 0, 0, 0
    for epoch, v, _lr in curve:
        if v < best * (1 - min_gain):
            best, last, longest, gap = v, epoch, max(longest, gap), 0
        else:
            gap += 1
    return last, longest, best


def _stop(curve: list, patience: int) -> tuple[int, float]:
    """(epoch, best so far) where the default early stop would have ended the fit."""
    best, since = float("inf"), 0
    for epoch, v, _lr in curve:
        if v < best - 1e-9:
            best, since = v, 0
        else:
            since += 1
            if since >= patience:
                return epoch, best
    return curve[-1][0], best


def main() -> None:
    from forceest.app.pipeline import load_prepared
    from forceest.base.config import load_params
    from forceest.estimators.factory import from_params

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--epochs", type=int, default=300)
    ap.add_argument("--robots", nargs="+", default=["classic", "si"])
    ap.add_argument("--min-gain", type=float, default=0.001)
    args = ap.parse_args()
    params = load_params(args.root / "params.yaml")
    long = dataclasses.replace(params, lstm=dataclasses.replace(params.lstm, epochs=args.epochs,
                                                                patience=args.epochs))
    print("| robot | joint | best val RMSE | at epoch | default stop: epoch | its best | ratio | longest run without a "
          "new best (validations) |")
    print("|---|---|---|---|---|---|---|---|")
    for robot in args.robots:
        est = from_params(long, progress=False, methods=("lstm",))["lstm"]
        est.fit(load_prepared(args.root, robot, "train"), load_prepared(args.root, robot, "val"))
        for log in est.logs_:
            last, longest, best = _runs(log.val_curve, args.min_gain)
            stop, at_stop = _stop(log.val_curve, params.lstm.patience)
            print(f"| {robot} | {log.joint} | {best:.4g} | {last} | {stop} | {at_stop:.4g} | "
                  f"{at_stop / best:.3f} | {longest} |", flush=True)


if __name__ == "__main__":
    main()
