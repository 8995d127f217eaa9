"""Physics of the PSM models: kinematics, Jacobians, gravity, dynamics."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from forceest.base.world import MassParams, WorldParams
from forceest.robots import PSM
from forceest.sim.trajectories import WORKSPACE_HIGH, WORKSPACE_LOW


def _random_q(robot: PSM, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(WORKSPACE_LOW, WORKSPACE_HIGH, size=(n, 6))


def test_forward_kinematics_matches_mdh_chain(robot):
    """FK from Pinocchio equals an independent product of MDH transforms and the tool rotation."""
    from forceest.robots.params import TOOL_ROTATION

    for q in _random_q(robot, 5):
        T = np.eye(4)
        for row, qi in zip(robot.spec.mdh, q, strict=True):
            theta = row.theta + (qi if row.kind == "R" else 0.0)
            d = row.d + (qi if row.kind == "P" else 0.0)
            ca, sa, ct, st = np.cos(row.alpha), np.sin(row.alpha), np.cos(theta), np.sin(theta)
            T = T @ np.array([[ct, -st, 0, row.a],
                              [st * ca, ct * ca, -sa, -sa * d],
                              [st * sa, ct * sa, ca, ca * d],
                              [0, 0, 0, 1]])
        tool = np.eye(4)
        tool[:3, :3] = TOOL_ROTATION
        np.testing.assert_allclose(robot.fk(q), T @ tool, atol=1e-12)


def test_insertion_moves_tip_along_shaft(robot):
    q = robot.home.copy()
    p0 = robot.tip_position(q)
    q[2] += 0.05
    p1 = robot.tip_position(q)
    assert np.linalg.norm(p1 - p0) == pytest.approx(0.05, abs=1e-12)
    assert np.linalg.norm(p1) > np.linalg.norm(p0)  # away from the RCM at the base origin


def test_jacobians_match_finite_differences(robot):
    h = 1e-7
    for q in _random_q(robot, 4, seed=1):
        T0 = robot.fk(q)
        J_tip, J_sp, J_body = robot.tip_jacobian(q), robot.spatial_jacobian(q), robot.body_jacobian(q)
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            T1 = robot.fk(q + dq)
            v = (T1[:3, 3] - T0[:3, 3]) / h
            w = pin.log3(T1[:3, :3] @ T0[:3, :3].T) / h
            np.testing.assert_allclose(J_tip[:3, j], v, atol=1e-5)
            np.testing.assert_allclose(J_tip[3:, j], w, atol=1e-5)
            # spatial (dVRK): linear part is the velocity of the point at the base origin
            np.testing.assert_allclose(J_sp[:3, j], v - np.cross(w, T0[:3, 3]), atol=1e-5)
            np.testing.assert_allclose(J_sp[3:, j], w, atol=1e-5)
            R = T0[:3, :3]
            np.testing.assert_allclose(J_body[:3, j], R.T @ v, atol=1e-5)


def test_transpose_jacobian_equals_plant_torque_under_tip_force(robot):
    """Jᵀ·F from the tip Jacobian equals the joint torque of an external force in RNEA."""
    rng = np.random.default_rng(2)
    model, data = robot.model, robot.model.createData()
    for q in _random_q(robot, 4, seed=3):
        force = rng.normal(0, 10, 3)  # force on the tip, base axes [N]
        pin.framesForwardKinematics(model, data, q)
        frame = model.frames[robot.tool_frame]
        joint = frame.parentJoint
        oMi = data.oMi[joint]
        p_tip = data.oMf[robot.tool_frame].translation
        # the same force as a wrench about the joint-6 origin, in joint-6 axes
        f_local = oMi.rotation.T @ force
        m_local = oMi.rotation.T @ np.cross(p_tip - oMi.translation, force)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[joint] = pin.Force(f_local, m_local)
        zero = np.zeros(6)
        tau_ext = pin.rnea(model, data, q, zero, zero, fext) - robot.gravity(q)
        # RNEA gives the motor torque that balances the force: −Jᵀ·F
        np.testing.assert_allclose(-tau_ext, robot.tip_jacobian(q)[:3].T @ force, atol=1e-9)


def _potential_energy(robot: PSM, q: np.ndarray) -> float:
    """V(q) = −Σ mᵢ g·cᵢ(q) from each body's mass and world COM: written here, not Pinocchio's gravity."""
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q)
    g = model.gravity.linear
    return -sum(model.inertias[i].mass * g @ data.oMi[i].act(model.inertias[i].lever)
                for i in range(1, model.njoints))


def test_gravity_torque_is_the_gradient_of_the_potential_energy(robot):
    """τ_g = ∂V/∂q at random poses: a law of the rigid-body model, whatever masses were calibrated
    (a wrong sign, frame or lever arm in the gravity path breaks it)."""
    h = 1e-6
    for q in _random_q(robot, 6, seed=3):
        grad = np.array([(_potential_energy(robot, q + h * e) - _potential_energy(robot, q - h * e)) / (2 * h)
                         for e in np.eye(6)])
        np.testing.assert_allclose(robot.gravity(q), grad, atol=1e-6)


@pytest.mark.parametrize("joint", [0, 1])
def test_gravity_about_a_revolute_axis_is_a_pendulum(robot, joint):
    """Turning one revolute joint moves a rigid load about a fixed axis, so its gravity torque is exactly
    a·cos q + b·sin q over the whole sweep; a fitted or tabulated gravity would not be."""
    q = robot.home.copy()
    sweep = np.linspace(robot.lower[joint], robot.upper[joint], 25)
    tau = []
    for x in sweep:
        q[joint] = x
        tau.append(robot.gravity(q)[joint])
    basis = np.column_stack([np.cos(sweep), np.sin(sweep)])
    coef, *_ = np.linalg.lstsq(basis, np.array(tau), rcond=None)
    np.testing.assert_allclose(basis @ coef, tau, atol=1e-9 + 1e-9 * np.abs(tau).max())


def test_si_holding_torque_is_what_the_loop_settles_to(si):
    """The simulated closed loop, PID and friction included, settles at home on an effort equal to the
    model's gravity torque there (to the Coulomb band): the plant integrates the same physics."""
    from forceest.sim import simulate

    rec = simulate(si, "pid_step", 0.6, seed=0)
    tail = rec.frame.iloc[-10:]
    effort = tail["tau_cmd1"].mean() if "tau_cmd1" in tail else tail["tau1"].mean()
    band = si.spec.coulomb[0] + 0.05
    assert abs(effort - si.gravity(si.home)[0]) <= band, (effort, si.gravity(si.home)[0], band)


def test_classic_is_counterbalanced_but_not_exactly(classic):
    """At the documented counter-mass (scale 1) the residual is small and not identically 0; the calibrated scale
    (searched in [0.7, 1.3]) leaves less than 1 N·m."""
    nominal = PSM.from_name("classic", dataclasses.replace(WorldParams(), mass=dataclasses.replace(
        MassParams(), classic_counter_scale=1.0)))
    qs = _random_q(classic, 400, seed=4)
    G = np.array([nominal.gravity(q) for q in qs])
    assert np.abs(G[:, :2]).max() < 0.3
    assert np.abs(G[:, :2]).max() > 0.02  # imbalance away from home: not identically zero
    calibrated = np.array([classic.gravity(q) for q in qs])
    assert np.abs(calibrated[:, :2]).max() < 1.0


def test_si_carries_much_more_gravity_than_classic(classic, si):
    qs = _random_q(si, 200, seed=5)
    g_si = np.array([si.gravity(q) for q in qs])[:, :2]
    g_cl = np.array([classic.gravity(q) for q in qs])[:, :2]
    assert np.abs(g_si).mean() > 10 * np.abs(g_cl).mean()


def test_forward_dynamics_conserves_power(robot):
    """The work-energy law: the power a torque puts in equals the rate of change of kinetic plus potential
    energy, vᵀτ = vᵀ M a + ½ vᵀ Ṁ v + vᵀ g(q), with Ṁ a finite difference of the mass matrix along v and
    g = ∂V/∂q: ties forward dynamics, the mass matrix and gravity together (a wrong mass matrix, a
    missing Coriolis term or a gravity of the wrong sign breaks it)."""
    rng = np.random.default_rng(6)
    h = 1e-6
    for q in _random_q(robot, 4, seed=7):
        v, tau = rng.normal(0, 0.5, 6), rng.normal(0, 1.0, 6)
        a = robot.forward_dynamics(q, v, tau)
        M = robot.mass_matrix(q)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        M_dot = (robot.mass_matrix(q + h * v) - robot.mass_matrix(q - h * v)) / (2 * h)
        power = v @ M @ a + 0.5 * v @ M_dot @ v + v @ robot.gravity(q)
        np.testing.assert_allclose(power, v @ tau, rtol=1e-6, atol=1e-8)
        # and inverse dynamics gives back the torque
        np.testing.assert_allclose(robot.inverse_dynamics(q, v, a), tau, atol=1e-8)


def test_friction_opposes_motion_and_uses_identified_values(si):
    v = np.array([1.0, -1.0, 0.1, 0.5, -0.5, 0.2])
    f = si.friction(v)
    assert np.all(np.sign(f) == np.sign(v))
    # far above the Stribeck velocity: Coulomb + viscous (dVRK identification, Si yaw 0.753 + 3.83·v)
    assert f[0] == pytest.approx(0.753 + 3.83, rel=1e-6)
