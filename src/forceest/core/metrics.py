"""Error metrics in the shape of the paper's Table II."""

from __future__ import annotations

import numpy as np

from forceest.base.names import AXES


def rmse(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Per-axis root-mean-square error (n, 3) → (3,) [N]."""
    d = np.asarray(estimate, dtype=float) - np.asarray(truth, dtype=float)
    return np.sqrt(np.mean(d**2, axis=0))


def force_range(truth: np.ndarray) -> np.ndarray:
    """Per-axis range (max − min) of the ground-truth force [N]."""
    truth = np.asarray(truth, dtype=float)
    return truth.max(axis=0) - truth.min(axis=0)


def pct_of_range(err: np.ndarray, rng: np.ndarray) -> np.ndarray:
    """RMSE as a percentage of the range."""
    return 100.0 * np.asarray(err) / np.asarray(rng)


def block_starts(n: int, block: int = 200, n_boot: int = 500, seed: int = 0) -> np.ndarray:
    """Start indices (n_boot, ceil(n/block)) of a circular moving-block bootstrap of ``n`` samples.

    Blocks wrap around the end, so every sample is drawn equally often (no edge effect). Shared
    by every method of one recording, so the replicates are paired: a difference or
    ratio of two methods' RMSE is bootstrapped on the same resampled time blocks.
    """
    block = max(1, min(block, n))
    rng = np.random.default_rng(seed)
    return rng.integers(0, n, size=(n_boot, int(np.ceil(n / block))))


def bootstrap_mean_square(d2: np.ndarray, starts: np.ndarray, block: int = 200) -> np.ndarray:
    """Mean of ``d2`` (n, k) over each replicate of :func:`block_starts`: (n_boot, k)."""
    d2 = np.asarray(d2, dtype=float).reshape(len(d2), -1)
    block = max(1, min(block, len(d2)))
    d2 = np.concatenate([d2, d2[:block]])  # circular: a block may wrap past the end
    c = np.concatenate([np.zeros((1, d2.shape[1])), np.cumsum(d2, axis=0)])
    sums = (c[starts + block] - c[starts]).sum(axis=1)
    return sums / (starts.shape[1] * block)


def interval(samples: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Percentile interval of bootstrap replicates."""
    a = (1 - level) / 2
    lo, hi = np.quantile(np.asarray(samples, dtype=float), [a, 1 - a])
    return float(lo), float(hi)


def has_sensor(frame) -> bool:
    """Whether the estimates carry the F/T sensor's force (truth_Fx..Fz)."""
    return all(f"truth_{a}" in frame.columns for a in AXES)


def xyz(frame, prefix: str) -> np.ndarray:
    """The (n, 3) force columns ``{prefix}_F{x,y,z}`` of a forces frame [N]."""
    return frame[[f"{prefix}_{a}" for a in AXES]].to_numpy()


def column_rmse(frame, col: str) -> np.ndarray:
    """Per-axis RMSE [N] of the force columns ``{col}_F{x,y,z}`` against the F/T sensor (``truth_F…``)."""
    return rmse(xyz(frame, col), xyz(frame, "truth"))


def torque_rmse(tau_hat: np.ndarray, tau: np.ndarray) -> list[float]:
    """Per-joint RMSE of an estimated torque against the measured effort [N·m; N for joint 3]."""
    err = np.asarray(tau_hat, dtype=float) - np.asarray(tau, dtype=float)
    return np.sqrt(np.mean(err ** 2, axis=0)).tolist()
