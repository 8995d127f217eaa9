"""Joint friction of the simulated arms: the identified Coulomb + viscous levels, and what a real
cable-driven joint adds to them (each a switch of ``world.friction``):

- a **bristle state** per joint (Dahl/LuGre without bristle damping): below the presliding
  displacement the joint behaves as a spring, so friction depends on the motion's history
  (hysteresis) and a joint at rest holds any torque up to the **Stribeck peak** (stiction);
- a **position dependence** of the Coulomb level along each cable-driven joint (capstans, pulleys);
- a slow **drift** of the Coulomb level (an Ornstein–Uhlenbeck process per joint and episode:
  lubricant, temperature, cable tension), why two runs of one trajectory never give the same torque.

The identification in ``forceest.estimators.model_based`` fits tanh-Coulomb + viscous: none of these
three effects is in its model class. With all three off this is exactly :meth:`PSM.friction`.

Friction = σ0·z + σ1·ż + viscous·v (LuGre). The bristle state z relaxes toward its steady state
z_ss = sign(v)·g(v)/σ0 at the rate σ0·|v|/g(v); for the velocity of one step this ODE has the exact
solution used here, stable at any step.
"""

from __future__ import annotations

import numpy as np

from forceest.base.world import FrictionParams
from forceest.robots.psm import PSM
from forceest.sim import kernels

PHASES = np.arange(6) * 1.3  #: fixed phase of each joint's position ripple [rad] (a property of the arm)


class Friction:
    """Friction torque of a batch of ``n_env`` arms of one robot, with its per-arm state."""

    def __init__(self, robot: PSM, params: FrictionParams, n_env: int, dt: float):
        s = robot.spec
        self.p = params
        self.coulomb = np.asarray(s.coulomb, dtype=float)
        self.viscous = np.asarray(s.viscous, dtype=float)
        self.vs = np.asarray(s.stribeck_velocity, dtype=float)
        prismatic = np.array([row.kind == "P" for row in s.mdh])
        bristle = np.where(prismatic, params.bristle_m, params.bristle_rad)
        self.sigma0 = self.coulomb / bristle  # bristle stiffness [N·m/rad | N/m]
        # bristle damping: ζ of the bristle spring on the joint's rotor (without it the presliding spring rings
        # and a joint under a steady push below breakaway creeps on: the LuGre "drift" artefact)
        self.sigma1 = 2.0 * params.bristle_damping * np.sqrt(self.sigma0 * np.asarray(s.armature, dtype=float))
        period = np.where(prismatic, params.position_period_m, params.position_period_rad)
        self.wavenumber = 2 * np.pi / period
        self.z = np.zeros((n_env, 6))
        self.drift = np.zeros((n_env, 6))
        self.decay = np.exp(-dt / params.drift_tau_s)
        self.drift_std = params.drift_std_si if robot.name == "si" else params.drift_std_classic  # per arm

    def drift_step(self, xi: np.ndarray) -> None:
        """Advance the Coulomb drift one servo period with standard normals ``xi`` (E, 6)."""
        if self.p.drift and self.drift_std > 0:
            kernels.drift_step(self.drift, self.decay, self.drift_std, xi)

    def level(self, q: np.ndarray) -> np.ndarray:
        """Coulomb level (E, 6) at positions ``q``: identified × position ripple × drift."""
        fc = np.broadcast_to(self.coulomb, q.shape).copy()
        if self.p.position and self.p.position_amplitude > 0:
            fc *= 1.0 + self.p.position_amplitude * np.sin(self.wavenumber * q + PHASES)
        if self.p.drift:
            fc *= np.maximum(1.0 + self.drift, 0.05)
        return fc

    def torque(self, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
        """Friction torque opposing the motion (E, 6) after a step of ``h`` s at velocity ``v``."""
        out = np.empty_like(q)
        amplitude = self.p.position_amplitude if self.p.position else 0.0
        kernels.friction_torque(q, v, h, self.z, self.coulomb, self.viscous, self.vs, self.sigma0, self.sigma1,
                                self.wavenumber, PHASES, self.drift, amplitude, self.p.drift, self.p.lugre,
                                self.p.stiction_ratio, out)
        return out
