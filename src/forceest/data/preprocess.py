"""Preprocessing: causal anti-aliased resampling, contiguous splits, per-joint torque scale.

Resampling runs a causal low-pass (4th-order Butterworth at 0.4 × the new rate, applied
forward only, per episode) on every continuous stream, then interpolates onto the new clock.
Nothing after a sample influences it, so the streaming estimator sees the same inputs.
All streams pass through the same filter, so they stay synchronised with one another.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import butter, sosfilt, sosfilt_zi

from forceest.data import schema as S

#: columns that are sampled, not filtered: ids, and the Jacobian (a function of q)
_NOT_FILTERED = {"t", "episode", *S.JAC}


def resample(rec: S.Recording, rate_hz: float) -> S.Recording:
    """Down-sample ``rec`` to ``rate_hz`` with a causal anti-alias filter, per episode."""
    src = rec.rate_hz
    if rate_hz > src + 1e-9:
        raise S.RecordingError(None, "rate_hz", f"a target rate ≤ the recording's {src:g} Hz "
                               f"(got {rate_hz:g})")
    if abs(rate_hz - src) < 1e-9:
        return S.Recording(rec.frame.copy(), dict(rec.meta))
    sos = butter(4, 0.4 * rate_hz, fs=src, output="sos")
    cols = [c for c in rec.frame.columns if c not in _NOT_FILTERED]
    parts = []
    for ep, g in rec.frame.groupby("episode", sort=False):
        t = g["t"].to_numpy()
        x = g[cols].to_numpy(dtype=float)
        if len(cols):
            zi = sosfilt_zi(sos)[:, :, None] * x[0][None, None, :]  # start at rest on x[0]
            x, _ = sosfilt(sos, x, axis=0, zi=zi)
        t_new = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1) / rate_hz
        out = {"t": t_new, "episode": np.full(len(t_new), ep)}
        for j, c in enumerate(cols):
            out[c] = np.interp(t_new, t, x[:, j])
        for c in S.JAC:
            if c in g.columns:
                out[c] = g[c].to_numpy()[np.clip(np.searchsorted(t, t_new, side="right") - 1, 0,
                                                 len(t) - 1)]
        parts.append(pd.DataFrame(out)[list(rec.frame.columns)])
    meta = dict(rec.meta, rate_hz=float(rate_hz), resampled_from_hz=src)
    return S.validate(S.Recording(pd.concat(parts, ignore_index=True), meta))


@dataclass(frozen=True)
class Splits:
    """Contiguous train / validation / test parts of one free-space recording."""

    train: S.Recording
    val: S.Recording
    test: S.Recording


def split(rec: S.Recording, fractions=(0.8, 0.1, 0.1), window: int = 1000) -> Splits:
    """Cut the recording in time order into three contiguous blocks.

    Cut points are rounded to whole ``window``s from the start of their episode, so the
    non-overlapping training windows never straddle two splits.
    """
    f = rec.frame
    n = len(f)
    if n < 3 * window:
        raise S.RecordingError(None, "t", f"at least 3 × window = {3 * window} samples to split "
                               f"80/10/10 (got {n}); record longer or lower data.window")
    starts = f.groupby("episode", sort=False).cumcount().to_numpy()  # index within episode
    cuts = []
    for frac in np.cumsum(fractions)[:-1]:
        i = int(round(frac * n))
        # move to the nearest window boundary of its episode
        back = starts[i] % window
        i = i - back if back < window / 2 or i - back + window > n else i - back + window
        cuts.append(int(np.clip(i, 1, n - 1)))
    a, b = cuts
    parts = [f.iloc[:a], f.iloc[a:b], f.iloc[b:]]
    names = ("train", "val", "test")
    recs = [S.Recording(p.reset_index(drop=True), dict(rec.meta, split=nm))
            for p, nm in zip(parts, names, strict=True)]
    return Splits(*recs)


def max_torque(train: S.Recording, margin: float = 1.2) -> np.ndarray:
    """Per-joint Tanh scale: ``margin`` × the largest |τ| seen in the training data."""
    return margin * np.abs(train.array(S.TAU)).max(axis=0)


def windows(rec: S.Recording, window: int) -> tuple[np.ndarray, np.ndarray]:
    """Non-overlapping windows within episodes: inputs (N, W, 12) = (q, q̇), targets (N, W, 6)."""
    xs, ys = [], []
    for _, g in rec.frame.groupby("episode", sort=False):
        x = g[S.Q + S.QD].to_numpy(dtype=np.float32)
        y = g[S.TAU].to_numpy(dtype=np.float32)
        n = len(g) // window
        if n:
            xs.append(x[: n * window].reshape(n, window, 12))
            ys.append(y[: n * window].reshape(n, window, 6))
    if not xs:
        raise S.RecordingError(None, "t", f"episodes of at least one window ({window} samples)")
    return np.concatenate(xs), np.concatenate(ys)
