"""The error's anatomy's design (:mod:`forceest.analysis.anatomy` computes it): the bands the error is split into
and the methods split. No estimator or filter: the report's figure and readings read them from here."""

from __future__ import annotations

from forceest.base.names import BASELINES

#: the frequency bands of the error [Hz]: below the first edge slow, between the edges the strokes, above fast
EDGES_HZ = (1.0, 3.0)
PARTS = ("offset", "slow", "stroke", "fast")
METHODS = (*BASELINES, "lstm", "model_based")
