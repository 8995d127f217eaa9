"""What a recording's schema allows but no arm records (issue 40, family 3), checked on every route a recording
takes into the estimators: the CLI's ingest, train and estimate, and the pipeline's data stage for a lab's files
(``data.source: files``). :func:`forceest.data.schema.validate` checks each value (types, limits, speeds, the rate);
this module checks how the values hang together.

Refused (a :class:`~forceest.base.errors.RecordingError` naming the file, field and row), because no estimate from
such a file means what it says: a joint effort 0 in every row; a hole in time inside an episode (resampling would invent
the rows between); a rate that changes inside an episode (resampling takes one rate); joint velocities that do not
integrate to the positions' change (another unit, another joint's, reversed in sign or time, or not recorded); a
free-space recording whose simulated truth or F/T sensor says the tip touched something.

A named warning (the data are only implausible, a real arm may record them): a joint that never moves in free space
(its estimators learn nothing about it), and efforts far below the friction a moving PSM joint must overcome (mN·m
for N·m?).
"""

from __future__ import annotations

import numpy as np

from forceest.base.errors import RecordingError
from forceest.data import schema

#: a step inside one episode this many times its median (and over 0.5 s) is a hole, not jitter or a dropped message
GAP_STEPS = 10
#: steps per block when looking for a change of rate: a block's median step is robust to jitter and dropped messages
RATE_BLOCK = 50
#: a block whose median step differs from the recording's by this factor either way is at another rate, when such
#: blocks follow one another for this long [s] (a rosbag that dropped every other message for 0.2 s is not refused)
RATE_FACTOR = 1.5
RATE_SPAN_S = 2.0
#: the blocks velocities are integrated over [s], and how far the integral of q̇ may sit from the change of q
VELOCITY_BLOCK_S = 1.0
VELOCITY_SLOPE = (0.5, 2.0)
#: a joint's ∫q̇ correlating above SWAP_CORR with another joint's change, and SWAP_MARGIN more than with its own: swapped
SWAP_CORR, SWAP_MARGIN = 0.95, 0.05
#: a joint "moves" when the RMS of its change over those blocks exceeds this [rad | m]
MOVES = 1e-3
#: efforts below this fraction of the arm's Coulomb friction in every one of joints 1-3 while they move: a unit slip
EFFORT_FLOOR = 0.02
#: a free-space recording's F/T sensor varying by more than this RMS [N] about its median: the tip is touching
FREESPACE_FORCE_RMS = 3.0


def check(rec: schema.Recording, path, kind: str | None) -> list[str]:
    """Refuse what no arm records; return the named warnings (the caller shows them). ``kind``: 'freespace',
    'contact' or None (unknown: the recording's own ``meta.kind``)."""
    kind = kind or rec.meta.get("kind")
    _efforts_recorded(rec, path)
    step, inside, median = _inside_steps(rec)
    _no_holes(rec, path, step, inside, median)
    _one_rate(rec, path, median)
    dq, iq = _blocks(rec)  # computed once: the slopes, the swap check and the effort scale read them
    moves, slope = _velocity_slopes(dq, iq)
    _velocities_of_their_joints(path, dq, iq, moves)
    _velocities_match(path, moves, slope)
    if kind == "freespace":
        _free_of_contact(rec, path)
    warnings = []
    if kind == "freespace":
        warnings += [f"{path}: field {col!r}: a joint that moves (it is {rec.frame[col].iat[0]:.6g} in every row: "
                     "its estimators learn nothing about it)" for col in schema.Q if rec.frame[col].nunique() == 1]
    warnings += _effort_scale(rec, path, moves)
    return warnings


def _efforts_recorded(rec: schema.Recording, path) -> None:
    for col in schema.TAU:
        if not rec.frame[col].to_numpy().any():
            raise RecordingError(path, col, "a measured joint effort (this column is 0 in every row: was it recorded?)")


def _episodes(rec: schema.Recording):
    """(first row, rows) of each episode."""
    ep = rec.frame["episode"].to_numpy()
    starts = np.flatnonzero(np.r_[True, ep[1:] != ep[:-1]])
    return zip(starts, np.diff(np.r_[starts, len(ep)]), strict=True)


def _inside_steps(rec: schema.Recording) -> tuple[np.ndarray, np.ndarray, float]:
    t, ep = rec.frame["t"].to_numpy(), rec.frame["episode"].to_numpy()
    step, inside = np.diff(t), ep[1:] == ep[:-1]
    return step, inside, float(np.median(step[inside])) if inside.any() else float("nan")


def _no_holes(rec: schema.Recording, path, step: np.ndarray, inside: np.ndarray, median: float) -> None:
    holes = np.flatnonzero(inside & (step > max(GAP_STEPS * median, 0.5))) if inside.any() else []
    if len(holes):
        r, ep = int(holes[0]), rec.frame["episode"].to_numpy()
        raise RecordingError(path, "t", f"samples without a hole inside an episode (episode {ep[r]}: {step[r]:.3g} s "
                             f"between rows {r} and {r + 1}, the median step is {median:.3g} s; resampling would "
                             "invent the rows between: give the part after it its own episode number)")


def _one_rate(rec: schema.Recording, path, median: float) -> None:
    t = rec.frame["t"].to_numpy()
    for start, rows in _episodes(rec):
        steps = np.diff(t[start:start + rows])
        blocks = len(steps) // RATE_BLOCK
        if blocks < 2:
            continue
        block = np.median(steps[: blocks * RATE_BLOCK].reshape(blocks, RATE_BLOCK), axis=1)
        off = (block > RATE_FACTOR * median) | (block < median / RATE_FACTOR)
        # a run of such blocks lasting RATE_SPAN_S is another rate; a shorter one, messages dropped for a moment
        edges = np.flatnonzero(np.diff(np.r_[0, off.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if RATE_BLOCK * block[a:b].sum() >= RATE_SPAN_S:
                r = int(start + a * RATE_BLOCK)
                raise RecordingError(path, "t", f"one sampling rate inside an episode (the median step is "
                                     f"{median:.3g} s, but {block[a]:.3g} s for {RATE_BLOCK * block[a:b].sum():.3g} s "
                                     f"from about row {r}: resampling takes one rate; give each rate its own file or "
                                     "episode)")


def _blocks(rec: schema.Recording) -> tuple[np.ndarray, np.ndarray]:
    """Over ~1 s blocks of each episode: the change of q, and the integral of q̇ dt (n_blocks, 6) each."""
    f = rec.frame
    t, q, qd = f["t"].to_numpy(), f[schema.Q].to_numpy(float), f[schema.QD].to_numpy(float)
    dqs, iqs = [], []
    for start, rows in _episodes(rec):
        ts = t[start:start + rows]
        if rows < 3:
            continue
        n = max(int(round(VELOCITY_BLOCK_S / max(np.median(np.diff(ts)), 1e-9))), 2)
        edges = np.arange(start, start + rows, n)
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            seg = slice(a, b + 1)
            dqs.append(q[b] - q[a])
            iqs.append(np.trapezoid(qd[seg], t[seg], axis=0))
    return np.asarray(dqs).reshape(-1, 6), np.asarray(iqs).reshape(-1, 6)


def _velocity_slopes(dq: np.ndarray, iq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per joint: the RMS change of q over ~1 s blocks, and the slope of ∫q̇ dt on that change (1 when they agree)."""
    if not len(dq):
        return np.zeros(6), np.ones(6)
    power = (dq**2).sum(axis=0)
    slope = np.where(power > 0, (dq * iq).sum(axis=0) / np.where(power > 0, power, 1.0), 1.0)
    return np.sqrt(power / len(dq)), slope


def _velocities_match(path, moves: np.ndarray, slope: np.ndarray) -> None:
    lo, hi = VELOCITY_SLOPE
    for j in range(6):
        if moves[j] > MOVES and not lo <= slope[j] <= hi:
            unit = "m" if j == 2 else "rad"
            raise RecordingError(path, schema.QD[j], f"joint velocities whose integral over {VELOCITY_BLOCK_S:g} s "
                                 f"blocks matches the change of {schema.Q[j]} (it is {slope[j]:.2g} × that change, "
                                 f"while {schema.Q[j]} moves {moves[j]:.3g} {unit} RMS a block: velocities in another "
                                 "unit, another joint's, reversed or not recorded, or the time column or --rate in "
                                 "another unit?)")


def _velocities_of_their_joints(path, dq: np.ndarray, iq: np.ndarray, moves: np.ndarray) -> None:
    """A joint's ∫q̇ that follows another joint's change far better than its own is that joint's velocity (two
    columns swapped; q1 and q2 move together in teleoperation, so the slopes alone passed a swap of qd1 and qd2)."""
    if len(dq) < 10:
        return
    with np.errstate(invalid="ignore", divide="ignore"):  # a joint that never moves has no correlation (NaN)
        corr = np.corrcoef(iq.T, dq.T)[:6, 6:]  # corr[j, k]: ∫qd_j against Δq_k
    for j in np.flatnonzero(moves > MOVES):
        r = np.where((moves > MOVES) & np.isfinite(corr[j]), np.abs(corr[j]), -1.0)
        k = int(np.argmax(r))  # a constant ∫q̇ (velocities of 0) has no correlation: the slope check names it
        own = abs(corr[j, j]) if np.isfinite(corr[j, j]) else 0.0
        if k != j and r[k] > SWAP_CORR and r[k] - own > SWAP_MARGIN:
            raise RecordingError(path, schema.QD[j], f"the velocity of {schema.Q[j]} (over {VELOCITY_BLOCK_S:g} s "
                                 f"blocks its integral follows the change of {schema.Q[k]} (correlation "
                                 f"{corr[j, k]:.2f}) far better than that of {schema.Q[j]} ({corr[j, j]:.2f}): columns "
                                 "swapped or mapped to the wrong joint?)")


def _free_of_contact(rec: schema.Recording, path) -> None:
    f = rec.frame
    truth = [c for c in schema.GT_F if c in f.columns]
    if truth and np.abs(f[truth].to_numpy(float)).max() > 0:
        r = int(np.flatnonzero(np.abs(f[truth].to_numpy(float)).max(axis=1) > 0)[0])
        raise RecordingError(path, truth[0], f"a free-space recording (its simulated tip force is not 0 from row {r}: "
                             "a contact recording given as free space?)")
    wrench = [c for c in schema.WRENCH[:3] if c in f.columns]
    if wrench:  # about each episode's median: a sensor never zeroed, or reading its tool's weight, is not contact
        x = np.array(f[wrench].to_numpy(float), dtype=float)  # a copy: the frame may hand out a read-only view
        for start, rows in _episodes(rec):
            x[start:start + rows] -= np.median(x[start:start + rows], axis=0)
        rms = np.sqrt((x**2).mean(axis=0))
        if rms.max() > FREESPACE_FORCE_RMS:
            c = int(np.argmax(rms))
            raise RecordingError(path, wrench[c], f"a free-space recording (its F/T sensor's {wrench[c]} varies by "
                                 f"{rms[c]:.3g} N RMS about its median, above {FREESPACE_FORCE_RMS:g} N: a contact "
                                 "recording given as free space?)")


def _effort_scale(rec: schema.Recording, path, moves: np.ndarray) -> list[str]:
    from forceest.robots.params import spec_for

    robot = rec.meta.get("robot")
    if robot not in schema.ROBOTS:
        return []
    coulomb = np.asarray(spec_for(robot).coulomb[:3])
    rms = np.sqrt((rec.frame[schema.TAU[:3]].to_numpy(float) ** 2).mean(axis=0))
    if (moves[:3] > MOVES).all() and (rms < EFFORT_FLOOR * coulomb).all():
        shown = ", ".join(f"{c} {v:.3g}" for c, v in zip(schema.TAU[:3], rms, strict=True))
        return [f"{path}: field {schema.TAU[0]!r}: efforts a moving PSM exerts (RMS {shown} N·m | N, below "
                f"{EFFORT_FLOOR:g} × the {robot}'s Coulomb friction in each joint: in mN·m, or scaled?)"]
    return []


def check_splits(parts, window: int, where) -> None:
    """Train, validation and test each hold at least one LSTM window: a window of most of the recording left the
    validation split empty (the LSTMs saved untrained, "best validation RMSE: inf") or the test split one row (the
    held-out table from one sample), both without a word."""
    for name, rec in (("training", parts.train), ("validation", parts.val), ("test", parts.test)):
        if len(rec.frame) < window:
            raise RecordingError(where, "data.window", f"a window that leaves the {name} split at least one window "
                                 f"(data.window = {window:,} samples; the {name} split has {len(rec.frame):,} of the "
                                 f"recording's {sum(len(p.frame) for p in (parts.train, parts.val, parts.test)):,}): "
                                 "record longer or lower data.window")
