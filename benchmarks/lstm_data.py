"""How much of the LSTM's free-space error is the amount of free space it trains on (issue 39: the Si NN's gap).

For each size in ``--minutes``, one free-space recording of the main run's arm and world is simulated on its own
seed stream (the learning curve's stream, replicate ``--replicate``: no recording of the main run), resampled and
split 80/10/10 as the prepare stage splits, and the LSTM of each joint in ``--joints`` is trained on it with the
main run's hyper-parameters (``params.yaml``'s ``lstm``; ``--epochs`` and ``--patience`` override). Every fit is
scored on its own held-out splits and on the **main run's free-space validation and test splits**
(``data/prepared/{robot}/{val,test}.parquet`` of a finished checkout): one held-out recording for every size, so the
sizes are compared on the same samples. No contact set is read: the NN's Table II cells stay out of sample.
``--twin`` records in the learnable table's twin world (no friction drift, no sensing noise, no ripple:
:func:`forceest.analysis.learnable.twin_world`), where only the fit's own splits are the same world.

Printed per (size, joint): the training windows, the epoch of the best validation state, the training RMSE at the
last epoch run, the RMSE on the fit's own validation and test splits and on the main run's (N·m, or N on the
insertion).

    python benchmarks/lstm_data.py ROOT [--robot si] [--minutes 5 20] [--joints 1 2 3] [--epochs 60] [--twin]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path


def _job(args: tuple) -> tuple:
    params, robot, minutes, replicate, joint, root, twin = args
    import torch

    torch.set_num_threads(1)  # one core per job, as the train stage's workers
    from forceest.base.names import stream_seed
    from forceest.core.metrics import torque_rmse
    from forceest.data import preprocess, schema
    from forceest.estimators.factory import from_params
    from forceest.sim import SimConfig, SimOptions, simulate

    if twin:  # the hidden processes off (the learnable table's twin): what is left is learnable from (q, q̇)
        from forceest.analysis.learnable import twin_world

        params = dataclasses.replace(params, world=twin_world(params.world),
                                     sim=dataclasses.replace(params.sim, pwm_ripple=False))
    seconds = 60.0 * minutes
    cfg = SimConfig(episode_s=min(params.sim.episode_s, seconds))
    rec = simulate(robot, "freespace", seconds, seed=stream_seed(params.seed, "curve_freespace", replicate),
                   options=SimOptions.from_params(params.sim, params.world), config=cfg)
    rec = preprocess.resample(rec, params.data.rate_hz)
    parts = preprocess.split(rec, params.data.split_fractions, params.data.window)
    est = from_params(params, progress=False, methods=("lstm",))["lstm"]
    # LSTMEstimator.fit's setup (windows, z-scoring, Tanh scale), then one joint's fit instead of all six
    X, Y = preprocess.windows(parts.train, est.window)
    x_all = parts.train.array(schema.Q + schema.QD)
    mean, std = x_all.mean(axis=0), x_all.std(axis=0) + 1e-6
    est.max_torque_ = preprocess.max_torque(parts.train)
    j = joint - 1
    net, log = est._fit_joint(j, X, Y[:, :, j], parts.val, mean, std)
    own_test = torque_rmse(est._predict_joint(net, parts.test), parts.test.array([schema.TAU[j]])[:, 0])
    main = []
    for split in ("val", "test"):
        held = schema.read_parquet(Path(root) / "data" / "prepared" / robot / f"{split}.parquet")
        main.append(torque_rmse(est._predict_joint(net, held), held.array([schema.TAU[j]])[:, 0]))
    return (minutes, joint, len(X), log.best_epoch, log.epochs_run, log.train_curve[-1][1], log.best_val_rmse,
            own_test, *main, log.seconds)


def main() -> None:
    from concurrent.futures import ProcessPoolExecutor

    from forceest.base.config import load_params

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--robot", default="si")
    ap.add_argument("--minutes", nargs="+", type=float, default=[5.0, 20.0])
    ap.add_argument("--joints", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--epochs", type=int, default=None)
    ap.add_argument("--patience", type=int, default=None)
    ap.add_argument("--replicate", type=int, default=90)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--twin", action="store_true", help="record in the world with its hidden processes off")
    args = ap.parse_args()
    params = load_params(args.root / "params.yaml")
    lstm = dataclasses.replace(params.lstm, epochs=args.epochs or params.lstm.epochs,
                               patience=args.patience or params.lstm.patience)
    params = dataclasses.replace(params, lstm=lstm)
    jobs = [(params, args.robot, m, args.replicate, j, args.root, args.twin)
            for m in args.minutes for j in args.joints]
    jobs.sort(key=lambda job: -job[2])  # the largest first: the two workers finish together
    twin = " (twin world: no drift, no sensing noise, no ripple)" if args.twin else ""
    print(f"{args.robot}{twin}: lstm epochs {lstm.epochs}, patience {lstm.patience}, hidden {lstm.hidden}, "
          f"batch {lstm.batch}, window {params.data.window}")
    print("| minutes | joint | train windows | best epoch | epochs run | train RMSE (last) | own val RMSE | "
          "own test RMSE | main run's val RMSE | main run's test RMSE | fit s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        rows = sorted(pool.map(_job, jobs))
    for m, j, n, best, run, train, val, test, main_val, main_test, sec in rows:
        print(f"| {m:g} | {j} | {n} | {best} | {run} | {train:.3f} | {val:.3f} | {test:.3f} | {main_val:.3f} | "
              f"{main_test:.3f} | {sec:.0f} |")


if __name__ == "__main__":
    main()
