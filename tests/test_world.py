"""The simulated world's physics beyond the rigid body (forceest.base.world): each effect measured, each switch
honoured."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from forceest.base.world import FrictionParams, TeleopParams, WorldParams
from forceest.robots import PSM
from forceest.sim import trajectories as traj
from forceest.sim.friction import Friction
from forceest.sim.plant import ClosedLoop, SimOptions

RATE = 1000.0


def _still(qd: np.ndarray, tol: float = 1e-4) -> np.ndarray:
    return (np.abs(qd) < tol).all(axis=1)


def test_free_space_rests_for_the_declared_fraction_and_never_without_the_switch():
    rng = np.random.default_rng(3)
    on = traj.freespace(120.0, RATE, rng, teleop=TeleopParams(rest_fraction=0.3))
    off = traj.freespace(120.0, RATE, np.random.default_rng(3), teleop=TeleopParams(rest=False))
    assert 0.18 < _still(on.qd).mean() < 0.42
    assert _still(off.qd).mean() < 0.01
    # every episode begins at rest for at least the shortest hold
    assert _still(on.qd[: int(0.4 * RATE)]).all()


def test_contact_strokes_hold_under_load():
    g = PSM.from_name("classic").model.gravity.linear
    kw = dict(duration=60.0, rate=RATE, depth=(0.008, 0.005), gravity=g)
    held = traj.contact_strokes(rng=np.random.default_rng(0), teleop=TeleopParams(contact_hold_prob=1.0), **kw)
    plain = traj.contact_strokes(rng=np.random.default_rng(0), teleop=TeleopParams(contact_hold=False), **kw)

    def loaded_and_still(d):
        speed = np.linalg.norm(np.gradient(d, 1 / RATE, axis=0), axis=1)
        return ((np.linalg.norm(d, axis=1) > 1e-3) & (speed < 1e-4)).mean()

    assert loaded_and_still(held) > 0.15
    assert loaded_and_still(plain) < 0.05


def _friction(**kw) -> Friction:
    p = FrictionParams(position=False, drift=False, **kw)
    return Friction(PSM.from_name("classic"), p, n_env=1, dt=1e-3)


def _loop_area(fr: Friction, amplitude: float, freq: float, joint: int = 0) -> float:
    """Area of the bristle force–position loop of one joint driven sinusoidally (two cycles, the second kept)."""
    h = 1e-4
    t = np.arange(0, 2 / freq, h)
    q = np.zeros((len(t), 6))
    q[:, joint] = amplitude * np.sin(2 * np.pi * freq * t)
    v = np.gradient(q, h, axis=0)
    f = []
    for k in range(len(t)):
        fr.torque(q[k][None], v[k][None], h)
        f.append(fr.sigma0[joint] * fr.z[0, joint])  # the bristle spring's force
    f = np.array(f)
    half = len(t) // 2
    return float(abs(np.trapezoid(f[half:], q[half:, joint])))


def test_bristle_friction_has_a_rate_independent_hysteresis_loop():
    amp = 0.5e-3  # half the presliding displacement: the joint never slides
    slow, fast = _loop_area(_friction(), amp, 0.25), _loop_area(_friction(), amp, 1.0)
    coulomb = PSM.from_name("classic").spec.coulomb[0]
    assert slow > 0.05 * coulomb * amp  # a real loop …
    assert slow == pytest.approx(fast, rel=0.35)  # … whose area does not scale with the rate (not viscous)



def test_stiction_holds_a_torque_below_the_breakaway_level():
    """A joint pushed by 0.8 × its Coulomb level: held (bristle creep only) with the bristle state; the tanh model
    of the identification lets it creep on at a steady velocity."""
    def displacement(lugre: bool) -> float:
        fr = _friction(lugre=lugre)
        h, inertia, push = 5e-4, 0.06, 0.8 * fr.coulomb[0]
        q, v = np.zeros((1, 6)), np.zeros((1, 6))
        for _ in range(int(8.0 / h)):
            acc = (push - fr.torque(q, v, h)[0, 0]) / inertia
            v[0, 0] += acc * h
            q[0, 0] += v[0, 0] * h
        return float(q[0, 0])

    assert displacement(True) < 2e-3  # ≤ 2 presliding displacements
    assert displacement(False) > 5 * displacement(True)


def test_all_switches_off_is_the_identified_friction_model():
    psm = PSM.from_name("si")
    fr = Friction(psm, FrictionParams(lugre=False, position=False, drift=False), n_env=2, dt=1e-3)
    v = np.random.default_rng(0).normal(0, 0.05, (2, 6))
    assert np.allclose(fr.torque(np.zeros((2, 6)), v, 5e-4), psm.friction(v))


def _hold(robot: str, seconds: float, world: WorldParams, seed: int = 0, spec=None, **opts) -> dict:
    psm = PSM(spec) if spec is not None else PSM.from_name(robot, world)
    loop = ClosedLoop(psm, psm.home, [np.random.default_rng([seed, 5])], SimOptions(world=world, **opts))
    n = int(seconds * RATE)
    return loop.run(np.tile(psm.home, (1, n, 1)))


def _hf(x: np.ndarray, cutoff: float = 10.0) -> float:
    sos = butter(4, cutoff, btype="highpass", fs=RATE, output="sos")
    return float(np.std(sosfiltfilt(sos, x)))


def test_effort_noise_grows_with_the_pid_gains():
    """The Si's gains on the Si's arm against the Classic's gains on the same arm, both moving along one trajectory:
    the gains turn the quantized encoder's velocity estimate into effort noise (the paper's hypothesis, claim 7)."""
    world = WorldParams()
    si = PSM.from_name("si", world).spec
    cl = PSM.from_name("classic", world).spec
    sp = traj.freespace(3.0, RATE, np.random.default_rng(7), teleop=TeleopParams(rest=False))

    quiet = dataclasses.replace(world, drive=dataclasses.replace(world.drive, sense_noise_scale=0.25))

    def noise(spec) -> float:  # the current-sense noise at its lowest: what the gains add shows
        loop = ClosedLoop(PSM(spec), sp.q[0], [np.random.default_rng(8)], SimOptions(world=quiet, pwm_ripple=False))
        return _hf(loop.run(sp.q[None], sp.qd[None])["tau"][0, 500:, 0], cutoff=30.0)

    assert noise(si) > 1.2 * noise(dataclasses.replace(si, kp=cl.kp, kd=cl.kd, ki=cl.ki))


def test_pwm_ripple_beats_into_the_effort_reading_when_the_adc_is_not_locked_to_the_pwm():
    """The earlier hypothesis (``drive.adc_locked`` off): a PWM clock off the servo clock by a crystal's tolerance, the
    sampled ripple beats at a few Hz, so it survives the 200 Hz resampling (where an unrelated alias would not)."""
    world = WorldParams()
    world = dataclasses.replace(world, drive=dataclasses.replace(world.drive, adc_locked=False))
    on = _hold("si", 6.0, world)["tau"][0, :, 0]
    off = _hold("si", 6.0, world, pwm_ripple=False)["tau"][0, :, 0]
    diff = on - off
    sos = butter(4, 80.0, fs=RATE, output="sos")  # what the resampling to 200 Hz keeps
    kept = sosfiltfilt(sos, diff)
    amp = PSM.from_name("si").spec.ripple_amplitude[0]
    assert np.std(kept) > 0.4 * amp / np.sqrt(3)  # a triangle's RMS is amplitude / √3
    spectrum = np.abs(np.fft.rfft(kept - kept.mean()))
    freqs = np.fft.rfftfreq(len(kept), 1 / RATE)
    beat = world.drive.pwm_hz * world.drive.clock_ppm * 1e-6
    assert abs(freqs[np.argmax(spectrum)] - beat) < 0.4


def test_the_dracs_adc_samples_the_ripple_at_one_phase_so_it_reads_as_an_offset():
    """The documented dRAC (``drive.adc_locked``, the default): each conversion at tick 511 of the PWM cycle, so
    ripple on and off differ by one constant per joint (within an ADC count), not by a beat or noise."""
    world = WorldParams()
    on = _hold("si", 3.0, world)["tau"][0, :, :3]
    off = _hold("si", 3.0, world, pwm_ripple=False)["tau"][0, :, :3]
    lsb = 2 * np.asarray(PSM.from_name("si").spec.adc_full_scale[:3]) / 2**16
    diff = on - off
    assert np.all(np.abs(diff - np.median(diff, axis=0)) <= 1.01 * lsb)


def test_friction_drift_makes_two_runs_of_one_trajectory_differ():
    def spread(drift: bool) -> float:
        world = WorldParams(friction=FrictionParams(drift=drift, drift_std_classic=0.5, drift_std_si=0.5,
                                                    drift_tau_s=2.0))
        psm = PSM.from_name("classic", world)
        sp = traj.freespace(8.0, RATE, np.random.default_rng(1), teleop=world.teleop)
        loop = ClosedLoop(psm, np.stack([sp.q[0]] * 2), [np.random.default_rng(i) for i in (2, 3)],
                          SimOptions(world=world))
        out = loop.run(np.stack([sp.q] * 2), np.stack([sp.qd] * 2))
        slow = butter(2, 2.0, fs=RATE, output="sos")  # the drift is slow: below 2 Hz, where sensing noise is small
        diff = sosfiltfilt(slow, out["tau"][0, :, :3] - out["tau"][1, :, :3], axis=0)
        return float(np.median(np.abs(diff)))

    assert spread(True) > 2 * spread(False)


def test_wrist_backlash_keeps_the_motor_within_the_play():
    world = WorldParams()
    psm = PSM.from_name("classic", world)
    sp = traj.freespace(3.0, RATE, np.random.default_rng(4), teleop=TeleopParams(rest=False))
    loop = ClosedLoop(psm, sp.q[0], [np.random.default_rng(0)], SimOptions(world=world))
    loop.run(sp.q[None], sp.qd[None], record=False)
    loop._sense(np.zeros((1, 6)), np.zeros((1, 6)))  # the play as the encoders see it
    gap = np.abs(loop.q_motor - loop.q)[0]
    assert np.all(gap[3:] <= world.backlash_rad / 2 + 1e-12) and np.all(gap[:3] == 0)


def test_calibrated_masses_move_the_gravity_they_should():
    base = WorldParams()
    mass = dataclasses.replace(base.mass, si_insertion_kg=2 * base.mass.si_insertion_kg)
    heavy = dataclasses.replace(base, mass=mass)
    q = PSM.from_name("si").home
    g0, g1 = PSM.from_name("si", base).gravity(q)[2], PSM.from_name("si", heavy).gravity(q)[2]
    assert g1 == pytest.approx(2 * g0, rel=0.05)
    # the Si's joint-1 holding torque at home stays the claim-5 value whatever the pitch COM
    near = dataclasses.replace(base, mass=dataclasses.replace(base.mass, si_pitch_com_m=0.1))
    assert PSM.from_name("si", near).gravity(q)[0] == pytest.approx(-1.47, abs=1e-6)


def test_each_arm_drifts_by_its_own_parameter():
    """The drift's size is each arm's own (issue 39: one fraction fitted on the Classic had driven the Si)."""
    p = FrictionParams(drift_std_classic=0.1, drift_std_si=0.3)
    assert Friction(PSM.from_name("classic"), p, n_env=1, dt=1e-3).drift_std == 0.1
    assert Friction(PSM.from_name("si"), p, n_env=1, dt=1e-3).drift_std == 0.3
    world = WorldParams(friction=p)
    for arm, std in (("classic", 0.1), ("si", 0.3)):
        loop = ClosedLoop(PSM.from_name(arm, world), PSM.from_name(arm).home,
                          [np.random.default_rng([k, 9]) for k in range(400)], SimOptions(world=world))
        assert abs(np.std(loop.friction.drift) / std - 1) < 0.1  # the stationary start at that arm's size
