"""Operator motion: seeded, smooth, band-limited setpoints at a human teleoperator's speeds.

Free space: each joint follows low-pass filtered Gaussian noise squashed into a workspace box
that lies inside both arms' limits (the same task on both robots). Contact: the tip holds the
shaft and the operator pushes and pulls it in strokes from the top and the sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import butter, sosfiltfilt

from forceest.robots.psm import PSM

#: Free-space workspace box [rad | m] (inside the Classic's and the Si's limits; inferred).
WORKSPACE_LOW = np.array([-0.8, -0.6, 0.04, -1.5, -0.9, -0.9])
WORKSPACE_HIGH = np.array([0.8, 0.6, 0.21, 1.5, 0.9, 0.9])
#: Band limit per joint [Hz]: a teleoperator moves the arm at up to ~1 rad/s, the wrist faster.
CUTOFF_HZ = np.array([0.25, 0.25, 0.25, 0.4, 0.5, 0.5])
KNOT_RATE = 20.0  # Hz: white-noise knots before filtering


@dataclass(frozen=True)
class Setpoints:
    """Position and velocity setpoints (T, 6) at ``rate`` Hz."""

    q: np.ndarray
    qd: np.ndarray
    rate: float


def rest_clock(duration: float, rate: float, rng: np.random.Generator, teleop) -> tuple[np.ndarray, np.ndarray]:
    """Path time s(t) and ds/dt at ``rate`` Hz for an operator who holds still part of the time.

    The hand moves (ds/dt = 1) and holds (ds/dt = 0: a pause, a hold, a clutch to re-centre the
    master) in turn; holds last ``hold_min_s``–``hold_max_s`` (uniform), moves are exponential with
    the mean that gives ``rest_fraction`` of the time at rest; 0.25 s raised-cosine blends between.
    Every episode starts with a hold (the arm at rest at its first pose).
    """
    T = int(round(duration * rate))
    speed = np.ones(T)
    if teleop is None or not teleop.rest or teleop.rest_fraction <= 0:
        return np.arange(T) / rate, speed
    mean_hold = 0.5 * (teleop.hold_min_s + teleop.hold_max_s)
    mean_move = mean_hold * (1 - teleop.rest_fraction) / teleop.rest_fraction
    ramp = max(2, int(0.25 * rate))
    k, moving = 0, False
    while k < T:
        n = int(rate * (rng.exponential(mean_move) if moving else rng.uniform(teleop.hold_min_s, teleop.hold_max_s)))
        if not moving:
            seg = slice(k, min(k + n, T))
            speed[seg] = 0.0
        k += max(n, 1)
        moving = not moving
    kernel = 0.5 * (1 - np.cos(2 * np.pi * np.arange(ramp) / ramp))
    speed = np.convolve(speed, kernel / kernel.sum(), mode="same")
    return np.cumsum(speed) / rate, speed


def freespace(duration: float, rate: float, rng: np.random.Generator,
              start: np.ndarray | None = None, teleop=None) -> Setpoints:
    """A random smooth trajectory of ``duration`` s in the workspace box.

    When ``start`` is given, the first second blends from it into the random motion. With
    ``teleop`` (``world.teleop``) the operator holds still part of the time (:func:`rest_clock`).
    """
    n_knots = int(np.ceil(duration * KNOT_RATE)) + 1 + 2 * int(4 * KNOT_RATE)
    white = rng.standard_normal((n_knots, 6))
    smooth = np.empty_like(white)
    for j in range(6):
        sos = butter(4, CUTOFF_HZ[j], fs=KNOT_RATE, output="sos")
        smooth[:, j] = sosfiltfilt(sos, white[:, j])
    pad = int(4 * KNOT_RATE)
    smooth = smooth[pad:-pad]
    smooth /= smooth.std(axis=0) + 1e-12
    centre, half = (WORKSPACE_HIGH + WORKSPACE_LOW) / 2, (WORKSPACE_HIGH - WORKSPACE_LOW) / 2
    knots = centre + half * np.tanh(0.7 * smooth)
    tk = np.arange(len(knots)) / KNOT_RATE
    spline = CubicSpline(tk, knots, axis=0)
    t = np.arange(int(round(duration * rate))) / rate
    path, dpath = rest_clock(duration, rate, rng, teleop)
    q, qd = spline(path), spline(path, 1) * dpath[:, None]
    if start is not None:
        w = np.clip(t / 1.0, 0.0, 1.0)[:, None]
        blend = w * w * (3 - 2 * w)  # smoothstep
        dblend = np.where(t < 1.0, 6 * w[:, 0] * (1 - w[:, 0]), 0.0)[:, None]
        q_new = np.asarray(start) + blend * (q - np.asarray(start))
        qd = blend * qd + dblend * (q - np.asarray(start))
        q = q_new
    return Setpoints(q, qd, rate)


def push_directions(gravity: np.ndarray) -> dict[str, np.ndarray]:
    """Unit push directions in the base frame: from the top (along gravity) and four sides."""
    down = gravity / np.linalg.norm(gravity)
    side1 = np.cross(down, [1.0, 0.0, 0.0])
    side1 /= np.linalg.norm(side1)
    side2 = np.cross(down, side1)
    return {"top": down, "side+1": side1, "side-1": -side1, "side+2": side2, "side-2": -side2}


def contact_strokes(duration: float, rate: float, rng: np.random.Generator,
                    depth: tuple[float, float], gravity: np.ndarray, speed: float = 1.0,
                    teleop=None) -> np.ndarray:
    """Tip displacement command δ(t) (T, 3) [m]: strokes of push or pull with rests between.

    Each stroke picks a direction (top or a side), push (+) or pull (−), a peak depth in
    [0.35, 1]·``depth`` (``depth`` = (sides, top) [m]) and a 1.2–3 s raised-cosine profile;
    rests last 0.3–1 s; ``speed`` divides both durations (the same random draws at any speed).
    With ``teleop.contact_hold`` a fraction ``contact_hold_prob`` of the strokes dwell at their peak
    for 0.3–``contact_hold_max_s`` s (a hold under load) between the rise and the release.
    """
    hold = teleop is not None and teleop.contact_hold
    named = push_directions(gravity)
    dirs = list(named.values())
    depths = [depth[1] if name == "top" else depth[0] for name in named]
    T = int(round(duration * rate))
    delta = np.zeros((T, 3))
    k = int(rate * rng.uniform(0.3, 0.8) / speed)
    while k < T:
        n = max(2, int(rate * rng.uniform(1.2, 3.0) / speed))
        i = rng.integers(len(dirs))
        d = dirs[i] * (1.0 if rng.random() < 0.6 else -1.0)
        peak = depths[i] * rng.uniform(0.35, 1.0)
        # a little off-axis component, as a hand never pushes straight
        d = d + 0.25 * rng.standard_normal(3)
        d /= np.linalg.norm(d)
        prof = 0.5 * (1 - np.cos(2 * np.pi * np.arange(n) / n))
        dwell = rng.uniform(0.3, teleop.contact_hold_max_s) if hold else 0.0
        if hold and rng.random() < teleop.contact_hold_prob:
            m = int(rate * dwell / speed)
            prof = np.concatenate([prof[: n // 2], np.ones(m), prof[n // 2:]])
            n += m
        seg = slice(k, min(k + n, T))
        delta[seg] += peak * prof[: seg.stop - seg.start, None] * d
        k += n + int(rate * rng.uniform(0.3, 1.0) / speed)
    return delta


def strokes_to_joints(robot: PSM, q_contact: np.ndarray, delta: np.ndarray,
                      rate: float) -> Setpoints:
    """Joint setpoints that move the tip by ``delta`` from ``q_contact`` (joints 1–3 only)."""
    jac = robot.tip_jacobian(q_contact)[:3, :3]
    dq = np.linalg.solve(jac, delta.T).T
    q = np.tile(np.asarray(q_contact, dtype=float), (len(delta), 1))
    q[:, :3] += dq
    qd = np.gradient(q, 1.0 / rate, axis=0)
    return Setpoints(q, qd, rate)
