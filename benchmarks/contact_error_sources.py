"""Where an arm's contact-set error comes from, on a finished default run: the main run's contact set simulated
again (the data stage's own seed stream and sizes) with the friction drift on and off, scored with the main run's
fitted estimators; and each method's error split by whether any of joints 1-3 is still (below one encoder count per
1 ms servo period) or all move.

    python benchmarks/contact_error_sources.py ROOT [--robot si] [--methods measured_only,bias,lstm]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd


def _rms(err: np.ndarray) -> str:
    return " / ".join(f"{x:.2f}" for x in np.sqrt((err**2).mean(axis=0)))


def main() -> None:
    from forceest.analysis.replicates import _simulate_kind
    from forceest.app.cli import main as cli
    from forceest.base.config import load_params
    from forceest.robots import calibrated_spec
    from forceest.sim import SimOptions

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--robot", default="si")
    ap.add_argument("--methods", default="measured_only,bias,lstm")
    args = ap.parse_args()
    params = load_params(args.root / "params.yaml")
    # one encoder count per servo period, the rest threshold of analysis.identified.rest_split
    count = np.asarray(calibrated_spec(args.robot).encoder_resolution[:3]) * SimOptions().servo_rate
    print(f"| {args.robot} contact set | method | RMSE Fx / Fy / Fz [N] | any of joints 1-3 still | all moving |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for drift in (True, False):
            friction = dataclasses.replace(params.world.friction, drift=drift)
            p = dataclasses.replace(params, world=dataclasses.replace(params.world, friction=friction))
            rec = _simulate_kind(p, args.robot, "contact", Path(tmp), None, 1.0)
            est = Path(tmp) / "estimates.parquet"
            cli(["estimate", "--model", str(args.root / "models" / args.robot), "--recording", str(rec), "--out",
                 str(est), "--params", str(args.root / "params.yaml"), "--methods", args.methods])
            e = pd.read_parquet(est).sort_values("t")
            qd = pd.read_parquet(rec, columns=["t", "episode", "qd1", "qd2", "qd3"]).sort_values("t")
            m = pd.merge_asof(e, qd, on="t", by="episode", direction="nearest")
            still = (m[["qd1", "qd2", "qd3"]].abs().to_numpy() < count).any(axis=1)
            for method in args.methods.split(","):
                err = np.stack([(m[f"{method}_F{a}"] - m[f"gt_F{a}"]).to_numpy() for a in "xyz"], axis=1)
                print(f"| drift {'on' if drift else 'off'} | {method} | {_rms(err)} | {_rms(err[still])} "
                      f"({still.mean():.0%}) | {_rms(err[~still])} |", flush=True)


if __name__ == "__main__":
    main()
