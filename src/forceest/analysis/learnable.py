"""What an estimator of (q, q̇) can learn of the free-space torque, per joint (the diagnostics stage's
``learnable.csv``, issue 39 item 7).

The simulated world adds processes that no estimator reading the joints' positions and velocities can follow: the
drift of each joint's friction level (a hidden random process per episode) and the drive's sensing (current-sense
noise, the PWM ripple as the ADC samples it). Their part of the held-out free-space torque is measured on a *twin*:
the same recording — the same seed, so the same setpoints — simulated with those processes off. The PID follows
the same setpoints in both, so the arm's motion barely moves and the twin's torque differs from the recording's by
what the hidden processes add (and by the PID's answer to them, which is as hidden).

Per joint, on the test split (the last tenth of free space, which no estimator trained on):

- ``total``: RMS of the measured torque, what the measured-only baseline leaves (it predicts no free-space torque);
- ``floor``: RMS of (recording − twin), the error no estimator of (q, q̇) can go below;
- ``lstm``: the LSTM's test RMSE (the train stage's, from the model folder's manifest);
- ``learnt``: the share of the learnable power the LSTM learnt, 1 − (lstm² − floor²) / (total² − floor²).

A lab's recordings have no twin: the table says so (``source`` is theirs, the numbers empty).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base.config import Params
from forceest.base.names import SIM

#: the table's columns
COLUMNS = ("robot", "joint", "source", "total", "floor", "lstm", "learnt", "floor_share")


def twin_world(world):
    """``world`` with its hidden processes off: no friction drift, no current-sense noise (the PWM ripple goes off
    through the simulator's switch)."""
    return dataclasses.replace(world, friction=dataclasses.replace(world.friction, drift=False),
                               drive=dataclasses.replace(world.drive, sense_noise_scale=0.0))


def twin_test_split(params: Params, robot: str):
    """The main run's free-space test split simulated again with the hidden processes off: the data stage's own
    recording (``replicates._simulate_kind``: its seed stream, sizes and episodes) in the twin world, then split as
    the prepare stage splits it."""
    import tempfile

    from forceest.analysis.replicates import _simulate_kind
    from forceest.data import preprocess, schema

    twin = dataclasses.replace(params, world=twin_world(params.world),
                               sim=dataclasses.replace(params.sim, pwm_ripple=False))
    with tempfile.TemporaryDirectory() as tmp:
        rec = schema.read_parquet(_simulate_kind(twin, robot, "freespace", Path(tmp), None, 1.0))
    fs = preprocess.resample(rec, params.data.rate_hz)
    return preprocess.split(fs, params.data.split_fractions, params.data.window).test


def table(params: Params, root: Path, sources: dict[str, str | None]) -> pd.DataFrame:
    """Per robot and joint: total, floor, the LSTM's test RMSE and the share of the learnable power it learnt."""
    from forceest.data import schema

    rows = []
    for robot in params.robots:
        manifest = json.loads((Path(root) / "models" / robot / "manifest.json").read_text())
        lstm = manifest.get("summary", {}).get("lstm", {}).get("test_torque_rmse")
        test = schema.read_parquet(Path(root) / "data" / "prepared" / robot / "test.parquet")
        tau = test.array(schema.TAU)
        twin = twin_test_split(params, robot).array(schema.TAU) if sources.get(robot) == SIM else None
        if twin is not None and twin.shape != tau.shape:
            raise ValueError(f"learnable: the {robot} twin's test split has {twin.shape[0]} rows, the recording's "
                             f"{tau.shape[0]}: the twin is not the main run's recording")
        for j in range(tau.shape[1]):
            total = float(np.sqrt(np.mean(tau[:, j] ** 2)))
            floor = None if twin is None else float(np.sqrt(np.mean((tau[:, j] - twin[:, j]) ** 2)))
            nn = None if lstm is None else float(lstm[j])
            learnt = None if floor is None or nn is None or total <= floor else \
                1.0 - (nn**2 - floor**2) / (total**2 - floor**2)
            rows.append({"robot": robot, "joint": j + 1, "source": sources.get(robot), "total": total,
                         "floor": floor, "lstm": nn, "learnt": learnt,
                         "floor_share": None if floor is None else floor**2 / total**2})
    return pd.DataFrame(rows, columns=list(COLUMNS))


#: the bands of the effort's spectrum [Hz] (the paper's SMA over 30 samples at 200 Hz removes most above ~3 Hz)
BANDS_HZ = ((0.0, 3.0), (3.0, 10.0), (10.0, 30.0), (30.0, 100.0))


def effort_bands(params: Params, root: Path) -> pd.DataFrame:
    """Per robot and joint: the held-out free-space effort's RMS in each band of :data:`BANDS_HZ` (Welch's PSD of
    the test split, 10 s segments, integrated over the band) — where the effort's power lies, the fast part
    above 3 Hz included."""
    from scipy.signal import welch

    from forceest.data import schema

    rows = []
    for robot in params.robots:
        test = schema.read_parquet(Path(root) / "data" / "prepared" / robot / "test.parquet")
        tau, rate = test.array(schema.TAU), test.rate_hz
        freqs, psd = welch(tau, fs=rate, nperseg=min(len(tau), int(10 * rate)), axis=0, detrend="constant")
        df = freqs[1] - freqs[0]
        for j in range(tau.shape[1]):
            row = {"robot": robot, "joint": j + 1}
            for lo, hi in BANDS_HZ:
                sel = (freqs >= lo) & (freqs < hi) if hi < rate / 2 else (freqs >= lo)
                row[f"rms_{lo:g}_{hi:g}_hz"] = float(np.sqrt(np.sum(psd[sel, j]) * df))
            rows.append(row)
    return pd.DataFrame(rows)
