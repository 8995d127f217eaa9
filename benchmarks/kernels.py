"""The simulator's period arithmetic compiled (``forceest.sim.kernels``, numba) against the numpy it replaced, in
one process: the same recordings, bit for bit, and the time each takes (``python benchmarks/run.py --only kernels``).

The baseline is the numpy code of ``sim/plant.py`` and ``sim/friction.py`` before the kernels (kept here, not in
the package), swapped in by subclassing the loop and the friction model; everything else — Pinocchio's ABA, the
contact, the trajectories, the recording — is the package's own in both.
"""

from __future__ import annotations

import numpy as np
from stages import _median


def _numpy_loop():
    """A ClosedLoop whose sensing, PID and friction are the numpy code the kernels replaced."""
    from forceest.sim import plant
    from forceest.sim.friction import PHASES, Friction

    class NumpyFriction(Friction):
        def drift_step(self, xi):
            if self.p.drift and self.drift_std > 0:
                self.drift = self.decay * self.drift + np.sqrt(1 - self.decay**2) * self.drift_std * xi

        def torque(self, q, v, h):
            fc = np.broadcast_to(self.coulomb, q.shape).copy()
            if self.p.position and self.p.position_amplitude > 0:
                fc *= 1.0 + self.p.position_amplitude * np.sin(self.wavenumber * q + PHASES)
            if self.p.drift:
                fc *= np.maximum(1.0 + self.drift, 0.05)
            if not self.p.lugre:
                return fc * np.tanh(v / self.vs) + self.viscous * v
            g = fc * (1.0 + (self.p.stiction_ratio - 1.0) * np.exp(-((v / self.vs) ** 2)))
            live = (g > 0) & (self.sigma0 > 0)
            z_ss = np.where(live, np.sign(v) * g / np.where(live, self.sigma0, 1.0), 0.0)
            rate = np.where(live, self.sigma0 * np.abs(v) / np.where(live, g, 1.0), 0.0)
            z_old = self.z
            self.z = z_ss + (z_old - z_ss) * np.exp(-rate * h)
            return self.sigma0 * self.z + self.sigma1 * (self.z - z_old) / h + self.viscous * v

    class NumpyLoop(plant.ClosedLoop):
        def __init__(self, robot, q0, rngs, options=plant.SimOptions()):
            super().__init__(robot, q0, rngs, options)
            old = self.friction
            self.friction = NumpyFriction(robot, options.world.friction, self.n_env, self.dt)
            self.friction.drift = old.drift

        def _sense(self, noise, jitter):
            self.q_motor = np.clip(self.q_motor, self.q - self.play, self.q + self.play)
            q_enc = np.round(self.q_motor / self.res) * self.res
            v_hw = self.v_est + self.alpha_v * ((q_enc - self.q_enc) / self.dt - self.v_est)
            self.v_est = np.where(self.software, self._software(q_enc), v_hw) if self.software.any() else v_hw
            self.q_enc = q_enc
            phase = self.phase0 + self.f_ripple * self.t + self.jitter_cycles * jitter
            frac = phase - np.floor(phase)
            measured = self.current + self.ripple * (4.0 * np.abs(frac - 0.5) - 1.0) + noise
            return q_enc, np.round(measured / self.adc_step) * self.adc_step

        def _software(self, q_enc):
            diff = np.round((q_enc - self.q_enc) / self.res)
            self.since_change = self.since_change + self.dt
            sign = np.sign(diff)
            moved = (diff - sign) / self.dt + sign / self.since_change
            v = np.where(diff != 0, moved * self.res, np.where(self.since_change < 1.0,
                                                             self.v_est - self.slope * self.dt, 0.0))
            v = np.where((diff == 0) & (np.sign(v) != np.sign(self.v_est)), 0.0, v)
            self.slope = np.where(diff != 0, v / 1.0, self.slope)
            self.since_change = np.where(diff != 0, 0.0, self.since_change)
            return v

        def _control(self, err, qdsp, q_enc, mode, tau_ff):
            self.integral += err * self.dt
            cmd = self.kp * err + self.kd * (qdsp - self.v_est) + self.ki * self.integral
            if self.options.gravity_feedforward:
                cmd += np.stack([self.robot.gravity(q) for q in q_enc])
            cmd = np.where(mode, 0.0, cmd) + tau_ff
            return np.clip(cmd, -self.limit, self.limit)

    return NumpyLoop


def bench_kernels(quick: bool) -> list[tuple]:
    from forceest.sim import SimConfig, experiments, simulate

    repeats = 1 if quick else 3
    cases = (("free space, one 30 s episode", "si", "freespace", 30.0, SimConfig(episode_s=30.0, batch=1)),
             ("free space, 16 episodes of 10 s batched", "si", "freespace", 160.0, SimConfig(episode_s=10.0)),
             ("contact set, 20 s", "classic", "contact", 20.0, SimConfig()))
    simulate("si", "freespace", 0.5, 0)  # the kernels' compiled code loaded (or compiled) once, as a stage does
    rows = []
    for label, robot, kind, dur, cfg in cases:
        run = lambda r=robot, k=kind, d=dur, c=cfg: simulate(r, k, d, 1, config=c)  # noqa: E731
        new, rec_new = _median(run, repeats)
        original = experiments.ClosedLoop
        experiments.ClosedLoop = _numpy_loop()
        try:
            old, rec_old = _median(run, repeats)
        finally:
            experiments.ClosedLoop = original
        same = rec_new.frame.equals(rec_old.frame)
        rows.append((f"simulator {label} ({robot}): numba kernels", f"{dur / new:.0f}× real time",
                     f"numpy (baseline) {dur / old:.0f}× real time; kernels / numpy = {old / new:.1f}× faster; "
                     f"recordings {'bit-identical' if same else 'DIFFER'}"))
    return rows
