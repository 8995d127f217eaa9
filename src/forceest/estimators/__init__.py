"""Free-space torque estimators sharing one interface: fit(free_space) → predict_torque(rec)."""

from forceest.estimators.base import TorqueEstimator
from forceest.estimators.baselines import BiasCompensation, MeasuredOnly, VectorSearch
from forceest.estimators.lstm import LSTMEstimator

#: in the paper's column order
ESTIMATORS: dict[str, type[TorqueEstimator]] = {
    "measured_only": MeasuredOnly,
    "bias": BiasCompensation,
    "vector_search": VectorSearch,
    "lstm": LSTMEstimator,
}

__all__ = ["ESTIMATORS", "BiasCompensation", "LSTMEstimator", "MeasuredOnly", "TorqueEstimator",
           "VectorSearch"]
