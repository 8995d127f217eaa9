"""Online force estimation: one sample in, one force out, LSTM state kept between calls.

The six per-joint LSTM cells and heads are stacked into batched NumPy matrices, so a step
is a handful of small matmuls (no torch call overhead, no re-run of a window). It matches
the batch path (:meth:`LSTMEstimator.predict_torque` + :func:`forces.tip_forces`) to 1e-5.
Feed samples at the model's rate, after the same causal low-pass as the training data
(:func:`forceest.data.preprocess.resample`).

What makes :class:`ForceEstimator` fast (``benchmarks/run.py`` times it against
:class:`ReferenceForceEstimator`, the first implementation, in the same process):

- the input z-scoring is folded into the input weights, and [x, h] goes through one stacked matmul
  per step for all six joints, in float32 (as the network was trained and the batch path runs);
- the three sigmoid gates are computed as 0.5 + 0.5·tanh(a/2) with their rows pre-halved, so one
  ``tanh`` serves all four gates;
- J⁻ᵀ is one 6×6 solve; the condition number (an SVD) that decides whether to damp is recomputed only
  when the Jacobian has moved enough that the decision could change (:meth:`ForceEstimator.needs_svd`).
"""

from __future__ import annotations

import numpy as np

from forceest.core.filters import StreamingSMA
from forceest.core.forces import wrench_from_residual
from forceest.estimators.lstm import LSTMEstimator


def _f64(t) -> np.ndarray:
    return t.detach().cpu().numpy().astype(np.float64)


class ForceEstimator:
    """``step(q, qd, tau, J=None) → F`` [N], base frame; optional causal SMA post-filter."""

    def __init__(self, lstm: LSTMEstimator, robot=None, sma_k: int | None = None,
                 damping: float = 1e-4, cond_threshold: float = 1e3):
        lstm.check_fitted()  # NotFittedError: a fitted or loaded LSTMEstimator is required
        self.robot, self.damping, self.cond_threshold = robot, float(damping), float(cond_threshold)
        nets = lstm.nets_
        mods = [n.lstm for n in nets]
        H = self.H = mods[0].hidden_size
        mean = np.stack([_f64(n.x_mean) for n in nets])  # (6, 12)
        std = np.stack([_f64(n.x_std) for n in nets])
        w_ih = np.stack([_f64(m.weight_ih_l0) for m in mods])  # (6, 4H, 12)
        w_hh = np.stack([_f64(m.weight_hh_l0) for m in mods])  # (6, 4H, H)
        b = np.stack([_f64(m.bias_ih_l0) + _f64(m.bias_hh_l0) for m in mods])  # (6, 4H)
        # W_ih·(x − m)/s = (W_ih/s)·x − W_ih·(m/s): the z-scoring folded into the weights and the bias
        b = b - np.einsum("jgi,ji->jg", w_ih, mean / std)
        w_ih = w_ih / std[:, None, :]
        # sigmoid(a) = 0.5 + 0.5·tanh(a/2): halve the i, f, o rows (PyTorch's gate order i, f, g, o)
        half = np.ones(4 * H)
        half[:2 * H] = half[3 * H:] = 0.5
        # float32, as the network was trained and as the batch path runs it: half the bytes per step of
        # float64, and the weights (≈1.7 MB at H = 128) stream through the cache about 4× faster
        f32 = np.float32
        W = np.concatenate([w_ih, w_hh], axis=2) * half[None, :, None]  # (6, 4H, 12+H)
        self.Wt = np.ascontiguousarray(W.transpose(0, 2, 1), dtype=f32)  # (6, 12+H, 4H): row vector × matrix
        self.b = (b * half).astype(f32)
        self.w1t = np.ascontiguousarray(np.stack([_f64(n.head[0].weight) for n in nets]).transpose(0, 2, 1),
                                        dtype=f32)  # (6, H, head)
        self.b1 = np.stack([_f64(n.head[0].bias) for n in nets]).astype(f32)
        self.w2 = np.stack([_f64(n.head[2].weight)[0] for n in nets]).astype(f32)  # (6, head)
        self.b2 = np.array([_f64(n.head[2].bias)[0] for n in nets], dtype=f32)
        self.scale = np.array([float(n.max_torque) for n in nets])
        self.sma = StreamingSMA(sma_k, 3) if sma_k else None
        self.svd_count = 0  #: SVDs computed so far (the benchmark and tests read it)
        self.reset()

    def reset(self) -> None:
        """Zero LSTM state (start of an episode)."""
        self.xh = np.zeros((6, 1, 12 + self.H), dtype=np.float32)  # [x, h] of each joint's cell, a row
        self.c = np.zeros((6, self.H), dtype=np.float32)
        self._J0 = None
        if self.sma is not None:
            self.sma = StreamingSMA(self.sma.k, 3)

    @property
    def h(self) -> np.ndarray:
        return self.xh[:, 0, 12:].astype(np.float64)

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Advance the six LSTMs by one sample; return τ̂ (6,)."""
        H, xh = self.H, self.xh
        xh[:, 0, :6] = q
        xh[:, 0, 6:12] = qd
        t = np.tanh(np.matmul(xh, self.Wt)[:, 0] + self.b)  # (6, 4H): all four gates in one call
        i, f, o = 0.5 + 0.5 * t[:, :H], 0.5 + 0.5 * t[:, H:2 * H], 0.5 + 0.5 * t[:, 3 * H:]
        self.c = f * self.c + i * t[:, 2 * H:3 * H]
        xh[:, 0, 12:] = o * np.tanh(self.c)
        hidden = np.matmul(xh[:, :, 12:], self.w1t)[:, 0] + self.b1
        np.maximum(hidden, 0.0, out=hidden)
        return np.tanh((self.w2 * hidden).sum(axis=1) + self.b2).astype(np.float64) * self.scale

    def needs_svd(self, J: np.ndarray) -> bool:
        """Whether the damping decision (cond(J) > threshold) could differ from the last SVD's.

        With Δ = ‖J − J₀‖_F ≥ ‖J − J₀‖₂, Weyl's inequality bounds every singular value of J within Δ of
        J₀'s, so cond(J) ∈ [(σ₁ − Δ)/(σ₆ + Δ), (σ₁ + Δ)/(σ₆ − Δ)]. While that whole interval lies on the
        side of the threshold the last SVD found, the decision is the same and no SVD is needed.
        """
        if self._J0 is None:
            return True
        delta = float(np.sqrt(np.sum((J - self._J0) ** 2)))
        s1, s6 = self._sv
        if delta >= s6:
            return True
        if self._damp:
            return (s1 - delta) / (s6 + delta) <= self.cond_threshold
        return (s1 + delta) / (s6 - delta) > self.cond_threshold

    def wrench(self, residual: np.ndarray, J: np.ndarray) -> np.ndarray:
        """Solve Jᵀ w = r for one sample, damped where J is ill-conditioned (as :func:`wrench_from_residual`)."""
        if self.needs_svd(J):
            s = np.linalg.svd(J, compute_uv=False)
            self.svd_count += 1
            self._J0, self._sv = J.copy(), (float(s[0]), float(s[-1]))
            cond = s[0] / s[-1] if s[-1] > 0 else np.inf
            self._damp = not np.isfinite(cond) or cond > self.cond_threshold
        if not self._damp:
            return np.linalg.solve(J.T, residual)
        return J @ np.linalg.solve(J.T @ J + self.damping * np.eye(6), residual)

    def step(self, q, qd, tau, jacobian: np.ndarray | None = None) -> np.ndarray:
        """Force of the tip on the environment [N], base frame, for one sample."""
        tau_hat = self.torque(q, qd)
        if jacobian is None:
            if self.robot is None:
                raise ValueError("jacobian: pass J or construct ForceEstimator with a robot model")
            jacobian = self.robot.spatial_jacobian(np.asarray(q, dtype=float))
        J = np.asarray(jacobian, dtype=float).reshape(6, 6)
        force = self.wrench(np.asarray(tau, dtype=float) - tau_hat, J)[:3]
        return self.sma.step(force) if self.sma is not None else force


class ReferenceForceEstimator:
    """The first implementation of :class:`ForceEstimator` (einsum cells, an SVD every step), kept as the
    baseline the benchmark times the fast one against and the tests compare it with."""

    def __init__(self, lstm: LSTMEstimator, robot=None, sma_k: int | None = None,
                 damping: float = 1e-4, cond_threshold: float = 1e3):
        lstm.check_fitted()  # NotFittedError: a fitted or loaded LSTMEstimator is required
        self.robot, self.damping, self.cond_threshold = robot, damping, cond_threshold
        nets = lstm.nets_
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
