"""Typed configuration: every key of ``params.yaml`` documented once, here or (``world:``) in forceest.base.world, and
validated. Load with :func:`load_params`; unknown keys and wrong types fail with the key's dotted name."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

from forceest.base import world as _world
from forceest.base.errors import OneLineParser, RecordingError, visible
from forceest.base.io import short
from forceest.base.names import FILES, SIM, DataSource
from forceest.base.ranges import MAX_INT, RULES
from forceest.base.study_params import (  # noqa: F401 (re-exported: the studies' sections of Params)
    CurveParams,
    FactorialParams,
    ReplicateParams,
    SensitivityParams,
    TradeoffParams,
    TransferParams,
    replicate_seeds,
    validate_budgets,
    validate_curve,
    validate_factorial,
    validate_replicates,
    validate_studies,
)


class ConfigError(ValueError):
    """A bad ``params.yaml`` value: names the file and the dotted key."""


@dataclass
class SimParams:
    """Simulated recordings (the default data source)."""

    freespace_s: float = 300.0  #: free-space teleoperation per robot [s] (paper: ~3000)
    contact_s: float = 150.0  #: contact set per robot [s] (paper: 150)
    episode_s: float = 60.0  #: free-space episode length [s]
    transient_s: float = 0.3  #: transient experiment length [s]
    pid_step_s: float = 0.6  #: homing experiment length [s]
    ablation_s: float = 20.0  #: free-space length of each Si noise-ablation variant [s]
    gravity_feedforward: bool = False  #: ablation: gravity feed-forward in the PID (paper: off)
    pwm_ripple: bool = True  #: ablation: PWM current ripple on the Si (paper: on)
    calibration_seeds: list = field(default_factory=lambda: [4, 5, 6])  #: fresh seeds re-measuring calibration


@dataclass
class DataParams:
    """Where the recordings come from and how they are prepared."""

    source: DataSource = SIM  #: "sim" (simulate) or "files" (ingest the recordings listed below)
    freespace: dict = field(default_factory=dict)  #: robot → recording path, {path, format, …}, or a list (episodes)
    contact: dict = field(default_factory=dict)  #: robot → recording path (source: files); the F/T sensor optional
    reference: dict = field(default_factory=dict)  #: robot → the contact run's trajectory, unloaded (files, no sensor)
    known_force: dict = field(default_factory=dict)  #: robot → [Fx, Fy, Fz]: a constant load in contact, base [N]
    rate_hz: float = 200.0  #: rate after down-sampling [Hz]
    val_frac: float = 0.1  #: validation fraction of free space (train = 1 − val − test)
    test_frac: float = 0.1  #: held-out test fraction of free space
    window: int = 1000  #: LSTM training window [samples] (the default 1000: 5 s at 200 Hz)

    @property
    def split_fractions(self) -> tuple[float, float, float]:
        """(train, validation, test) fractions of free space: train = 1 − val − test."""
        return (1.0 - self.val_frac - self.test_frac, self.val_frac, self.test_frac)


@dataclass
class LSTMParams:
    """The per-joint LSTM (the network of the authors' dvrk_force_estimation code; its Tanh output scale, max_torque,
    comes from the training data)."""

    hidden: int = 128  #: LSTM hidden size
    head: int = 64  #: width of the linear head
    epochs: int = 60  #: maximum epochs (paper: 1000)
    batch: int = 8  #: windows per batch, capped by the data (paper: 32,764 → one full batch per epoch)
    lr: float = 1e-3  #: Adam learning rate
    val_every: int = 5  #: validate every N epochs
    patience: int = 4  #: early stop after N validations without improvement
    plateau_patience: int = 2  #: reduce-on-plateau patience, in validations
    threads: int = 2  #: CPU cores for a fit's joints or a study's units (one torch thread each)
    precision: str = "fp32"  #: training arithmetic: "fp32", or "bf16" autocast (float32 master weights; see benchmarks)


@dataclass
class BaselineParams:
    """The three baselines."""

    bias_velocity_threshold: float = 0.0  #: fixed |q̇| threshold [rad/s; m/s]; 0 = the noise rule below
    bias_noise_multiple: float = 3.0  #: near-static = all |q̇_j| < this × the velocity-noise std of joint j
    vs_index: str = "flat"  #: FAISS index: "flat" (exact) or "ivf" (approximate)
    vs_nlist: int = 256  #: IVF cells (ivf only)
    vs_nprobe: int = 8  #: IVF cells searched (ivf only)
    vs_k: int = 1  #: neighbours averaged


@dataclass
class ModelBasedParams:
    """Beyond the paper: the identified-dynamics baseline and the hybrid (LSTM on its residual)."""

    coulomb_velocity: float = 0.01  #: velocity scale of the identified Coulomb term tanh(q̇ / v) [rad/s; m/s]
    accel_cutoff_hz: float = 20.0  #: low-pass of the causal q̈ (backward difference of q̇) [Hz]
    hybrid_epochs: int = 5  #: epochs of the hybrid's residual LSTM (at most lstm.epochs; its other keys from lstm)


@dataclass
class ForceParams:
    """τ residual → tip force."""

    damping: float = 1e-4  #: damped least-squares λ² for ill-conditioned J
    cond_threshold: float = 1e3  #: condition number above which damping is applied
    frame: str = "sensor"  #: evaluate in the "sensor" frame (as the paper) or "base"


@dataclass
class FilterParams:
    """Causal post-filter."""

    k: int = 30  #: simple moving average window [samples] (paper: 30)


@dataclass
class Params:
    """The whole ``params.yaml``."""

    seed: int = 0  #: one seed for simulation, splits and training
    robots: list = field(default_factory=lambda: ["classic", "si"])  #: arms to process
    variant: str = "default"  #: name shown in the book (default, smoke, paper)
    sim: SimParams = field(default_factory=SimParams)
    #: the simulated physics (forceest.base.world)
    world: _world.WorldParams = field(default_factory=_world.WorldParams)
    data: DataParams = field(default_factory=DataParams)
    lstm: LSTMParams = field(default_factory=LSTMParams)
    baselines: BaselineParams = field(default_factory=BaselineParams)
    model_based: ModelBasedParams = field(default_factory=ModelBasedParams)
    forces: ForceParams = field(default_factory=ForceParams)
    filter: FilterParams = field(default_factory=FilterParams)
    sensitivity: SensitivityParams = field(default_factory=SensitivityParams)
    tradeoff: TradeoffParams = field(default_factory=TradeoffParams)
    transfer: TransferParams = field(default_factory=TransferParams)
    curve: CurveParams = field(default_factory=CurveParams)
    replicates: ReplicateParams = field(default_factory=ReplicateParams)
    factorial: FactorialParams = field(default_factory=FactorialParams)


def _build(cls, values: Any, where: str, path: str):
    if not isinstance(values, dict):
        raise ConfigError(f"{path}: {where or 'top level'}: expected a mapping, got {short(values)}")
    hints = get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - names
    if unknown:
        import difflib

        bad = sorted(unknown)[0]
        key = f"{where}.{str(bad)[:80]}".lstrip(".")
        retired = getattr(cls, "RETIRED", {})
        if bad in retired:
            raise ConfigError(f"{path}: {key}: {retired[bad]}")
        near = difflib.get_close_matches(str(bad), sorted(names), n=1)
        hint = f" (did you mean '{near[0]}'?)" if near else ""
        raise ConfigError(f"{path}: {key}: unknown key{hint}; expected one of {sorted(names)}")
    kwargs = {}
    for name, value in values.items():
        key = f"{where}.{name}".lstrip(".")
        hint = hints[name]
        if dataclasses.is_dataclass(hint):
            kwargs[name] = _build(hint, value, key, path)
            continue
        kwargs[name] = _check(hint, value, key, path)
    return cls(**kwargs)


def _check(hint, value, key: str, path: str):
    text = str(hint)
    if hint is bool:
        ok = isinstance(value, bool)
    elif hint is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif hint is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        try:
            value = float(value) if ok else value
        except OverflowError:  # an integer of hundreds of digits: no float holds it
            raise ConfigError(f"{path}: {key}: expected a finite number, got {short(value)}") from None
    elif hint is str:
        ok = isinstance(value, str)
    elif "list" in text:
        ok = isinstance(value, list) or (value is None and "None" in text)
    elif "dict" in text:
        ok = isinstance(value, dict)
    else:
        ok = True
    if not ok:
        raise ConfigError(f"{path}: {key}: expected {getattr(hint, '__name__', text.replace('typing.', ''))}, got "
                          f"{short(value)}")
    if key in RULES:  # the one range table says what it allows, in its words (validate, _validate_ranges)
        return value
    if hint is float and not math.isfinite(value):  # .inf / .nan: no duration, rate or threshold is infinite
        raise ConfigError(f"{path}: {key}: expected a finite number, got {short(value)}")
    if hint is int and not abs(value) <= MAX_INT:  # 2**64 as a seed or 2**70 as a size overflowed in C++, later
        raise ConfigError(f"{path}: {key}: expected an integer of at most {MAX_INT:,} in size, got {short(value)}")
    return value


def _checker(path: str):
    def bad(key, expected, got):
        raise ConfigError(f"{path}: {key}: expected {expected}, got {short(got)}")
    return bad


_ABSENT = object()


def _dotted(p: Params, key: str):
    """The value of a dotted key, or _ABSENT where params.yaml has no such key (a rule of the CLI or a constructor)."""
    node = p
    for part in key.split("."):
        if not dataclasses.is_dataclass(node) or part not in {f.name for f in dataclasses.fields(node)}:
            return _ABSENT
        node = getattr(node, part)
    return node


def _validate_ranges(p: Params, bad) -> None:
    """Every key of the one range table (forceest.base.ranges.RULES) that params.yaml holds."""
    for key, rule in RULES.items():
        value = _dotted(p, key)
        if value is not _ABSENT and not rule.holds(value):
            bad(key, rule.expected(), value)


def _validate_run(p: Params, bad) -> None:
    """robots, data.* (what a single value's range cannot say)"""
    from forceest.base.names import ROBOTS, is_robot_name

    if not p.robots:
        bad("robots", f"at least one arm: {ROBOTS}", p.robots)
    for r in p.robots:
        if not is_robot_name(r):
            bad("robots", f"a list of arms: {ROBOTS}, or units of one kind named kind_label (si_a, si_b)", p.robots)
    if len(set(p.robots)) != len(p.robots):
        bad("robots", "each arm once", p.robots)
    for kind in ("freespace", "contact", "reference", "known_force"):
        for robot in getattr(p.data, kind):
            if not is_robot_name(robot):
                bad(f"data.{kind}", f"a mapping robot → recording with robots from {ROBOTS} (or units of them)",
                    robot)
            if kind in ("reference", "known_force") and p.data.source != FILES:
                bad(f"data.{kind}.{robot}", "data.source: files (a simulated contact set has its F/T sensor)",
                    p.data.source)
    for robot, f in p.data.known_force.items():
        if not (isinstance(f, list | tuple) and len(f) == 3 and all(map(RULES["known_force"].holds, f))):
            bad(f"data.known_force.{robot}", f"[Fx, Fy, Fz] in the base frame, each {RULES['known_force'].expected()}",
                f)


def validate(p: Params, path: str = "params.yaml") -> Params:
    """Range checks that types alone cannot express: the run and its data, the methods, the studies."""
    bad = _checker(path)
    _validate_ranges(p, bad)
    _validate_run(p, bad)
    validate_studies(p, bad)
    validate_budgets(p, bad)
    validate_curve(p, bad)
    validate_replicates(p, bad)
    validate_factorial(p, bad)
    _world.validate(p.world, bad)
    return p


def load_params(path: str | Path = "params.yaml") -> Params:
    """Read, type-check and range-check ``params.yaml``."""
    path = Path(path)
    from forceest.base.yamlio import read_yaml

    raw = read_yaml(path, ConfigError, "a params.yaml file") or {}
    return validate(_build(Params, raw, "", str(path)), str(path))


def params_from_dict(raw: dict, path: str = "<dict>") -> Params:
    """Build validated params from a mapping (used by notebooks and tests)."""
    return validate(_build(Params, raw, "", path), path)


def from_flat(flat: dict[str, Any], path: str = "<notebook parameters>") -> Params:
    """Params from dotted keys (``{"sim.freespace_s": 300}``); the rest keep their defaults.

    The notebooks receive their values from ``dvc.yaml`` as papermill parameters and build their params
    with this, so DVC sees exactly which keys each stage uses."""
    nested: dict = {}
    for key, value in flat.items():
        node = nested
        *heads, last = key.split(".")
        for h in heads:
            node = node.setdefault(h, {})
        node[last] = value
    return validate(_build(Params, nested, "", path), path)


def field_docs(cls) -> list[tuple[str, str, str]]:
    """(key, default, doc) for each field of a params class, from the ``#:`` comments."""
    import inspect

    src = inspect.getsource(cls).splitlines()
    docs, above = {}, []
    for line in src:
        s = line.strip()
        if s.startswith("#:"):  # a doc above its field, over one or more lines
            above.append(s[2:].strip())
        elif "#:" in s and ":" in s.split("#:")[0]:
            name = s.split(":")[0].strip()
            docs[name] = " ".join([*above, s.split("#:", 1)[1].strip()])
            above = []
        elif above and ":" in s:
            docs[s.split(":")[0].strip()] = " ".join(above)
            above = []
    return [(f.name, repr(f.default) if f.default is not dataclasses.MISSING else "…",
             docs.get(f.name, "")) for f in dataclasses.fields(cls)]


def _has_cuda() -> bool:
    import torch

    return torch.cuda.is_available()


def main(argv: list[str] | None = None) -> int:
    """``python -m forceest.base.config check params.yaml [--stamp FILE]``: validate the whole file.

    The pipeline's first stage (``params``, always run) calls this, so an unknown or misspelt key
    anywhere in ``params.yaml`` stops ``dvc repro`` before anything runs — not only in the stages
    that happen to read it. The stamp file's content never changes, so it re-runs nothing.
    """
    import sys

    ap = OneLineParser(prog="python -m forceest.base.config")
    ap.add_argument("action", choices=["check"])
    ap.add_argument("path", nargs="?", default="params.yaml")
    ap.add_argument("--stamp", type=Path, help="write this file when the params are valid")
    ap.add_argument("--pipeline", type=Path, help="copy dvc.yaml here (the book reads the copy: DVC refuses "
                    "dvc.yaml itself as a dependency)")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.path)
    except ConfigError as exc:
        print(visible(f"params: {exc}"), file=sys.stderr)
        return 2
    from forceest.base import compute, io

    if params.lstm.precision == "bf16" and not compute.has_avx512_core() and not _has_cuda():
        print(visible(f"params: {args.path}: {compute.BF16_REFUSED}"), file=sys.stderr)
        return 2

    inputs = {Path(args.path).resolve(): "the params file it checks", Path("dvc.yaml").resolve(): "dvc.yaml"}
    for flag, out in (("--stamp", args.stamp), ("--pipeline", args.pipeline)):
        if out is not None and Path(out).resolve() in inputs:  # the stamp once replaced params.yaml itself
            print(visible(f"params: {out}: {flag}: a file apart from the inputs (this is "
                          f"{inputs[Path(out).resolve()]}, which writing would replace; nothing was written)"),
                  file=sys.stderr)
            return 2
    pipeline = None
    if args.pipeline is not None:
        try:
            pipeline = Path("dvc.yaml").read_text()
        except OSError as exc:  # read here, so that a missing dvc.yaml is not told as an output that failed
            print(visible(f"params: dvc.yaml: cannot read it for --pipeline ({exc.strerror or exc})"), file=sys.stderr)
            return 2
    for flag, out, text in (("--stamp", args.stamp, "params.yaml: every key known, typed and in range\n"),
                            ("--pipeline", args.pipeline, pipeline)):
        if out is None:
            continue
        try:
            io.write_text(out, text)
        except OSError as exc:  # a read-only folder, a full disk: one line naming the file, no traceback
            print(visible(f"params: {exc.filename or out}: cannot write it ({exc.strerror or exc})"), file=sys.stderr)
            return 2
        except RecordingError as exc:  # io's own refusal (a device, a missing folder): the file and the flag
            print(visible(f"params: {exc.where}: {flag}: {exc.expected}"), file=sys.stderr)
            return 2
        except ValueError as exc:  # a path no file can have (a NUL byte)
            print(visible(f"params: {out}: {flag}: a file path ({exc})"), file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
