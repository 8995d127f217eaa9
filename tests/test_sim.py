"""The closed-loop simulator and its recorded experiments."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from forceest.analysis.transient import homing_response, transient_response
from forceest.base.world import DriveParams, WorldParams
from forceest.data import schema
from forceest.robots import PSM
from forceest.sim import ClosedLoop, SimOptions, simulate


def _conservative(robot: PSM) -> PSM:
    spec = dataclasses.replace(robot.spec, coulomb=(0.0,) * 6, viscous=(0.0,) * 6,
                               kp=(0.0,) * 6, kd=(0.0,) * 6)
    return PSM(spec)


def _energy_drift(robot: PSM, substeps: int) -> tuple[float, float]:
    q0 = np.array([0.3, -0.2, 0.12, 0.5, 0.3, -0.2])
    world = WorldParams(drive=DriveParams(noise_in_loop=False))  # no motor torque: sensing noise stays out
    sim = ClosedLoop(robot, q0, [np.random.default_rng(0)],
                     SimOptions(pwm_ripple=False, substeps=substeps, world=world))
    sim.current[:] = 0.0
    sim.v[:] = [0.4, -0.3, 0.02, 1.0, -0.8, 0.6]
    e0 = robot.energy(sim.q[0], sim.v[0])
    kinetic0 = e0 - robot.energy(sim.q[0], np.zeros(6))
    sim.run(np.tile(q0, (1, 300, 1)), torque_mode=np.ones(6, bool))
    assert abs(sim.q[0] - q0).max() > 0.05  # it really moved
    return abs(robot.energy(sim.q[0], sim.v[0]) - e0), kinetic0


@pytest.mark.parametrize("name", ["classic", "si"])
def test_energy_is_conserved_without_friction_and_control(name):
    """No friction, no control, no motor torque: energy is constant up to the integrator's
    first-order error, which shrinks with the step."""
    robot = _conservative(PSM.from_name(name))
    coarse, kinetic0 = _energy_drift(robot, substeps=2)
    fine, _ = _energy_drift(robot, substeps=20)
    # the default 2 kHz physics, frictionless and uncontrolled from fast joint velocities: 1 % (Classic) and 10 %
    # (the calibrated Si, insertion 1.32 kg and pitch COM 0.19 m; 9 % at the calibration before, 4 % with the masses
    # before any calibration), 10× smaller at 10× the substeps: the integrator's first order
    assert coarse < 0.15 * kinetic0
    assert fine < coarse / 5
    assert fine < 0.015 * kinetic0


def test_transient_classic_slow_si_fast():
    """The mechanism of claim 5: the Classic's slower current loop; how close each is to the paper's ~30 / ~10 ms
    is a calibration target, re-measured over seeds in results/tables/calibration_targets.csv."""
    cl = [transient_response(simulate("classic", "transient", 0.3, seed=s)) for s in (0, 1)]
    si = [transient_response(simulate("si", "transient", 0.3, seed=s)) for s in (0, 1)]
    assert np.mean([r.t95 for r in cl]) > 1.5 * np.mean([r.t95 for r in si])
    assert 0.010 <= np.mean([r.t95 for r in cl]) <= 0.050
    assert si[0].hold_torque == pytest.approx(-1.47, abs=0.15)  # gravity held at home
    assert abs(cl[0].hold_torque) < 0.05  # counterbalanced


def test_homing_si_returns_home_and_overshoots_classic_barely_moves():
    rec = simulate("si", "pid_step", 0.8, seed=0)
    si = homing_response(simulate("si", "pid_step", 0.6, seed=0))
    cl = homing_response(simulate("classic", "pid_step", 0.6, seed=0))
    t, q1 = rec.frame["t"].to_numpy(), rec.frame["q1"].to_numpy()
    start = abs(q1[t < rec.meta["command_time"]].mean())  # distance from home (0) at the command
    after = abs(q1[t >= rec.meta["command_time"] + 0.5 - 1e-9]).max()
    assert start > 0.003
    assert after <= 0.1 * start  # home within 10 % of the starting offset 0.5 s after the command
    assert 1.0 <= si.overshoot <= 2.0
    assert si.settle_time <= 0.3
    assert cl.excursion < si.excursion / 3


def test_p_d_loop_without_integral_cannot_reach_home():
    """Without integral action the Si stops g/Kp short of home: the cause the integral gain removes."""
    spec = PSM.from_name("si").spec
    rec = simulate(PSM(dataclasses.replace(spec, ki=(0.0,) * 6)), "pid_step", 0.6, seed=0)
    q1_end = rec.frame["q1"].to_numpy()[-5:].mean()
    sag = abs(PSM.from_name("si").gravity(np.array(spec.home))[0]) / spec.kp[0]
    assert q1_end > 0.8 * sag  # still at least ~the gravity sag away from home


def test_freespace_has_no_external_force(freespace_si):
    f = freespace_si.frame
    assert np.all(f[schema.GT_F].to_numpy() == 0.0)
    assert np.all(f[schema.GT_TAU_EXT].to_numpy() == 0.0)
    # the measured effort is the free-space torque plus sensing noise only
    resid = f[schema.TAU].to_numpy() - f[schema.GT_TAU_FREE].to_numpy()
    assert np.abs(resid[:, 0]).std() < 0.2
    assert not freespace_si.has("wrench")


def test_freespace_is_seeded_and_deterministic():
    a = simulate("classic", "freespace", 3.0, seed=11).frame
    b = simulate("classic", "freespace", 3.0, seed=11).frame
    c = simulate("classic", "freespace", 3.0, seed=12).frame
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a[schema.Q].to_numpy(), c[schema.Q].to_numpy())


def test_freespace_moves_at_operator_speeds_inside_limits(freespace_si, si):
    q = freespace_si.array(schema.Q)
    qd = freespace_si.array(schema.QD)
    assert si.within_limits(freespace_si.array(schema.QSP)).all()
    assert 0.2 < np.abs(qd[:, :2]).max() < 3.0  # rad/s, a human hand on the MTM
    assert q[:, 0].max() - q[:, 0].min() > 0.3  # covers the workspace, not a point


def test_contact_sensor_reads_the_tip_force(contact_si):
    rec = contact_si
    f = rec.frame
    pose = np.asarray(rec.meta["sensor_to_base_true"])
    f_base = f[schema.GT_F].to_numpy()
    f_sensor = f[["Fx", "Fy", "Fz"]].to_numpy()
    err = f_sensor - f_base @ pose[:3, :3]
    assert np.abs(err).std(axis=0).max() < 0.05  # ATI noise and resolution only
    ranges = f_base.max(0) - f_base.min(0)
    assert ranges.max() > 5.0  # real pushes (12.9 N on this 20 s at the calibrated stroke depths)
    calibrated = rec.sensor_to_base
    angle = np.arccos((np.trace(calibrated[:3, :3].T @ pose[:3, :3]) - 1) / 2)
    assert 0 < np.rad2deg(angle) < 0.5


def test_contact_ground_truth_is_consistent(contact_si, si):
    f = contact_si.frame.iloc[::500]
    for _, row in f.iterrows():
        q = row[schema.Q].to_numpy(dtype=float)
        J = si.tip_jacobian(q)[:3]
        tau = J.T @ row[schema.GT_F].to_numpy(dtype=float)
        np.testing.assert_allclose(row[schema.GT_TAU_EXT].to_numpy(dtype=float), tau, atol=0.05)
    rec_j = contact_si.jacobians()[0]
    np.testing.assert_allclose(rec_j, si.spatial_jacobian(contact_si.array(schema.Q)[0]), atol=1e-12)


def test_si_effort_is_noisier_than_classic_in_free_space():
    stats = {}
    for name in ("classic", "si"):
        f = simulate(name, "freespace", 4.0, seed=1).frame
        resid = f[schema.TAU].to_numpy() - f[schema.GT_TAU_FREE].to_numpy()
        stats[name] = resid[:, 0].std()
    # the inferred sensing noises are 0.12 % / 0.05 % of full scale (× one calibrated scale for both arms), the
    # Si's full scale is five times the Classic's, and the Si adds its PWM ripple
    assert stats["si"] > 1.5 * stats["classic"]


def test_ablation_switches_change_the_physics():
    gff = simulate("si", "freespace", 2.0, seed=2, options=SimOptions(gravity_feedforward=True))
    # the ripple is in the reading only: the same arm motion, an effort reading off by the sampled triangle wave
    # (sampled at a free-running phase: the documented dRAC's locked ADC reads it as an offset, test_world)
    world = WorldParams()
    free = dataclasses.replace(world, drive=dataclasses.replace(world.drive, adc_locked=False))
    base = simulate("si", "freespace", 2.0, seed=2, options=SimOptions(world=free))
    no_ripple = simulate("si", "freespace", 2.0, seed=2, options=SimOptions(pwm_ripple=False, world=free))
    np.testing.assert_array_equal(no_ripple.array(schema.Q), base.array(schema.Q))
    ripple = base.array(schema.TAU)[:, 0] - no_ripple.array(schema.TAU)[:, 0]
    amp = PSM.from_name("si").spec.ripple_amplitude[0]
    assert 0.7 * amp / np.sqrt(3) < ripple.std() < 1.3 * amp / np.sqrt(3)
    err = lambda r: np.abs(r.array(schema.QSP) - r.array(schema.Q))[:, 1].mean()  # noqa: E731
    pd_only = PSM(dataclasses.replace(PSM.from_name("si").spec, ki=(0.0,) * 6))
    base_pd = simulate(pd_only, "freespace", 2.0, seed=2)
    gff_pd = simulate(pd_only, "freespace", 2.0, seed=2, options=SimOptions(gravity_feedforward=True))
    assert err(gff_pd) < 0.5 * err(base_pd)  # gravity no longer held by the P-D error
    assert simulate("si", "freespace", 2.0, seed=2).meta["params_hash"] != gff.meta["params_hash"]
