"""One registry of the figures: id, the paper's number, what it shows, the files it reads, whether it is
always simulated. The pipeline's figure stages, ``dvc.yaml`` (checked by a test), the book's captions
and its reproduce boxes all read it; the plotting functions live in :mod:`forceest.report.figures`,
:mod:`forceest.report.beyond` and :mod:`forceest.studies.sensitivity.tables`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Figure:
    """One figure of the book (``results/figures/{id}.png|svg|csv``)."""

    id: str  #: stage name and file stem, e.g. ``fig3_filter``
    paper: str | None  #: its number in the paper; None: ours, the paper has no counterpart
    shows: str  #: what it shows, in a few words (the notebook prints it)
    inputs: tuple[str, ...]  #: the result files or folders it reads (its stage's non-code deps)
    always_simulated: bool = False  #: made from simulated experiments whatever ``data.source`` is


FIGURES: dict[str, Figure] = {f.id: f for f in (
    Figure("fig1_setup", "1", "the arms at the contact pose", ("data/raw",)),
    Figure("fig2_lstm", "2", "the per-joint LSTM and its validation curves", ("models", "data/raw")),
    Figure("fig3_filter", "3", "the Si NN before and after the causal SMA", ("results/filtered",)),
    Figure("fig4_methods", "4", "every method against the F/T sensor, both arms", ("results/filtered",)),
    Figure("fig5_transient", "5", "the torque-step transient", ("data/raw", "results/analysis.json"), True),
    Figure("fig6_pid_position", "6", "PID homing of joint 1", ("data/raw", "results/analysis.json"), True),
    Figure("fig7_pid_structure", "7", "the servo loop and the Si noise ablation", ("results/analysis.json",), True),
    Figure("fig8_sensitivity", None, "the sensitivity sweep", ("results/sensitivity",), True),
    Figure("fig9_filters", None, "the post-filters' accuracy against latency, with the Pareto front",
           ("results/tradeoff", "results/estimates")),
    Figure("fig10_transfer", None, "unit-to-unit transfer and the fine-tuning curve", ("results/transfer",), True),
    Figure("fig11_curve", None, "the NN's learning curve against free-space minutes and epochs",
           ("results/tables/curve_points.csv", "results/tables/curve_fit.csv"), True),
    Figure("fig12_anatomy", None, "each method's error by frequency band, and the SMA's smoothing and lag",
           ("results/tables/anatomy.csv", "results/tables/sma_split.csv")),
)}


def figure(name: str) -> Figure:
    """The registered figure ``name``; a ValueError listing the known ids otherwise."""
    if name not in FIGURES:
        raise ValueError(f"figure: expected one of {sorted(FIGURES)}, got {name!r}")
    return FIGURES[name]
