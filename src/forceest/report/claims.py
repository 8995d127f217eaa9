"""The paper's claims (Yang et al. 2024), one row per claim part, checked on our numbers by code.

Every row carries its role (``calibration`` or ``out_of_sample``), the paper's value, ours, the
tolerance from :data:`forceest.base.paper.TOLERANCE` with its reason, the verdict, and where
ours is an RMSE comparison the 95 % moving-block bootstrap interval of ours (paired across
methods of one recording) and whether the verdict is the same at both ends of that interval
(``robust``: the difference the claim relies on is significant at that level).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from forceest.base import paper
from forceest.base.names import AXES, BASELINES
from forceest.base.numbers import fixed
from forceest.base.paper import protocol_column
from forceest.core.metrics import block_starts, bootstrap_mean_square, column_rmse, force_range, interval
from forceest.core.metrics import xyz as _xyz

CALIBRATION, OUT_OF_SAMPLE = "calibration", "out_of_sample"
BLOCK = 200  #: bootstrap block [samples]: 1 s at 200 Hz keeps the error's autocorrelation
N_BOOT = 500


@dataclass
class Claim:
    """One checked claim part (a row of ``results/claims.csv``)."""

    id: str
    text: str
    role: str
    paper: str
    ours: float
    ours_text: str
    tolerance: str
    reason: str
    verdict: str
    ci_low: float | None = None
    ci_high: float | None = None
    robust: str = "n/a"
    #: the run seeds the verdict rests on (the main run's and its replicates': :mod:`forceest.report.seeds`),
    #: in how many of them the claim holds, and ours in each ("seed: value; …")
    seeds: int = 1
    seeds_hold: int = 0
    seed_values: str = ""
    #: the main run's own 95 % moving-block bootstrap interval (within one recording) and SD of ours
    boot_low: float | None = None
    boot_high: float | None = None
    within_sd: float | None = None
    between_sd: float | None = None  #: SD of ours between seeds (None: one seed)
    #: whether the claim counts as evidence: a calibration target holds by construction (the simulator was
    #: fitted to it), so it does not
    counted: str = "yes"
    rule: str = ""  #: the key of its tolerance in :data:`forceest.base.paper.TOLERANCE`
    target: float | None = None  #: the paper's number the tolerance is relative to (None: not needed)


class Replicates:
    """Paired bootstrap replicates of per-axis RMSE for every method column of one robot's frame."""

    def __init__(self, frame: pd.DataFrame, seed: int = 0, n_boot: int = N_BOOT, block: int = BLOCK):
        self.frame, self.block = frame, block
        self.truth = _xyz(frame, "truth")
        self.starts = block_starts(len(frame), block, n_boot, seed)
        self._cache: dict[str, np.ndarray] = {}

    def rmse(self, col: str) -> np.ndarray:
        """(n_boot, 3) replicate RMSE of the column prefix ``col`` (e.g. ``lstm_sma``)."""
        if col not in self._cache:
            d2 = (_xyz(self.frame, col) - self.truth) ** 2
            self._cache[col] = np.sqrt(bootstrap_mean_square(d2, self.starts, self.block))
        return self._cache[col]

    def ave(self, col: str) -> np.ndarray:
        return self.rmse(col).mean(axis=1)



def _check(kind: str, value, ours: float, target: float | None) -> bool:
    if kind == "order":
        return ours > 0
    if kind == "interval":
        return value[0] <= ours <= value[1]
    if kind == "relative":
        return abs(ours - target) <= value * abs(target)
    if kind == "absolute":
        return abs(ours - target) <= value
    if kind == "below":
        return ours <= value
    raise ValueError(f"tolerance kind {kind!r}")


def _band(kind: str, value, target: float | None) -> tuple[float, float]:
    """The set of values of ours for which the check holds, as an interval [lo, hi]."""
    if kind == "order":
        return 0.0, np.inf
    if kind == "interval":
        return float(value[0]), float(value[1])
    if kind == "relative":
        return target - value * abs(target), target + value * abs(target)
    if kind == "absolute":
        return target - value, target + value
    return -np.inf, float(value)  # below


def _robust(kind: str, value, target: float | None, lo: float, hi: float) -> bool:
    """The verdict cannot change within [lo, hi]: the interval lies wholly inside or wholly outside the band."""
    a, b = _band(kind, value, target)
    return (a <= lo and hi <= b) or hi < a or lo > b


def _tol_text(kind: str, value, target: float | None) -> str:
    if kind == "order":
        return "difference > 0"
    if kind == "interval":
        return f"[{value[0]:g}, {value[1]:g}]"
    if kind == "relative":
        return f"±{100 * value:g} % of {target:g}"
    if kind == "absolute":
        return f"±{value:g} of {target:g}"
    return f"≤ {value:.3g}"


def _claim(cid: str, tol_key: str, text: str, role: str, paper_text: str, ours: float, ours_text: str,
           target: float | None = None, reps: np.ndarray | None = None) -> Claim:
    kind, value, reason = paper.TOLERANCE[tol_key]
    ok = _check(kind, value, ours, target)
    c = Claim(cid, text, role, paper_text, float(ours), ours_text, _tol_text(kind, value, target), reason,
              "holds" if ok else "does not hold", seeds_hold=int(ok),
              counted="yes" if role == OUT_OF_SAMPLE else "no: a calibration target (the simulator was fitted to it)",
              rule=tol_key, target=target)
    if reps is not None:
        lo, hi = interval(reps)
        c.ci_low, c.ci_high, c.boot_low, c.boot_high = lo, hi, lo, hi
        c.within_sd = float(np.std(reps, ddof=1))
        c.robust = "yes" if _robust(kind, value, target, lo, hi) else "no"
    return c


def holds(tol_key: str, ours: float, target: float | None = None) -> bool:
    """The verdict of ``tol_key`` (a key of :data:`forceest.base.paper.TOLERANCE`) on ``ours``."""
    kind, value, _ = paper.TOLERANCE[tol_key]
    return _check(kind, value, ours, target)


def robust(tol_key: str, target: float | None, lo: float, hi: float) -> bool:
    """The verdict of ``tol_key`` is the same everywhere in [lo, hi]."""
    kind, value, _ = paper.TOLERANCE[tol_key]
    return _robust(kind, value, target, lo, hi)


def rmse_claims(frames: dict[str, pd.DataFrame], seed: int = 0) -> list[Claim]:
    """Claims 1–4: the RMSE comparisons on the contact sets (out of sample)."""
    out: list[Claim] = []
    reps = {r: Replicates(f, seed) for r, f in frames.items()}
    ave = {r: {m: float(np.mean(column_rmse(f, protocol_column(r, m)))) for m in (*BASELINES, "lstm")}
           for r, f in frames.items()}
    rep_ave = {r: {m: reps[r].ave(protocol_column(r, m)) for m in (*BASELINES, "lstm")} for r in frames}
    tags = {r: paper.robot_tag(r) for r in frames}
    for r in frames:
        a, ra = ave[r], rep_ave[r]
        best = min(BASELINES, key=a.get)
        rep_best = np.min(np.stack([ra[m] for m in BASELINES]), axis=0)
        out.append(_claim(f"1a_{r}", "1a", f"the NN beats every baseline on the {tags[r]} (Ave row)",
                          OUT_OF_SAMPLE, "NN below the best baseline", a[best] - a["lstm"],
                          f"NN {fixed(a['lstm'], 2)} N vs best baseline ({best}) {fixed(a[best], 2)} N",
                          reps=rep_best - ra["lstm"]))
        others = min(a["bias"], a["measured_only"])
        out.append(_claim(f"1b_{r}", "1b", f"vector search is the best baseline on the {tags[r]} (Ave row)",
                          OUT_OF_SAMPLE, "VS below bias and measured only", others - a["vector_search"],
                          f"VS {fixed(a['vector_search'], 2)}, bias {fixed(a['bias'], 2)}, measured only "
                          f"{fixed(a['measured_only'], 2)} N",
                          reps=np.minimum(ra["bias"], ra["measured_only"]) - ra["vector_search"]))
    if "classic" in frames and "si" in frames:
        ratio = ave["si"]["lstm"] / ave["classic"]["lstm"]
        out.append(_claim("2a", "2a", "Si NN RMSE is 2–3× the Classic's (Ave rows)", OUT_OF_SAMPLE, "2–3×",
                          ratio, f"{fixed(ratio, 2)}× ({fixed(ave['si']['lstm'], 2)} / "
                          f"{fixed(ave['classic']['lstm'], 2)} N)",
                          reps=rep_ave["si"]["lstm"] / rep_ave["classic"]["lstm"]))
    for r, target in (("classic", 3.07), ("si", 5.21)):
        if r not in frames:
            continue
        rng = float(np.mean(force_range(_xyz(frames[r], "truth"))))
        pct = 100 * ave[r]["lstm"] / rng
        out.append(_claim(f"2b_{r}", f"2b_{'cls' if r == 'classic' else 'si'}",
                          f"NN error ≈ {target} % of the force range on the {tags[r]}", OUT_OF_SAMPLE,
                          f"{target} %", pct,
                          f"{fixed(pct, 2)} % (NN {fixed(ave[r]['lstm'], 2)} N of range {fixed(rng, 1)} N)",
                          reps=100 * rep_ave[r]["lstm"] / rng))
    if "si" in frames:
        a, ra = ave["si"], rep_ave["si"]
        for m, ptext in (("bias", "4.0× (8.69 / 2.16)"), ("vector_search", "3.4× (7.43 / 2.16)")):
            ratio = a[m] / a["lstm"]
            out.append(_claim(f"3a_{m}", "3a", f"on the Si the NN is 2–4× better than {WORDS[m]}", OUT_OF_SAMPLE,
                              ptext, ratio, f"{fixed(ratio, 2)}×", reps=ra[m] / ra["lstm"]))
        f = frames["si"]
        worst = {m: float(np.abs(f[f"{m}_Fx"] - f["truth_Fx"]).max()) for m in BASELINES}
        m = max(worst, key=worst.get)
        out.append(_claim("3b", "3b", "baseline errors on the Si reach 30–40 N on x", OUT_OF_SAMPLE, "30–40 N",
                          worst[m], f"largest |error| on Fx {fixed(worst[m], 1)} N ({WORDS[m]})"))
        # no within-recording interval: a resampled maximum can never exceed the recorded one, so a bootstrap of it
        # is too narrow; 3b's interval comes from the seeds alone (forceest.report.seeds)
        rep_pre, rep_post = reps["si"].rmse("lstm"), reps["si"].rmse("lstm_sma")
        pre, post = column_rmse(f, "lstm"), column_rmse(f, "lstm_sma")
        for i, (axis, target) in enumerate(zip(AXES, paper.SMA_REDUCTION_PCT, strict=True)):
            red = 100 * (pre[i] - post[i]) / pre[i]
            out.append(_claim(f"4_{axis}", "4", f"SMA k=30 lowers the Si NN RMSE on {axis} by {target:g} %",
                              OUT_OF_SAMPLE, f"{target:g} %", red, f"{fixed(red, 1)} %", target=target,
                              reps=100 * (rep_pre[:, i] - rep_post[:, i]) / rep_pre[:, i]))
    return out


def experiment_claims(analysis: dict) -> list[Claim]:
    """Claims 5–6 (calibration targets) and claim 7 (the ablation, out of sample)."""
    out: list[Claim] = []
    tr, hm = analysis.get("transient", {}), analysis.get("homing", {})
    for r, target in (("classic", paper.TRANSIENT["classic_settle_s"]), ("si", paper.TRANSIENT["si_settle_s"])):
        if r in tr:
            v = tr[r]["t95"]
            out.append(_claim(f"5a_{r}", "5a",
                              f"transient: the {ARM[r]} reaches steady state in ~{fixed(1e3 * target, 0)} ms",
                              CALIBRATION, f"~{fixed(1e3 * target, 0)} ms", v,
                              f"{fixed(1e3 * v, 1)} ms (where the 100 Hz trial mean crosses 95 % of the fitted "
                              f"amplitude {fixed(tr[r]['amplitude'], 3)} N·m)", target=target))
    for r, target in (("si", paper.TRANSIENT["si_hold_nm"]), ("classic", paper.TRANSIENT["classic_hold_nm"])):
        if r in tr:
            v = tr[r]["hold_torque"]
            out.append(_claim(f"5b_{r}", "5b", f"the {ARM[r]} holds ~{target:g} N·m at home", CALIBRATION,
                              f"{target:g} N·m", v, f"{fixed(v, 3)} N·m", target=target))
    if "si" in hm:
        s = hm["si"]
        out.append(_claim("6_overshoot", "6_overshoot", "homing: the Si's effort overshoots by ~1.5 N·m",
                          CALIBRATION, "~1.5 N·m", s["overshoot"], f"{fixed(s['overshoot'], 2)} N·m",
                          target=paper.HOMING["si_overshoot_nm"]))
        out.append(_claim("6_settle", "6_settle", "homing: the Si's effort settles in ~0.2 s", CALIBRATION,
                          "~0.2 s", s["settle_time"], f"{fixed(s['settle_time'], 2)} s",
                          target=paper.HOMING["si_settle_s"]))
        if "classic" in hm:
            ratio = hm["classic"]["excursion"] / s["excursion"]
            out.append(_claim("6_classic", "6_classic", "homing: the Classic barely moves its torque", CALIBRATION,
                              "barely moves", ratio, f"Classic excursion {fixed(hm['classic']['excursion'], 2)} vs Si "
                              f"{fixed(s['excursion'], 2)} N·m ({fixed(ratio, 2)}×)"))
    ab = analysis.get("ablation_effects")
    if ab:
        # pre-specified: the authors' favoured cause is the Si's much higher gains (needed because it has no
        # gravity compensation) → the Classic-gains factor; gravity feed-forward and all three are context
        diff = ab["classic_gains"]["reduction"] - ab["no_ripple"]["reduction"]
        reps = np.asarray(ab["classic_gains"]["replicates"]) - np.asarray(ab["no_ripple"]["replicates"])
        out.append(_claim("7", "7", "the Si's extra noise comes more from its much higher gains (no gravity "
                          "compensation) than from PWM ripple (one factor at a time)", OUT_OF_SAMPLE,
                          "gains > ripple", diff,
                          f"force-noise floor drop {fixed(ab['classic_gains']['reduction'], 3)} N "
                          f"(Classic gains alone) vs {fixed(ab['no_ripple']['reduction'], 3)} N (ripple off alone); "
                          f"context: {fixed(ab['gravity_ff']['reduction'], 3)} N (gravity feed-forward alone), "
                          f"{fixed(ab['all']['reduction'], 3)} N (all three); a negative drop: the floor rose",
                          reps=reps))
    return out


#: how a claim's ours reads, by its tolerance rule: (scale, format) — the mean over seeds is printed in the unit
#: and precision its per-seed text uses
SHOWN = {"1a": (1, "{:.2f} N"), "1b": (1, "{:.2f} N"), "2a": (1, "{:.2f}×"), "2b_cls": (1, "{:.2f} %"),
         "2b_si": (1, "{:.2f} %"), "3a": (1, "{:.2f}×"), "3b": (1, "{:.1f} N"), "4": (1, "{:.1f} %"),
         "5a": (1e3, "{:.1f} ms"), "5b": (1, "{:.3f} N·m"), "6_overshoot": (1, "{:.2f} N·m"),
         "6_settle": (1, "{:.2f} s"), "6_classic": (1, "{:.2f}×"), "7": (1, "{:.3f} N")}


def shown(rule: str, value: float) -> str:
    """``value`` of a claim of tolerance rule ``rule`` in the unit and precision of its text (``SHOWN``)."""
    scale, fmt = SHOWN.get(rule, (1, "{:.3g}"))
    return fmt.format(scale * value).replace("-", "−")


#: an arm and a method as a claim's text names them
ARM = {"classic": "Classic", "si": "Si"}
WORDS = {"measured_only": "measured only", "bias": "bias compensation", "vector_search": "vector search",
         "lstm": "the NN"}


def claims_frame(claims: list[Claim]) -> pd.DataFrame:
    return pd.DataFrame([asdict(c) for c in claims])


def headline(claims: list[Claim]) -> dict:
    """Counts a reader can check: out-of-sample claims held, calibration targets reached."""
    oos = [c for c in claims if c.role == OUT_OF_SAMPLE]
    cal = [c for c in claims if c.role == CALIBRATION]
    return {"out_of_sample_hold": sum(c.verdict == "holds" for c in oos), "out_of_sample_total": len(oos),
            "out_of_sample_robust": sum(c.robust == "yes" for c in oos),
            "out_of_sample_hold_robust": sum(c.verdict == "holds" and c.robust == "yes" for c in oos),
            "calibration_reached": sum(c.verdict == "holds" for c in cal), "calibration_total": len(cal),
            # what the verdicts rest on (forceest.report.seeds): seeds per claim, and the verdicts seeds disagree on
            "seeds_min": min((c.seeds for c in oos), default=0), "seeds_max": max((c.seeds for c in oos), default=0),
            "out_of_sample_all_seeds_hold": sum(c.seeds_hold == c.seeds for c in oos),
            "out_of_sample_flip": sum(0 < c.seeds_hold < c.seeds for c in oos),
            "out_of_sample_mixed": sum(c.verdict == "mixed" for c in oos),
            "out_of_sample_no_seed_holds": sum(c.seeds_hold == 0 for c in oos)}
