"""Causal post-filters and the latency they add."""

from __future__ import annotations

import numpy as np

from forceest.base import ranges
from forceest.data.schema import episode_segments


def sma(x: np.ndarray, k: int = 30, episodes: np.ndarray | None = None) -> np.ndarray:
    """Causal simple moving average over the last ``k`` samples (the sample itself included).

    Never reaches across an episode boundary; the first k−1 samples of an episode average
    what is available. Works along axis 0 of (n,) or (n, m) arrays.
    """
    k = ranges.check("filter.k", k)
    x = np.asarray(x, dtype=float)
    eps = np.zeros(len(x), dtype=np.int64) if episodes is None else np.asarray(episodes)
    out = np.empty_like(x)
    for seg in episode_segments(eps):
        xs = x[seg]
        c = np.cumsum(xs, axis=0)
        c = np.concatenate([np.zeros((1,) + xs.shape[1:]), c])
        n = np.arange(1, len(xs) + 1)
        lo = np.maximum(n - k, 0)
        counts = (n - lo).reshape((-1,) + (1,) * (xs.ndim - 1))
        out[seg] = (c[n] - c[lo]) / counts
    return out


def sma_delay(k: int, rate_hz: float) -> float:
    """Group delay of a k-sample SMA [s]: (k − 1) / 2 samples (72.5 ms for k = 30 at 200 Hz;
    the paper quotes ~75 ms, i.e. k / 2 samples)."""
    return (k - 1) / 2.0 / rate_hz


class StreamingSMA:
    """The same filter one sample at a time (a ring buffer); matches :func:`sma`."""

    def __init__(self, k: int, dim: int):
        k = ranges.check("filter.k", k)
        self.k, self.buf, self.n, self.sum = k, np.zeros((k, dim)), 0, np.zeros(dim)

    def step(self, x: np.ndarray) -> np.ndarray:
        i = self.n % self.k
        self.sum += x - self.buf[i]
        self.buf[i] = x
        self.n += 1
        return self.sum / min(self.n, self.k)
