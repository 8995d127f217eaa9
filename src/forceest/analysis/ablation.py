"""Why is the Si noisier? Ablations of the authors' two hypotheses (FACTS §1 claim 7).

For each variant of the Si (as recorded; no PWM ripple; gravity feed-forward; the Classic's
gains) we simulate the same free-space motion and measure the *force-noise floor*: the part
of the measured effort above the operator's bandwidth (≥ 5 Hz, after the same causal
preprocessing as the pipeline), mapped to the tip through J⁻ᵀ. No estimator can predict that
part from (q, q̇), so it bounds every method from below.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from forceest.data import schema as S
from forceest.data.preprocess import resample
from forceest.forces import jacobians, wrench_from_residual
from forceest.robots import PSM
from forceest.sim import SimOptions, simulate

VARIANTS = ("si", "si_no_ripple", "si_gravity_ff", "si_classic_gains", "classic")


def _variant(name: str) -> tuple[PSM, SimOptions]:
    if name == "classic":
        return PSM.from_name("classic"), SimOptions()
    robot = PSM.from_name("si")
    if name == "si_no_ripple":
        return robot, SimOptions(pwm_ripple=False)
    if name == "si_gravity_ff":
        return robot, SimOptions(gravity_feedforward=True)
    if name == "si_classic_gains":
        cl = PSM.from_name("classic").spec
        spec = dataclasses.replace(robot.spec, kp=cl.kp, kd=cl.kd)
        return PSM(spec), SimOptions(gravity_feedforward=True)  # low gains cannot hold the Si alone
    return robot, SimOptions()


def force_noise_floor(rec: S.Recording, rate_hz: float = 200.0, cutoff_hz: float = 5.0) -> dict:
    """High-frequency part of the measured effort (joints 1–3), as a tip force [N RMS]."""
    r = resample(rec, rate_hz)
    tau = r.array(S.TAU)
    n = int(round(rate_hz / cutoff_hz)) | 1  # centred moving average of 1/cutoff s (odd length)
    kernel = np.ones(n) / n
    smooth = np.column_stack([np.convolve(tau[:, j], kernel, mode="valid") for j in range(6)])
    half = n // 2
    hf = tau[half:len(tau) - half] - smooth
    hf[:, 3:] = 0.0  # wrist effort: too small to matter at the tip, and tool-specific
    force = wrench_from_residual(hf, jacobians(r)[half:len(tau) - half])[:, :3]
    return {"force_noise": float(np.sqrt(np.mean(np.sum(force**2, axis=1)))),
            "torque_noise": np.sqrt(np.mean(hf[:, :3] ** 2, axis=0)).tolist()}


def run_ablation(duration: float = 20.0, seed: int = 0) -> dict:
    """Force-noise floor of every variant on the same seeded free-space motion."""
    out = {}
    for name in VARIANTS:
        robot, opts = _variant(name)
        rec = simulate(robot, "freespace", duration, seed=seed, options=opts)
        out[name] = force_noise_floor(rec)
    return out
