"""A PSM as a Pinocchio model built from its modified-DH table.

Frames: ``base`` is the PSM base frame of the dVRK kinematics (z along the yaw axis, the RCM at
its origin); gravity is expressed in it, rotated by the −45° mount. The ``tool`` frame is the
tool tip after the fixed tool rotation of dVRK kinematics.

Jacobians (all 6×6, rows [linear; angular], columns joints 1–6):
- ``spatial_jacobian``: the dVRK "spatial" Jacobian, twist of the tool in the base frame with the
  linear part taken at the base origin (Pinocchio ``WORLD``);
- ``body_jacobian``: the same twist in the tool frame at the tip (``LOCAL``);
- ``tip_jacobian``: base-frame axes, linear part at the tip (``LOCAL_WORLD_ALIGNED``), so that
  τ = Jᵀ·[F; M] for a force F [N] and moment M [N·m] applied at the tip, in base axes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from forceest.base.world import MassParams, WorldParams
from forceest.robots.params import SI_GRAVITY_TARGET_J1, TOOL_ROTATION, Body, PSMSpec, spec_for

GRAVITY = 9.81


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def _inertia(body: Body) -> pin.Inertia:
    return pin.Inertia(body.mass, np.array(body.com, dtype=float), np.diag(body.inertia))


def build_model(spec: PSMSpec) -> tuple[pin.Model, int]:
    """Build the Pinocchio model of ``spec``; return it and the tool frame id."""
    model = pin.Model()
    model.name = f"psm_{spec.name}"
    parent = 0
    for i, (row, body) in enumerate(zip(spec.mdh, spec.bodies, strict=True)):
        # Craig MDH: Rx(alpha) · Tx(a) · Rz(theta) · Tz(d); the joint then acts about/along z.
        rot = _rx(row.alpha) @ _rz(row.theta)
        trans = _rx(row.alpha) @ np.array([row.a, 0.0, 0.0]) + rot @ np.array([0.0, 0.0, row.d])
        placement = pin.SE3(rot, trans)
        joint = pin.JointModelRZ() if row.kind == "R" else pin.JointModelPZ()
        jid = model.addJoint(
            parent,
            joint,
            placement,
            f"joint{i + 1}",
            max_effort=np.array([spec.effort_limit[i]]),
            max_velocity=np.array([10.0]),
            min_config=np.array([spec.lower[i]]),
            max_config=np.array([spec.upper[i]]),
        )
        model.appendBodyToJoint(jid, _inertia(body), pin.SE3.Identity())
        if i in spec.counter_bodies:
            model.appendBodyToJoint(jid, _inertia(spec.counter_bodies[i]), pin.SE3.Identity())
        parent = jid
    tool = model.addFrame(
        pin.Frame("tool", parent, pin.SE3(TOOL_ROTATION.copy(), np.zeros(3)), pin.FrameType.OP_FRAME)
    )
    model.armature = np.array(spec.armature, dtype=float)
    p = spec.base_pitch
    # dVRK kinematics: gravity in the PSM base frame = (0, g·sin p, g·cos p) with g = −9.81 m/s².
    model.gravity.linear = np.array([0.0, -GRAVITY * np.sin(p), -GRAVITY * np.cos(p)])
    return model, tool


class PSM:
    """A simulated or modelled PSM: kinematics, Jacobians, dynamics and friction.

    Methods take one configuration ``q`` (6,) [rad, rad, m, rad, rad, rad] unless stated.
    """

    def __init__(self, spec: PSMSpec):
        self.spec = spec
        self.name = spec.name
        self.model, self.tool_frame = build_model(spec)
        self.data = self.model.createData()
        self.lower = np.array(spec.lower)
        self.upper = np.array(spec.upper)
        self.home = np.array(spec.home)

    @classmethod
    def from_name(cls, name: str, world: WorldParams | None = None) -> PSM:
        """The calibrated Classic or Si PSM (see :func:`calibrated_spec`), masses of ``world`` (default: committed)."""
        return cls(calibrated_spec(name, world))

    # --- kinematics ---------------------------------------------------------------------
    def fk(self, q: np.ndarray) -> np.ndarray:
        """Homogeneous transform base → tool tip (4×4)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.tool_frame].homogeneous.copy()

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """Tool-tip position in the base frame [m]."""
        return self.fk(q)[:3, 3]

    def _jacobian(self, q: np.ndarray, ref: pin.ReferenceFrame) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame, ref).copy()

    def spatial_jacobian(self, q: np.ndarray) -> np.ndarray:
        """dVRK spatial Jacobian (base axes, linear part at the base origin)."""
        return self._jacobian(q, pin.ReferenceFrame.WORLD)

    def body_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Body Jacobian (tool-tip frame)."""
        return self._jacobian(q, pin.ReferenceFrame.LOCAL)

    def tip_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Jacobian at the tip in base axes: τ = Jᵀ·[F; M] for a tip wrench in base axes."""
        return self._jacobian(q, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    # --- dynamics -----------------------------------------------------------------------
    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Joint torque that holds ``q`` against gravity [N·m | N]."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)).copy()

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """τ = M(q)a + C(q,v)v + g(q), rotor inertia included, friction excluded."""
        return pin.rnea(self.model, self.data, *(np.asarray(x, dtype=float) for x in (q, v, a))).copy()

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ for the joint torque ``tau`` (friction excluded: pass τ − friction)."""
        return pin.aba(self.model, self.data, *(np.asarray(x, dtype=float) for x in (q, v, tau))).copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q), rotor inertia included."""
        m = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(m) + np.triu(m, 1).T

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic + potential energy [J] (rotor inertia included)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        kinetic = 0.5 * v @ self.mass_matrix(q) @ v
        return float(kinetic + pin.computePotentialEnergy(self.model, self.data, q))

    def friction(self, v: np.ndarray) -> np.ndarray:
        """Smooth Coulomb + viscous friction torque opposing ``v``; works on (..., 6) arrays."""
        s = self.spec
        v = np.asarray(v, dtype=float)
        return (np.asarray(s.coulomb) * np.tanh(v / np.asarray(s.stribeck_velocity))
                + np.asarray(s.viscous) * v)

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """Boolean mask of the rows of ``q`` (..., 6) that lie inside the joint limits."""
        q = np.asarray(q)
        return np.all((q >= self.lower - 1e-12) & (q <= self.upper + 1e-12), axis=-1)


def _counterbalance(spec: PSMSpec, scale: float = 1.0) -> PSMSpec:
    """Add a counter-mass on the pitch body so bodies 2–6 have their COM on the RCM at home.

    ``scale`` ≠ 1 leaves a residual: the counter-mass × ``scale`` at the balancing position, so the
    arm is over- or under-balanced by a pose-dependent gravity torque (a real counterbalance is
    never exact: the parallelogram's springs and the tool's mass)."""
    model, _ = build_model(spec)
    data = model.createData()
    pin.forwardKinematics(model, data, np.array(spec.home))
    moment = np.zeros(3)
    for jid in range(2, 7):  # Pinocchio joint ids 2..6 carry bodies 2..6
        inertia = model.inertias[jid]
        moment += inertia.mass * data.oMi[jid].act(inertia.lever)
    mass = 1.5
    local = data.oMi[2].rotation.T @ (-moment / mass)  # frame-2 origin is the RCM
    return replace(spec, counter_bodies={1: Body(mass * scale, tuple(local), (0.01, 0.01, 0.01))})


def _calibrate_si_gravity(spec: PSMSpec) -> PSMSpec:
    """Shift the pitch-link COM along the pitch axis until joint 1 holds −1.47 N·m at home."""

    def g1(offset: float) -> float:
        b = spec.bodies[1]
        body = Body(b.mass, (b.com[0], b.com[1], offset), b.inertia)
        trial = replace(spec, bodies=(spec.bodies[0], body, *spec.bodies[2:]))
        model, _ = build_model(trial)
        return float(pin.computeGeneralizedGravity(model, model.createData(), np.array(spec.home))[0])

    g0, g_unit = g1(0.0), g1(1.0)
    offset = (SI_GRAVITY_TARGET_J1 - g0) / (g_unit - g0)  # g1 is affine in the offset
    b = spec.bodies[1]
    body = Body(b.mass, (b.com[0], b.com[1], float(offset)), b.inertia)
    return replace(spec, bodies=(spec.bodies[0], body, *spec.bodies[2:]))


def _with_mass(spec: PSMSpec, joint: int, mass: float | None = None, com_y: float | None = None) -> PSMSpec:
    b = spec.bodies[joint]
    com = b.com if com_y is None else (b.com[0], com_y, b.com[2])
    body = Body(b.mass if mass is None else mass, com, b.inertia)
    return replace(spec, bodies=tuple(body if i == joint else x for i, x in enumerate(spec.bodies)))


def calibrated_spec(name: str, world: WorldParams | None = None) -> PSMSpec:
    """The robot's spec with its calibrations applied: the masses of ``world.mass`` (calibrated),
    the Classic's counterbalance, the Si's gravity at home (claim 5)."""
    spec = spec_for(name)
    m = world.mass if world is not None else MassParams()
    if spec.name == "classic":
        return _counterbalance(_with_mass(spec, 2, mass=m.classic_insertion_kg), m.classic_counter_scale)
    spec = _with_mass(_with_mass(spec, 1, com_y=-m.si_pitch_com_m), 2, mass=m.si_insertion_kg)
    return _calibrate_si_gravity(spec)
