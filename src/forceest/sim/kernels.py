"""The simulator's per-period arithmetic as compiled loops (numba): friction, sensing and the PID.

One servo period of a batch of arms is a few dozen operations on (episodes, 6) arrays; as numpy calls each
costs a microsecond of dispatch whatever the batch, so a period took ~150 µs, most of it friction's bristle
update. These loops do the same arithmetic element by element in the same order (IEEE double, no fast-math),
once per period, and write into the arrays they are given. ``cache=True`` keeps the compiled code beside the
module (``__pycache__``), so a process compiles it once per machine.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def friction_torque(q, v, h, z, coulomb, viscous, vs, sigma0, sigma1, wavenumber, phases, drift,
                    position_amplitude, use_drift, lugre, stiction_ratio, out):
    """Friction (E, 6) into ``out`` after a step of ``h`` s, the bristle state ``z`` advanced in place.

    Coulomb level = identified × (1 + a·sin(k·q + φ)) × max(1 + drift, 0.05); then tanh-Coulomb + viscous, or
    LuGre: z relaxes toward z_ss = sign(v)·g(v)/σ0 at the rate σ0·|v|/g(v) (exact for the step's velocity),
    friction = σ0·z + σ1·ż + viscous·v."""
    n_env, n_joint = q.shape
    for e in range(n_env):
        for j in range(n_joint):
            fc = coulomb[j]
            if position_amplitude > 0.0:
                fc = fc * (1.0 + position_amplitude * np.sin(wavenumber[j] * q[e, j] + phases[j]))
            if use_drift:
                fc = fc * max(1.0 + drift[e, j], 0.05)
            x = v[e, j]
            if not lugre:
                out[e, j] = fc * np.tanh(x / vs[j]) + viscous[j] * x
                continue
            r = x / vs[j]
            g = fc * (1.0 + (stiction_ratio - 1.0) * np.exp(-(r * r)))
            z_ss, rate = 0.0, 0.0
            if g > 0.0 and sigma0[j] > 0.0:  # a joint without Coulomb friction has no bristles
                z_ss = np.sign(x) * g / sigma0[j]
                rate = sigma0[j] * abs(x) / g
            z_old = z[e, j]
            z_new = z_ss + (z_old - z_ss) * np.exp(-rate * h)
            z[e, j] = z_new
            out[e, j] = sigma0[j] * z_new + sigma1[j] * (z_new - z_old) / h + viscous[j] * x


@njit(cache=True)
def triangle(phase):
    """Unit triangle wave of a phase in cycles, in [−1, 1]."""
    frac = phase - np.floor(phase)
    return 4.0 * abs(frac - 0.5) - 1.0


@njit(cache=True)
def sense(q, q_motor, play, res, q_enc, v_est, alpha_v, dt, software, since_change, slope,
          current, ripple, phase0, f_ripple, t, jitter_cycles, jitter, noise, adc_step, measured):
    """The drive's reading of one period, in place: cable play, encoder counts, the velocity estimate
    (a low-passed finite difference, or sawRobotIO1394's software estimate on ``software`` joints), and the
    current ADC's effort (current + PWM ripple sampled at t + sensing noise, quantized)."""
    n_env, n_joint = q.shape
    for e in range(n_env):
        for j in range(n_joint):
            qm = min(max(q_motor[e, j], q[e, j] - play[j]), q[e, j] + play[j])
            q_motor[e, j] = qm
            enc = np.rint(qm / res[j]) * res[j]
            if software[j]:
                v_est[e, j] = _software_velocity(enc, q_enc[e, j], res[j], dt, v_est[e, j], since_change, slope, e, j)
            else:
                v_est[e, j] = v_est[e, j] + alpha_v * ((enc - q_enc[e, j]) / dt - v_est[e, j])
            q_enc[e, j] = enc
            phase = phase0[e, j] + f_ripple * t + jitter_cycles * jitter[e, j]
            value = current[e, j] + ripple[j] * triangle(phase) + noise[e, j]
            measured[e, j] = np.rint(value / adc_step[j]) * adc_step[j]


@njit(cache=True)
def _software_velocity(enc, enc_old, res, dt, v_old, since_change, slope, e, j):
    """sawRobotIO1394's software velocity (mtsRobot1394::ConvertState): one count over the time since the last
    count change, more counts over the period plus that; with no change it decays linearly to zero in 1 s
    (and not past zero)."""
    diff = np.rint((enc - enc_old) / res)
    since_change[e, j] += dt
    if diff != 0.0:
        sign = np.sign(diff)
        v = ((diff - sign) / dt + sign / since_change[e, j]) * res
        slope[e, j] = v / 1.0
        since_change[e, j] = 0.0
        return v
    v = v_old - slope[e, j] * dt if since_change[e, j] < 1.0 else 0.0
    if np.sign(v) != np.sign(v_old):
        v = 0.0
    return v


@njit(cache=True)
def pid(err, qdsp, v_est, integral, kp, kd, ki, dt, feedforward, mode, tau_ff, limit, cmd):
    """The PID on the sensed state (+ ``feedforward``, the gravity torque or zeros), joints in torque
    ``mode`` driven by ``tau_ff`` alone, clipped to the drive's limit: into ``cmd``; ``integral`` in place."""
    n_env, n_joint = err.shape
    for e in range(n_env):
        for j in range(n_joint):
            integral[e, j] += err[e, j] * dt
            u = kp[j] * err[e, j] + kd[j] * (qdsp[e, j] - v_est[e, j]) + ki[j] * integral[e, j]
            u = u + feedforward[e, j]
            u = (0.0 if mode[j] else u) + tau_ff[e, j]
            cmd[e, j] = min(max(u, -limit[j]), limit[j])


@njit(cache=True)
def drift_step(drift, decay, std, xi):
    """The Coulomb drift's Ornstein–Uhlenbeck step in place: d ← a·d + √(1 − a²)·σ·ξ."""
    gain = np.sqrt(1.0 - decay * decay) * std
    n_env, n_joint = drift.shape
    for e in range(n_env):
        for j in range(n_joint):
            drift[e, j] = decay * drift[e, j] + gain * xi[e, j]
