"""The parameters of the studies beyond the main pipeline (``sensitivity:``, ``tradeoff:``, ``transfer:``,
``curve:``, ``replicates:``, ``factorial:`` of ``params.yaml``): their keys, documented once, and their range checks.
Part of :mod:`forceest.base.config`, which holds them in :class:`~forceest.base.config.Params` and re-exports them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from forceest.base.names import ROBOTS, SIM


@dataclass
class SensitivityParams:
    """The sensitivity sweep (``results/sensitivity``): the main run with one factor changed at a time, at the main
    run's sizes and seed. Each list holds the factor's levels, its base (the main run's) among them."""

    si_friction: list = field(default_factory=lambda: [1.0, 2.0])  #: × Si Coulomb friction (joints 1–3); base 1
    sense_noise: list = field(default_factory=lambda: [1.0, 2.0])  #: × current-sense noise; base 1
    contact_speed: list = field(default_factory=lambda: [0.25, 1.0])  #: × operator stroke rate in contact; base 1
    ft_calibration_deg: list = field(default_factory=lambda: [0.25, 2.0])  #: sensor-to-base calibration error [deg]

    #: keys of earlier versions and where what they set went: a params file that still has one is told so
    RETIRED: ClassVar[dict[str, str]] = {
        **{k: "no longer a key: the sweep runs at the main run's sizes (sim.freespace_s, sim.contact_s, lstm.*); "
              "the unit-transfer study's own sizes are transfer.freespace_s / contact_s / epochs / batch"
           for k in ("freespace_s", "contact_s", "epochs", "batch")},
        **{k: "no longer a factor of the sweep: the learning curve (curve.minutes, curve.epochs) measures the "
              "free-space minutes and the training budget" for k in ("freespace_min", "epochs_x")}}


#: the sweep's factors and their base levels: the main run's (``forceest.studies.sensitivity.design`` says what each
#: scales)
SENSITIVITY_BASE = {"si_friction": 1.0, "sense_noise": 1.0, "contact_speed": 1.0, "ft_calibration_deg": 0.25}


@dataclass
class TradeoffParams:
    """Beyond the paper: the post-filter's accuracy–latency trade-off (``results/tradeoff``)."""

    k_max: int = 60  #: longest SMA of the sweep [samples]; the other families span the same delays


@dataclass
class TransferParams:
    """Beyond the paper: unit-to-unit transfer (``results/transfer``), at smaller sizes than the main run."""

    robot: str = "si"  #: the robot whose two simulated units are compared
    spread: float = 0.1  #: unit B's link masses and friction differ from unit A's by ± this fraction
    freespace_s: float = 60.0  #: free space each unit's estimators are fitted on [s]
    contact_s: float = 30.0  #: each unit's contact set [s]
    epochs: int = 10  #: LSTM epochs of each unit's fit
    batch: int = 1  #: windows per batch of each unit's fit (same cost per epoch as larger batches on a CPU, more steps)
    finetune_s: list = field(default_factory=lambda: [30.0, 120.0, 300.0])  #: new-unit free space to fine-tune on [s]
    finetune_steps: int = 16  #: gradient steps (windows, batch 1) of each fine-tuning, whatever its data


@dataclass
class CurveParams:
    """The NN's learning curve (``results/curve``): Table II's RMSE against free-space minutes and epochs."""

    minutes: list = field(default_factory=lambda: [0.75, 1.5])  #: free-space sizes fitted [min], beside the main run's
    replicates: int = 3  #: independent free-space recordings (and network seeds) per size
    epochs: list = field(default_factory=lambda: [10, 20, 30, 40, 50, 60])  #: NN budgets (epoch axis), × lstm.val_every
    epoch_minutes: float = 0.75  #: the size of the epoch axis [min] (trains to max(epochs))
    paper_minutes: float = 50.0  #: where the data axis is extrapolated (the paper's ~50 min per robot)
    paper_epochs: int = 1000  #: where the epoch axis is extrapolated (the paper's 1000 epochs)


@dataclass
class ReplicateParams:
    """Independent replicates of the main run (``results/replicates``): the claims' unit of inference."""

    #: replicates beside the main run: replicate r (1 … count) is the main run under run seed ``seed + 1000·r``
    #: (new recordings, the experiments of claims 5–7, every estimator refitted). Simulated data only: with
    #: ``data.source: files`` there are none (a lab's recordings are one replicate). 0: the claims rest on the main run
    count: int = 2


@dataclass
class FactorialParams:
    """The sensitivity design (``results/factorial``): a replicated 2^(6−1) fractional factorial over six factors,
    each at two levels, the first of which is the main run's (so the all-first corner is the main run)."""

    #: replicates of each of the 32 corners (replicate r runs seed + 1000·r, the seeds of ``replicates:``); each
    #: corner costs about a main run's data and training of both arms. 0: the design is not run (default); else ≥ 2
    replicates: int = 0
    friction: list = field(default_factory=lambda: [1.0, 2.0])  #: × Coulomb friction of joints 1–3 (both arms)
    effort_noise: list = field(default_factory=lambda: [1.0, 2.0])  #: × current-sense (effort) noise
    rests: list = field(default_factory=lambda: [True, False])  #: the operator's holds in free space and contact
    contact_speed: list = field(default_factory=lambda: [1.0, 0.25])  #: × operator stroke rate in contact
    mass_scale: list = field(default_factory=lambda: [1.0, 1.2])  #: × every link's mass and inertia (gravity load)
    #: × lstm.epochs (the training budget; early stopping keeps the best epoch, which the training notebooks show
    #: per joint: a budget binds only below it)
    epochs_x: list = field(default_factory=lambda: [1.0, 0.25])


#: factor → the main run's level, which must be the factor's first (the rests' is the world's: world.teleop.rest)
FACTORIAL_BASE = {"friction": 1.0, "effort_noise": 1.0, "contact_speed": 1.0, "mass_scale": 1.0, "epochs_x": 1.0}


def validate_budgets(p, bad) -> None:
    """The epochs and seeds a study derives from its keys are epochs and seeds by the one range table (an epoch
    budget of 2,000,000 passed the checker and failed in the stage, naming lstm.epochs)."""
    from forceest.base.ranges import RULES

    epochs, seed = RULES["lstm.epochs"], RULES["seed"]
    derived = {"transfer.epochs": [p.transfer.epochs] if isinstance(p.transfer.epochs, int | float) else [None],
               "curve.epochs": list(p.curve.epochs),
               "lstm.epochs × factorial.epochs_x": [p.lstm.epochs * x for x in p.factorial.epochs_x
                                                     if isinstance(x, int | float)]}
    for key, budgets in derived.items():
        if not all(epochs.holds(max(1, int(round(b)))) if isinstance(b, int | float) else False for b in budgets):
            bad(key, f"epoch budgets of {epochs.expected()}", budgets)
    most = max(p.replicates.count, p.curve.replicates, p.factorial.replicates)
    if not seed.holds(p.seed + REPLICATE_SEED_STRIDE * most):
        bad("seed", f"a seed whose replicates' run seeds (seed + {REPLICATE_SEED_STRIDE} × r, r up to {most}) are "
            f"seeds too: {seed.expected()}", p.seed)


def validate_factorial(p, bad) -> None:
    """factorial.*"""
    fp = p.factorial
    if not (fp.replicates == 0 or 2 <= fp.replicates <= 10):
        bad("factorial.replicates", "0 (not run) or a count in [2, 10]: each replicate is 32 corners, each about a "
            "main run, and one replicate leaves no seed-to-seed error to put intervals on", fp.replicates)
    for key, base in FACTORIAL_BASE.items():
        levels = getattr(fp, key)
        if not (positive_levels(levels, 1e3) and len(levels) == 2 and levels[0] == base and levels[1] != base):
            bad(f"factorial.{key}", f"two levels [main run's, other]: the first {base:g} (the main run), the "
                "second another non-negative number below 1e3", levels)
    if fp.contact_speed[1] <= 0 or fp.mass_scale[1] <= 0 or fp.epochs_x[1] <= 0:
        bad("factorial.contact_speed / mass_scale / epochs_x", "second levels > 0",
            (fp.contact_speed, fp.mass_scale, fp.epochs_x))
    rest = p.world.teleop.rest
    if not (len(fp.rests) == 2 and all(isinstance(v, bool) for v in fp.rests) and fp.rests == [rest, not rest]):
        bad("factorial.rests", f"[{str(rest).lower()}, {str(not rest).lower()}]: the main run's world.teleop.rest "
            "first, then the other", fp.rests)


#: run seed of replicate r: seed + REPLICATE_SEED_STRIDE · r (distinct from the main run's and from each other, so
#: no two recordings of one run share a noise draw: forceest.base.names.stream_seed)
REPLICATE_SEED_STRIDE = 1000


def replicate_seeds(p) -> list[int]:
    """The run seeds of the replicates of params ``p`` ([] for a lab's own recordings)."""
    if p.data.source != SIM:
        return []
    return [p.seed + REPLICATE_SEED_STRIDE * r for r in range(1, p.replicates.count + 1)]


def validate_replicates(p, bad) -> None:
    """replicates.*"""
    if not 0 <= p.replicates.count <= 50:
        bad("replicates.count", "a count of replicates in [0, 50] (each costs a main run's data and training)",
            p.replicates.count)


def positive_levels(levels, upper: float = float("inf")) -> bool:
    return bool(levels) and all(isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < upper
                                for v in levels)


def validate_studies(p, bad) -> None:
    """sensitivity.*, tradeoff.*, transfer.*"""
    sp = p.sensitivity
    for key, base in SENSITIVITY_BASE.items():
        levels = getattr(sp, key)
        if not positive_levels(levels) or base not in levels or (key != "ft_calibration_deg" and min(levels) <= 0):
            kind = "non-negative" if key == "ft_calibration_deg" else "positive"
            bad(f"sensitivity.{key}", f"a list of {kind} levels holding the main run's level {base:g} (the sweep's "
                "base is the main run)", levels)
    if not 30 <= p.tradeoff.k_max <= 200:
        bad("tradeoff.k_max", "an SMA length in [30, 200] (the paper's k = 30 is the reference; the latency "
            "search stops at 200 samples)", p.tradeoff.k_max)
    tp = p.transfer
    if tp.robot not in ROBOTS:
        bad("transfer.robot", f"one of {ROBOTS}", tp.robot)
    if not 0 < tp.spread < 1:
        bad("transfer.spread", "a fraction in (0, 1)", tp.spread)
    if not (tp.freespace_s > 0 and tp.contact_s > 0 and tp.finetune_steps >= 1 and tp.batch >= 1):
        bad("transfer.freespace_s / contact_s / finetune_steps / batch", "positive sizes",
            (tp.freespace_s, tp.contact_s, tp.finetune_steps, tp.batch))
    if not positive_levels(tp.finetune_s, 1e5) or min(tp.finetune_s) <= 0:
        bad("transfer.finetune_s", "a non-empty list of durations in (0, 1e5) s", tp.finetune_s)
    window_s = p.data.window / p.data.rate_hz  # checked before anything is simulated or fitted
    if min(tp.finetune_s) < window_s:
        bad("transfer.finetune_s / data.window", f"fine-tuning durations of at least one LSTM window (data.window = "
            f"{p.data.window:,} samples at data.rate_hz = {p.data.rate_hz:g} Hz is {window_s:g} s; the shortest "
            f"duration is {min(tp.finetune_s):g} s): a longer duration or a shorter window", tp.finetune_s)
    if tp.freespace_s > 1e5:
        bad("transfer.freespace_s", "a duration below 1e5 s", tp.freespace_s)
    if tp.freespace_s < 3 * window_s:
        bad("transfer.freespace_s / data.window", f"a transfer free space of at least 3 LSTM windows to split into "
            f"train / val / test (data.window = {p.data.window:,} samples at data.rate_hz = {p.data.rate_hz:g} Hz is "
            f"{window_s:g} s, so {3 * window_s:g} s): a longer duration or a shorter window", tp.freespace_s)


def curve_size_splits(p, minutes: float) -> bool:
    """Whether the curve stage can split ``minutes`` of free space (analysis.curve.one_size): the cut points of
    ``preprocess.split`` (which this layer may not import; tests/test_ranges.py holds the two to the same answer, size
    by size) on as many rows, in the simulator's episodes (the curve simulates its free space, a lab's run too),
    leave a validation and a test split once the cuts snap to whole LSTM windows."""
    import numpy as np

    n, window = int(round(60.0 * minutes * p.data.rate_hz)), p.data.window  # analysis.transfer.first_seconds
    if n < 3 * window:
        return False
    per_episode = max(int(round(p.sim.episode_s * p.data.rate_hz)), 1)  # the curve always simulates its free space
    cuts = []
    for frac in np.cumsum(p.data.split_fractions)[:-1]:
        i = int(round(frac * n))
        back = (i % per_episode) % window  # the sample's index within its episode, to the window before it
        i = i - back if back < window / 2 or i - back + window > n else i - back + window
        cuts.append(int(np.clip(i, 1, n - 1)))
    return cuts[0] < cuts[1] < n


def validate_curve(p, bad) -> None:
    """curve.*"""
    cp, lp = p.curve, p.lstm
    window_s = p.data.window / p.data.rate_hz
    if not positive_levels(cp.minutes, 1e4):
        bad("curve.minutes", "a non-empty list of sizes in (0, 1e4) min", cp.minutes)
    if not all(map(lambda m: curve_size_splits(p, m), cp.minutes)):
        bad("curve.minutes / data.window", f"sizes each large enough that its validation and test fractions "
            f"({p.data.val_frac:g}, {p.data.test_frac:g}) hold whole LSTM windows once the cuts snap to them "
            f"(data.window = {p.data.window:,} samples is {window_s:g} s): larger sizes or a shorter window",
            cp.minutes)
    if not 1 <= cp.replicates <= 100:
        bad("curve.replicates", "a count in [1, 100]", cp.replicates)
    if (not cp.epochs or not all(isinstance(e, int) and not isinstance(e, bool) and e >= 1 for e in cp.epochs)
            or any(e % lp.val_every for e in cp.epochs)):
        bad("curve.epochs", f"a non-empty list of epoch budgets, multiples of lstm.val_every ({lp.val_every})",
            cp.epochs)
    if cp.epoch_minutes not in cp.minutes:
        bad("curve.epoch_minutes", f"one of curve.minutes {cp.minutes}", cp.epoch_minutes)
    if not (cp.paper_minutes > 0 and cp.paper_epochs >= 1):
        bad("curve.paper_minutes / paper_epochs", "positive sizes", (cp.paper_minutes, cp.paper_epochs))
