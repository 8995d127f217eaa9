"""Calibration of the simulated world's unknown parameters on the calibration half of the paper's numbers.

The search space is :data:`SPACE` (world parameters whose provenance is ``calibrated``, within their
physical ranges); the targets are ``forceest.base.paper.CALIBRATION_TARGETS``, read only through
``paper.calibration_target`` (``tests/test_calibration_split.py`` proves the objective reads nothing
else). One candidate is measured on every seed of :data:`SEEDS` (the same seeds for every candidate,
disjoint from the evaluation seeds' streams) with shorter simulations than the pipeline's
(:class:`Budget`); the objective is the mean over target groups of the squared residual in units of
max(tolerance, between-seed spread) — log-ratio units for positive targets. The optimiser is Optuna's
CMA-ES (``cmaes``) with a fixed budget of trials, shared by any number of worker processes through an
Optuna journal file (one machine) or a database URL (several).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfilt, sosfiltfilt

from forceest.analysis.transient import homing_response, transient_response
from forceest.base import paper
from forceest.base import world as W
from forceest.base.config import Params, params_from_dict
from forceest.base.names import AXES
from forceest.core.estimation import estimate_forces, score
from forceest.core.metrics import force_range
from forceest.data import preprocess as P
from forceest.data import schema as S
from forceest.estimators.factory import from_params
from forceest.robots import PSM
from forceest.sim import SimConfig, SimOptions, simulate
from forceest.sim import trajectories as traj
from forceest.sim.plant import ClosedLoop

#: dotted world key → (low, high, log scale): the calibrated parameters and their physical bounds
SPACE: dict[str, tuple[float, float, bool]] = {
    **{k: (lo, hi, k.endswith("scale") and "counter" not in k) for k, (lo, hi, src) in W.RANGES.items()
       if src == "calibrated"},
    **{f"contact.{r}.{i}": (*W.DEPTH_RANGE, True) for r in ("classic", "si") for i in (0, 1)},
}
#: calibration seeds: the same for every candidate; their streams (1_000_000 + …) never meet an evaluation seed's
SEEDS = (1, 2, 3)
SEED_BASE = 1_000_000


@dataclass(frozen=True)
class Budget:
    """The fixed size of one calibration: trials and the loop's simulation lengths."""

    trials: int = 220  #: candidates evaluated (all workers together): 20 CMA-ES generations of 11
    freespace_s: float = 40.0  #: free space per seed and robot [s]
    contact_s: float = 150.0  #: contact set per seed and robot [s]: Table II's (sim.contact_s), so its cells
    #: and ranges are measured on the duration the paper's were (a range grows with the recording: 20 s gave 1/1.5)
    repeat_s: float = 20.0  #: length of the Classic repeatability pair [s]
    sampler_seed: int = 0  #: CMA-ES seed


def apply(world: W.WorldParams, values: dict[str, float]) -> W.WorldParams:
    """A copy of ``world`` with the dotted keys of ``values`` set (``contact.si.0`` is a list entry),
    checked against the physical ranges as ``params.yaml`` is."""
    world = json.loads(json.dumps(dataclasses.asdict(world)))
    for key, v in values.items():
        parts = key.split(".")
        node = world
        for p in parts[:-1]:
            node = node[int(p)] if isinstance(node, list) else node[p]
        last = parts[-1]
        if isinstance(node, list):
            node[int(last)] = float(v)
        else:
            node[last] = float(v)
    return params_from_dict({"world": world}, "<calibration candidate>").world


def current(world: W.WorldParams) -> dict[str, float]:
    """The values of :data:`SPACE` in ``world``."""
    out = {}
    for key in SPACE:
        parts = key.split(".")
        v = W.get(world, ".".join(parts[:2])) if parts[0] == "contact" else W.get(world, key)
        out[key] = float(v[int(parts[2])]) if parts[0] == "contact" else float(v)
    return out


# --- measuring one candidate ------------------------------------------------------------------------

def _hf_rms(tau: np.ndarray, rate: float, cutoff: float = 10.0) -> np.ndarray:
    sos = butter(4, cutoff, btype="highpass", fs=rate, output="sos")
    return np.sqrt(np.mean(sosfiltfilt(sos, tau, axis=0) ** 2, axis=0))


def _repeatability(psm: PSM, options: SimOptions, seed: int, seconds: float) -> float:
    """Median tip-force difference of two runs of one trajectory (the WPI-AIM yardstick's protocol)."""
    rate = options.servo_rate
    rngs = [np.random.default_rng([SEED_BASE + seed, 7, i]) for i in range(3)]
    sp = traj.freespace(seconds, rate, rngs[0], teleop=options.world.teleop)
    loop = ClosedLoop(psm, np.stack([sp.q[0]] * 2), rngs[1:], options)
    out = loop.run(np.stack([sp.q] * 2), np.stack([sp.qd] * 2))
    sos = butter(4, 80.0, fs=rate, output="sos")
    dtau = sosfilt(sos, out["tau"][0] - out["tau"][1], axis=0)[:: int(rate / 200)]
    q = out["q"][0][:: int(rate / 200)]
    forces = np.stack([np.linalg.solve(psm.spatial_jacobian(qi).T, d)[:3] for qi, d in zip(q, dtau, strict=True)])
    return float(np.median(np.linalg.norm(forces, axis=1)))


def table2_cells(frame, name: str) -> dict[str, float]:
    """The calibration half of Table II for one arm from its contact-set forces, scored as the report scores Table II
    (``estimation.score``: the paper's protocol per method; the sensor force's range); a test holds the two equal."""
    out = {f"table2_{method}_{name}_{a}": float(v) for method in ("measured_only", "bias")
           for a, v in zip(AXES, score(frame, name, method), strict=True)}
    rng = force_range(frame[[f"truth_{a}" for a in AXES]].to_numpy())
    out.update({f"table2_range_{name}_{a}": float(v) for a, v in zip(AXES, rng, strict=True)})
    return out


def _robot_targets(params: Params, psm: PSM, options: SimOptions, seed: int, budget: Budget) -> dict:
    name, rate = psm.name, params.data.rate_hz
    fs = P.resample(simulate(psm, "freespace", budget.freespace_s, seed=SEED_BASE + 10 * seed,
                             options=options, config=SimConfig(episode_s=budget.freespace_s)), rate)
    ct = P.resample(simulate(psm, "contact", budget.contact_s, seed=SEED_BASE + 10 * seed + 1, options=options),
                    rate)
    ests = {m: e.fit(fs) for m, e in from_params(params, progress=False, methods=("measured_only", "bias")).items()}
    bias = ests["bias"]
    out = {f"bias_{name}_j{j + 1}": float(bias.bias_[j]) for j in range(3)}
    tau = fs.array(S.TAU)[:, :3]
    if name == "si":
        out.update({f"range_si_j{j + 1}": float(np.ptp(tau[:, j])) for j in range(3)})
    else:
        out.update({f"effort_hf_classic_j{j + 1}": float(v) for j, v in enumerate(_hf_rms(tau, rate))})
        out["repeatability_classic"] = _repeatability(psm, options, seed, budget.repeat_s)
    out.update(table2_cells(estimate_forces(params, ct, ests)[0], name))
    tr = transient_response(simulate(psm, "transient", params.sim.transient_s, seed=SEED_BASE + 10 * seed + 2,
                                     options=options))
    out[f"transient_settle_{name}"], out[f"hold_{name}"] = tr.t95, tr.hold_torque
    if name == "si":
        hm = homing_response(simulate(psm, "pid_step", params.sim.pid_step_s, seed=SEED_BASE + 10 * seed + 3,
                                      options=options))
        out["homing_overshoot_si"], out["homing_settle_si"] = hm.overshoot, hm.settle_time
    return out


def measure(params: Params, world: W.WorldParams, seed: int, budget: Budget = Budget()) -> dict[str, float]:
    """Every calibration target's simulated value for ``world`` on one calibration seed."""
    options = SimOptions.from_params(params.sim, world)
    out: dict[str, float] = {}
    for robot in ("classic", "si"):
        out.update(_robot_targets(params, PSM.from_name(robot, world), options, seed, budget))
    return out


# --- the objective: calibration targets only -----------------------------------------------------------

def residuals(measured: list[dict[str, float]]) -> dict[str, dict]:
    """Per calibration target: ours (mean over seeds), its spread, the residual, tolerance, z and reached."""
    out = {}
    for name in paper.CALIBRATION_TARGETS:
        target = paper.calibration_target(name)
        vals = np.array([m[name] for m in measured if name in m], dtype=float)
        if target.kind == "log":
            logs = np.log(np.maximum(vals, 1e-12))
            r, tol = float(logs.mean() - np.log(target.value)), float(np.log1p(paper.REACH))
            sd = float(logs.std(ddof=1)) if len(vals) > 1 else 0.0
        else:
            r, tol = float(vals.mean() - target.value), max(paper.REACH * abs(target.value), target.floor)
            sd = float(vals.std(ddof=1)) if len(vals) > 1 else 0.0
        out[name] = {"ours": float(vals.mean()), "spread": sd, "residual": r, "tolerance": tol,
                     "z": r / max(tol, sd), "reached": bool(abs(r) <= tol), "group": target.group}
    return out


def objective(measured: list[dict[str, float]]) -> float:
    """Mean over target groups of the mean squared z of the group's targets (each group weighs the same)."""
    res = residuals(measured)
    groups: dict[str, list[float]] = {}
    for r in res.values():
        groups.setdefault(r["group"], []).append(r["z"] ** 2)
    return float(np.mean([np.mean(v) for v in groups.values()]))


#: the modules whose code a measurement runs, by name (each found wherever it sits in the package, so moving one to
#: another subpackage keeps the calibration): editing one's code makes the committed calibration stale
MEASURED_CODE = ("calibration", "transient", "plant", "kernels", "friction", "trajectories", "experiments", "params",
                 "psm", "world", "preprocess", "baselines", "forces", "estimation")


def measured_files() -> dict:
    """Module name of :data:`MEASURED_CODE` → its file in the package (each name must be one file's)."""
    from pathlib import Path

    package = Path(__file__).resolve().parents[1]
    out = {}
    for name in MEASURED_CODE:
        found = sorted(p for p in package.rglob(f"{name}.py") if "__pycache__" not in p.parts)
        if len(found) != 1:
            raise RuntimeError(f"the measured module {name!r} must be one file of the package, found {found}")
        out[name] = found[0]
    return out


def fixed_world(world: W.WorldParams) -> dict:
    """The world's declared and inferred parameters and switches (everything but :data:`SPACE`), flat."""
    flat = _flat(dataclasses.asdict(world))
    return {k: v for k, v in flat.items() if k not in SPACE and not k.startswith("contact.")}


def inputs_hash(params: Params, budget: Budget) -> str:
    """sha256 of everything a calibration result depends on but its own output: the targets, the space,
    the seeds, the budget, the world's fixed parameters, the loop's settings and the measured code."""
    code = {m: hashlib.sha256(_code_only(path).encode()).hexdigest() for m, path in measured_files().items()}
    blob = {"targets": {k: dataclasses.asdict(v) for k, v in paper.CALIBRATION_TARGETS.items()},
            "space": SPACE, "seeds": SEEDS, "budget": dataclasses.asdict(budget),
            "world_fixed": fixed_world(params.world),
            "loop": {"transient_s": params.sim.transient_s, "pid_step_s": params.sim.pid_step_s,
                     "rate_hz": params.data.rate_hz, "baselines": dataclasses.asdict(params.baselines),
                     "forces": dataclasses.asdict(params.forces), "sim_switches": [params.sim.gravity_feedforward,
                                                                                  params.sim.pwm_ripple]},
            "code": code}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _code_only(path) -> str:
    """The code of a module without its comments and docstrings (``ast.dump``): editing a document does not make
    the calibration stale, editing what runs does. Imports are read as what they bind: one name per statement, the
    package's own without their subpackage path (``from forceest.sim.plant import ClosedLoop`` as ``from forceest
    import ClosedLoop``), each run of consecutive imports in a sorted order — so moving a module to another
    subpackage, and the import sorting that follows, leave the calibration valid (every measured module's code is
    hashed itself)."""
    import ast

    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            body = body[1:] or [ast.Pass()]
        node.body = _imports_normalised(body)
    return ast.dump(tree)


def _imports_normalised(body: list) -> list:
    """``body`` with each run of consecutive import statements as one import per bound name, sorted."""
    import ast

    def own(name):
        return "forceest" if name and name.split(".")[0] == "forceest" else name

    out, run = [], []
    for stmt in body:
        if isinstance(stmt, ast.ImportFrom):
            run += [ast.ImportFrom(module=own(stmt.module), names=[a], level=stmt.level) for a in stmt.names]
        elif isinstance(stmt, ast.Import):
            run += [ast.Import(names=[ast.alias(name=own(a.name), asname=a.asname)]) for a in stmt.names]
        else:
            out += sorted(run, key=ast.dump) + [stmt]
            run = []
    return out + sorted(run, key=ast.dump)


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        out.update(_flat(v, key + ".") if isinstance(v, dict) else {key: v})
    return out
