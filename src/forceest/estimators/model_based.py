"""A model-based baseline and a hybrid: identified rigid-body dynamics + friction, and an LSTM on its residual.

Not in the paper (issue 11). The classic identification route (Wang et al. 2019 for the dVRK Classic):
τ is linear in the dynamic parameters, τ = Y(q, q̇, q̈)·π, with Y Pinocchio's joint-torque regressor
(ten inertial parameters per body: m, m·c, the inertia at the joint frame) plus one column per joint for
the rotor inertia (armature·q̈), Coulomb friction tanh(q̇ / v_c), viscous friction q̇ and a constant
offset (a current-sensor bias). Only the kinematics (the dVRK DH table and the gravity direction) come
from the robot model; every inertial, friction and offset number is identified from free-space data.

Identification: q̈ from a causal derivative of the recorded q̇ (a backward difference, then a first-order
low-pass at ``accel_cutoff_hz``), least squares on the stacked regressor, rows weighted per joint by the
inverse std of that joint's first-pass residual (two-step weighted LS), columns scaled to unit norm, and
the singular directions below ``rcond`` of the largest dropped (the minimum-norm solution). The normal
equations are accumulated over blocks of samples, so memory does not grow with the recording.
**Documented choice: no physical-consistency constraint** — masses or inertias may come out non-physical.
Only the identifiable combinations (the base parameters) are determined by the data; along the directions
the data cannot see, the minimum-norm solution has no component, so a parameter that is identifiable only
in combination with others takes whatever value the smallest-norm solution gives it (often non-physical).
``identifiable[i]`` is the norm of parameter *i*'s (scaled) unit direction projected on the identified
subspace: 1 when the data determine it alone, below 1 when only combinations containing it are determined.

Prediction: τ̂ = Y(q, q̇, q̈)·π̂ — RNEA with the identified parameters (the regressor is RNEA written as a
linear map of them) — plus the identified friction and offset. Causal: q̈ uses past samples only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from forceest.base.errors import ModelError
from forceest.data import schema
from forceest.data.schema import Recording
from forceest.estimators.base import TorqueEstimator, check_float

INERTIAL = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")  #: Pinocchio's order
PER_JOINT = ("armature", "coulomb", "viscous", "offset")


def parameter_names() -> list[str]:
    """The 84 parameter names: 10 inertial per body, then armature, Coulomb, viscous, offset per joint."""
    names = [f"body{j}.{p}" for j in range(1, 7) for p in INERTIAL]
    return names + [f"joint{j}.{p}" for p in PER_JOINT for j in range(1, 7)]


def true_parameters(robot) -> np.ndarray:
    """The simulator's own parameters in :func:`parameter_names` order (a :class:`~forceest.robots.PSM`)."""
    m, s = robot.model, robot.spec
    inertial = np.concatenate([m.inertias[j].toDynamicParameters() for j in range(1, m.njoints)])
    return np.concatenate([inertial, m.armature, s.coulomb, s.viscous, np.zeros(6)])


def causal_acceleration(rec: Recording, cutoff_hz: float) -> np.ndarray:
    """q̈ from q̇: a backward difference, low-passed at ``cutoff_hz`` (first order), per episode, causal."""
    qd, rate = rec.array(schema.QD), rec.rate_hz
    alpha = 1.0 - np.exp(-2.0 * np.pi * cutoff_hz / rate)
    out = np.zeros_like(qd)
    episodes = rec.frame["episode"].to_numpy()
    for seg in schema.episode_segments(episodes):
        if len(seg) < 2:
            continue
        raw = np.diff(qd[seg], axis=0) * rate
        y = np.zeros(6)
        for i, x in enumerate(raw, start=1):
            y = y + alpha * (x - y)
            out[seg[i]] = y
    return out


class ModelBased(TorqueEstimator):
    """Identified rigid-body dynamics + friction (see the module docstring). Fitted: ``robot_`` (the robot
    identified), ``theta_`` (84,), ``identifiable_`` (84,), ``rank_``, ``joint_weights_`` (6,)."""

    name, label = "model_based", "model-based"

    def __init__(self, *, coulomb_velocity: float = 0.01, accel_cutoff_hz: float = 20.0, rcond: float = 1e-6):
        self.coulomb_velocity = check_float("model_based.coulomb_velocity", coulomb_velocity)
        self.accel_cutoff_hz = check_float("model_based.accel_cutoff_hz", accel_cutoff_hz)
        self.rcond = check_float("model_based.rcond", rcond)
        self._psm = None  # a cache of the robot model, not fitted state

    def _robot(self, name: str):
        from forceest.robots import PSM

        if self._psm is None or self._psm.name != name:
            self._psm = PSM.from_name(name)  # the kinematics and gravity direction only
        return self._psm

    BLOCK = 20_000  #: samples per block of the regressor (≈ 80 MB)

    def _blocks(self, rec: Recording):
        """(regressor (m, 6, 84), efforts (m, 6)) of consecutive blocks of samples: τ = W·θ (the kinematics of
        ``rec``'s robot)."""
        model = self._robot(rec.robot).model
        data = model.createData()
        q, qd, tau = rec.array(schema.Q), rec.array(schema.QD), rec.array(schema.TAU)
        qdd = causal_acceleration(rec, self.accel_cutoff_hz)
        reg, eye = pin.computeJointTorqueRegressor, np.eye(6)
        for a in range(0, len(q), self.BLOCK):
            b = min(a + self.BLOCK, len(q))
            W = np.zeros((b - a, 6, 84))
            for i in range(a, b):
                W[i - a, :, :60] = reg(model, data, q[i], qd[i], qdd[i])
            W[:, :, 60:66] = qdd[a:b, :, None] * eye
            W[:, :, 66:72] = np.tanh(qd[a:b] / self.coulomb_velocity)[:, :, None] * eye
            W[:, :, 72:78] = qd[a:b, :, None] * eye
            W[:, :, 78:84] = eye
            yield W, tau[a:b]

    def regressor(self, rec: Recording) -> np.ndarray:
        """(n, 6, 84) regressor of every sample: τ = W·θ."""
        return np.concatenate([W for W, _ in self._blocks(rec)]) if len(rec.frame) else np.zeros((0, 6, 84))

    def fit(self, train: Recording, val: Recording | None = None) -> ModelBased:
        self._clear_fitted()
        weights = np.ones(6)
        theta, rank, vt = self._solve(train, weights)  # ordinary LS
        sq, n = np.zeros(6), 0
        for W, tau in self._blocks(train):
            r = np.einsum("njp,p->nj", W, theta) - tau
            sq, n = sq + (r ** 2).sum(axis=0), n + len(r)
        weights = 1.0 / np.maximum(np.sqrt(sq / max(n, 1)), 1e-9)  # then rows weighted by 1 / that joint's RMS
        theta, rank, vt = self._solve(train, weights)
        self.robot_ = train.robot
        self.theta_, self.rank_, self.joint_weights_ = theta, rank, weights / weights.max()
        self.identifiable_ = np.linalg.norm(vt[:rank], axis=0)
        self.fitted_ = True
        return self

    def _solve(self, rec: Recording, weights: np.ndarray):
        """Minimum-norm weighted LS through the normal equations of the column-scaled problem: the
        eigen-decomposition of AᵀA gives the right singular vectors and the squared singular values of A."""
        ata, atb = np.zeros((84, 84)), np.zeros(84)
        w2 = weights ** 2
        for W, tau in self._blocks(rec):
            ata += np.einsum("njp,j,njq->pq", W, w2, W, optimize=True)
            atb += np.einsum("njp,j,nj->p", W, w2, tau, optimize=True)
        scale = np.sqrt(np.diag(ata))
        scale[scale == 0] = 1.0
        s2, v = np.linalg.eigh(ata / np.outer(scale, scale))
        order = np.argsort(s2)[::-1]
        s2, v = np.maximum(s2[order], 0.0), v[:, order]
        keep = np.sqrt(s2) > self.rcond * np.sqrt(s2[0])
        theta_scaled = v[:, keep] @ ((v[:, keep].T @ (atb / scale)) / s2[keep])
        return theta_scaled / scale, int(keep.sum()), v.T

    def predict_torque(self, rec: Recording) -> np.ndarray:
        self.check_fitted()
        if rec.robot != self.robot_:
            raise ValueError(f"model_based: identified on the {self.robot_}, asked to predict the {rec.robot}")
        if not len(rec.frame):
            return np.zeros((0, 6))
        return np.concatenate([W @ self.theta_ for W, _ in self._blocks(rec)])

    def _state(self) -> dict:
        return {"robot": self.robot_, "parameters": parameter_names(), "theta": self.theta_.tolist(),
                "identifiable": self.identifiable_.tolist(), "rank": self.rank_,
                "joint_weights": self.joint_weights_.tolist()}

    def _restore(self, cfg: dict, folder: Path) -> None:
        g = lambda key, **kw: self._get(cfg, folder, key, **kw)  # noqa: E731
        robot = g("robot", kind=str)
        if robot not in schema.ROBOTS:
            raise ModelError(Path(folder) / "config.json", "robot", f"one of {schema.ROBOTS}, got {robot!r}")
        self.robot_ = robot
        self.theta_ = g("theta", shape=(84,))
        self.identifiable_ = g("identifiable", shape=(84,))
        self.joint_weights_ = g("joint_weights", shape=(6,))
        self.rank_ = g("rank", kind=int)


def with_torque(rec: Recording, tau: np.ndarray) -> Recording:
    """A copy of ``rec`` whose effort columns are ``tau`` (n, 6)."""
    frame = rec.frame.copy()
    frame[schema.TAU] = tau
    return Recording(frame, dict(rec.meta))


class Hybrid(TorqueEstimator):
    """The model-based estimate plus a per-joint LSTM trained on its free-space residual τ − τ̂_model.

    ``model`` / ``lstm``: the keyword arguments of its :class:`ModelBased` and :class:`LSTMEstimator`
    (checked here: an unknown key or a bad value is a ValueError naming it); held as their full
    ``get_params()``. Fitted: ``model_`` and ``lstm_``, the two fitted estimators.
    """

    name, label = "hybrid", "hybrid (model + LSTM)"

    def __init__(self, *, model: dict | None = None, lstm: dict | None = None):
        from forceest.estimators.lstm import LSTMEstimator

        self.model = _part_params("model", ModelBased, model)
        self.lstm = _part_params("lstm", LSTMEstimator, lstm)

    @staticmethod
    def _residual(model: ModelBased, rec: Recording | None) -> Recording | None:
        return None if rec is None else with_torque(rec, rec.array(schema.TAU) - model.predict_torque(rec))

    def fit(self, train: Recording, val: Recording | None = None) -> Hybrid:
        from forceest.estimators.lstm import LSTMEstimator

        self._clear_fitted()
        model, lstm = ModelBased(**self.model), LSTMEstimator(**self.lstm)
        model.fit(train)
        lstm.fit(self._residual(model, train), self._residual(model, val))
        self.model_, self.lstm_ = model, lstm
        self.fitted_ = True
        return self

    def fine_tune(self, train: Recording, val: Recording | None, epochs: int, max_windows: int | None = None,
                  *, model: ModelBased | None = None) -> Hybrid:
        """A copy re-identified on ``train`` whose residual LSTM trains on from this one's weights
        (:meth:`LSTMEstimator.fine_tune`: at most ``epochs``, on at most ``max_windows`` windows).

        ``model``: the identification already re-fitted on ``train`` (a fitted :class:`ModelBased` with this
        hybrid's ``model`` hyper-parameters), used as it is instead of being fitted again."""
        self.check_fitted()
        if model is None:
            model = ModelBased(**self.model).fit(train)
        elif not isinstance(model, ModelBased) or model.get_params() != self.model:
            raise ValueError(f"model: expected a ModelBased with this hybrid's hyper-parameters {self.model}, "
                             f"got {model!r:.80}")
        else:
            model.check_fitted()
        new = type(self)(model=self.model, lstm=self.lstm)
        new.model_ = model
        new.lstm_ = self.lstm_.fine_tune(self._residual(model, train), self._residual(model, val), epochs,
                                         max_windows)
        new.fitted_ = True
        return new

    def predict_torque(self, rec: Recording) -> np.ndarray:
        self.check_fitted()
        return self.model_.predict_torque(rec) + self.lstm_.predict_torque(rec)

    def _write_files(self, folder: Path) -> None:
        self.model_.save(folder / "model")
        self.lstm_.save(folder / "lstm")

    def _restore(self, cfg: dict, folder: Path) -> None:
        from forceest.estimators.lstm import LSTMEstimator

        self.model_ = ModelBased.load(folder / "model")
        self.lstm_ = LSTMEstimator.load(folder / "lstm")
        for key, part in (("model", self.model_), ("lstm", self.lstm_)):
            if part.get_params() != getattr(self, key):
                raise ModelError(folder / "config.json", key, f"the hyper-parameters of {key}/config.json "
                                 f"({part.get_params()}), got {getattr(self, key)}")


def _part_params(key: str, cls: type[TorqueEstimator], given: dict | None) -> dict:
    """The full hyper-parameters of one part of the hybrid from the keyword arguments ``given``, checked."""
    if given is None:
        given = {}
    if not isinstance(given, dict):
        raise ValueError(f"hybrid.{key}: expected a dict of {cls.__name__} arguments, got {given!r:.60}")
    known = cls._param_names()
    unknown = [k for k in given if k not in known]
    if unknown:
        raise ValueError(f"hybrid.{key}: unknown key {unknown[0]!r} (expected some of {known})")
    return cls(**given).get_params()
