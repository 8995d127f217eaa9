"""Online force estimation: one sample in, one force out, LSTM state kept between calls.

The six per-joint LSTM cells and heads are stacked into batched NumPy matrices, so a step
is a handful of small matmuls (no torch call overhead, no re-run of a window). It matches
the batch path (:meth:`LSTMEstimator.predict_torque` + :func:`forces.tip_forces`) to 1e-5.
Feed samples at the model's rate, after the same causal low-pass as the training data
(:func:`forceest.data.preprocess.resample`).
"""

from __future__ import annotations

import numpy as np

from forceest.estimators.lstm import LSTMEstimator
from forceest.filters import StreamingSMA
from forceest.forces import wrench_from_residual


class ForceEstimator:
    """``step(q, qd, tau, J=None) → F`` [N], base frame; optional causal SMA post-filter."""

    def __init__(self, lstm: LSTMEstimator, robot=None, sma_k: int | None = None,
                 damping: float = 1e-4, cond_threshold: float = 1e3):
        if not lstm.nets:
            raise ValueError("lstm: a fitted or loaded LSTMEstimator is required")
        self.robot, self.damping, self.cond_threshold = robot, damping, cond_threshold
        nets = lstm.nets
        lstm_mods = [n.lstm for n in nets]
        self.H = lstm_mods[0].hidden_size
        f64 = lambda t: t.detach().cpu().numpy().astype(np.float64)  # noqa: E731
        self.w_ih = np.stack([f64(m.weight_ih_l0) for m in lstm_mods])  # (6, 4H, 12)
        self.w_hh = np.stack([f64(m.weight_hh_l0) for m in lstm_mods])  # (6, 4H, H)
        self.b = np.stack([f64(m.bias_ih_l0) + f64(m.bias_hh_l0) for m in lstm_mods])  # (6, 4H)
        self.w1 = np.stack([f64(n.head[0].weight) for n in nets])  # (6, head, H)
        self.b1 = np.stack([f64(n.head[0].bias) for n in nets])
        self.w2 = np.stack([f64(n.head[2].weight)[0] for n in nets])  # (6, head)
        self.b2 = np.array([f64(n.head[2].bias)[0] for n in nets])
        self.mean = np.stack([f64(n.x_mean) for n in nets])  # (6, 12)
        self.std = np.stack([f64(n.x_std) for n in nets])
        self.scale = np.array([float(n.max_torque) for n in nets])
        self.sma = StreamingSMA(sma_k, 3) if sma_k else None
        self.reset()

    def reset(self) -> None:
        """Zero LSTM state (start of an episode)."""
        self.h = np.zeros((6, self.H))
        self.c = np.zeros((6, self.H))
        if self.sma is not None:
            self.sma = StreamingSMA(self.sma.k, 3)

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Advance the six LSTMs by one sample; return τ̂ (6,)."""
        x = np.concatenate([q, qd])
        z = (x[None, :] - self.mean) / self.std  # (6, 12)
        gates = np.einsum("jgi,ji->jg", self.w_ih, z) + np.einsum("jgh,jh->jg", self.w_hh, self.h) + self.b
        H = self.H
        i = 1.0 / (1.0 + np.exp(-gates[:, :H]))
        f = 1.0 / (1.0 + np.exp(-gates[:, H:2 * H]))
        g = np.tanh(gates[:, 2 * H:3 * H])
        o = 1.0 / (1.0 + np.exp(-gates[:, 3 * H:]))
        self.c = f * self.c + i * g
        self.h = o * np.tanh(self.c)
        hidden = np.maximum(np.einsum("jkh,jh->jk", self.w1, self.h) + self.b1, 0.0)
        return np.tanh(np.einsum("jk,jk->j", self.w2, hidden) + self.b2) * self.scale

    def step(self, q, qd, tau, jacobian: np.ndarray | None = None) -> np.ndarray:
        """Force of the tip on the environment [N], base frame, for one sample."""
        q, qd, tau = (np.asarray(v, dtype=float) for v in (q, qd, tau))
        tau_hat = self.torque(q, qd)
        if jacobian is None:
            if self.robot is None:
                raise ValueError("jacobian: pass J or construct ForceEstimator with a robot model")
            jacobian = self.robot.spatial_jacobian(q)
        jac = np.asarray(jacobian, dtype=float).reshape(1, 6, 6)
        force = wrench_from_residual((tau - tau_hat)[None], jac, self.damping, self.cond_threshold)[0, :3]
        return self.sma.step(force) if self.sma is not None else force
