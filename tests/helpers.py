"""Small synthetic recordings with known answers."""

from __future__ import annotations

import numpy as np
import pandas as pd

from forceest.data import schema as S


def synthetic(n: int = 4000, rate: float = 200.0, seed: int = 0, robot: str = "si", episodes: int = 1,
              fn=None) -> S.Recording:
    """Random smooth joint motion; τ = fn(q, qd) (default: a known nonlinear function)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    freqs = rng.uniform(0.1, 0.6, 6)
    phase = rng.uniform(0, 2 * np.pi, 6)
    q = 0.5 * np.sin(2 * np.pi * freqs * t[:, None] + phase)
    q[:, 2] = 0.12 + 0.05 * np.sin(2 * np.pi * freqs[2] * t + phase[2])
    qd = np.gradient(q, 1 / rate, axis=0)
    if fn is None:
        def fn(q, qd):
            tau = np.zeros_like(q)
            tau[:, 0] = 2.0 * np.sin(q[:, 1]) + 0.5 * qd[:, 0]
            tau[:, 1] = 1.5 * np.cos(q[:, 0]) - 0.3 * qd[:, 1]
            tau[:, 2] = 3.0 * q[:, 2] + 0.1 * np.tanh(10 * qd[:, 2])
            tau[:, 3:] = 0.05 * q[:, 3:]
            return tau
    tau = fn(q, qd)
    data = {"t": t, "episode": np.repeat(np.arange(episodes), int(np.ceil(n / episodes)))[:n]}
    for group, arr in ((S.Q, q), (S.QD, qd), (S.TAU, tau)):
        data.update({c: arr[:, i] for i, c in enumerate(group)})
    meta = {"robot": robot, "source": "sim", "rate_hz": rate, "kind": "synthetic"}
    return S.validate(S.Recording(pd.DataFrame(data), meta))
