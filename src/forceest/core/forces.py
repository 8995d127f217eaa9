"""τ residual → tool-tip force: F = J⁻ᵀ (τ − τ̂), damped where J is ill-conditioned.

With the dVRK spatial Jacobian (or the tip Jacobian in base axes) the first three entries
of J⁻ᵀ·r are the force of the tip on the environment in base-frame axes [N], whatever the
reference point of the moment part.
"""

from __future__ import annotations

import numpy as np

from forceest.data import schema as S
from forceest.data.schema import Recording


def wrench_from_residual(residual: np.ndarray, jac: np.ndarray, damping: float = 1e-4,
                         cond_threshold: float = 1e3) -> np.ndarray:
    """Solve Jᵀ w = r per sample; (n, 6) residual, (n, 6, 6) Jacobians → (n, 6) wrenches.

    Where cond(J) > ``cond_threshold``: damped least squares w = J (JᵀJ + λ² I)⁻¹ r.
    """
    residual = np.asarray(residual, dtype=float)
    jac = np.asarray(jac, dtype=float)
    if jac.ndim != 3 or jac.shape[1:] != (6, 6) or len(jac) != len(residual):
        raise ValueError(f"jacobian: expected shape ({len(residual)}, 6, 6), got {jac.shape}")
    jt = np.transpose(jac, (0, 2, 1))
    cond = np.linalg.cond(jac)
    bad = ~np.isfinite(cond) | (cond > cond_threshold)
    out = np.empty_like(residual)
    good = ~bad
    if good.any():
        out[good] = np.linalg.solve(jt[good], residual[good][..., None])[..., 0]
    if bad.any():
        jtj = jt[bad] @ jac[bad] + damping * np.eye(6)
        out[bad] = (jac[bad] @ np.linalg.solve(jtj, residual[bad][..., None]))[..., 0]
    return out


def jacobians(rec: Recording, robot=None) -> np.ndarray:
    """The recording's own spatial Jacobians, or the model's at the recorded q."""
    if rec.has("jacobian"):
        return rec.jacobians()
    if robot is None:
        from forceest.robots import PSM

        robot = PSM.from_name(rec.robot)
    return np.stack([robot.spatial_jacobian(q) for q in rec.array(S.Q)])


def tip_forces(rec: Recording, tau_hat: np.ndarray, robot=None, damping: float = 1e-4,
               cond_threshold: float = 1e3) -> np.ndarray:
    """Estimated force of the tip on the environment, base frame (n, 3) [N]."""
    residual = rec.array(S.TAU) - np.asarray(tau_hat)
    return wrench_from_residual(residual, jacobians(rec, robot), damping, cond_threshold)[:, :3]


def to_sensor_frame(force_base: np.ndarray, sensor_to_base: np.ndarray) -> np.ndarray:
    """Rotate base-frame forces (n, 3) into the F/T sensor frame with the recorded transform."""
    rot = np.asarray(sensor_to_base, dtype=float)[:3, :3]
    return np.asarray(force_base) @ rot
