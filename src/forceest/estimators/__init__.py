"""Free-space torque estimators sharing one interface: fit(free_space) → predict_torque(rec)."""

from forceest.estimators.base import TorqueEstimator
from forceest.estimators.baselines import BiasCompensation, MeasuredOnly, Oracle, ScaledVectorSearch, VectorSearch
from forceest.estimators.lstm import LSTMEstimator
from forceest.estimators.model_based import Hybrid, ModelBased

#: the paper's four methods, in its column order
ESTIMATORS: dict[str, type[TorqueEstimator]] = {
    "measured_only": MeasuredOnly,
    "bias": BiasCompensation,
    "vector_search": VectorSearch,
    "lstm": LSTMEstimator,
}
#: our additions, reported in table2_extended only: a variant, the model-based baseline and its hybrid with
#: the LSTM, and the sim-only noise floor
EXTRA_ESTIMATORS: dict[str, type[TorqueEstimator]] = {
    "vector_search_scaled": ScaledVectorSearch,
    "model_based": ModelBased,
    "hybrid": Hybrid,
    "oracle": Oracle,
}

#: every estimator class by the name its saved config.json records (what :func:`store.load_model` reads)
BY_NAME: dict[str, type[TorqueEstimator]] = {cls.name: cls for cls in
                                             (*ESTIMATORS.values(), *EXTRA_ESTIMATORS.values())}

__all__ = ["BY_NAME", "ESTIMATORS", "EXTRA_ESTIMATORS", "BiasCompensation", "Hybrid", "LSTMEstimator", "MeasuredOnly",
           "ModelBased",
           "Oracle", "ScaledVectorSearch", "TorqueEstimator", "VectorSearch"]
