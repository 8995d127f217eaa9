"""The paper's published numbers (Yang et al. 2024), kept as data to compare against, never as results.

Which of them the simulator was calibrated against, and which are out-of-sample checks:
``ROLE`` says it for every group, and the book prints it.
"""

from __future__ import annotations

from dataclasses import dataclass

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

#: The paper's protocol for Table II: the causal SMA is applied to the Si NN (the paper's Si NN row equals its
#: Table I post-filtered row) and to the Si vector search (the authors' MATLAB script
#: vu-maple-lab/dvrk_force_estimation indirect_method/vector_search.mlx applies a causal 30-sample moving average
#: before its RMSE, and its saved figure reads Table II's Si vector-search row to four digits: FACTS §2c); nothing
#: establishes a filter on the Classic NN or any other baseline cell (the authors' baseline notebooks). Every
#: method unfiltered and filtered is in table2_extended, never in Table II.
SMA_IN_TABLE2 = {"classic": (), "si": ("vector_search", "lstm")}


def protocol_column(robot: str, method: str) -> str:
    """The frame column prefix Table II uses for a method on a robot (the paper's SMA protocol)."""
    return f"{method}_sma" if method in SMA_IN_TABLE2.get(robot.split("_", 1)[0], ()) else method  # a unit: its kind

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
    "table2_baseline_rmse": "calibration (the measured-only and bias columns; the pre-registered split, chapter world)",
    "table1": "out-of-sample check",
    "transient": "calibration (current-loop time constants, Si gravity at home)",
    "homing": "calibration (homing offset, Stribeck velocity of joints 1–3)",
}

ROWS = tuple(TABLE2)
ROBOT_TAG = {"classic": "Cls", "si": "Si"}


def robot_tag(robot: str) -> str:
    """A robot's tag in Table II's row names; a unit of a kind (``si_b``): the kind's and the unit's (``Si-b``)."""
    head, _, unit = robot.partition("_")
    return f"{ROBOT_TAG[head]}-{unit}" if unit else ROBOT_TAG[head]


# --- The pre-registered split (issue 17) ------------------------------------------------------------
# Committed before the calibration's first run and never moved to fit a result: the simulator's unknown
# parameters may be calibrated on CALIBRATION_TARGETS only; everything in OUT_OF_SAMPLE is what it is
# judged on. tests/test_calibration_split.py fails if the calibration objective can read anything else.

@dataclass(frozen=True)
class Target:
    """One number the simulator may be calibrated on.

    ``kind``: ``log`` — a positive quantity, compared as log(ours / paper), reached within ±20 %;
    ``signed`` — compared as ours − paper, reached within ±max(20 % of |paper|, ``floor``).
    """

    value: float
    kind: str
    floor: float
    source: str
    group: str


REACH = 0.20  #: a calibration target is reached within ±20 % (issue 17), or ± its floor when signed


def _table2_targets() -> dict[str, Target]:
    out = {}
    for row, values in TABLE2.items():
        axis, tag = row.split()
        if axis == "Ave":
            continue
        robot = {v: k for k, v in ROBOT_TAG.items()}[tag]
        for col in ("measured_only", "bias", "range"):
            out[f"table2_{col}_{robot}_{axis}"] = Target(
                values[TABLE2_COLUMNS.index(col)], "log", 0.0,
                f"paper, Table II {row} {col}", f"Table II {col} column")
    return out


def _joints(prefix: str, values, kind: str, floors, source: str, group: str) -> dict[str, Target]:
    return {f"{prefix}_j{j + 1}": Target(v, kind, f, source, group)
            for j, (v, f) in enumerate(zip(values, floors, strict=True))}


#: In order of independence from Table II: the authors' bias vectors, the Si's free-space torque ranges,
#: the real Classic's repeatability and effort noise, claims 5–6, the contact force ranges, then the
#: measured-only and bias columns of Table II.
CALIBRATION_TARGETS: dict[str, Target] = {
    **_joints("bias_si", (-0.657, 3.790, -6.162), "signed", (0.1, 0.1, 0.2),
              "authors' baseline notebooks (zero_v), Si bias vector", "bias vectors (authors' code)"),
    **_joints("bias_classic", (0.0073, -0.149, -0.796), "signed", (0.02, 0.02, 0.1),
              "authors' baseline notebooks (zero_v), Classic bias vector", "bias vectors (authors' code)"),
    **_joints("range_si", (7.9, 23.6, 14.6), "log", (0.0, 0.0, 0.0),
              "Si free-space torque ranges seen during identification (dVRK)", "Si free-space torque ranges"),
    "repeatability_classic": Target(0.59, "log", 0.0, "real Classic, two runs of one trajectory: median "
                                    "tip-force difference (WPI-AIM identification runs)", "Classic repeatability"),
    **_joints("effort_hf_classic", (0.015, 0.0135, 0.15), "log", (0.0, 0.0, 0.0),
              "real Classic effort RMS above 10 Hz (WPI-AIM runs; midpoints of 0.011–0.016 N·m, 0.12–0.18 N)",
              "Classic effort noise"),
    "transient_settle_classic": Target(0.030, "signed", 0.010, "paper, claim 5", "claims 5–6"),
    "transient_settle_si": Target(0.010, "signed", 0.010, "paper, claim 5", "claims 5–6"),
    "hold_si": Target(-1.47, "signed", 0.1, "paper, claim 5", "claims 5–6"),
    "hold_classic": Target(0.0, "signed", 0.1, "paper, claim 5", "claims 5–6"),
    "homing_overshoot_si": Target(1.5, "log", 0.0, "paper, claim 6", "claims 5–6"),
    "homing_settle_si": Target(0.2, "signed", 0.05, "paper, claim 6", "claims 5–6"),
    **_table2_targets(),
}

#: What the simulator is judged on and may never be tuned against.
OUT_OF_SAMPLE = ("Table II vector_search column", "Table II lstm column", "Table II pct_of_range column",
                 "Table II Ave rows", "Table I (pre- and post-filtered)", "claim 4 SMA gains",
                 "claims 1–4 and 7")


def calibration_target(name: str) -> Target:
    """The one door through which calibration reads the paper: a calibration target, or an error."""
    if name not in CALIBRATION_TARGETS:
        raise KeyError(f"{name!r} is not a calibration target (the pre-registered split in forceest/paper.py)")
    return CALIBRATION_TARGETS[name]
