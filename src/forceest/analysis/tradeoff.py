"""The post-filter's accuracy–latency trade-off (beyond the paper): which causal filter beats the k = 30 SMA.

Four causal filter families run on the unfiltered force estimates of the contact set, per episode, each
over a grid of its one or two knobs:

- ``sma``: the paper's simple moving average, k = 1 … ``k_max`` samples;
- ``ema``: exponential moving average y += α (x − y), α = 1 / (1 + d) for a DC group delay of d samples;
- ``one_euro``: the one-euro filter (Casiez et al. 2012): an EMA whose cut-off rises with the speed of the
  signal, f_c = min_cutoff + β·|ẋ| (ẋ itself low-passed at 1 Hz; β in Hz per N/s), so it lags less when
  the force moves;
- ``kalman``: a steady-state Kalman filter on each force axis with a local-linear-trend model (force and
  its rate, the rate driven by white noise — a white force acceleration — of variance q per sample,
  measurement noise r = 1): it follows ramps without the EMA's lag; the ratio q / r is its knob.

For every filter: the RMSE against the F/T sensor (per axis and the mean of the three, the paper's "Ave")
and two latencies:

- ``latency_ms``, **measured the same way for all four**: the filter is run on the F/T force itself and
  the lag (parabolic peak) that maximises the cross-correlation of its output with its input is taken. On
  this clean signal no estimator noise pulls the peak toward zero (as it would on the noisy estimate, where
  the white noise's own lag-0 term dominates), and no estimator error that correlates with the motion
  shifts it (the estimates' cross-correlation with the sensor peaks 250–300 ms *ahead* of it for that
  reason); for a filter whose delay depends on frequency (EMA, one-euro, Kalman) it is the delay at the
  frequencies and speeds the contact force has;
- ``group_delay_ms``, the DC group delay (the centroid of the impulse response; (k − 1)/2 samples for the
  SMA). For the non-linear one-euro filter, that of the EMA at its ``min_cutoff``: an upper bound, since
  its cut-off only rises above it.

A filter is on the Pareto front (by ``latency_ms``) when no other filter of the same robot and method has
both lower RMSE and lower latency. It **dominates the paper's SMA k = 30** when its RMSE is lower and
neither latency is larger — a verdict that holds under both definitions.

What the study says per robot and method (which filter dominates it, with the lowest RMSE) is a reading,
computed by the ``report`` stage: :func:`forceest.report.readings.filters_reading`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from forceest.core.filters import sma
from forceest.core.metrics import AXES, rmse
from forceest.data.schema import episode_segments

FAMILIES = ("sma", "ema", "one_euro", "kalman")
MAX_LAG = 200  #: longest lag searched for the latency [samples] (1 s at 200 Hz)


def _lti(x: np.ndarray, b: np.ndarray, a: np.ndarray, episodes: np.ndarray) -> np.ndarray:
    """A causal IIR filter per episode, started at the episode's first sample (no start-up transient)."""
    from scipy.signal import lfilter_zi

    out = np.empty_like(x)
    zi = lfilter_zi(b, a)
    for seg in episode_segments(episodes):
        xs = x[seg]
        out[seg] = lfilter(b, a, xs, axis=0, zi=zi[:, None] * xs[0][None, :])[0]
    return out


def ema_coeffs(delay: float) -> tuple[np.ndarray, np.ndarray]:
    alpha = 1.0 / (1.0 + delay)
    return np.array([alpha]), np.array([1.0, alpha - 1.0])


def kalman_coeffs(ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Transfer function of the steady-state local-linear-trend Kalman filter (dt = 1 sample, r = 1)."""
    from scipy.linalg import solve_discrete_are

    F = np.array([[1.0, 1.0], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    Q = ratio * np.array([[1 / 3, 1 / 2], [1 / 2, 1.0]])  # white jerk, integrated over one sample
    P = solve_discrete_are(F.T, H.T, Q, np.array([[1.0]]))  # prior covariance
    K = P @ H.T / (H @ P @ H.T + 1.0)  # (2, 1)
    # posterior x_k = A x_{k-1} + K z_k with A = (I − K H) F; output y = H x
    A = (np.eye(2) - K @ H) @ F
    from scipy.signal import ss2tf

    b, a = ss2tf(A, K, H @ A, H @ K)  # state ξ_k = x_{k-1}: ξ_{k+1} = A ξ_k + K z_k, y_k = H A ξ_k + H K z_k
    return np.asarray(b).ravel(), np.asarray(a).ravel()


def group_delay(b: np.ndarray, a: np.ndarray, n: int = 5000) -> float:
    """DC group delay [samples]: the centroid of the impulse response."""
    h = lfilter(b, a, np.r_[1.0, np.zeros(n - 1)])
    return float(np.sum(np.arange(n) * h) / np.sum(h))


def one_euro(x: np.ndarray, episodes: np.ndarray, rate_hz: float, min_cutoff, beta,
             d_cutoff: float = 1.0) -> np.ndarray:
    """The one-euro filter (Casiez et al. 2012) on (n, 3) forces, per episode, for S settings at once:
    ``min_cutoff`` [Hz] and ``beta`` [s/N] broadcast to (S,); returns (S, n, 3)."""
    te = 1.0 / rate_hz
    fc0 = np.atleast_1d(np.asarray(min_cutoff, dtype=float))[:, None]
    b = np.atleast_1d(np.asarray(beta, dtype=float))[:, None]
    fc0, b = np.broadcast_arrays(fc0, b)

    def alpha(fc):
        return 1.0 / (1.0 + 1.0 / (2.0 * np.pi * fc * te))

    a_d = alpha(d_cutoff)
    out = np.empty((len(fc0), *x.shape))
    for seg in episode_segments(episodes):
        xs = x[seg]
        y = np.repeat(xs[0][None, :], len(fc0), axis=0)
        dx = np.zeros(x.shape[1])  # the derivative does not depend on the setting
        out[:, seg[0]] = y
        for i in range(1, len(seg)):
            dx = dx + a_d * ((xs[i] - xs[i - 1]) / te - dx)
            y = y + alpha(fc0 + b * np.abs(dx)) * (xs[i] - y)
            out[:, seg[i]] = y
    return out


def latency(filtered: np.ndarray, raw: np.ndarray, max_lag: int = MAX_LAG) -> float:
    """Lag [samples] of ``filtered`` behind ``raw``: the peak of their cross-correlation summed over axes
    (each lag averaged over its overlapping pairs), refined by a parabola."""
    f = filtered - filtered.mean(axis=0)
    r = raw - raw.mean(axis=0)
    n = len(f)
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spec = np.fft.rfft(f, size, axis=0) * np.conj(np.fft.rfft(r, size, axis=0))
    c = np.fft.irfft(spec, size, axis=0)[: max_lag + 1].sum(axis=1)  # c[lag] = Σ f[t] r[t − lag]
    c = c / (n - np.arange(max_lag + 1))  # per overlapping pair: no bias toward short lags
    i = int(np.argmax(c))
    if 0 < i < max_lag:  # parabolic refinement of the peak
        den = c[i - 1] - 2 * c[i] + c[i + 1]
        return float(i + (0.5 * (c[i - 1] - c[i + 1]) / den if den != 0 else 0.0))
    return float(i)


def euro_delay(knobs: dict, rate_hz: float) -> float:
    """The one-euro filter's delay bound [samples]: the DC delay of the EMA at its ``min_cutoff``."""
    alpha = 1.0 / (1.0 + rate_hz / (2.0 * np.pi * knobs["min_cutoff"]))
    return (1.0 - alpha) / alpha


def grid(k_max: int) -> list[tuple[str, str, dict]]:
    """Every (family, setting label, knobs) of the study."""
    out = [("sma", f"k={k}", {"k": k}) for k in range(1, k_max + 1)]
    delays = sorted({(k - 1) / 2 for k in range(2, k_max + 1, 2)} | {0.5, 1.0})
    out += [("ema", f"d={d:g}", {"delay": d}) for d in delays]
    out += [("one_euro", f"fc={fc:g},beta={b:g}", {"min_cutoff": fc, "beta": b})
            for fc in (0.5, 1.0, 2.0, 4.0, 8.0) for b in (0.0, 0.003, 0.01, 0.03, 0.1)]
    out += [("kalman", f"q/r={r:.0e}", {"ratio": r}) for r in np.logspace(-9, -1, 17)]
    return out


def apply(family: str, knobs: dict, x: np.ndarray, episodes: np.ndarray, rate_hz: float) -> tuple[np.ndarray, float]:
    """(filtered forces, DC group delay in samples or NaN for the non-linear one-euro)."""
    if family == "sma":
        return sma(x, knobs["k"], episodes), (knobs["k"] - 1) / 2.0
    if family == "ema":
        b, a = ema_coeffs(knobs["delay"])
        return _lti(x, b, a, episodes), group_delay(b, a)
    if family == "kalman":
        b, a = kalman_coeffs(knobs["ratio"])
        return _lti(x, b, a, episodes), group_delay(b, a)
    if family == "one_euro":
        return one_euro(x, episodes, rate_hz, knobs["min_cutoff"], knobs["beta"])[0], euro_delay(knobs, rate_hz)
    raise ValueError(f"tradeoff: unknown filter family {family!r}; expected one of {FAMILIES}")


def best_baseline(frame: pd.DataFrame, baselines: tuple[str, ...]) -> str:
    """The baseline with the lowest unfiltered Ave RMSE against the sensor on this frame."""
    truth = frame[[f"truth_{a}" for a in AXES]].to_numpy()
    return min(baselines, key=lambda m: float(np.mean(rmse(frame[[f"{m}_{a}" for a in AXES]].to_numpy(), truth))))


#: the study's columns (a robot without an F/T sensor has no rows)
COLUMNS = ["robot", "method", "role", "family", "setting", "latency_ms", "group_delay_ms", "rmse_Fx", "rmse_Fy",
           "rmse_Fz", "rmse_ave", "pareto", "dominates_sma30"]


def study(frames: dict[str, tuple[pd.DataFrame, dict]], k_max: int, baselines: tuple[str, ...],
          reference_k: int = 30) -> pd.DataFrame:
    """One row per (robot, method, filter): RMSE, latency, Pareto membership, dominance over SMA k = 30."""
    rows = []
    for robot, (frame, meta) in frames.items():
        rate = float(meta["rate_hz"])
        episodes = frame["episode"].to_numpy()
        truth = frame[[f"truth_{a}" for a in AXES]].to_numpy()
        best = best_baseline(frame, baselines)
        for method, role in (("lstm", "NN"), (best, "best baseline")):
            raw = frame[[f"{method}_{a}" for a in AXES]].to_numpy()
            settings = grid(k_max)
            euro = [kn for fam, _, kn in settings if fam == "one_euro"]  # all one-euro settings in one pass
            cut, beta = [kn["min_cutoff"] for kn in euro], [kn["beta"] for kn in euro]
            euro_out = one_euro(raw, episodes, rate, cut, beta)
            euro_truth = one_euro(truth, episodes, rate, cut, beta)  # the same filters on the sensor force
            for family, setting, knobs in settings:
                if family == "one_euro":
                    i = euro.index(knobs)
                    y, y_truth, gd = euro_out[i], euro_truth[i], euro_delay(knobs, rate)
                else:
                    y, gd = apply(family, knobs, raw, episodes, rate)
                    y_truth = apply(family, knobs, truth, episodes, rate)[0]
                err = rmse(y, truth)
                rows.append({"robot": robot, "method": method, "role": role, "family": family, "setting": setting,
                             "latency_ms": 1000.0 * latency(y_truth, truth) / rate,
                             "group_delay_ms": round(1000.0 * gd / rate, 9) + 0.0,  # the Kalman's ±1e-11: 0
                             **{f"rmse_{a}": float(e) for a, e in zip(AXES, err, strict=True)},
                             "rmse_ave": float(np.mean(err))})
    df = pd.DataFrame(rows, columns=COLUMNS[:-2])
    df["pareto"] = False
    df["dominates_sma30"] = False
    for _, g in df.groupby(["robot", "method"], sort=False):
        lat, err = g["latency_ms"].to_numpy(), g["rmse_ave"].to_numpy()
        dominated = ((lat[None, :] <= lat[:, None]) & (err[None, :] <= err[:, None])
                     & ((lat[None, :] < lat[:, None]) | (err[None, :] < err[:, None]))).any(axis=1)
        df.loc[g.index, "pareto"] = ~dominated
        ref = g[(g["family"] == "sma") & (g["setting"] == f"k={reference_k}")]
        if len(ref):
            r_lat, r_gd, r_err = (float(ref[c].iloc[0]) for c in ("latency_ms", "group_delay_ms", "rmse_ave"))
            gd = g["group_delay_ms"].to_numpy()
            # lower RMSE, and no more latency by either definition (a 1e-9 ms tolerance for the equal DC delays)
            dom = (err < r_err) & (lat <= r_lat) & (gd <= r_gd + 1e-9)
            df.loc[g.index, "dominates_sma30"] = dom
    return df

