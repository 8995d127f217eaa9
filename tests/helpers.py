"""Small synthetic recordings with known answers."""

from __future__ import annotations

import numpy as np
import pandas as pd

from forceest.data import schema


def synthetic(n: int = 4000, rate: float = 200.0, seed: int = 0, robot: str = "si", episodes: int = 1,
              fn=None) -> schema.Recording:
    """Random smooth joint motion; τ = fn(q, qd) (default: a known nonlinear function)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    freqs = rng.uniform(0.1, 0.6, 6)
    phase = rng.uniform(0, 2 * np.pi, 6)
    q = 0.5 * np.sin(2 * np.pi * freqs * t[:, None] + phase)
    q[:, 2] = 0.12 + 0.05 * np.sin(2 * np.pi * freqs[2] * t + phase[2])
    qd = np.gradient(q, 1 / rate, axis=0)
    if fn is None:
        def fn(q, qd):
            tau = np.zeros_like(q)
            tau[:, 0] = 2.0 * np.sin(q[:, 1]) + 0.5 * qd[:, 0]
            tau[:, 1] = 1.5 * np.cos(q[:, 0]) - 0.3 * qd[:, 1]
            tau[:, 2] = 3.0 * q[:, 2] + 0.1 * np.tanh(10 * qd[:, 2])
            tau[:, 3:] = 0.05 * q[:, 3:]
            return tau
    tau = fn(q, qd)
    data = {"t": t, "episode": np.repeat(np.arange(episodes), int(np.ceil(n / episodes)))[:n]}
    for group, arr in ((schema.Q, q), (schema.QD, qd), (schema.TAU, tau)):
        data.update({c: arr[:, i] for i, c in enumerate(group)})
    meta = {"robot": robot, "source": "sim", "rate_hz": rate, "kind": "synthetic"}
    return schema.validate(schema.Recording(pd.DataFrame(data), meta))


def lab_csv(path, robot: str = "classic", seed: int = 0, seconds: float = 30.0, rate: float = 200.0,
            payload=None, drop: int = 0, fmt: str = "%.17g", psm=None):
    """A file shaped like a public dVRK identification recording: no header, no time column, 21 columns
    (q, q̇, τ of the six joints plus the jaw, in that order), at ``rate``. Generated from the simulator's
    free space; ``payload`` (the force of the tip on a load, base frame [N]) adds Jᵀ·[F, 0] to the measured
    efforts along the same trajectory; ``drop`` removes the first samples (a run started later); ``psm``: another
    arm of the kind (a unit with other masses and friction) instead of the calibrated one."""
    from forceest.data import preprocess
    from forceest.robots import PSM
    from forceest.sim import SimConfig, simulate

    recorded = simulate(psm or robot, "freespace", seconds, seed, config=SimConfig(episode_s=seconds))
    rec = preprocess.resample(recorded, rate)
    q, qd, tau = rec.array(schema.Q), rec.array(schema.QD), rec.array(schema.TAU)
    if payload is not None:
        psm = PSM.from_name(robot)
        wrench = np.r_[np.asarray(payload, dtype=float), 0.0, 0.0, 0.0]
        tau = tau + np.stack([psm.spatial_jacobian(x).T @ wrench for x in q])
    t = np.arange(len(q)) / rate
    jaw = 0.3 + 0.2 * np.sin(2 * np.pi * 0.4 * t)
    cols = [q, jaw[:, None], qd, np.gradient(jaw, 1 / rate)[:, None], tau, 0.01 * jaw[:, None]]
    table = np.hstack(cols)[drop:]
    np.savetxt(path, table, delimiter=",", fmt=fmt)
    return rec, table


#: the mapping of such a file: canonical name → 0-based column
LAB_MAPPING = {**{f"q{j}": j - 1 for j in range(1, 7)}, **{f"qd{j}": 7 + j - 1 for j in range(1, 7)},
               **{f"tau{j}": 14 + j - 1 for j in range(1, 7)}}
