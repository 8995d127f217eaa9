"""One rule per value: the range, type, unit and reason of every bounded parameter, in one table.

The params checker (:mod:`forceest.base.config`), the command line (:mod:`forceest.app.cliargs`: ``--seed``, ``--k``,
``--epochs``, ``--rate``, ``--max-lag``, ``--known-force``) and the constructors (the estimators' keyword checks in
:mod:`forceest.estimators.base`, :func:`forceest.core.filters.sma`) all read :data:`RULES`, so a value means the same
wherever it is given: ``filter.k: 0`` in ``params.yaml``, ``--k 0`` and ``sma(x, k=0)`` are refused with the same
words. What a single value cannot say (a window that fits the recording, ``val_frac + test_frac``, a size list)
stays with the check that sees the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceest.base.names import DATA_SOURCES

#: the largest integer any parameter takes (a C int: torch, FAISS and NumPy's seeds take one)
MAX_INT = 2**31 - 1


@dataclass(frozen=True)
class Range:
    """``kind`` (int or float) between ``low`` and ``high`` (``None``: unbounded; ``open_*``: the bound excluded)."""

    kind: type
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    unit: str = ""
    why: str = ""

    def holds(self, value) -> bool:
        """Whether ``value`` is of this kind (a bool is not a number; a NumPy scalar is, an array is not) and within
        the bounds; a float finite."""
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if self.kind is int and not isinstance(value, int):
            return False
        if self.kind is float:
            try:
                value = float(value)  # an int of 400 digits has no float: refused, as an inf is
            except OverflowError:
                return False
            if not math.isfinite(value):
                return False
        lo = self.low
        hi = self.high if self.high is not None else (MAX_INT if self.kind is int else None)
        if lo is not None and (value <= lo if self.open_low else value < lo):
            return False
        return hi is None or (value < hi if self.open_high else value <= hi)

    def expected(self) -> str:
        """What is expected, in words: 'an integer in 1 .. 2048', 'a number in (0, 1)', 'a number > 0 s'."""
        noun = "an integer" if self.kind is int else "a number"
        unit = "" if not self.unit else f" ({self.unit})" if self.kind is int else f" {self.unit}"
        hi = self.high if self.high is not None else (MAX_INT if self.kind is int else None)  # a C int, said
        if self.low is not None and hi is not None:
            if self.kind is int:
                return f"{noun} in {self.low:g} .. {int(hi):,}{unit}"
            left, right = "(" if self.open_low else "[", ")" if self.open_high else "]"
            return f"{noun} in {left}{self.low:g}, {hi:g}{right}{unit}"
        if self.low is not None:
            return f"{noun} {'>' if self.open_low else '≥'} {self.low:g}{unit}"
        if hi is not None:
            return f"{noun} {'<' if self.open_high else '≤'} {hi:g}{unit}"
        return f"a finite {noun.split()[-1]}{unit}"


@dataclass(frozen=True)
class Choice:
    """One of a closed set of names."""

    names: tuple[str, ...]
    why: str = ""

    def holds(self, value) -> bool:
        return isinstance(value, str) and value in self.names

    def expected(self) -> str:
        return " or ".join(f"'{n}'" for n in self.names)


_S = "a duration below 1e5 s (about 200 GB of simulated data at 1 kHz)"
_POS = "a count of at least one"

RULES: dict[str, Range | Choice] = {
    "seed": Range(int, 0, MAX_INT, why="one seed for NumPy, torch and FAISS, which take a C int"),
    **{f"sim.{k}": Range(float, 0, 1e5, True, True, "s", _S)
       for k in ("freespace_s", "contact_s", "episode_s", "transient_s", "pid_step_s", "ablation_s")},
    "data.source": Choice(DATA_SOURCES, "simulate, or ingest the files data.freespace / data.contact list"),
    "data.rate_hz": Range(float, 0, 1000, True, False, "Hz", "the servo loop runs at 1 kHz: a rate above it is "
                          "up-sampling"),
    "data.val_frac": Range(float, 0, 0.5, True, True, why="a fraction of free space; training keeps the rest"),
    "data.test_frac": Range(float, 0, 0.5, True, True, why="a fraction of free space; training keeps the rest"),
    "data.window": Range(int, 1, 100_000, unit="samples", why="an LSTM training window (the paper: 1000; 100,000 "
                         "is 500 s at 200 Hz, and each batch holds batch × window samples of every joint)"),
    "lstm.hidden": Range(int, 1, 2048, why="above 2048 units six joints' nets and Adam's state pass 1.5 GB "
                         "(the paper: 128)"),
    "lstm.head": Range(int, 1, 4096, why="the width of the linear head (the paper: 64)"),
    "lstm.epochs": Range(int, 1, 10**6, why="training passes (the paper: 1000)"),
    "lstm.batch": Range(int, 1, unit="windows", why="capped by the data when fitted (the paper: 32,764)"),
    "lstm.lr": Range(float, 0, 1, True, True, why="Adam's step size"),
    "lstm.val_every": Range(int, 1, unit="epochs", why=_POS),
    "lstm.patience": Range(int, 1, unit="validations", why=_POS),
    "lstm.plateau_patience": Range(int, 0, unit="validations", why="0: reduce the rate at the first plateau"),
    "lstm.threads": Range(int, 1, 512, why="CPU threads for torch"),
    "lstm.precision": Choice(("fp32", "bf16"), "bf16 autocast needs AVX-512 BF16 or a GPU"),
    "baselines.bias_velocity_threshold": Range(float, 0, unit="rad/s; m/s", why="0 selects the noise rule"),
    "baselines.bias_noise_multiple": Range(float, 0, open_low=True, why="a multiple of the velocity noise's SD"),
    "baselines.vs_index": Choice(("flat", "ivf"), "exact or approximate search"),
    "baselines.vs_nlist": Range(int, 1, why="IVF cells"),
    "baselines.vs_nprobe": Range(int, 1, why="IVF cells searched"),
    "baselines.vs_k": Range(int, 1, why="neighbours averaged (also at most the table size, when fitted)"),
    "model_based.coulomb_velocity": Range(float, 0, open_low=True, unit="rad/s; m/s", why="tanh's velocity scale"),
    "model_based.accel_cutoff_hz": Range(float, 0, open_low=True, unit="Hz", why="a low-pass cut-off"),
    "model_based.hybrid_epochs": Range(int, 1, 10**6, why="training passes of the residual LSTM"),
    "model_based.rcond": Range(float, 0, open_low=True, why="least squares' singular-value cut-off"),
    "forces.damping": Range(float, 0, why="damped least squares' λ² (0: none)"),
    "forces.cond_threshold": Range(float, 1, why="a condition number"),
    "forces.frame": Choice(("sensor", "base"), "the frame forces are compared in"),
    "filter.k": Range(int, 1, unit="samples", why="a moving-average window (also at most the recording, when "
                      "filtered)"),
    # the command line's own values
    "simulate.duration": Range(float, 0, open_low=True, unit="s", why="checked against memory when simulated"),
    "recording.rate_hz": Range(float, 10, 10_000, unit="Hz", why="a recording's sampling rate (--rate, a lab entry's "
                               "rate_hz, or its time column's): a dVRK arm streams at 100 Hz .. a few kHz; outside "
                               "it the time is almost surely in another unit"),
    "evaluate.max_lag": Range(float, 0, 30, True, False, "s", "each shift searched costs a pass over the overlap"),
    "known_force": Range(float, -1000, 1000, unit="N", why="each of Fx, Fy, Fz of a known load (--known-force, "
                         "data.known_force): a load a PSM's tip bears (an ATI Gamma reads ±130 N in x, y and "
                         "±400 N in z)"),
}


def expected(key: str) -> str:
    """What ``key`` takes, in words."""
    return RULES[key].expected()


def holds(key: str, value) -> bool:
    """Whether ``value`` is allowed for ``key``."""
    return RULES[key].holds(value)


def check(key: str, value, name: str | None = None):
    """``value`` if :data:`RULES` allows it for ``key``, else ValueError naming ``name`` (default: the key)."""
    rule = RULES[key]
    if not rule.holds(value):
        raise ValueError(f"{name or key}: expected {rule.expected()}, got {value!r:.60}")
    if isinstance(rule, Range):
        return int(value) if rule.kind is int else float(value)
    return value
