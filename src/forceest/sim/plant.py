"""Closed-loop PSM simulation at the 1 kHz servo rate, batched over independent episodes.

One servo period, for every episode at once:

1. **Sense** (what the drive reports at t_k): quantized encoder position, the velocity estimate (a
   low-passed finite difference, or on the Si's joints 1–3 sawRobotIO1394's software estimate), the
   measured effort = current-loop state + PWM ripple as the ADC samples it + current-sense noise,
   quantized by the ADC (``kernels.sense``).
2. **Control**: PID on (setpoint − measured), optional gravity feed-forward, optional joints in
   torque mode, saturation. Table III gains.
3. **Physics**: ``substeps`` semi-implicit Euler steps of Pinocchio's ABA with friction, the
   current loop as a first-order lag toward the command, and the contact force at the tip.

PWM ripple is a current ripple at the switching frequency: the mechanics averages it out over one period,
so it could enter the measurement only. The dRAC converts its current ADC at a fixed tick of each PWM
cycle (``world.drive.adc_locked``, documented), so the sampled ripple is a fixed offset; with the switch
off it is sampled at a free-running phase and beats (the earlier hypothesis). High gains act on the
quantized, differentiated encoder signal and do move the arm: that noise is physical.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from forceest.base.world import WorldParams
from forceest.robots.psm import PSM
from forceest.sim import kernels
from forceest.sim.friction import Friction

#: the dRAC's current-ADC trigger: tick 511 of the 2048-tick PWM cycle (mechatronics-firmware PwmAdcTiming.v)
ADC_TICK, PWM_TICKS = 511, 2048


@dataclass(frozen=True)
class SimOptions:
    """Switches and rates of the simulator; the two ablation switches default to the paper's Si."""

    gravity_feedforward: bool = False  #: add g(q) to the PID output (the paper's Si had none)
    pwm_ripple: bool = True  #: PWM current ripple on arms with PWM amplifiers
    substeps: int = 2  #: physics steps per 1 kHz servo period
    servo_rate: float = 1000.0  #: servo and recording rate [Hz]
    world: WorldParams = field(default_factory=WorldParams)  #: the effects beyond the rigid body

    @classmethod
    def from_params(cls, sim, world: WorldParams | None = None) -> SimOptions:
        """The switches that ``params.yaml`` sets (``sim.gravity_feedforward``, ``sim.pwm_ripple``, ``world``)."""
        return cls(gravity_feedforward=sim.gravity_feedforward, pwm_ripple=sim.pwm_ripple,
                   world=world if world is not None else WorldParams())


class Contact:
    """A stiff shaft held by the tool tip: a bilateral spring–damper to an anchor point.

    ``anchor`` [m] in the base frame; stiffness [N/m]; damping [N·s/m]. The force returned is the
    force *on the tip* (the tip pushes the shaft with the opposite force).
    """

    def __init__(self, anchor: np.ndarray, stiffness: float = 4000.0, damping: float = 5.0):
        self.anchor = np.asarray(anchor, dtype=float)  # (E, 3)
        self.stiffness = stiffness
        self.damping = damping

    def force_on_tip(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        return -self.stiffness * (p - self.anchor) - self.damping * v


class ClosedLoop:
    """A batch of ``n_env`` independent arms of one robot under PID control.

    The arms start at rest at the PD equilibrium of the setpoint ``q0`` (sagged by g/Kp).
    State persists between :meth:`run` calls, so an experiment can settle, then record.
    ``rngs`` gives one generator per episode, so an episode's noise does not depend on the batch.
    """

    def __init__(self, robot: PSM, q0: np.ndarray, rngs: list[np.random.Generator],
                 options: SimOptions = SimOptions()):
        self.robot, self.options, self.rngs = robot, options, rngs
        s = robot.spec
        self.n_env = len(rngs)
        q0 = np.broadcast_to(np.asarray(q0, dtype=float), (self.n_env, 6)).copy()
        if not robot.within_limits(q0).all():
            raise ValueError(f"q0: initial configuration outside the {robot.name} joint limits")
        # Start at rest at the controller's equilibrium for the setpoint q0: a P-D joint sags by
        # q0 − q = g(q)/Kp; a joint with integral action holds q0 with Ki·∫e = g(q0).
        # With gravity feed-forward neither: the feed-forward carries g(q) and the arm rests at q0.
        ki = np.asarray(s.ki, dtype=float) * (not options.gravity_feedforward)
        sags = (np.asarray(s.kp) > 0) & (ki == 0) & (not options.gravity_feedforward)
        inv_kp = np.divide(1.0, s.kp, out=np.zeros(6), where=sags)
        q_rest = q0.copy()
        for _ in range(3):
            q_rest = q0 - np.stack([robot.gravity(q) for q in q_rest]) * inv_kp
        self.dt = 1.0 / options.servo_rate
        self.h = self.dt / options.substeps
        self.kp, self.kd, self.ki = (np.asarray(x) for x in (s.kp, s.kd, s.ki))
        self.limit = np.asarray(s.effort_limit)
        w = options.world
        self.res = np.asarray(s.encoder_resolution)
        full = s.effort_scale if s.adc_full_scale is None else s.adc_full_scale
        self.adc_step = 2.0 * np.asarray(full) / 2**s.adc_bits
        self.software = np.asarray(s.software_velocity, dtype=bool)
        self.since_change = np.zeros((self.n_env, 6))  # time since the joint's count last changed [s]
        self.slope = np.zeros((self.n_env, 6))  # the software velocity's decay toward zero [/s]
        self.alpha_v = 1.0 - np.exp(-2 * np.pi * s.velocity_cutoff * self.dt)
        self.beta_i = 1.0 - np.exp(-self.h / s.current_tau)
        ripple_on = options.pwm_ripple and s.ripple_frequency > 0
        self.ripple = np.asarray(s.ripple_amplitude) if ripple_on else np.zeros(6)
        self.phase0 = np.array([r.uniform(0, 1, 6) for r in rngs])  # ripple phase at t = 0 [cycles]
        if w.drive.adc_locked:
            # the dRAC converts at a fixed tick of each PWM cycle and the host reads that sample: a fixed phase. The
            # model reads the triangle there, near its mean crossing, so the offset is ~0; on the real drive the
            # ripple's phase at that tick moves with the duty cycle (an offset up to ± the ripple's amplitude, a
            # smooth function of the command), not modelled
            self.f_ripple, self.jitter_cycles = 0.0, 0.0
            self.phase0 = np.full_like(self.phase0, ADC_TICK / PWM_TICKS)
        else:
            # sampled at a free-running phase: the ripple beats at |f_pwm − n·f_servo| (a crystal's offset)
            self.f_ripple = w.drive.pwm_hz * (1.0 + 1e-6 * w.drive.clock_ppm)
            self.jitter_cycles = self.f_ripple * 1e-6 * w.drive.jitter_us
        self.noise_scale = np.asarray(s.sense_noise) * w.drive.sense_noise_scale
        self.friction = Friction(robot, w.friction, self.n_env, self.dt)
        if w.friction.drift:  # each arm's friction starts where its drift happens to be (stationary draw)
            self.friction.drift = np.array([r.standard_normal(6) for r in rngs]) * self.friction.drift_std
        play = w.backlash_rad if w.backlash else 0.0
        self.play = np.array([0.0, 0.0, 0.0, play, play, play]) / 2  # half-width of the wrist cables' play
        self.q = q_rest
        self.v = np.zeros((self.n_env, 6))
        self.q_motor = q_rest.copy()  # motor side of the wrist cables (= q on joints 1-3)
        self.q_enc = self._quantize(q_rest)
        self.v_est = np.zeros((self.n_env, 6))
        self.current = np.stack([robot.gravity(q) for q in q_rest])
        self.integral = np.divide(self.current, ki, out=np.zeros((self.n_env, 6)), where=ki > 0)
        self.no_ff = np.zeros((self.n_env, 6))
        self.t = 0.0
        self.datas = [robot.model.createData() for _ in range(self.n_env)]

    def _quantize(self, q: np.ndarray) -> np.ndarray:
        return np.round(q / self.res) * self.res

    def _tip(self, e: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip position (3,) and translational tip Jacobian (3, 6) in base axes."""
        model, data = self.robot.model, self.datas[e]
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, self.robot.tool_frame,
                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return data.oMf[self.robot.tool_frame].translation.copy(), jac[:3].copy()

    def run(self, qsp: np.ndarray, qdsp: np.ndarray | None = None, tau_ff: np.ndarray | None = None,
            torque_mode: np.ndarray | None = None, contact: Contact | None = None,
            record: bool = True) -> dict[str, np.ndarray]:
        """Advance ``T`` servo periods with setpoints ``qsp`` (E, T, 6); return the record.

        ``qdsp`` velocity setpoints (default 0), ``tau_ff`` feed-forward effort, ``torque_mode``
        a (6,) mask of joints driven by ``tau_ff`` alone (PID off). The record holds arrays
        (E, T, …) sampled at each period start: t, q, qd, tau, qsp, tau_cmd, and the ground
        truth gt_tau_ext, gt_tau_free (motor effort minus contact part) and gt_force (tip on
        the environment, base frame) when ``contact`` is given.
        """
        E = self.n_env
        qsp = self._checked_setpoints(np.asarray(qsp, dtype=float))
        T = qsp.shape[1]
        qdsp = np.zeros_like(qsp) if qdsp is None else np.asarray(qdsp, dtype=float)
        tau_ff = np.zeros_like(qsp) if tau_ff is None else np.asarray(tau_ff, dtype=float)
        mode = np.zeros(6, bool) if torque_mode is None else np.asarray(torque_mode, bool)
        noise = np.stack([r.standard_normal((T, 6)) for r in self.rngs], axis=1)  # (T, E, 6)
        jitter = np.stack([r.standard_normal((T, 6)) for r in self.rngs], axis=1)
        drift = np.stack([r.standard_normal((T, 6)) for r in self.rngs], axis=1)
        noise *= self.noise_scale
        names = ("t", "q", "qd", "tau", "qsp", "tau_cmd", "gt_tau_ext", "gt_tau_free", "gt_force")
        out = {k: np.zeros((E, T) if k == "t" else (E, T, 3 if k == "gt_force" else 6))
               for k in names} if record else {}
        f_tip = np.zeros((E, 3))
        tau_env = np.zeros((E, 6))
        for k in range(T):
            q_enc, measured = self._sense(noise[k], jitter[k])  # 1. sense
            if contact is not None:
                f_tip, tau_env = self._contact(contact)
            cmd = self._control(qsp[:, k] - q_enc, qdsp[:, k], q_enc, mode, tau_ff[:, k])  # 2. control
            if record:
                out["t"][:, k] = self.t
                out["q"][:, k], out["qd"][:, k], out["tau"][:, k] = q_enc, self.v_est, measured
                out["qsp"][:, k], out["tau_cmd"][:, k] = qsp[:, k], cmd
                out["gt_tau_ext"][:, k] = -tau_env  # effort the motors add against the contact
                out["gt_tau_free"][:, k] = self.current + tau_env
                out["gt_force"][:, k] = -f_tip
            self.friction.drift_step(drift[k])
            self._physics(cmd, contact, tau_env, noise[k])  # 3. physics
            self.t += self.dt
        return out

    def _checked_setpoints(self, qsp: np.ndarray) -> np.ndarray:
        robot, E = self.robot, self.n_env
        if qsp.ndim != 3 or qsp.shape[0] != E or qsp.shape[2] != 6:
            raise ValueError(f"qsp: expected setpoints of shape ({E}, T, 6), got {qsp.shape}")
        outside = ~robot.within_limits(qsp)
        if outside.any():
            e, k = np.argwhere(outside)[0]
            j = int(np.flatnonzero((qsp[e, k] < robot.lower) | (qsp[e, k] > robot.upper))[0])
            raise ValueError(f"setpoint: joint {j + 1} = {qsp[e, k, j]:.4g} at sample {k} is "
                             f"outside the {robot.name} limits [{robot.lower[j]:.4g}, "
                             f"{robot.upper[j]:.4g}]")
        return qsp

    def _sense(self, noise: np.ndarray, jitter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Encoders (quantized q, the velocity estimate) and the current sensor (ripple, noise, ADC): the drive's
        reading of this period (``kernels.sense``; the encoder state is updated in place)."""
        measured = np.empty_like(self.current)
        kernels.sense(self.q, self.q_motor, self.play, self.res, self.q_enc, self.v_est, self.alpha_v, self.dt,
                      self.software, self.since_change, self.slope, self.current, self.ripple, self.phase0,
                      self.f_ripple, self.t, self.jitter_cycles, jitter, noise, self.adc_step, measured)
        return self.q_enc, measured

    def _contact(self, contact: Contact) -> tuple[np.ndarray, np.ndarray]:
        """(force on the tip (E, 3) [N], its joint torque (E, 6)) at the current state."""
        E = self.n_env
        p_tip, jac = np.zeros((E, 3)), np.zeros((E, 3, 6))
        for e in range(E):
            p_tip[e], jac[e] = self._tip(e, self.q[e])
        v_tip = np.einsum("eij,ej->ei", jac, self.v)
        f_tip = contact.force_on_tip(p_tip, v_tip)
        return f_tip, np.einsum("eij,ei->ej", jac, f_tip)

    def _control(self, err: np.ndarray, qdsp: np.ndarray, q_enc: np.ndarray, mode: np.ndarray,
                 tau_ff: np.ndarray) -> np.ndarray:
        """The PID (plus gravity feed-forward when switched on) on the sensed state, clipped to the drive."""
        ff = np.stack([self.robot.gravity(q) for q in q_enc]) if self.options.gravity_feedforward else self.no_ff
        cmd = np.empty_like(err)
        kernels.pid(err, qdsp, self.v_est, self.integral, self.kp, self.kd, self.ki, self.dt, ff, mode, tau_ff,
                    self.limit, cmd)
        return cmd

    def _physics(self, cmd: np.ndarray, contact: Contact | None, tau_env: np.ndarray,
                 noise: np.ndarray) -> None:
        """One servo period of rigid-body dynamics (ABA) in ``substeps`` semi-implicit Euler steps.

        With ``world.drive.noise_in_loop`` the current loop drives the *sensed* current to the
        command, so the motor current is the command minus the sensing noise (within its bandwidth).
        """
        robot, E = self.robot, self.n_env
        target = cmd - noise if self.options.world.drive.noise_in_loop else cmd
        for s in range(self.options.substeps):
            self.current += self.beta_i * (target - self.current)
            if contact is not None and s > 0:
                tau_env = self._contact(contact)[1]
            net = self.current - self.friction.torque(self.q, self.v, self.h) + tau_env
            acc = np.empty((E, 6))
            for e in range(E):
                acc[e] = pin.aba(robot.model, self.datas[e], self.q[e], self.v[e], net[e])
            self.v += acc * self.h
            self.q += self.v * self.h
