"""Why is the Si noisier? Ablations of the authors' two hypotheses (paper, claim 7).

One factor at a time: the Si as recorded; without PWM ripple; with gravity feed-forward; with
the Classic's gains (P, D and no integral, without feed-forward); all three changes together;
and the Classic. For each we simulate the same free-space motion and measure the *force-noise floor*: the part
of the measured effort above the operator's bandwidth (≥ 5 Hz, after the same causal
preprocessing as the pipeline), mapped to the tip through J⁻ᵀ. No estimator can predict that
part from (q, q̇), so it bounds every method from below.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from forceest.base.world import WorldParams
from forceest.core.forces import jacobians, wrench_from_residual
from forceest.core.metrics import block_starts, bootstrap_mean_square, interval
from forceest.data import schema
from forceest.data.preprocess import resample
from forceest.robots import PSM
from forceest.sim import SimOptions, simulate

VARIANTS = ("si", "si_no_ripple", "si_gravity_ff", "si_classic_gains", "si_all", "classic")
#: effect name → the variant that changes only that factor (``all``: the three together)
EFFECTS = {"no_ripple": "si_no_ripple", "gravity_ff": "si_gravity_ff", "classic_gains": "si_classic_gains",
           "all": "si_all"}


def _variant(name: str, world: WorldParams | None = None) -> tuple[PSM, SimOptions]:
    world = world if world is not None else WorldParams()
    if name == "classic":
        return PSM.from_name("classic", world), SimOptions(world=world)
    robot = PSM.from_name("si", world)
    cl = PSM.from_name("classic", world).spec
    classic_gains = PSM(dataclasses.replace(robot.spec, kp=cl.kp, kd=cl.kd, ki=cl.ki))
    return {"si": (robot, SimOptions(world=world)),
            "si_no_ripple": (robot, SimOptions(pwm_ripple=False, world=world)),
            "si_gravity_ff": (robot, SimOptions(gravity_feedforward=True, world=world)),
            "si_classic_gains": (classic_gains, SimOptions(world=world)),
            "si_all": (classic_gains, SimOptions(gravity_feedforward=True, pwm_ripple=False, world=world))}[name]


def force_noise_floor(rec: schema.Recording, rate_hz: float = 200.0, cutoff_hz: float = 5.0,
                      skip_s: float = 1.0) -> dict:
    """High-frequency part of the measured effort (joints 1–3), as a tip force [N RMS].

    The first ``skip_s`` seconds (the arm leaving its rest pose) are left out.
    """
    r = resample(rec, rate_hz)
    r = schema.Recording(r.frame[r.frame["t"] >= r.frame["t"].iloc[0] + skip_s].reset_index(drop=True), r.meta)
    tau = r.array(schema.TAU)
    n = int(round(rate_hz / cutoff_hz)) | 1  # centred moving average of 1/cutoff s (odd length)
    kernel = np.ones(n) / n
    smooth = np.column_stack([np.convolve(tau[:, j], kernel, mode="valid") for j in range(6)])
    half = n // 2
    hf = tau[half:len(tau) - half] - smooth
    hf[:, 3:] = 0.0  # wrist effort: too small to matter at the tip, and tool-specific
    force = wrench_from_residual(hf, jacobians(r)[half:len(tau) - half])[:, :3]
    return {"force_noise": float(np.sqrt(np.mean(np.sum(force**2, axis=1)))),
            "torque_noise": np.sqrt(np.mean(hf[:, :3] ** 2, axis=0)).tolist(),
            "force_sq": np.sum(force**2, axis=1)}


def run_ablation(duration: float = 20.0, seed: int = 0, n_boot: int = 500, block: int = 200,
                 world: WorldParams | None = None) -> tuple[dict, dict]:
    """Force-noise floor of every variant on the same seeded free-space motion, and the effect
    of each factor: the drop of the Si's floor [N], with moving-block bootstrap replicates. All
    variants follow the same seeded motion sample for sample, so the replicates are paired (the
    same time blocks for every variant) and a difference is bootstrapped block by block."""
    floors, reps = {}, {}
    for name in VARIANTS:
        robot, opts = _variant(name, world)
        rec = simulate(robot, "freespace", duration, seed=seed, options=opts)
        res = force_noise_floor(rec)
        sq = res.pop("force_sq")
        starts = block_starts(len(sq), block, n_boot, seed=seed)  # the same blocks for every variant
        reps[name] = np.sqrt(bootstrap_mean_square(sq, starts, block)[:, 0])
        lo, hi = interval(reps[name])
        floors[name] = {**res, "ci_low": lo, "ci_high": hi}
    effects = {}
    for effect, name in EFFECTS.items():
        d = reps["si"] - reps[name]
        lo, hi = interval(d)
        effects[effect] = {"variant": name, "reduction": floors["si"]["force_noise"] - floors[name]["force_noise"],
                           "ci_low": lo, "ci_high": hi, "replicates": np.round(d, 6).tolist()}
    return floors, effects
