"""Transient and PID-homing analyses (paper, claims 5 and 6), from recordings.

Both work on any recording with ``t``, ``tau1`` (and ``tau_cmd1``/``q1``), simulated or real.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from forceest.data.schema import Recording


@dataclass(frozen=True)
class TransientResult:
    """Response of the measured effort of one joint to a torque step."""

    hold_torque: float  #: mean measured effort before the step [N·m]
    step: float  #: size of the commanded step [N·m]
    amplitude: float  #: fitted amplitude of the measured response [N·m] (≈ step if it is reached)
    time_constant: float  #: fitted first-order time constant [s]
    t95: float  #: time from the step to 95 % of the fitted amplitude, read off the recording's samples [s]
    t95_samples: float  #: first sample at or past 95 % of the fitted amplitude (noisy) [s]
    noise_std: float  #: std of the trial-averaged effort before the step [N·m]

    def as_dict(self) -> dict:
        return asdict(self)


def mean_trial(rec: Recording, column: str) -> tuple[np.ndarray, np.ndarray]:
    """Time since the start of each episode (trial) and the column averaged over trials."""
    f = rec.frame
    rel = f["t"] - f.groupby("episode")["t"].transform("first")
    g = pd.DataFrame({"rel": np.round(rel.to_numpy(), 6), "v": f[column].to_numpy()}).groupby("rel")["v"]
    mean = g.mean()
    return mean.index.to_numpy(), mean.to_numpy()


def transient_response(rec: Recording, joint: int = 1) -> TransientResult:
    """Average the trials, then fit τ(t) = τ0 + A·(1 − exp(−(t − t_s)/T)) to the measured effort after the step.

    Both A and T are fitted (A in closed form for each T on a grid), so the fit shows whether the
    response reaches the commanded step rather than assuming it does. The time to steady state (``t95``, what
    claim 5, the calibration and the figure all read) is where the trial mean first crosses 95 % of A, linearly
    interpolated between the recording's samples: at the paper's 100 Hz a response faster than one sample reads
    ≈ 9.5 ms (the paper's "within ~10 ms" is that resolution), not the fit's 3 T, which samples cannot resolve
    below their period (any T under a few ms fits them alike, so 3 T read 0.5 ms on one seed, 17 ms on others).
    """
    t, tau = mean_trial(rec, f"tau{joint}")
    t_step = float(rec.meta.get("step_time", 0.03))
    step = float(rec.meta.get("step", 0.1))
    before, after = t < t_step - 1e-9, t >= t_step - 1e-9
    tau0 = float(tau[before].mean())
    noise = float(tau[before].std()) if before.sum() > 1 else 0.0
    ta, ya = t[after] - t_step, tau[after] - tau0
    grid = np.geomspace(1e-4, 0.2, 400)
    best = (np.inf, step, grid[0])
    for T in grid:
        basis = 1 - np.exp(-ta / T)
        amp = float(basis @ ya / (basis @ basis))
        sse = float(np.sum((ya - amp * basis) ** 2))
        if sse < best[0]:
            best = (sse, amp, float(T))
    _, amp, T = best
    reached = np.flatnonzero(ya >= 0.95 * amp)
    first = float(ta[reached[0]]) if len(reached) else float("nan")
    return TransientResult(tau0, step, amp, T, _crossing(ta, ya, 0.95 * amp, reached), first, noise)


def _crossing(ta: np.ndarray, ya: np.ndarray, level: float, reached: np.ndarray) -> float:
    """Time at which ``ya`` first reaches ``level``, linear between the sample before and the first at or past it."""
    if not len(reached):
        return float("nan")
    k = int(reached[0])
    if k == 0:
        return float(ta[0])
    return float(ta[k - 1] + (ta[k] - ta[k - 1]) * (level - ya[k - 1]) / (ya[k] - ya[k - 1]))


@dataclass(frozen=True)
class HomingResult:
    """Response of the measured effort to a homing (position) command of one joint."""

    initial_torque: float  #: mean effort before the command [N·m]
    final_torque: float  #: mean effort over the last 10 % of the record [N·m]
    overshoot: float  #: largest |τ − final| after the command [N·m]
    excursion: float  #: max − min of the effort after the command [N·m]
    settle_time: float  #: time from the command until τ (3-sample mean) stays within the band [s]
    band: float  #: settling band: max(10 % of the overshoot, 3 × pre-command noise std) [N·m]

    def as_dict(self) -> dict:
        return asdict(self)


def homing_response(rec: Recording, joint: int = 1) -> HomingResult:
    """Overshoot and settling of the measured effort after the homing command."""
    t = rec.frame["t"].to_numpy()
    tau = rec.frame[f"tau{joint}"].to_numpy()
    t_cmd = float(rec.meta.get("command_time", 0.1))
    before, after = t < t_cmd - 1e-9, t >= t_cmd - 1e-9
    n_end = max(3, int(0.1 * len(t)))
    final = float(tau[-n_end:].mean())
    dev = np.abs(tau[after] - final)
    overshoot = float(dev.max())
    noise = float(tau[before].std()) if before.sum() > 1 else 0.0
    band = max(0.1 * overshoot, 3 * noise)
    # settling is judged on a 3-sample running mean, so one noisy sample does not restart it
    smooth = np.abs(np.convolve(tau[after] - final, np.ones(3) / 3, mode="same"))
    outside = np.flatnonzero(smooth > band)
    ta = t[after] - t_cmd
    settle = float(ta[outside[-1] + 1]) if len(outside) and outside[-1] + 1 < len(ta) else (
        0.0 if not len(outside) else float(ta[-1]))
    return HomingResult(float(tau[before].mean()), final, overshoot,
                        float(tau[after].max() - tau[after].min()), settle, band)
