"""Parameters of the two PSM generations, each with its source.

Every number the simulator uses lives here, in one table per robot, so the book can print it
with its provenance. Sources:

- ``paper``: Yang et al. 2024 (arXiv:2405.07453); ``dVRK kinematics``: the dVRK software's kinematics files
  (sawIntuitiveResearchKit, share/kinematic and share/tool); ``dVRK identification``: the published friction
  identification of the Classic (WPI-AIM dvrk_dynamics_identification, Wang et al. 2019) and the dVRK-Si gravity
  model's link masses; ``the authors' code``: dvrk_force_estimation (the LSTM and the baseline notebooks).
- ``calibrated``: unknown physically, fitted to a figure of the paper (gravity at home,
  transient and homing curves, force ranges). Never to the Table II RMSEs.
- ``inferred``: a plausible engineering value with no public source; a documented default.

Units: m, rad, kg, kg·m², N·m (revolute) or N (prismatic), s.

Left out on purpose: the Classic identification's constant friction "offsets" (yaw −0.300,
pitch 0.142). As a physical torque they would make the counterbalanced Classic hold ~0.3 N·m
at home, against the paper's ~0 (claim 5); they read like a current-sensor bias of that arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HALF_PI = float(np.pi / 2)


@dataclass(frozen=True)
class MDHRow:
    """One row of the modified Denavit–Hartenberg table (Craig's convention)."""

    alpha: float  #: twist about the previous x axis [rad]
    a: float  #: length along the previous x axis [m]
    theta: float  #: joint angle offset about z [rad]
    d: float  #: offset along z [m]; for the prismatic joint this is added to q
    kind: str  #: "R" revolute or "P" prismatic


@dataclass(frozen=True)
class Body:
    """Lumped rigid body attached after one joint, in that joint's frame."""

    mass: float  #: [kg]
    com: tuple[float, float, float]  #: centre of mass in the joint frame [m]
    inertia: tuple[float, float, float]  #: principal moments about the COM [kg·m²]


@dataclass(frozen=True)
class PSMSpec:
    """Everything that defines one simulated PSM: kinematics, inertia, friction, drive, control."""

    name: str  #: "classic" or "si"
    mdh: tuple[MDHRow, ...]
    lower: tuple[float, ...]  #: joint lower limits [rad | m]
    upper: tuple[float, ...]  #: joint upper limits [rad | m]
    bodies: tuple[Body, ...]  #: one lumped body per joint
    counter_bodies: dict[int, Body]  #: extra counter-masses (joint index → body), Classic only
    armature: tuple[float, ...]  #: reflected rotor inertia per joint [kg·m² | kg]
    coulomb: tuple[float, ...]  #: Coulomb friction [N·m | N]
    viscous: tuple[float, ...]  #: viscous friction [N·m·s/rad | N·s/m]
    stribeck_velocity: tuple[float, ...]  #: velocity scale of the smooth (tanh) Coulomb term [rad/s | m/s]
    kp: tuple[float, ...]  #: PID proportional gains [N·m/rad | N/m]
    kd: tuple[float, ...]  #: PID derivative gains [N·m·s/rad | N·s/m]
    ki: tuple[float, ...]  #: PID integral gains [N·m/(rad·s)]
    effort_limit: tuple[float, ...]  #: command saturation [N·m | N]
    effort_scale: tuple[float, ...]  #: drive full scale (ftmax) [N·m | N]
    current_tau: float  #: time constant of the closed current loop [s]
    ripple_amplitude: tuple[float, ...]  #: PWM current-ripple amplitude as torque [N·m | N]
    ripple_frequency: float  #: PWM switching frequency [Hz]
    sense_noise: tuple[float, ...]  #: std of the current-sense noise as torque [N·m | N]
    adc_bits: int  #: current ADC resolution over ±effort_scale
    encoder_resolution: tuple[float, ...]  #: one encoder count [rad | m]
    velocity_cutoff: float  #: first-order low-pass on the finite-difference velocity [Hz]
    base_pitch: float  #: mounting pitch of the arm base [rad]
    home: tuple[float, ...]  #: home configuration [rad | m]
    #: joints whose velocity is sawRobotIO1394's count-event (software) estimate
    software_velocity: tuple[bool, ...] = (False,) * 6
    adc_full_scale: tuple[float, ...] | None = None  #: ± full scale of the current ADC as effort (None: effort_scale)


# --- kinematics (dVRK kinematics) -------------------------------------------------------------------

def _mdh(insertion_offset: float, roll_offset: float) -> tuple[MDHRow, ...]:
    return (
        MDHRow(+HALF_PI, 0.0, +HALF_PI, 0.0, "R"),
        MDHRow(-HALF_PI, 0.0, -HALF_PI, 0.0, "R"),
        MDHRow(+HALF_PI, 0.0, 0.0, -insertion_offset, "P"),
        MDHRow(0.0, 0.0, 0.0, roll_offset, "R"),
        MDHRow(-HALF_PI, 0.0, -HALF_PI, 0.0, "R"),
        MDHRow(-HALF_PI, 0.0091, -HALF_PI, 0.0, "R"),
    )


#: Tool-tip rotation applied after joint 6 (dVRK kinematics), no translation.
TOOL_ROTATION = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])

#: Wrist gains: the paper gives joints 1–3 only (Table III); same on both arms (inferred).
WRIST_KP = (1.5, 2.0, 2.0)
WRIST_KD = (0.03, 0.03, 0.03)
#: Home pose used by the experiments: mid insertion so the tip is past the RCM (inferred).
HOME = (0.0, 0.0, 0.12, 0.0, 0.0, 0.0)
#: Wrist bodies: a few grams each (inferred), identical on both tools.
_WRIST_BODIES = (
    Body(0.020, (0.0, 0.0, 0.0), (2e-6, 2e-6, 1e-6)),
    Body(0.010, (0.005, 0.0, 0.0), (5e-7, 5e-7, 5e-7)),
    Body(0.010, (0.0, 0.0, 0.0), (5e-7, 5e-7, 5e-7)),
)
_WRIST_ARMATURE = (5e-4, 5e-4, 5e-4)


def classic_spec() -> PSMSpec:
    """The first-generation (Classic) PSM: counterbalanced, linear amplifiers, low gains."""
    bodies = (
        Body(0.80, (0.0, 0.0, 0.0), (0.02, 0.02, 0.01)),
        Body(1.20, (0.0, -0.15, 0.0), (0.04, 0.01, 0.04)),
        Body(0.20, (0.0, 0.0, 0.15), (3e-3, 3e-3, 1e-4)),
        *_WRIST_BODIES,
    )
    spec = PSMSpec(
        name="classic",
        mdh=_mdh(0.4318, 0.4162),
        lower=(-1.588, -0.925, 0.0, -4.538, -1.396, -1.396),
        upper=(1.588, 0.925, 0.24, 4.538, 1.396, 1.396),
        bodies=bodies,
        counter_bodies={},  # filled by the counterbalance solve in psm.py
        armature=(0.06, 0.06, 0.6, *_WRIST_ARMATURE),
        coulomb=(0.050, 0.0668, 0.448, 0.00247, 0.0070, 0.0070),
        viscous=(0.0905, 0.218, 1.204, 0.00111, 0.0122, 0.0122),
        stribeck_velocity=(0.001, 0.001, 0.003, 0.01, 0.01, 0.01),
        kp=(120.0, 120.0, 6000.0, *WRIST_KP),
        kd=(5.0, 5.0, 200.0, *WRIST_KD),
        ki=(0.0,) * 6,
        effort_limit=(6.6, 6.6, 20.0, 0.66, 0.5, 0.4),
        effort_scale=(3.316, 3.316, 9.878, 0.33, 0.25, 0.20),
        current_tau=0.008,
        ripple_amplitude=(0.0,) * 6,
        ripple_frequency=0.0,
        sense_noise=(0.004, 0.004, 0.012, 4e-4, 3e-4, 2.5e-4),
        adc_bits=16,
        # dVRK io-config generator, Classic: 2π / (CPT · gear ratio), CPT 14400, ratios 56.5 / 56.5 / 336.6 (m⁻¹)
        encoder_resolution=(7.7227e-6, 7.7227e-6, 1.2963e-6, 1e-4, 1e-4, 1e-4),
        velocity_cutoff=50.0,
        # ±6.25 A (16 bit, 5242.88 counts/A, QLA) × gear ratio × torque constant 0.0438 N·m/A
        adc_full_scale=(15.467, 15.467, 92.144, 0.33, 0.25, 0.20),
        base_pitch=-np.pi / 4,
        home=HOME,
    )
    return spec


#: Lateral COM offset of the Si yaw link, solved so that joint 1 needs −1.47 N·m at home
#: (paper, claim 5). psm.py recomputes and checks it; this is the value it converges to.
SI_GRAVITY_TARGET_J1 = -1.47

#: Integral gain of the Si joints 1–2 [N·m/(rad·s)]. Without it a P-D loop with no gravity
#: feed-forward stops g/Kp + Coulomb/Kp ≈ 3.3 mrad short of home (the homing figure returns
#: home). dVRK's PID has an integral term; Table III gives none, so the value is calibrated:
#: a round gain that brings joint 1 within 10 % of its starting offset 0.5 s after the command
#: (paper, claim 6); the integrator is still unwinding stiction then (the effort creeps).
SI_KI = 1000.0


def si_spec() -> PSMSpec:
    """The dVRK-Si PSM: no counterbalance, PWM amplifiers, five-fold gains."""
    # Gravity-model masses (dVRK identification): yaw 0.994; the three pitch links lumped (5.106 kg);
    # insertion 0.637. The pitch COM lies behind the RCM, as the parallelogram does.
    bodies = (
        Body(0.994, (0.0, 0.0, 0.0), (0.03, 0.03, 0.015)),  # lateral COM set by calibration
        Body(5.106, (0.0, -0.25, 0.0), (0.15, 0.03, 0.15)),
        Body(0.637, (0.0, 0.0, 0.10), (6e-3, 6e-3, 2e-4)),
        *_WRIST_BODIES,
    )
    return PSMSpec(
        name="si",
        mdh=_mdh(0.4826, 0.4670),
        lower=(-2.964, -1.265, 0.0, -4.538, -1.396, -1.396),
        upper=(2.964, 1.301, 0.29, 4.538, 1.396, 1.396),
        bodies=bodies,
        counter_bodies={},
        armature=(0.10, 0.10, 0.5, *_WRIST_ARMATURE),
        coulomb=(0.753, 1.78, 0.448, 0.00247, 0.0070, 0.0070),
        viscous=(3.83, 2.39, 1.204, 0.00111, 0.0122, 0.0122),
        stribeck_velocity=(0.001, 0.001, 0.003, 0.01, 0.01, 0.01),
        kp=(600.0, 600.0, 6000.0, *WRIST_KP),
        kd=(30.0, 30.0, 200.0, *WRIST_KD),
        ki=(SI_KI, SI_KI, 0.0, 0.0, 0.0, 0.0),
        effort_limit=(34.0, 34.0, 80.0, 0.66, 0.5, 0.4),
        effort_scale=(17.08, 17.08, 40.91, 0.33, 0.25, 0.20),
        current_tau=0.003,
        ripple_amplitude=(0.034, 0.034, 0.08, 7e-4, 5e-4, 4e-4),
        ripple_frequency=19531.25,
        sense_noise=(0.0085, 0.0085, 0.02, 1.5e-4, 1.2e-4, 1e-4),
        adc_bits=16,
        # dVRK io-config generator, SiPSM: 2π / (CPT · gear ratio), CPT 81920 / 81920 / 50000,
        # ratios 83.3333 / 85 / 965.91
        encoder_resolution=(9.2039e-7, 9.0234e-7, 1.3010e-7, 1e-4, 1e-4, 1e-4),
        velocity_cutoff=50.0,
        software_velocity=(True, True, True, False, False, False),  # velocity_source: SOFTWARE (joints 1-3)
        # ±65536 / 4800 / 2 A (joints 1-2), ±2.048 A (joint 3) × gear ratio × torque constant (0.0603, 0.0385 N·m/A)
        adc_full_scale=(34.304, 34.990, 76.160, 0.33, 0.25, 0.20),
        base_pitch=-np.pi / 4,
        home=HOME,
    )


def spec_for(name: str) -> PSMSpec:
    """Return the specification of ``"classic"`` or ``"si"``; a clear error otherwise."""
    if name == "classic":
        return classic_spec()
    if name == "si":
        return si_spec()
    raise ValueError(f"robot: unknown robot {name!r}; expected 'classic' or 'si'")
