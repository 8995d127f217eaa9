"""Where each field of a :class:`~forceest.robots.params.PSMSpec` comes from: the book prints it beside the values.

Kept apart from the values so that a documentation edit is not an edit of the code the calibration measured.
"""

from __future__ import annotations

#: Where each field's values come from; the book prints this beside the values.
SOURCES: dict[str, str] = {
    "mdh": "dVRK kinematics (sawIntuitiveResearchKit share/kinematic)",
    "lower": "dVRK kinematics",
    "upper": "dVRK kinematics",
    "bodies": "Si: link masses from the dVRK-Si gravity model, but the pitch links' COM distance from the RCM and "
    "the insertion stage's mass (with its tool and adapter) calibrated (world.mass); the pitch COM along the "
    "pitch axis solved to −1.47 N·m on joint 1 at home (paper, claim 5); inertias inferred; Classic: inferred, "
    "but the insertion stage's mass calibrated (world.mass)",
    "counter_bodies": "Classic: solved so the arm is balanced at home (the Classic is mechanically "
    "counterbalanced), then scaled by world.mass.classic_counter_scale (calibrated: the residual)",
    "armature": "inferred (reflected rotor inertia)",
    "coulomb": "the level of world.friction's bristle model (stiction above it, position ripple and drift "
    "around it); dVRK identification (Classic: WPI-AIM dvrk_dynamics_identification; Si yaw/pitch: OLS); "
    "Si insertion and wrist: Classic values (inferred)",
    "viscous": "dVRK identification (Classic: WPI-AIM dvrk_dynamics_identification; Si yaw/pitch: OLS); "
    "Si insertion and wrist: Classic values (inferred)",
    "stribeck_velocity": "the bristle model's Stribeck velocity. Joints 1–3: the value an earlier calibration of the "
    "plain tanh model gave for the Si homing (claim 6), kept; the Stribeck peak itself is "
    "world.friction.stiction_ratio (calibrated); wrist inferred (larger, for a stable 2 kHz integration of its "
    "tiny inertia)",
    "kp": "joints 1–3 paper, Table III; wrist inferred",
    "kd": "joints 1–3 paper, Table III; wrist inferred",
    "ki": "Classic: none (Table III lists no integral gain). Si joints 1–2: calibrated so that 0.5 s after "
    "the homing command joint 1 is within 10 % of its starting offset (claim 6; it is still creeping in "
    "then); a P-D loop without gravity feed-forward stops 3.3 mrad short",
    "effort_limit": "inferred (2 × ftmax)",
    "effort_scale": "dVRK arm configuration (ftmax); Si wrist: Classic values",
    "current_tau": "calibrated (transient: Classic ~30 ms, Si ~10 ms, paper, claim 5)",
    "ripple_amplitude": "inferred: 0.2 % of ftmax on the Si PWM amplifiers (0 on linear amps), set when the ripple "
    "was sampled at a free-running phase; with world.drive.adc_locked (documented) the ADC reads it at one phase of "
    "each PWM cycle, an offset (≈ 0 in the model)",
    "ripple_frequency": "only marks an arm with PWM amplifiers (> 0; the value is not used): the switching "
    "frequency is world.drive.pwm_hz (documented, 72 kHz on the dRAC)",
    "sense_noise": "inferred (0.12 % / 0.05 % of ftmax, Classic / Si), × world.drive.sense_noise_scale (calibrated)",
    "adc_bits": "documented: 16-bit current ADCs (Classic QLA; Si dRAC AD4008)",
    "adc_full_scale": "documented, joints 1–3: the current ADC's ± range (Classic QLA ±6.25 A; Si dRAC ±6.8267 A "
    "joints 1–2, ±2.048 A joint 3: dvrk-io-config-generator.py, drac-util) × gear ratio × motor torque constant; "
    "wrist: ftmax (inferred)",
    "encoder_resolution": "documented, joints 1–3: 2π / (counts per motor turn × gear ratio) from the dVRK "
    "io-config generator (Classic 14400 counts, ratios 56.5 / 56.5 / 336.6; Si 81920 / 81920 / 50000 counts, ratios "
    "83.3333 / 85 / 965.91); wrist inferred",
    "software_velocity": "documented: the Si's joints 1–3 report sawRobotIO1394's software velocity "
    "(velocity_source SOFTWARE in the Si io-config; mtsRobot1394::ConvertState), the Classic's its firmware's",
    "velocity_cutoff": "inferred: the first-order low-pass of the finite-difference velocity on the Classic and the "
    "Si's wrist (the Si's joints 1–3 report the software estimate, software_velocity)",
    "base_pitch": "dVRK kinematics (−45° mount)",
    "home": "inferred (mid insertion)",
}
