"""The paper's published numbers (Yang et al. 2024), kept as data to compare against, never as results.

Which of them the simulator was calibrated against, and which are out-of-sample checks:
``ROLE`` says it for every group, and the book prints it.
"""

from __future__ import annotations

#: Table I — dVRK-Si tip-force RMSE [N], LSTM before / after SMA k = 30.
TABLE1 = {"pre-filtered": (3.27, 3.02, 1.76), "post-filtered": (2.47, 2.41, 1.60)}

#: Table II — RMSE [N] per method, range [N], NN RMSE as % of range.
TABLE2_COLUMNS = ("measured_only", "bias", "vector_search", "lstm", "range", "pct_of_range")
TABLE2 = {
    "Fx Cls": (3.11, 1.42, 1.29, 1.08, 38.09, 2.83),
    "Fy Cls": (3.93, 1.57, 1.43, 0.90, 35.44, 2.54),
    "Fz Cls": (1.25, 1.52, 1.49, 0.89, 20.22, 4.40),
    "Ave Cls": (2.76, 1.50, 1.40, 0.96, 31.25, 3.07),
    "Fx Si": (13.73, 11.88, 9.68, 2.47, 36.33, 6.80),
    "Fy Si": (24.52, 11.20, 9.67, 2.41, 32.39, 7.44),
    "Fz Si": (15.56, 3.0, 2.94, 1.60, 55.69, 2.87),
    "Ave Si": (17.94, 8.69, 7.43, 2.16, 41.47, 5.21),
}

#: Table III — PID gains, Classic / Si (joints 1–3).
TABLE3 = {"classic": {"kp": (120, 120, 6000), "kd": (5, 5, 200)},
          "si": {"kp": (600, 600, 6000), "kd": (30, 30, 200)}}

#: Claim 5 and 6 numbers.
TRANSIENT = {"classic_settle_s": 0.030, "si_settle_s": 0.010, "si_hold_nm": -1.47, "classic_hold_nm": 0.0}
HOMING = {"si_overshoot_nm": 1.5, "si_settle_s": 0.2}
SMA_REDUCTION_PCT = (24.0, 21.0, 10.0)

#: The paper's protocol for Table II: the causal SMA is applied to the Si NN only (the paper's
#: Si NN row equals its Table I post-filtered row; it says nothing of filtering the Classic NN
#: or any baseline, the authors' baseline notebooks). Our other choices are in table2_extended, never in Table II.
SMA_IN_TABLE2 = {"classic": (), "si": ("lstm",)}


def protocol_column(robot: str, method: str) -> str:
    """The frame column prefix Table II uses for a method on a robot (the paper's SMA protocol)."""
    return f"{method}_sma" if method in SMA_IN_TABLE2.get(robot, ()) else method

#: How each claim part is checked: (kind, value, one-line reason). Kinds:
#: ``order`` — a difference must have the paper's sign (value: unused);
#: ``interval`` — ours must lie in [lo, hi]; ``relative`` — within ±value × the paper's number;
#: ``absolute`` — within ±value of it; ``below`` — ours ≤ value.
TOLERANCE = {
    "1a": ("order", 0.0, "an ordering claim: the NN's RMSE must be below the best baseline's"),
    "1b": ("order", 0.0, "an ordering claim: vector search's RMSE must be below the other baselines'"),
    "2a": ("interval", (2.0, 3.0), "the paper states the interval 2–3×"),
    "2b_cls": ("interval", (2.54, 4.40), "'~3.07 %': the spread of the paper's own per-axis values (Fx–Fz)"),
    "2b_si": ("interval", (2.87, 7.44), "'~5.21 %': the spread of the paper's own per-axis values (Fx–Fz)"),
    "3a": ("interval", (1.95, 4.05), "'2–4×' to the rounding of the paper's own ratios (bias/NN 8.69/2.16 = 4.02×)"),
    "3b": ("interval", (30.0, 40.0), "the paper states the interval 30–40 N"),
    "4": ("relative", 0.5, "one recording's filter gain, no CI in the paper: within ±50 % is the same effect"),
    "5a": ("absolute", 0.010, "±1 sample at the paper's 100 Hz logging rate"),
    "5b": ("absolute", 0.1, "±0.1 N·m, the size of the torque step the same figure shows"),
    "6_overshoot": ("relative", 0.25, "'~1.5 N·m' read off a figure: ±25 %"),
    "6_settle": ("absolute", 0.05, "'~0.2 s' read off a figure logged at 100 Hz: ±5 samples"),
    "6_classic": ("below", 1 / 3, "'barely moves': the Classic's effort excursion at most a third of the Si's"),
    "7": ("order", 0.0, "an ordering claim: the Classic's gains must lower the Si's noise floor more than ripple off"),
}

ROLE = {
    "table2_range": "calibration (operator stroke depth per robot)",
    "table2_rmse": "out-of-sample check (never used to tune simulator or estimators)",
    "table1": "out-of-sample check",
    "transient": "calibration (current-loop time constants, Si gravity at home)",
    "homing": "calibration (homing offset, Stribeck velocity of joints 1–3)",
}

ROWS = tuple(TABLE2)
ROBOT_TAG = {"classic": "Cls", "si": "Si"}
