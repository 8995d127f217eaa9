"""Why our Table II differs from the paper's: vary one inferred quantity or protocol choice at a time.

For one robot, every factor of :data:`FACTORS` is swept over its levels (``params.sensitivity``)
with everything else at the sweep's base: a smaller free-space set and training budget than
the main pipeline (``sensitivity.freespace_s``, ``contact_s``, ``epochs``), so the sweep fits in
minutes. Each level simulates what it changes, fits the paper's four methods (and the oracle
noise floor), and scores them on its contact set exactly as Table II does. One row per
(factor, level, method, axis) of ``results/sensitivity/{robot}.csv``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pandas as pd

from forceest.analysis.sensitivity_design import FACTORS, METHODS
from forceest.analysis.workers import over_cores
from forceest.config import Params
from forceest.data import preprocess, schema
from forceest.estimation import estimate_forces, filter_frame, fit_in_memory, score
from forceest.names import AXES, PAPER_METHODS, VOLATILE, stream_seed
from forceest.robots import PSM
from forceest.sim import SimConfig, SimOptions, simulate
from forceest.sim.experiments import SensorSpec


def _robot(name: str, friction: float = 1.0, noise: float = 1.0, world=None) -> PSM:
    spec = PSM.from_name(name, world).spec
    coulomb = np.asarray(spec.coulomb, dtype=float)
    coulomb[:3] *= friction
    return PSM(dataclasses.replace(spec, coulomb=tuple(coulomb),
                                   sense_noise=tuple(np.asarray(spec.sense_noise) * noise)))


class _Run:
    """One robot's sweep: caches the base-level data and fitted estimators shared by factors."""

    def __init__(self, params: Params, robot: str):
        self.params, self.robot = params, robot
        self.sp = params.sensitivity
        self.seed = params.seed
        self._base_fit = None
        self._base_contact = None
        self._base_fs = None
        self.options = SimOptions.from_params(params.sim, params.world)

    # --- data ---------------------------------------------------------------------------
    def arm(self, **kw) -> PSM:
        """This robot in the run's world, with the factors of ``kw`` (see :func:`_robot`)."""
        return _robot(self.robot, world=self.params.world, **kw)

    def freespace(self, psm: PSM, seconds: float) -> schema.Recording:
        cfg = SimConfig(episode_s=min(self.params.sim.episode_s, seconds))
        seed = stream_seed(self.seed, "sensitivity_freespace")
        return preprocess.resample(simulate(psm, "freespace", seconds, seed=seed, options=self.options, config=cfg),
                                   self.params.data.rate_hz)

    def contact(self, psm: PSM, speed: float = 1.0, calib_deg: float = 0.25) -> schema.Recording:
        cfg = SimConfig(stroke_speed=speed, sensor=SensorSpec(calibration_error_deg=calib_deg))
        seed = stream_seed(self.seed, "sensitivity_contact")
        recorded = simulate(psm, "contact", self.sp.contact_s, seed=seed, options=self.options, config=cfg)
        return preprocess.resample(recorded, self.params.data.rate_hz)

    # --- fit + score ----------------------------------------------------------------------
    def fit(self, fs: schema.Recording, epochs: int) -> dict:
        lstm = dataclasses.replace(self.params.lstm, epochs=max(1, epochs), batch=self.sp.batch)
        p = dataclasses.replace(self.params, lstm=lstm)
        parts = preprocess.split(fs, p.data.split_fractions, p.data.window)
        return fit_in_memory(p, parts, PAPER_METHODS)  # + the oracle

    def base_freespace(self) -> schema.Recording:
        if self._base_fs is None:
            self._base_fs = self.freespace(self.arm(), self.sp.freespace_s)
        return self._base_fs

    def base_fit(self) -> dict:
        if self._base_fit is None:
            self._base_fit = self.fit(self.base_freespace(), self.sp.epochs)
        return self._base_fit

    def score(self, ests: dict, ct: schema.Recording) -> list[dict]:
        """Forces, SMA and RMSE exactly as the estimate → filter → report stages compute them."""
        frame, meta = filter_frame(*estimate_forces(self.params, ct, ests), self.params.filter.k)
        speed = float(np.median(np.abs(ct.array(schema.QD[:2])), axis=0).max())  # joints 1–2 [rad/s]
        rows = []
        for m in METHODS:
            err = score(frame, self.robot, m)
            for axis, v in zip((*AXES, "Ave"), (*err, float(np.mean(err))), strict=True):
                rows.append({"method": m, "axis": axis, "rmse": float(v), "contact_speed_rad_s": speed})
        return rows

    # --- one level ------------------------------------------------------------------------
    def level(self, factor: str, level: float) -> list[dict]:
        sp, base = self.sp, FACTORS[factor][2]
        if factor in ("si_friction", "sense_noise"):
            kw = {"friction" if factor == "si_friction" else "noise": level}
            psm = self.arm(**kw)
            if level == base:
                return self.score(self.base_fit(), self.base_contact())
            return self.score(self.fit(self.freespace(psm, sp.freespace_s), sp.epochs), self.contact(psm))
        if factor == "contact_speed":
            ct = self.base_contact() if level == base else self.contact(self.arm(), speed=level)
            return self.score(self.base_fit(), ct)
        if factor == "ft_calibration_deg":
            ct = self.base_contact() if level == base else self.contact(self.arm(), calib_deg=level)
            return self.score(self.base_fit(), ct)
        if factor == "freespace_min":
            seconds = 60.0 * level
            if abs(seconds - sp.freespace_s) < 1e-3:
                return self.score(self.base_fit(), self.base_contact())
            # the same number of gradient steps as the base (at least one epoch): fewer epochs, more data
            epochs = max(1, int(round(sp.epochs * sp.freespace_s / seconds)))
            return self.score(self.fit(self.freespace(self.arm(), seconds), epochs), self.base_contact())
        if factor == "epochs_x":
            if level == base:
                return self.score(self.base_fit(), self.base_contact())
            return self.score(self.fit(self.base_freespace(), int(round(sp.epochs * level))), self.base_contact())
        raise ValueError(f"sensitivity: unknown factor {factor!r}; expected one of {list(FACTORS)}")

    def base_contact(self) -> schema.Recording:
        if self._base_contact is None:
            self._base_contact = self.contact(self.arm())
        return self._base_contact


def _uses_base_fit(sp, factor: str, level: float) -> bool:
    """Whether :meth:`_Run.level` scores this level with the base level's fit."""
    if factor in ("contact_speed", "ft_calibration_deg"):
        return True
    if factor == "freespace_min":
        return abs(60.0 * level - sp.freespace_s) < 1e-3
    return level == FACTORS[factor][2]


def _fit_size(sp, factor: str, level: float) -> float:
    """A level's own fit's work, in windows × epochs of the base (for the order the units start in)."""
    if factor == "freespace_min":
        return 60.0 * level / sp.freespace_s * max(1, int(round(sp.epochs * sp.freespace_s / (60.0 * level))))
    return level * sp.epochs if factor == "epochs_x" else sp.epochs


def _levels(params: Params, robot: str, levels: list[tuple[str, float]]) -> dict:
    """Some levels of one robot's sweep in a worker process: (factor, level) → (its rows, its wall time)."""
    run_, out = _Run(params, robot), {}
    for factor, level in levels:
        t0 = time.perf_counter()
        out[(factor, level)] = run_.level(factor, level), round(time.perf_counter() - t0, 2)
        print(f"{VOLATILE}sensitivity {robot} {factor}={level:g}: done ({out[(factor, level)][1]:.0f} s)")
    return out


#: the columns of ``results/sensitivity/{robot}.csv``
COLUMNS = ("factor", "level", "robot", "method", "axis", "rmse", "contact_speed_rad_s", "meaning")


def run(params: Params, robot: str, timings: dict | None = None) -> pd.DataFrame:
    """Every factor that applies to ``robot`` at every level: the sensitivity rows.

    The wall time of each level goes into ``timings`` (not into the output, which must be the same
    bytes on every run)."""
    levels = [(factor, float(level)) for factor, (_, robots, _) in FACTORS.items() if robot in robots
              for level in getattr(params.sensitivity, factor)]
    # the levels scored with the base level's fit share it (one unit); every other level fits its own (a unit
    # each, the largest first): a unit per core, each unit's fits on its own core
    shared = [fl for fl in levels if _uses_base_fit(params.sensitivity, *fl)]
    own = sorted((fl for fl in levels if fl not in shared), key=lambda fl: -_fit_size(params.sensitivity, *fl))
    units = ([shared] if shared else []) + [[fl] for fl in own]
    done: dict = {}
    for out in over_cores(params, _levels, [(robot, u) for u in units]):
        done.update(out)
    rows = []
    for factor, level in levels:
        level_rows, seconds = done[(factor, level)]
        rows += [{"factor": factor, "level": level, "robot": robot, **r, "meaning": FACTORS[factor][0]}
                 for r in level_rows]
        if timings is not None:
            timings[f"{factor}={level:g}"] = seconds
        print(f"sensitivity {robot} {factor}={level:g}: done")  # in the sweep's order, whichever unit ran it
    return pd.DataFrame(rows, columns=list(COLUMNS))
