"""Every estimator of the pipeline, constructed from ``params.yaml``: the one place that maps keys to arguments."""

from __future__ import annotations

from forceest.base.config import Params
from forceest.data.schema import Recording
from forceest.estimators.base import TorqueEstimator
from forceest.estimators.baselines import BiasCompensation, MeasuredOnly, ScaledVectorSearch, VectorSearch
from forceest.estimators.lstm import LSTMEstimator
from forceest.estimators.model_based import Hybrid, ModelBased


def lstm_arguments(params: Params, progress: bool = True) -> dict:
    """The keyword arguments of :class:`LSTMEstimator` that ``params`` sets (``lstm.*``, window, seed)."""
    lp = params.lstm
    return dict(hidden=lp.hidden, head=lp.head, epochs=lp.epochs, batch=lp.batch, lr=lp.lr, val_every=lp.val_every,
                patience=lp.patience, plateau_patience=lp.plateau_patience, window=params.data.window,
                seed=params.seed, threads=lp.threads, progress=progress, precision=lp.precision)


def from_params(params: Params, progress: bool = True, methods: tuple[str, ...] | None = None
                ) -> dict[str, TorqueEstimator]:
    """Unfitted estimators, the paper's four first, then ours (``methods``: a subset, in this order)."""
    b, mb = params.baselines, params.model_based
    vs = dict(index=b.vs_index, k=b.vs_k, nlist=b.vs_nlist, nprobe=b.vs_nprobe, seed=params.seed)
    lstm = lstm_arguments(params, progress)
    model = dict(coulomb_velocity=mb.coulomb_velocity, accel_cutoff_hz=mb.accel_cutoff_hz)
    makers = {
        "measured_only": MeasuredOnly,
        "bias": lambda: BiasCompensation(velocity_threshold=b.bias_velocity_threshold,
                                         noise_multiple=b.bias_noise_multiple),
        "vector_search": lambda: VectorSearch(**vs),
        "vector_search_scaled": lambda: ScaledVectorSearch(**vs),
        "lstm": lambda: LSTMEstimator(**lstm),
        # beyond the paper (table2_extended only): identified dynamics, and an LSTM on its residual
        "model_based": lambda: ModelBased(**model),
        "hybrid": lambda: Hybrid(model=model, lstm=dict(lstm, epochs=min(params.lstm.epochs, mb.hybrid_epochs))),
    }
    if methods is not None:
        unknown = sorted(set(methods) - set(makers))
        if unknown:
            raise ValueError(f"methods: expected names from {list(makers)}, got {unknown}")
    return {name: make() for name, make in makers.items() if methods is None or name in methods}


def project_training(params: Params, train: Recording, robot: str) -> dict | None:
    """On a CPU, state what training the LSTM (and the hybrid's residual LSTM) will take before it starts: one
    step timed in a pinned worker, scaled to this training set and budget
    (:meth:`~forceest.estimators.lstm.LSTMEstimator.projected_seconds`). Printed for the person watching (the
    runner keeps it out of the notebook); None on a GPU, where the fit is minutes."""
    import sys

    from forceest.base.names import VOLATILE
    from forceest.data.preprocess import windows

    est = from_params(params, progress=False, methods=("lstm",))["lstm"]
    n = len(windows(train, params.data.window)[0])
    proj = est.projected_seconds(n)
    if proj["seconds"] is None:
        return None
    hybrid_epochs = min(params.lstm.epochs, params.model_based.hybrid_epochs)
    proj["hybrid_seconds"] = proj["seconds"] * hybrid_epochs / params.lstm.epochs
    hours = (proj["seconds"] + proj["hybrid_seconds"]) / 3600
    print(f"{VOLATILE}train {robot}: no CUDA GPU, so the CPU: {n} windows × {params.lstm.epochs} epochs × 6 joints "
          f"on {proj['workers']} worker processes, {proj['ms_per_window_epoch']:.1f} ms per window-epoch (measured "
          f"now) → about {proj['seconds'] / 60:.1f} min for the LSTM and {proj['hybrid_seconds'] / 60:.1f} min for the "
          f"hybrid's residual ({hours:.2f} h; early stopping can end it sooner). A CUDA GPU is used when present.",
          file=sys.__stderr__, flush=True)
    return {"windows": n, "epochs": params.lstm.epochs, **proj}
