"""Free-space torque estimators sharing one interface: fit(free_space) → predict_torque(rec)."""

from forceest.estimators.base import TorqueEstimator
from forceest.estimators.baselines import BiasCompensation, MeasuredOnly, Oracle, ScaledVectorSearch, VectorSearch
from forceest.estimators.lstm import LSTMEstimator

#: the paper's four methods, in its column order
ESTIMATORS: dict[str, type[TorqueEstimator]] = {
    "measured_only": MeasuredOnly,
    "bias": BiasCompensation,
    "vector_search": VectorSearch,
    "lstm": LSTMEstimator,
}
#: our additions, reported in table2_extended only: a variant, and the sim-only noise floor
EXTRA_ESTIMATORS: dict[str, type[TorqueEstimator]] = {
    "vector_search_scaled": ScaledVectorSearch,
    "oracle": Oracle,
}

__all__ = ["ESTIMATORS", "EXTRA_ESTIMATORS", "BiasCompensation", "LSTMEstimator", "MeasuredOnly",
           "Oracle", "ScaledVectorSearch", "TorqueEstimator", "VectorSearch"]
