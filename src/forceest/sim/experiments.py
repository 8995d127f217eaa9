"""Recorded experiments: free-space teleoperation, contact on the F/T sensor, transient, homing.

Each returns a canonical :class:`~forceest.data.schema.Recording` with ``source = "sim"`` and the
ground-truth columns; :func:`simulate` dispatches on the kind.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from forceest.data import schema as S
from forceest.robots.psm import PSM
from forceest.sim import trajectories as traj
from forceest.sim.plant import ClosedLoop, Contact, SimOptions

KINDS = ("freespace", "contact", "transient", "pid_step")


@dataclass(frozen=True)
class SensorSpec:
    """Simulated ATI Gamma F/T sensor under the shaft (resolution of the common ATI calibration; rest inferred)."""

    resolution: tuple[float, ...] = (1 / 160, 1 / 160, 1 / 80, 1 / 2000, 1 / 2000, 1 / 2000)
    noise: tuple[float, ...] = (1 / 160, 1 / 160, 1 / 80, 1 / 2000, 1 / 2000, 1 / 2000)
    depth_below_anchor: float = 0.05  #: sensor origin below the grasp point [m]
    yaw_deg: float = 30.0  #: sensor x axis rotated about its z (up) axis [deg]
    calibration_error_deg: float = 0.25  #: error of the user's sensor-to-base calibration [deg]


@dataclass(frozen=True)
class SimConfig:
    """Sizes and settings of the recorded experiments (all documented defaults)."""

    episode_s: float = 60.0  #: free-space episode length [s] (one episode ≈ one bag)
    batch: int = 16  #: episodes simulated side by side
    contact_q: tuple[float, ...] = (0.15, 0.10, 0.14, 0.0, 0.0, 0.0)  #: where the shaft is
    stroke_speed: float = 1.0  #: operator stroke rate in contact, × the default 1.2–3 s strokes
    shaft_stiffness: float = 4000.0  #: shaft + sensor mount stiffness [N/m] (inferred)
    shaft_damping: float = 5.0  #: [N·s/m] (inferred)
    settle_s: float = 1.0  #: unrecorded settling before each experiment [s]
    transient_step: float = 0.1  #: torque step [N·m] (paper, claim 5)
    transient_time: float = 0.03  #: step time [s] (claim 5)
    transient_repeats: int = 16  #: trials of the step experiment, averaged by the analysis
    homing_offset: float = 0.0045  #: joint-1 distance from home before homing [rad] (calibrated)
    homing_settle_s: float = 3.0  #: settling before homing, long enough for the Si integrator [s]
    homing_time: float = 0.1  #: homing command time [s] (claim 6)
    experiment_rate: float = 100.0  #: logging rate of the two experiments [Hz] (claims 5–6)
    sensor: SensorSpec = field(default_factory=SensorSpec)


def params_hash(robot: PSM, kind: str, duration: float, seed: int, options: SimOptions,
                config: SimConfig) -> str:
    """sha256 over everything that determines a simulated recording."""
    blob = json.dumps({"spec": repr(robot.spec), "kind": kind, "duration": duration, "seed": seed,
                       "options": asdict(options), "config": asdict(config)},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _rngs(seed: int, kind: str, n: int) -> list[np.random.Generator]:
    tag = KINDS.index(kind)
    return [np.random.default_rng([seed, tag, i]) for i in range(n)]


def _frame(out: dict, episode_ids, t0s) -> pd.DataFrame:
    parts = []
    for e, (ep, t0) in enumerate(zip(episode_ids, t0s, strict=True)):
        cols = {"t": out["t"][e] - out["t"][e, 0] + t0, "episode": np.full(out["t"].shape[1], ep)}
        for name, group in (("q", S.Q), ("qd", S.QD), ("tau", S.TAU), ("qsp", S.QSP),
                            ("tau_cmd", S.TAU_CMD), ("gt_tau_ext", S.GT_TAU_EXT),
                            ("gt_tau_free", S.GT_TAU_FREE), ("gt_force", S.GT_F)):
            for j, c in enumerate(group):
                cols[c] = out[name][e, :, j]
        parts.append(pd.DataFrame(cols))
    return pd.concat(parts, ignore_index=True)


def _meta(robot: PSM, kind: str, duration: float, seed: int, options: SimOptions,
          config: SimConfig, rate: float, **extra) -> dict:
    return {"schema": S.SCHEMA, "robot": robot.name, "source": "sim", "kind": kind,
            "rate_hz": rate, "seed": seed, "duration_s": duration,
            "params_hash": params_hash(robot, kind, duration, seed, options, config),
            "options": asdict(options), "sensor_to_base": None,
            "notes": "simulated by forceest (Pinocchio); ground truth in gt_* columns", **extra}


def freespace(robot: PSM, duration: float, seed: int, options: SimOptions = SimOptions(),
              config: SimConfig = SimConfig()) -> S.Recording:
    """Free-space teleoperation, no contact: ``duration`` s in episodes of ``episode_s``."""
    rate = options.servo_rate
    lengths = []
    left = duration
    while left > 1e-9:
        lengths.append(min(config.episode_s, left))
        left -= lengths[-1]
    rngs = _rngs(seed, "freespace", len(lengths))
    sps = [traj.freespace(n, rate, r, teleop=options.world.teleop) for n, r in zip(lengths, rngs, strict=True)]
    frames = []
    t0s = np.concatenate([[0.0], np.cumsum([len(s.q) / rate for s in sps])[:-1]])
    for start in range(0, len(sps), config.batch):
        idx = [i for i in range(start, min(start + config.batch, len(sps)))]
        by_len: dict[int, list[int]] = {}
        for i in idx:
            by_len.setdefault(len(sps[i].q), []).append(i)
        for ids in by_len.values():
            sim = ClosedLoop(robot, np.stack([sps[i].q[0] for i in ids]),
                             [rngs[i] for i in ids], options)
            out = sim.run(np.stack([sps[i].q for i in ids]), np.stack([sps[i].qd for i in ids]))
            frames.append(_frame(out, ids, [t0s[i] for i in ids]))
    frame = pd.concat(frames).sort_values("t", kind="stable").reset_index(drop=True)
    return S.Recording(frame, _meta(robot, "freespace", duration, seed, options, config, rate))


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def sensor_pose(robot: PSM, anchor: np.ndarray, sensor: SensorSpec) -> np.ndarray:
    """True sensor-to-base transform: sensor z up (against gravity), below the anchor."""
    up = -robot.model.gravity.linear / np.linalg.norm(robot.model.gravity.linear)
    x0 = np.cross(up, [0.0, 0.0, 1.0])
    x0 /= np.linalg.norm(x0)
    x = _rotation(up, np.deg2rad(sensor.yaw_deg)) @ x0
    rot = np.column_stack([x, np.cross(up, x), up])
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = anchor - sensor.depth_below_anchor * up
    return pose


def contact(robot: PSM, duration: float, seed: int, options: SimOptions = SimOptions(),
            config: SimConfig = SimConfig()) -> S.Recording:
    """Pushing and pulling the shaft on the F/T sensor, from the top and the sides."""
    rate = options.servo_rate
    rng = _rngs(seed, "contact", 1)[0]
    q_c = np.array(config.contact_q)
    sim = ClosedLoop(robot, q_c, [rng], options)
    n_settle = int(config.settle_s * rate)
    sim.run(np.tile(q_c, (1, n_settle, 1)), record=False)
    anchor = robot.tip_position(sim.q[0])  # the shaft is mounted where the tip rests
    delta = traj.contact_strokes(duration, rate, rng, tuple(getattr(options.world.contact, robot.name)),
                                 robot.model.gravity.linear, config.stroke_speed, options.world.teleop)
    sp = traj.strokes_to_joints(robot, q_c, delta, rate)
    shaft = Contact(anchor[None], config.shaft_stiffness, config.shaft_damping)
    out = sim.run(sp.q[None], sp.qd[None], contact=shaft)
    frame = _frame(out, [0], [0.0])
    # F/T sensor: force of the tip on the shaft, in the sensor frame, about the sensor origin.
    sens = config.sensor
    pose = sensor_pose(robot, anchor, sens)
    rot, origin = pose[:3, :3], pose[:3, 3]
    f_base = frame[S.GT_F].to_numpy()
    moment_base = np.cross(anchor - origin, f_base)
    wrench = np.hstack([f_base @ rot, moment_base @ rot])
    wrench += rng.standard_normal(wrench.shape) * np.asarray(sens.noise)
    res = np.asarray(sens.resolution)
    wrench = np.round(wrench / res) * res
    for j, c in enumerate(S.WRENCH):
        frame[c] = wrench[:, j]
    q = frame[S.Q].to_numpy()
    jac = np.stack([robot.spatial_jacobian(qi) for qi in q]).reshape(len(q), 36)
    for j, c in enumerate(S.JAC):
        frame[c] = jac[:, j]
    # what the user's calibration gives: the true pose off by a small rotation
    err = _rotation(rng.standard_normal(3), np.deg2rad(sens.calibration_error_deg))
    calibrated = pose.copy()
    calibrated[:3, :3] = err @ rot
    meta = _meta(robot, "contact", duration, seed, options, config, rate,
                 sensor_to_base=calibrated.tolist(), sensor_to_base_true=pose.tolist(),
                 anchor=anchor.tolist())
    return S.Recording(frame, meta)


def _decimate(frame: pd.DataFrame, factor: int) -> pd.DataFrame:
    return frame.iloc[::factor].reset_index(drop=True)


def transient(robot: PSM, duration: float, seed: int, options: SimOptions = SimOptions(),
              config: SimConfig = SimConfig()) -> S.Recording:
    """Joint 1 in torque mode at home: hold, then a 0.1 N·m step at 30 ms; logged at 100 Hz.

    ``transient_repeats`` independent trials (one episode each, own noise), as one would
    repeat a step on the bench to average the measurement noise out.
    """
    rate = options.servo_rate
    n = config.transient_repeats
    sim = ClosedLoop(robot, robot.home, _rngs(seed, "transient", n), options)
    n_settle = int(config.settle_s * rate)
    pre = sim.run(np.tile(robot.home, (n, n_settle, 1)))
    hold = pre["tau_cmd"][:, -int(0.2 * rate):, 0].mean(axis=1)  # PID effort holding home
    T = int(round(duration * rate))
    t = np.arange(T) / rate
    ff = np.zeros((n, T, 6))
    ff[:, :, 0] = hold[:, None] + config.transient_step * (t >= config.transient_time - 1e-9)
    mode = np.array([True, False, False, False, False, False])
    out = sim.run(np.tile(robot.home, (n, T, 1)), tau_ff=ff, torque_mode=mode)
    out["t"] = out["t"] - out["t"][:, :1]
    factor = int(round(rate / config.experiment_rate))
    frame = _decimate(_frame(out, list(range(n)), [e * T / rate for e in range(n)]), factor)
    meta = _meta(robot, "transient", duration, seed, options, config, config.experiment_rate,
                 joint=1, step_time=config.transient_time, step=config.transient_step,
                 hold_torque=float(hold.mean()), trial_length_s=T / rate)
    return S.Recording(frame, meta)


def pid_step(robot: PSM, duration: float, seed: int, options: SimOptions = SimOptions(),
             config: SimConfig = SimConfig()) -> S.Recording:
    """PID homing of joint 1: from ``homing_offset`` off home, commanded home at 0.1 s; 100 Hz."""
    rate = options.servo_rate
    start = robot.home.copy()
    start[0] += config.homing_offset
    sim = ClosedLoop(robot, start, _rngs(seed, "pid_step", 1), options)
    sim.run(np.tile(start, (1, int(config.homing_settle_s * rate), 1)), record=False)
    T = int(round(duration * rate))
    t = np.arange(T) / rate
    qsp = np.tile(start, (1, T, 1))
    qsp[0, t >= config.homing_time - 1e-9, 0] = robot.home[0]
    out = sim.run(qsp)
    out["t"] = out["t"] - out["t"][:, :1]
    factor = int(round(rate / config.experiment_rate))
    frame = _decimate(_frame(out, [0], [0.0]), factor)
    meta = _meta(robot, "pid_step", duration, seed, options, config, config.experiment_rate,
                 joint=1, command_time=config.homing_time, offset=config.homing_offset)
    return S.Recording(frame, meta)


def simulate(robot: str | PSM, kind: str, duration: float, seed: int = 0,
             options: SimOptions = SimOptions(), config: SimConfig = SimConfig()) -> S.Recording:
    """Record ``kind`` on ``robot`` for ``duration`` s; errors name the bad argument."""
    if isinstance(robot, str):
        from forceest.robots import ROBOTS

        if robot not in ROBOTS:
            raise ValueError(f"--robot: unknown robot {robot!r}; expected one of {ROBOTS}")
        robot = PSM.from_name(robot, options.world)
    if kind not in KINDS:
        raise ValueError(f"--kind: unknown kind {kind!r}; expected one of {KINDS}")
    if not (isinstance(duration, (int, float)) and np.isfinite(duration) and duration > 0):
        raise ValueError(f"--duration: expected a positive number of seconds, got {duration!r}")
    fn = {"freespace": freespace, "contact": contact, "transient": transient,
          "pid_step": pid_step}[kind]
    return fn(robot, float(duration), int(seed), options, config)
