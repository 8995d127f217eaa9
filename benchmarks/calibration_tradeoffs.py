"""What moves each calibration target: across the committed study's completed trials, the correlation of every
target (its mean over the calibration seeds) with every searched parameter (log where the space is log-scaled),
and the range each target took over the trials. The world chapter's reasons for missed targets
(``book.world_chapter.WHY``) are read from this table.

    python benchmarks/calibration_tradeoffs.py [--journal params/calibration.journal] [--min-abs 0.4]
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd


def main() -> None:
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from forceest.base import paper, world

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--journal", default="params/calibration.journal")
    ap.add_argument("--min-abs", type=float, default=0.4, help="show correlations at least this large")
    args = ap.parse_args()
    record = world.calibration_record() or {}
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.load_study(study_name=record["study"], storage=JournalStorage(JournalFileBackend(args.journal)))
    done = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    space = record["space"]
    x = pd.DataFrame([{k: np.log(v) if space[k][2] else v for k, v in t.params.items()} for t in done])
    y = pd.DataFrame([pd.DataFrame(t.user_attrs["measured"]).mean() for t in done])
    print(f"study {record['study']}: {len(done)} completed trials; parameters as searched (log where log-scaled)\n")
    print("| target | paper | trials' min | trials' max | parameters with |corr| ≥ "
          f"{args.min_abs:g} |")
    print("|---|---|---|---|---|")
    for name in y.columns:
        corr = {p: float(np.corrcoef(x[p], y[name])[0, 1]) for p in x.columns}
        strong = ", ".join(f"{p} {c:+.2f}" for p, c in sorted(corr.items(), key=lambda kv: -abs(kv[1]))
                           if abs(c) >= args.min_abs)
        target = paper.CALIBRATION_TARGETS.get(name)
        print(f"| {name} | {target.value if target else '—'} | {y[name].min():.4g} | {y[name].max():.4g} | "
              f"{strong or '—'} |")


if __name__ == "__main__":
    main()
