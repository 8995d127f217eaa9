"""The physics of the simulated world beyond the rigid-body model (issue 17): each effect a switch in
``params.yaml`` (``world:``), each number with its source and the physical range it is held to.

Provenance of a number: ``documented`` — the hardware's own files (firmware, io-config; the source beside it);
``declared`` — what teleoperation looks like, set before any result and never fitted; ``inferred`` — a plausible
engineering value with no public source; ``calibrated`` — unknown physically, fitted by ``forceest calibrate``
(Optuna's CMA-ES) to the calibration targets of the pre-registered split (``forceest.base.paper.CALIBRATION_TARGETS``)
and never to the out-of-sample half.
The calibrated values in this file and in ``params.yaml`` are the ones ``base/calibration.json``
records; ``forceest check-calibration`` (the ``params`` stage) fails when that record no longer matches
the calibration's inputs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

#: The committed calibration record (written by ``python -m forceest.app.calibrate run``).
CALIBRATION_FILE = Path(__file__).with_name("calibration.json")


def calibration_record() -> dict | None:
    """The committed calibration record, or None before the first calibration."""
    return json.loads(CALIBRATION_FILE.read_text()) if CALIBRATION_FILE.exists() else None


_REC = calibration_record()
_CAL: dict = _REC["after"] if _REC else {}


def _cal(key: str, before: float) -> float:
    """The calibrated value of ``key`` (``before``: the inferred value the calibration started from)."""
    return float(_CAL.get(key, before))


@dataclass
class TeleopParams:
    """How an operator moves the arm (declared: from what teleoperation looks like, not fitted)."""

    rest: bool = True  #: switch: free-space runs with holds, pauses and clutching (off: never at rest)
    rest_fraction: float = 0.3  #: fraction of free-space time the hand holds still [0, 0.8]
    hold_min_s: float = 0.5  #: shortest hold or clutch pause [s]
    hold_max_s: float = 4.0  #: longest hold or clutch pause [s]
    contact_hold: bool = True  #: switch: strokes in contact dwell at their peak (holds under load)
    contact_hold_prob: float = 0.5  #: fraction of strokes held at their peak [0, 1]
    contact_hold_max_s: float = 2.0  #: longest hold under load [s] (shortest: 0.3 s)


@dataclass
class FrictionParams:
    """Friction beyond the identified tanh-Coulomb + viscous model."""

    lugre: bool = True  #: switch: a Dahl/LuGre bristle state per joint (presliding hysteresis, stiction)
    stiction_ratio: float = _cal("friction.stiction_ratio", 1.3)  #: Stribeck peak: static / Coulomb
    bristle_rad: float = 1.0e-3  #: presliding displacement of the revolute joints [rad] (inferred)
    bristle_m: float = 1.0e-4  #: presliding displacement of the insertion [m] (inferred)
    bristle_damping: float = 1.0  #: damping ratio of the bristle spring on the rotor inertia (inferred)
    position: bool = True  #: switch: Coulomb friction varies along the cable-driven joints
    position_amplitude: float = 0.15  #: ± fraction of the Coulomb level (inferred) [0, 0.5]
    position_period_rad: float = 0.6  #: spatial period on revolute joints [rad] (inferred: capstan turn)
    position_period_m: float = 0.02  #: spatial period on the insertion [m] (inferred: pulley turn)
    drift: bool = True  #: switch: slow drift of the Coulomb level (lubricant, temperature, cable tension)
    #: drift std on the Classic, fraction of its Coulomb level (calibrated on Classic targets: its repeatability)
    drift_std_classic: float = _cal("friction.drift_std_classic", _cal("friction.drift_std", 0.2))
    #: drift std on the Si, fraction of the Si's Coulomb level (itself 15–27× the Classic's; calibrated on Si targets:
    #: Table II's Si measured-only and bias columns; until issue 39 one fraction drove both arms, a Classic fact)
    drift_std_si: float = _cal("friction.drift_std_si", 0.2)
    drift_tau_s: float = 20.0  #: its correlation time [s] (inferred)

    RETIRED: ClassVar[dict[str, str]] = {
        "drift_std": "no longer a key: the drift's size is each arm's own (friction.drift_std_classic, "
                     "friction.drift_std_si), calibrated on that arm's targets (issue 39)"}


@dataclass
class DriveParams:
    """The drive's sensing chain: what the PID acts on and what the effort reading contains."""

    noise_in_loop: bool = True  #: switch: the current loop regulates the *sensed* current (noise moves the arm)
    sense_noise_scale: float = _cal("drive.sense_noise_scale", 1.0)  #: × the current-sense noise, both arms
    #: PWM frequency of the Si's dRAC amplifiers [Hz] (documented: the firmware's 147.456 MHz PWM clock over a
    #: 2048-tick cycle, mechatronics-firmware PwmAdcTiming.v / DRAC.v; notes/si_drive_sources.md)
    pwm_hz: float = 72000.0
    #: switch: the current ADC converts at a fixed tick of every PWM cycle (documented: PwmAdcTiming.v triggers
    #: the conversion at counter 511 of 2048, and the host reads the latest sample), so the sampled ripple is a
    #: fixed offset, not a beat; off: the servo samples the ripple at a free-running phase (the earlier hypothesis)
    adc_locked: bool = True
    clock_ppm: float = 30.0  #: PWM clock offset from the servo clock [ppm] (inferred; only with adc_locked off)
    jitter_us: float = 1.0  #: sampling-time jitter of the effort reading [µs] (inferred; only with adc_locked off)

    RETIRED: ClassVar[dict[str, str]] = {
        "encoder_scale": "no longer a key: joints 1-3 of both arms count their encoders as the dVRK's io-config "
                         "files say (forceest.robots.sources), so no scale is calibrated (issue 39)"}


@dataclass
class MassParams:
    """Inertial parameters no public source fixes. Every field of this class is calibrated (bounds: RANGES)."""

    si_pitch_com_m: float = _cal("mass.si_pitch_com_m", 0.25)  #: Si pitch links' COM from the RCM [m]
    si_insertion_kg: float = _cal("mass.si_insertion_kg", 0.637)  #: Si insertion + tool + adapter [kg]
    classic_insertion_kg: float = _cal("mass.classic_insertion_kg", 0.20)  #: Classic insertion + tool [kg]
    classic_counter_scale: float = _cal("mass.classic_counter_scale", 1.0)  #: × the balancing counter-mass


def _depths(robot: str, sides: float, top: float):
    return field(default_factory=lambda: [_cal(f"contact.{robot}.0", sides), _cal(f"contact.{robot}.1", top)])


@dataclass
class ContactParams:
    """Operator stroke depth in contact, (sides, top) [m] per robot (calibrated: Table II range)."""

    classic: list = _depths("classic", 0.0088, 0.005)  #: Classic stroke depth (sides, top) [m]
    si: list = _depths("si", 0.006, 0.011)  #: Si stroke depth (sides, top) [m]


@dataclass
class WorldParams:
    """Every effect of the simulated world beyond the rigid-body PSM (``params.yaml`` ``world:``)."""

    teleop: TeleopParams = field(default_factory=TeleopParams)  #: how the operator moves (declared)
    friction: FrictionParams = field(default_factory=FrictionParams)  #: friction beyond tanh
    drive: DriveParams = field(default_factory=DriveParams)  #: the sensing chain
    mass: MassParams = field(default_factory=MassParams)  #: masses no source fixes (calibrated)
    contact: ContactParams = field(default_factory=ContactParams)  #: stroke depths (calibrated)
    backlash: bool = True  #: switch: cable play between the wrist's motor encoders and joints 4–6
    backlash_rad: float = 1.0e-3  #: its width [rad] (inferred)


#: The physical range and provenance of every numeric world parameter (dotted key → (low, high, source)).
RANGES: dict[str, tuple[float, float, str]] = {
    "teleop.rest_fraction": (0.0, 0.8, "declared"),
    "teleop.hold_min_s": (0.1, 10.0, "declared"),
    "teleop.hold_max_s": (0.1, 20.0, "declared"),
    "teleop.contact_hold_prob": (0.0, 1.0, "declared"),
    "teleop.contact_hold_max_s": (0.3, 10.0, "declared"),
    "friction.stiction_ratio": (1.0, 2.0, "calibrated"),
    "friction.bristle_rad": (1e-5, 1e-2, "inferred"),
    "friction.bristle_m": (1e-6, 1e-3, "inferred"),
    "friction.bristle_damping": (0.0, 3.0, "inferred"),
    "friction.position_amplitude": (0.0, 0.5, "inferred"),
    "friction.position_period_rad": (0.05, 6.3, "inferred"),
    "friction.position_period_m": (0.002, 0.2, "inferred"),
    "friction.drift_std_classic": (0.0, 0.8, "calibrated"),
    "friction.drift_std_si": (0.0, 0.8, "calibrated"),
    "friction.drift_tau_s": (1.0, 600.0, "inferred"),
    "drive.sense_noise_scale": (0.25, 8.0, "calibrated"),
    "drive.pwm_hz": (1000.0, 100000.0, "documented"),
    "drive.clock_ppm": (0.0, 200.0, "inferred"),
    "drive.jitter_us": (0.0, 50.0, "inferred"),
    "mass.si_pitch_com_m": (0.05, 0.35, "calibrated"),
    "mass.si_insertion_kg": (0.4, 1.6, "calibrated"),
    "mass.classic_insertion_kg": (0.05, 0.6, "calibrated"),
    "mass.classic_counter_scale": (0.7, 1.3, "calibrated"),
    "backlash_rad": (0.0, 0.02, "inferred"),
}
#: Contact depths: each entry in this range [m], calibrated.
DEPTH_RANGE = (0.001, 0.03)


def get(world: WorldParams, key: str):
    """The value of a dotted world key (``"friction.drift_std_si"``)."""
    obj = world
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


def validate(world: WorldParams, bad) -> None:
    """Every numeric world value inside its physical range; ``bad(key, expected, got)`` raises."""
    for key, (lo, hi, _) in RANGES.items():
        v = get(world, key)
        if not (lo <= v <= hi):
            bad(f"world.{key}", f"a value in [{lo:g}, {hi:g}] (its physical range)", v)
    if world.teleop.hold_min_s > world.teleop.hold_max_s:
        bad("world.teleop.hold_min_s", "at most world.teleop.hold_max_s", world.teleop.hold_min_s)
    for robot in ("classic", "si"):
        depth = getattr(world.contact, robot)
        lo, hi = DEPTH_RANGE
        if not (isinstance(depth, list) and len(depth) == 2
                and all(isinstance(d, (int, float)) and not isinstance(d, bool) and lo <= d <= hi for d in depth)):
            bad(f"world.contact.{robot}", f"[sides, top] depths in [{lo:g}, {hi:g}] m", depth)
