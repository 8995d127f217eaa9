"""One LSTM per joint (the network of the authors' dvrk_force_estimation code).

(q, q̇) of all six joints → free-space effort of one joint.

Network: LSTM(12 → hidden, one layer) → Linear(hidden → head) → ReLU → Linear(head → 1) → Tanh × max_torque.
Inputs are z-scored with the training mean/std (buffers of the module, so a checkpoint is self-contained; the
authors feed raw values). Training: non-overlapping windows, MSE on every step, Adam, reduce-on-plateau, validation
every ``val_every`` epochs on whole validation episodes run statefully, early stopping, best checkpoint kept.
Checkpoints: ``joint{j}.pt`` state_dicts + ``config.json``, loaded with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import copy
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from forceest.base import ranges
from forceest.base.compute import in_pinned_process, on_release
from forceest.base.errors import ModelError
from forceest.data import schema
from forceest.data.preprocess import max_torque as torque_scale
from forceest.data.preprocess import windows
from forceest.data.schema import Recording
from forceest.estimators.base import TorqueEstimator, check_float, check_int


def device(name: str | None = None) -> torch.device:
    """``name`` ("cpu" or "cuda") when given; else CUDA when present, CPU otherwise."""
    return torch.device(name or ("cuda" if torch.cuda.is_available() else "cpu"))


class JointLSTM(nn.Module):
    """The per-joint network; forward takes (B, T, 12) and returns (B, T) effort."""

    def __init__(self, hidden: int = 128, head: int = 64, max_torque: float = 1.0,
                 x_mean: np.ndarray | None = None, x_std: np.ndarray | None = None):
        super().__init__()
        self.lstm = nn.LSTM(12, hidden, num_layers=1, batch_first=True)
        self.head = nn.Sequential(nn.Linear(hidden, head), nn.ReLU(), nn.Linear(head, 1))
        self.register_buffer("x_mean", torch.as_tensor(np.zeros(12) if x_mean is None else x_mean, dtype=torch.float32))
        self.register_buffer("x_std", torch.as_tensor(np.ones(12) if x_std is None else x_std, dtype=torch.float32))
        self.register_buffer("max_torque", torch.tensor(float(max_torque)))

    def forward(self, x: torch.Tensor, state=None):
        z = (x - self.x_mean) / self.x_std
        out, state = self.lstm(z, state)
        return torch.tanh(self.head(out).squeeze(-1)) * self.max_torque, state


@dataclass
class TrainLog:
    """What training one joint did: epochs, validation curve, best validation RMSE (and, in memory
    only, the wall time: it is not saved, so a model folder is the same bytes on every run)."""

    joint: int
    epochs_run: int = 0
    seconds: float = 0.0
    best_val_rmse: float = float("nan")
    best_epoch: int = 0
    val_curve: list = field(default_factory=list)  #: (epoch, val RMSE [N·m | N], lr)
    train_curve: list = field(default_factory=list)  #: (epoch, train RMSE)


_POOLS: dict[tuple[int, str], object] = {}


def _pool(workers: int, precision: str = "fp32"):
    """A pool of ``workers`` processes (kept for the next fit) in the pinned environment: one thread, and for fp32
    the AVX2 kernels, forked from the pinned server (:func:`forceest.base.compute.executor`); bf16's spawned in this
    CPU's own kernels (oneDNN has no bf16 LSTM below AVX-512)."""
    import multiprocessing.util

    from forceest.base.compute import bf16_env, executor, pinned_env

    key = (workers, precision)
    if not _POOLS:  # closed before multiprocessing joins its children at exit (and before the pools' queues close):
        multiprocessing.util.Finalize(None, _close_pools, exitpriority=100)  # else a worker's idle pool hangs it
    on_release(_close_pools)
    if key not in _POOLS:
        _POOLS[key] = executor(workers, pinned_env() if precision == "fp32" else bf16_env())
    return _POOLS[key]


def _close_pools() -> None:
    while _POOLS:
        _POOLS.popitem()[1].shutdown(wait=True)


def _train_joint(est: LSTMEstimator, j: int, X: np.ndarray, Y: np.ndarray, val, mean, std, init, budgets=None):
    """One joint's training in a worker process (a module-level function: the pool pickles it by name)."""
    return est._fit_joint(j, X, Y, val, mean, std, init, budgets)


def _time_steps(hidden: int, head: int, window: int, windows: int, steps: int) -> float:
    """Seconds per window of one training step (forward, backward, Adam) of one JointLSTM on random data, the
    median of ``steps`` after one warm-up: measured in a pinned worker, where the training runs."""
    torch.manual_seed(0)
    net = JointLSTM(hidden, head)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    x, y = torch.randn(windows, window, 12), torch.zeros(windows, window)
    times = []
    for _ in range(steps + 1):
        t0 = time.perf_counter()
        pred, _ = net(x)
        loss = torch.mean((pred - y) ** 2)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t0)
    return float(np.median(times[1:])) / windows


def _predict_joint(net: JointLSTM, rec: Recording) -> np.ndarray:
    """One joint's τ̂ in a worker process (pinned like the training, whatever the caller's environment)."""
    return LSTMEstimator._predict_joint(net, rec)


class LSTMEstimator(TorqueEstimator):
    """Six JointLSTMs; see the module docstring. Fitted: ``nets_`` (six JointLSTMs), ``logs_`` (six
    TrainLogs), ``max_torque_`` (6,) (the Tanh scale of each joint: ``max_torque``, or the training data's)."""

    name, label = "lstm", "NN (LSTM)"
    #: the hyper-parameters of training (config.json's ``hp`` holds them with the run-time ones)
    TRAINING = ("hidden", "head", "epochs", "batch", "lr", "val_every", "patience", "plateau_patience", "window",
                "seed")

    def __init__(self, *, hidden: int = 128, head: int = 64, epochs: int = 60, batch: int = 8,
                 lr: float = 1e-3, val_every: int = 5, patience: int = 4, plateau_patience: int = 2,
                 window: int = 1000, max_torque: list | None = None, seed: int = 0, threads: int = 2,
                 progress: bool = True, device: str | None = None, precision: str = "fp32"):
        for key, value in (("hidden", hidden), ("head", head), ("epochs", epochs), ("batch", batch),
                           ("val_every", val_every), ("patience", patience)):
            setattr(self, key, check_int(f"lstm.{key}", value))
        self.lr = check_float("lstm.lr", lr)
        self.plateau_patience = check_int("lstm.plateau_patience", plateau_patience, 0)
        self.window, self.seed = check_int("data.window", window), check_int("seed", seed, 0)
        if max_torque is not None:
            mt = np.asarray(max_torque, dtype=float)
            if mt.shape != (6,) or not (np.isfinite(mt) & (mt > 0)).all():
                raise ValueError(f"max_torque: expected six positive numbers, got {max_torque!r}")
            max_torque = [float(x) for x in mt]
        if device not in (None, "cpu", "cuda"):
            raise ValueError(f"device: expected 'cpu', 'cuda' or None (auto), got {device!r}")
        precision = ranges.check("lstm.precision", precision)
        self.max_torque = max_torque  #: a fixed Tanh scale per joint; None: the training data's
        self.precision = precision
        self.threads, self.progress, self.device = check_int("lstm.threads", threads), progress, device

    @property
    def hp(self) -> dict:
        """The hyper-parameters of training, by name (:data:`TRAINING`)."""
        return {key: getattr(self, key) for key in self.TRAINING}

    @classmethod
    def from_networks(cls, nets: list[JointLSTM], **params) -> LSTMEstimator:
        """A fitted estimator made of six trained JointLSTMs (their ``max_torque`` buffers become
        ``max_torque_``; ``hidden`` and ``head`` are theirs; ``params``: the other hyper-parameters)."""
        if len(nets) != 6 or not all(isinstance(n, JointLSTM) for n in nets):
            raise ValueError(f"nets: expected six JointLSTMs, got {len(nets)} objects")
        est = cls(hidden=nets[0].lstm.hidden_size, head=nets[0].head[0].out_features, **params)
        est.nets_, est.logs_ = list(nets), []
        est.max_torque_ = np.array([float(n.max_torque) for n in nets])
        est.fitted_ = True
        return est

    # --- training -------------------------------------------------------------------------
    def fit(self, train: Recording, val: Recording | None = None, budgets: list[int] | None = None
            ) -> LSTMEstimator:
        X, Y = windows(train, self.window)
        self._clear_fitted()
        x_all = train.array(schema.Q + schema.QD)
        mean, std = x_all.mean(axis=0), x_all.std(axis=0) + 1e-6
        self.max_torque_ = (np.asarray(self.max_torque, dtype=float)
                            if self.max_torque is not None else torque_scale(train))
        self.nets_, self.logs_ = self._fit_joints(X, Y, val, mean, std, budgets=budgets)
        self.fitted_ = True
        return self

    def fine_tune(self, train: Recording, val: Recording | None, epochs: int,
                  max_windows: int | None = None) -> LSTMEstimator:
        """A copy trained further on ``train`` for at most ``epochs``, starting from these weights (their
        z-scoring and Tanh scale kept), with the same learning rate, schedule and early stopping.
        ``max_windows``: train on that many of the recording's windows only (a seeded random choice)."""
        self.check_fitted()
        torch.set_num_threads(self.threads)
        new = copy.copy(self)
        new.epochs = check_int("epochs", epochs)
        X, Y = windows(train, new.window)
        if max_windows is not None and len(X) > check_int("max_windows", max_windows):
            pick = np.sort(np.random.default_rng([self.seed, 7]).choice(len(X), max_windows, replace=False))
            X, Y = X[pick], Y[pick]
        new.nets_, new.logs_ = new._fit_joints(X, Y, val, None, None, inits=self.nets_)
        new.fitted_ = True
        return new

    def fit_budgets(self, train: Recording, val: Recording | None, budgets: list[int]) -> dict[int, LSTMEstimator]:
        """Train once for ``max(budgets)`` epochs and return, per budget E, the estimator a fit with ``epochs=E``
        gives: the best validation state of the first E epochs. The same weights, since the shuffles, the
        schedule and early stopping depend only on the epochs run so far — for an E that is a multiple of
        ``val_every`` (a fit's last epoch is always validated; any other E would validate once more). The
        learning curve's epoch axis (:mod:`forceest.analysis.curve`)."""
        budgets = sorted({check_int("budget", e) for e in budgets})
        if any(e % self.val_every and e != budgets[-1] for e in budgets):
            raise ValueError(f"budgets: expected multiples of lstm.val_every = {self.val_every} (the largest may be "
                             f"any), got {budgets}")
        full = copy.copy(self)
        full.epochs = budgets[-1]
        full.fit(train, val, budgets=budgets)
        out = {}
        for e in budgets:
            out[e] = est = copy.copy(full)
            est.epochs, est.nets_ = e, [copy.deepcopy(net) for net in full.nets_]
            for net, states in zip(est.nets_, full.snapshots_, strict=True):
                net.load_state_dict(states[e])
                net.eval()
        del full.snapshots_
        return out

    def projected_seconds(self, n_windows: int, steps: int = 3, windows: int = 4) -> dict:
        """What a CPU fit of six joints on ``n_windows`` windows would take: one step timed in a pinned worker
        (``windows`` random windows, the median of ``steps``), scaled linearly to the epoch's windows, × ``epochs``
        × the rounds of six joints over the workers. An upper bound where early stopping ends a joint sooner;
        validation is left out. On a GPU: no projection (the fit is minutes)."""
        workers = min(self.threads, 6)
        if device(self.device).type == "cuda":
            return {"device": "cuda", "seconds": None}
        pool = _pool(workers, self.precision)
        per_window = pool.submit(_time_steps, self.hidden, self.head, self.window, windows, steps).result()
        rounds = -(-6 // workers)
        return {"device": "cpu", "workers": workers, "ms_per_window_epoch": 1e3 * per_window,
                "seconds": per_window * n_windows * self.epochs * rounds}

    def _fit_joints(self, X: np.ndarray, Y: np.ndarray, val: Recording | None, mean, std,
                    inits: list[JointLSTM] | None = None, budgets: list[int] | None = None
                    ) -> tuple[list[JointLSTM], list[TrainLog]]:
        """The six joints: on a GPU one after the other here; on a CPU in ``threads`` worker processes of one
        thread each, pinned to one code path (:mod:`forceest.base.compute`), so the weights are the same bytes
        whatever the load, the thread count or the processor (see the module's note). With ``budgets``, each
        joint's best state at each budget goes to ``snapshots_`` (:meth:`fit_budgets`)."""
        jobs = [(j, X, Y[:, :, j], val, mean, std, None if inits is None else inits[j], budgets) for j in range(6)]
        if device(self.device).type == "cuda" or in_pinned_process(min(self.threads, 6), self.precision):
            out = [self._fit_joint(*job) for job in jobs]
        else:
            worker = copy.copy(self)
            worker.nets_ = worker.logs_ = None  # the jobs carry what a worker needs
            pool = _pool(min(self.threads, 6), self.precision)
            out = list(pool.map(_train_joint, [worker] * 6, *zip(*jobs, strict=True)))
        if budgets is not None:
            self.snapshots_ = [o[2] for o in out]
        return [o[0] for o in out], [o[1] for o in out]

    def _fit_joint(self, j: int, X: np.ndarray, Y: np.ndarray, val: Recording | None,
                   mean: np.ndarray | None, std: np.ndarray | None,
                   init: JointLSTM | None = None, budgets: list[int] | None = None):
        from tqdm.std import tqdm  # not tqdm.auto: in a kernel without ipywidgets it warns

        hp, dev = self.hp, device(self.device)
        torch.manual_seed(hp["seed"] * 100 + j)
        gen = np.random.default_rng([hp["seed"], j])
        scale = float(self.max_torque_[j])
        net = (JointLSTM(hp["hidden"], hp["head"], scale, mean, std) if init is None else copy.deepcopy(init)).to(dev)
        opt = torch.optim.Adam(net.parameters(), lr=hp["lr"])
        sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=0.5, patience=hp["plateau_patience"])
        xt = torch.as_tensor(X, device=dev)
        yt = torch.as_tensor(Y, device=dev) / scale  # loss on a unit scale per joint
        n, bs = len(X), min(hp["batch"], len(X))
        log = TrainLog(joint=j + 1)
        best, best_state, since = float("inf"), copy.deepcopy(net.state_dict()), 0
        snapshots: dict[int, dict] = {}
        t0 = time.perf_counter()
        bar = tqdm(range(1, hp["epochs"] + 1), desc=f"joint {j + 1}", disable=not self.progress, leave=False)
        for epoch in bar:
            net.train()
            perm = gen.permutation(n)
            total = 0.0
            for s in range(0, n, bs):
                idx = torch.as_tensor(perm[s:s + bs], device=dev)
                # bf16: the forward pass under autocast, the weights, optimiser and loss stay float32
                with torch.autocast(dev.type, dtype=torch.bfloat16, enabled=self.precision == "bf16"):
                    pred, _ = net(xt[idx])
                loss = torch.mean((pred.float() / scale - yt[idx]) ** 2)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                total += float(loss.detach()) * len(idx)
            train_rmse = float(np.sqrt(total / n)) * scale
            log.train_curve.append((epoch, train_rmse))
            log.epochs_run = epoch
            if epoch % hp["val_every"] == 0 or epoch == hp["epochs"]:
                v = self._val_rmse(net, j, val) if val is not None else train_rmse
                sched.step(v)
                log.val_curve.append((epoch, v, opt.param_groups[0]["lr"]))
                bar.set_postfix(val_rmse=f"{v:.4f}")
                if v < best - 1e-9:
                    best, best_state, since, log.best_epoch = v, copy.deepcopy(net.state_dict()), 0, epoch
                else:
                    since += 1
                    if since >= hp["patience"]:
                        break
            if budgets is not None and epoch in budgets:
                snapshots[epoch] = copy.deepcopy(best_state)
        net.load_state_dict(best_state)
        net.eval()
        log.seconds, log.best_val_rmse = time.perf_counter() - t0, best
        if budgets is None:
            return net.cpu(), log
        # a budget past an early stop: the state the stop kept
        states = {e: {k: v.cpu() for k, v in snapshots.get(e, best_state).items()} for e in budgets}
        return net.cpu(), log, states

    @torch.no_grad()
    def _val_rmse(self, net: JointLSTM, j: int, val: Recording) -> float:
        net.eval()
        pred = self._predict_joint(net, val)
        return float(np.sqrt(np.mean((pred - val.array([schema.TAU[j]])[:, 0]) ** 2)))

    # --- prediction -----------------------------------------------------------------------
    @staticmethod
    @torch.no_grad()
    def _predict_joint(net: JointLSTM, rec: Recording) -> np.ndarray:
        """Run statefully over each episode from a zero state (causal)."""
        dev = next(net.parameters()).device
        out = np.empty(len(rec.frame))
        pos = 0
        for _, g in rec.frame.groupby("episode", sort=False):
            x = torch.from_numpy(np.array(g[schema.Q + schema.QD], dtype=np.float32)).to(dev)[None]
            y, _ = net(x)
            out[pos:pos + len(g)] = y[0].cpu().numpy()
            pos += len(g)
        return out

    def predict_torque(self, rec: Recording) -> np.ndarray:
        """τ̂ (n, 6), each joint run statefully over each episode; on a CPU in the pinned worker processes,
        like the training (the same bytes whatever the load, the thread count or the caller's environment),
        in float32 whatever the training's precision (no autocast here: a bf16 model predicts on any CPU)."""
        self.check_fitted()
        if device(self.device).type == "cuda" or in_pinned_process(min(self.threads, 6), "fp32"):
            return np.column_stack([self._predict_joint(net, rec) for net in self.nets_])
        pool = _pool(min(self.threads, 6))
        return np.column_stack(list(pool.map(_predict_joint, self.nets_, [rec] * 6)))

    # --- persistence ----------------------------------------------------------------------
    def _saved_params(self) -> dict:
        return {"hp": self.get_params()}

    @classmethod
    def _from_saved_params(cls, cfg: dict, folder: Path) -> LSTMEstimator:
        hp = cls._get(cfg, folder, "hp", kind=dict)
        try:
            return cls(**hp)
        except (TypeError, ValueError) as exc:
            raise ModelError(Path(folder) / "config.json", "hp",
                             f"the hyper-parameters forceest wrote ({exc})") from None

    def _state(self) -> dict:
        return {"max_torque": self.max_torque_.tolist(),
                "logs": [{k: v for k, v in asdict(lg).items() if k != "seconds"}  # wall time: not a result
                         for lg in self.logs_]}

    def _write_files(self, folder: Path) -> None:
        for j, net in enumerate(self.nets_):
            torch.save(net.state_dict(), folder / f"joint{j + 1}.pt")

    def _restore(self, cfg: dict, folder: Path) -> None:
        where = folder / "config.json"
        self.max_torque_ = self._get(cfg, folder, "max_torque", shape=(6,))
        try:
            self.logs_ = [TrainLog(**lg) for lg in self._get(cfg, folder, "logs", kind=list)]
        except TypeError as exc:
            raise ModelError(where, "logs", f"the training logs forceest wrote ({exc})") from None
        self.nets_ = [self._load_joint(folder, j) for j in range(6)]

    def _load_joint(self, folder: Path, j: int) -> JointLSTM:
        path = folder / f"joint{j + 1}.pt"
        if not path.is_file():
            raise ModelError(path, f"joint{j + 1}.pt", f"the joint-{j + 1} checkpoint (not found)")
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)  # bounded by its (hashed) file's size
            hh, hd = state["lstm.weight_hh_l0"].shape, state["head.0.weight"].shape  # before a net of the config's
            if (tuple(hh), hd[0]) != ((4 * self.hidden, self.hidden), self.head):  # size is allocated
                raise RuntimeError(f"the checkpoint holds hidden={hh[-1]}, head={hd[0]}")
            net = JointLSTM(self.hidden, self.head, self.max_torque_[j])
            net.load_state_dict(state)
        except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError, … for bad files
            first = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else type(exc).__name__
            raise ModelError(path, f"joint{j + 1}.pt", f"a state_dict of JointLSTM(hidden={self.hidden}, "
                             f"head={self.head}) ({first})") from None
        saved = float(state["max_torque"])
        if not np.isclose(saved, self.max_torque_[j], rtol=1e-6, atol=0):
            raise ModelError(folder / "config.json", "max_torque", f"the scale the checkpoint was trained with: "
                             f"joint {j + 1} is {self.max_torque_[j]:g} here but {saved:g} in {path.name}")
        net.eval()
        return net
