"""The paper's three baselines: measured only, bias compensation, vector search (FAISS)."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import ClassVar

import numpy as np

from forceest.base.errors import ModelError
from forceest.data import schema as S
from forceest.data.schema import Recording
from forceest.estimators.base import TorqueEstimator, check_float, check_int


class MeasuredOnly(TorqueEstimator):
    """τ̂ = 0: the force is pinv(Jᵀ)·effort, what dVRK's ``measured_cf`` reports."""

    name, label = "measured_only", "measured only"

    def fit(self, train: Recording, val: Recording | None = None) -> MeasuredOnly:
        self.fitted_ = True
        return self

    def predict_torque(self, rec: Recording) -> np.ndarray:
        self.check_fitted()
        return np.zeros((len(rec.frame), 6))


class BiasCompensation(TorqueEstimator):
    """τ̂ = the mean free-space effort over the near-static samples (all six |q̇_j| ≤ threshold_j).

    The authors (the authors' baseline notebooks) averaged the rows where all six |q̇| < 3e-5 on the real encoders.
    A fixed number does not carry over to other encoders, so by default the threshold follows
    the recording's own velocity-noise level: threshold_j = ``noise_multiple`` × σ_j, where
    σ_j = 1.4826 · median(|Δq̇_j|) / √2 is a robust estimate of the white-noise std of q̇_j from
    its sample-to-sample differences (the operator's motion is smooth at the sampling rate, so
    the differences are mostly noise). A positive ``velocity_threshold`` (the same for all six
    joints, like the authors' 3e-5) overrides the rule; 0 or None selects it.
    Fitted: ``bias_`` (6,), ``thresholds_`` (6,); ``n_still_`` and ``n_poses_`` (distinct poses at
    0.01 rad / 1 mm) say what was averaged; ``warnings_`` says when that is little (fewer than
    ``MIN_STILL`` samples or one pose).
    """

    name, label = "bias", "bias comp."
    MIN_STILL = 200  #: fewer near-static samples than this (1 s at 200 Hz) triggers a warning
    POSE_GRID = (0.01, 0.01, 0.001, 0.01, 0.01, 0.01)  #: pose cell size [rad | m]

    def __init__(self, *, velocity_threshold: float | None = None, noise_multiple: float = 3.0):
        if velocity_threshold is not None:
            velocity_threshold = check_float("baselines.bias_velocity_threshold", velocity_threshold, 0.0,
                                             strict=False)
        self.velocity_threshold = velocity_threshold  #: [rad/s; m/s for joint 3], None = the rule
        self.noise_multiple = check_float("baselines.bias_noise_multiple", noise_multiple)

    @staticmethod
    def velocity_noise(qd: np.ndarray) -> np.ndarray:
        """Robust white-noise std of each velocity column from its first differences (6,)."""
        d = np.abs(np.diff(np.asarray(qd, dtype=float), axis=0))
        return 1.4826 * np.median(d, axis=0) / np.sqrt(2.0)

    def fit(self, train: Recording, val: Recording | None = None) -> BiasCompensation:
        self._clear_fitted()
        qd = train.array(S.QD)
        if self.velocity_threshold:
            self.thresholds_ = np.full(6, float(self.velocity_threshold))
        else:
            self.thresholds_ = self.noise_multiple * self.velocity_noise(qd)
        still = (np.abs(qd) <= self.thresholds_).all(axis=1)  # ≤: exactly still encoders give σ̂ = 0
        self.n_still_ = int(still.sum())
        self.warnings_ = []
        if self.n_still_ == 0:  # none still: the MIN_STILL samples nearest to it, loudly
            closeness = (np.abs(qd) / np.maximum(self.thresholds_, 1e-12)).max(axis=1)
            still = np.zeros(len(qd), bool)
            still[np.argsort(closeness, kind="stable")[: self.MIN_STILL]] = True
            self.warnings_.append("bias compensation found no near-static sample (all six |q̇_j| below "
                                  f"{np.array2string(self.thresholds_, precision=3)}); it averaged the "
                                  f"{int(still.sum())} samples nearest to static instead")
        self.bias_ = train.array(S.TAU)[still].mean(axis=0)
        cells = np.round(train.array(S.Q)[still] / np.asarray(self.POSE_GRID)).astype(np.int64)
        self.n_poses_ = int(len(np.unique(cells, axis=0)))
        if 0 < self.n_still_ < self.MIN_STILL:
            self.warnings_.append(f"bias compensation averaged only {self.n_still_} near-static samples "
                                  f"(fewer than {self.MIN_STILL})")
        if self.n_poses_ < 2:
            self.warnings_.append("bias compensation averaged a single pose: its bias holds at that "
                                  "pose only")
        self.fitted_ = True
        return self

    def predict_torque(self, rec: Recording) -> np.ndarray:
        self.check_fitted()
        return np.tile(self.bias_, (len(rec.frame), 1))

    def _state(self) -> dict:
        return {"bias": self.bias_.tolist(), "thresholds": self.thresholds_.tolist(), "n_still": self.n_still_,
                "n_poses": self.n_poses_, "warnings": self.warnings_}

    def _restore(self, cfg: dict, folder: Path) -> None:
        g = lambda key, **kw: self._get(cfg, folder, key, **kw)  # noqa: E731
        self.bias_, self.thresholds_ = g("bias", shape=(6,)), g("thresholds", shape=(6,))
        self.n_still_, self.n_poses_ = g("n_still", kind=int), g("n_poses", kind=int)
        self.warnings_ = list(g("warnings", kind=list))


class VectorSearch(TorqueEstimator):
    """τ̂(q, q̇) = the effort of the nearest free-space sample in (q, q̇) space.

    FAISS ``IndexFlatL2`` (exact) by default, ``IndexIVFFlat`` as the approximate option.
    As the authors ran it (the authors' baseline notebooks), the features are the raw, unscaled [q1..q6, q̇1..q̇6]
    and k = 1. :class:`ScaledVectorSearch` (``vector_search_scaled``, our variant) z-scores each column
    with the training mean and std first: which of the two an estimator is, is its class (``scaled``).
    Fitted: ``mean_`` / ``std_`` (12,) (0 and 1 unscaled), ``table_`` (n, 6) float32 efforts, ``index_``.
    """

    name, label = "vector_search", "vector search"
    scaled: ClassVar[bool] = False  #: z-score the features (the class, not an argument)

    def __init__(self, *, index: str = "flat", k: int = 1, nlist: int = 256, nprobe: int = 8, seed: int = 0):
        if index not in ("flat", "ivf"):
            raise ValueError(f"baselines.vs_index: expected 'flat' or 'ivf', got {index!r}")
        self.index = index
        self.k = check_int("baselines.vs_k", k)
        self.nlist = check_int("baselines.vs_nlist", nlist)
        self.nprobe = check_int("baselines.vs_nprobe", nprobe)
        self.seed = check_int("seed", seed, 0)

    def _features(self, rec: Recording) -> np.ndarray:
        x = rec.array(S.Q + S.QD)
        return np.ascontiguousarray(((x - self.mean_) / self.std_).astype(np.float32))

    def fit(self, train: Recording, val: Recording | None = None) -> VectorSearch:
        self._clear_fitted()
        self.mean_, self.std_ = np.zeros(12), np.ones(12)
        if self.scaled:
            x = train.array(S.Q + S.QD)
            self.mean_, self.std_ = x.mean(axis=0), x.std(axis=0) + 1e-9
        feats = self._features(train)
        if self.k > len(feats):
            raise ValueError(f"baselines.vs_k: expected at most the table size ({len(feats)} training samples), "
                             f"got {self.k}")
        self.table_ = train.array(S.TAU).astype(np.float32)
        self.index_ = self._build(feats)
        self.fitted_ = True
        return self

    def _build(self, feats: np.ndarray):
        with faiss_threads(1):
            return self._build_index(feats)

    def _build_index(self, feats: np.ndarray):
        import faiss

        d = feats.shape[1]
        if self.index == "flat":
            index = faiss.IndexFlatL2(d)
        else:
            nlist = int(min(self.nlist, max(1, len(feats) // 39)))
            index = faiss.IndexIVFFlat(faiss.IndexFlatL2(d), d, nlist)
            cp = faiss.ClusteringParameters()
            cp.seed = self.seed
            index.cp = cp
            index.train(feats)
            index.nprobe = min(self.nprobe, nlist)
        index.add(feats)
        return index

    def search(self, feats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances and ids of the k nearest training samples of each feature row.

        An IVF index searching ``nprobe`` of its cells can find fewer than k neighbours (FAISS
        pads with id −1); those rows are searched again over every cell, so no id is ever −1.
        """
        self.check_fitted()
        with faiss_threads(1):  # FAISS splits the distance GEMM by thread: a near-tie can fall either way
            return self._search(np.ascontiguousarray(feats, dtype=np.float32))

    def _search(self, feats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dist, ids = self.index_.search(feats, self.k)
        short = (ids < 0).any(axis=1)
        ivf = faiss_ivf(self.index_) if short.any() else None
        if ivf is not None:
            saved = ivf.nprobe
            ivf.nprobe = ivf.nlist
            try:
                dist[short], ids[short] = self.index_.search(np.ascontiguousarray(feats[short]), self.k)
            finally:
                ivf.nprobe = saved
        return dist, ids

    def neighbour_distance(self, rec: Recording) -> np.ndarray:
        """(n,) Euclidean distance of each sample of ``rec`` to its nearest table entry (feature units)."""
        self.check_fitted()
        return np.sqrt(np.maximum(self.search(self._features(rec))[0][:, 0], 0.0))

    def predict_torque(self, rec: Recording) -> np.ndarray:
        self.check_fitted()
        _, ids = self.search(self._features(rec))
        return self.table_[ids].mean(axis=1).astype(np.float64)

    def _state(self) -> dict:
        return {"scaled": self.scaled, "mean": self.mean_.tolist(), "std": self.std_.tolist()}

    def _write_files(self, folder: Path) -> None:
        import faiss

        np.save(folder / "torques.npy", self.table_)
        faiss.write_index(self.index_, str(folder / "index.faiss"))

    def _restore(self, cfg: dict, folder: Path) -> None:
        import faiss

        if self._get(cfg, folder, "scaled", kind=bool) != self.scaled:
            raise ModelError(folder / "config.json", "scaled", f"{self.scaled} for {self.name!r}, got {cfg['scaled']}")
        self.mean_, self.std_ = self._get(cfg, folder, "mean", shape=(12,)), self._get(cfg, folder, "std", shape=(12,))
        try:
            self.table_ = np.load(folder / "torques.npy", allow_pickle=False)
        except (OSError, ValueError, EOFError) as exc:
            raise ModelError(folder / "torques.npy", "torques", f"a NumPy array file ({exc})") from None
        if self.table_.ndim != 2 or self.table_.shape[1] != 6 or not np.isfinite(self.table_).all():
            raise ModelError(folder / "torques.npy", "torques",
                             f"finite efforts of shape (n, 6), got {self.table_.shape}")
        try:
            self.index_ = faiss.read_index(str(folder / "index.faiss"))
        except RuntimeError as exc:
            raise ModelError(folder / "index.faiss", "index", "a FAISS index written by forceest "
                             f"({str(exc).splitlines()[-1][:120]})") from None
        if self.index_.d != 12 or self.index_.ntotal != len(self.table_):
            raise ModelError(folder / "index.faiss", "index", f"12-d vectors, one per row of torques.npy "
                             f"({len(self.table_)}), got d={self.index_.d}, {self.index_.ntotal} vectors")
        if self.k > self.index_.ntotal:
            raise ModelError(folder / "config.json", "k",
                             f"at most the table size ({self.index_.ntotal}), got {self.k}")
        if self.index == "ivf":
            faiss_ivf(self.index_).nprobe = min(self.nprobe, faiss_ivf(self.index_).nlist)


class ScaledVectorSearch(VectorSearch):
    """Our variant of vector search: the same index over z-scored (q, q̇) (not the paper's)."""

    name, label = "vector_search_scaled", "vector search (scaled)"
    scaled: ClassVar[bool] = True


class Oracle(TorqueEstimator):
    """τ̂ = the simulator's true free-space effort (``gt_tau_free``): the noise floor of a row.

    Not an estimator anyone can run on a real arm: it reads the simulator's ground truth of the
    very recording it predicts. The force it gives differs from the sensor only by measurement
    noise, the sensor's calibration and the J⁻ᵀ mapping, so every method is also shown as a
    ratio to it. Requires the ``gt_tau_free`` columns (simulated recordings).
    """

    name, label = "oracle", "oracle (true τ_free)"

    def fit(self, train: Recording, val: Recording | None = None) -> Oracle:
        self.fitted_ = True
        return self

    def predict_torque(self, rec: Recording) -> np.ndarray:
        self.check_fitted()
        if not rec.has("gt_tau_free"):
            raise S.RecordingError(rec.meta.get("path", "recording"), "gt_tau_free1",
                                   "the simulator's ground-truth columns (the oracle runs on simulated data only)")
        return rec.array(S.GT_TAU_FREE)


@contextlib.contextmanager
def faiss_threads(n: int):
    """FAISS on ``n`` OpenMP threads within the block (its thread count is process-wide: restored after)."""
    import faiss

    saved = faiss.omp_get_max_threads()
    faiss.omp_set_num_threads(n)
    try:
        yield
    finally:
        faiss.omp_set_num_threads(saved)


def faiss_ivf(index):
    """The IVF part of a FAISS index (``nprobe``, ``nlist``); a flat index has none (None)."""
    import faiss

    try:
        return faiss.extract_index_ivf(index)
    except RuntimeError:
        return None
