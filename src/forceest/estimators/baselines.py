"""The paper's three baselines: measured only, bias compensation, vector search (FAISS)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forceest.data import schema as S
from forceest.data.schema import Recording
from forceest.estimators.base import TorqueEstimator


class MeasuredOnly(TorqueEstimator):
    """τ̂ = 0: the force is pinv(Jᵀ)·effort, what dVRK's ``measured_cf`` reports."""

    name, label = "measured_only", "measured only"

    def fit(self, train: Recording, val: Recording | None = None) -> MeasuredOnly:
        return self

    def predict_torque(self, rec: Recording) -> np.ndarray:
        return np.zeros((len(rec.frame), 6))

    def save(self, folder: Path) -> None:
        self._write_json(Path(folder), {"name": self.name})

    @classmethod
    def load(cls, folder: Path) -> MeasuredOnly:
        cls._read_json(folder)
        return cls()


class BiasCompensation(TorqueEstimator):
    """τ̂ = the mean free-space effort while the arm is still (all |q̇| < threshold)."""

    name, label = "bias", "bias comp."

    def __init__(self, velocity_threshold: float = 0.02):
        self.velocity_threshold = velocity_threshold  #: [rad/s; m/s for joint 3]
        self.bias = np.zeros(6)
        self.n_still = 0

    def fit(self, train: Recording, val: Recording | None = None) -> BiasCompensation:
        qd = np.abs(train.array(S.QD))
        tau = train.array(S.TAU)
        still = (qd < self.velocity_threshold).all(axis=1)
        if not still.any():  # no still sample: use the slowest 1 %
            speed = np.linalg.norm(qd, axis=1)
            still = speed <= np.quantile(speed, 0.01)
        self.bias = tau[still].mean(axis=0)
        self.n_still = int(still.sum())
        return self

    def predict_torque(self, rec: Recording) -> np.ndarray:
        return np.tile(self.bias, (len(rec.frame), 1))

    def save(self, folder: Path) -> None:
        self._write_json(Path(folder), {"name": self.name, "bias": self.bias.tolist(),
                                        "velocity_threshold": self.velocity_threshold,
                                        "n_still": self.n_still})

    @classmethod
    def load(cls, folder: Path) -> BiasCompensation:
        cfg = cls._read_json(folder)
        est = cls(cfg["velocity_threshold"])
        est.bias, est.n_still = np.asarray(cfg["bias"]), cfg["n_still"]
        return est


class VectorSearch(TorqueEstimator):
    """τ̂(q, q̇) = the effort of the nearest free-space sample in normalised (q, q̇) space.

    FAISS ``IndexFlatL2`` (exact) by default, ``IndexIVFFlat`` as the approximate option.
    Features are z-scored with the training mean and std, per column.
    """

    name, label = "vector_search", "vector search"

    def __init__(self, index: str = "flat", k: int = 1, nlist: int = 256, nprobe: int = 8, seed: int = 0):
        if index not in ("flat", "ivf"):
            raise ValueError(f"baselines.vs_index: expected 'flat' or 'ivf', got {index!r}")
        self.index_kind, self.k, self.nlist, self.nprobe, self.seed = index, k, nlist, nprobe, seed
        self.mean = np.zeros(12)
        self.std = np.ones(12)
        self.table = np.zeros((0, 6), dtype=np.float32)
        self.index = None

    def _features(self, rec: Recording) -> np.ndarray:
        x = rec.array(S.Q + S.QD)
        return np.ascontiguousarray(((x - self.mean) / self.std).astype(np.float32))

    def fit(self, train: Recording, val: Recording | None = None) -> VectorSearch:

        x = train.array(S.Q + S.QD)
        self.mean, self.std = x.mean(axis=0), x.std(axis=0) + 1e-9
        feats = self._features(train)
        self.table = train.array(S.TAU).astype(np.float32)
        self.index = self._build(feats)
        return self

    def _build(self, feats: np.ndarray):
        import faiss

        d = feats.shape[1]
        if self.index_kind == "flat":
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
        """Distances and ids of the k nearest training samples of each feature row."""
        return self.index.search(np.ascontiguousarray(feats, dtype=np.float32), self.k)

    def predict_torque(self, rec: Recording) -> np.ndarray:
        _, ids = self.search(self._features(rec))
        return self.table[ids].mean(axis=1).astype(np.float64)

    def save(self, folder: Path) -> None:
        import faiss

        folder = Path(folder)
        self._write_json(folder, {"name": self.name, "index": self.index_kind, "k": self.k,
                                  "nlist": self.nlist, "nprobe": self.nprobe, "seed": self.seed,
                                  "mean": self.mean.tolist(), "std": self.std.tolist()})
        np.save(folder / "torques.npy", self.table)
        faiss.write_index(self.index, str(folder / "index.faiss"))

    @classmethod
    def load(cls, folder: Path) -> VectorSearch:
        import faiss

        folder = Path(folder)
        cfg = cls._read_json(folder)
        est = cls(cfg["index"], cfg["k"], cfg["nlist"], cfg["nprobe"], cfg["seed"])
        est.mean, est.std = np.asarray(cfg["mean"]), np.asarray(cfg["std"])
        est.table = np.load(folder / "torques.npy", allow_pickle=False)
        est.index = faiss.read_index(str(folder / "index.faiss"))
        if est.index_kind == "ivf":
            faiss.extract_index_ivf(est.index).nprobe = min(est.nprobe, est.index.nlist)
        return est
