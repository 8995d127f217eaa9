"""Tables I–III, the claim checks and the paper-vs-ours comparison, computed from results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest import io
from forceest.metrics import AXES, force_range, rmse
from forceest.report import paper

BASELINES = ("measured_only", "bias", "vector_search")


def _xyz(frame: pd.DataFrame, prefix: str) -> np.ndarray:
    return frame[[f"{prefix}_{a}" for a in AXES]].to_numpy()


def method_rmse(frame: pd.DataFrame, method: str, filtered: bool = False) -> np.ndarray:
    """Per-axis RMSE of a method against the F/T sensor [N]."""
    col = f"{method}_sma" if filtered else method
    return rmse(_xyz(frame, col), _xyz(frame, "truth"))


def table2(results: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Table II: baselines unfiltered, NN after the SMA (as in the paper, where the Si NN row
    equals Table I's post-filtered row); range of the sensor force; NN RMSE % of range."""
    rows = []
    for robot, frame in results.items():
        tag = paper.ROBOT_TAG[robot]
        errs = {m: method_rmse(frame, m) for m in BASELINES}
        errs["lstm"] = method_rmse(frame, "lstm", filtered=True)
        rng = force_range(_xyz(frame, "truth"))
        for i, axis in enumerate(AXES):
            rows.append({"row": f"{axis} {tag}", **{m: errs[m][i] for m in errs}, "range": rng[i],
                         "pct_of_range": 100 * errs["lstm"][i] / rng[i]})
        ave = {m: float(np.mean(errs[m])) for m in errs}
        rows.append({"row": f"Ave {tag}", **ave, "range": float(np.mean(rng)),
                     "pct_of_range": 100 * ave["lstm"] / float(np.mean(rng))})
    return pd.DataFrame(rows, columns=["row", *paper.TABLE2_COLUMNS])


def table1(results: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Table I: LSTM RMSE before/after the causal SMA, per robot (the paper shows the Si)."""
    rows = []
    for robot, frame in results.items():
        pre, post = method_rmse(frame, "lstm"), method_rmse(frame, "lstm", filtered=True)
        for label, v in (("pre-filtered", pre), ("post-filtered", post),
                         ("reduction %", 100 * (pre - post) / pre)):
            rows.append({"robot": robot, "row": label, **dict(zip(AXES, v, strict=True))})
    return pd.DataFrame(rows, columns=["robot", "row", *AXES])


def table3() -> pd.DataFrame:
    """Table III: the PID gains the simulator runs with (read from the robot specs)."""
    from forceest.robots import spec_for

    rows = []
    c, s = spec_for("classic"), spec_for("si")
    for j, name in enumerate(("outer yaw", "outer pitch", "insertion", "roll", "wrist pitch", "wrist yaw")):
        rows.append({"joint": j + 1, "name": name, "P classic": c.kp[j], "P si": s.kp[j],
                     "D classic": c.kd[j], "D si": s.kd[j],
                     "source": "Table III (paper)" if j < 3 else "inferred (not in the paper)"})
    return pd.DataFrame(rows)


def write_table(df: pd.DataFrame, stem: Path, caption: str, floatfmt: str = ".2f") -> list[Path]:
    """CSV (full precision), Markdown and LaTeX versions of one table."""
    stem = Path(stem)
    out = [io.write_csv(stem.with_suffix(".csv"), df)]
    out.append(io.write_text(stem.with_suffix(".md"), df.to_markdown(index=False, floatfmt=floatfmt) + "\n"))
    tex = df.to_latex(index=False, float_format=lambda x: format(x, floatfmt), caption=caption,
                      label=f"tab:{stem.name}")
    out.append(io.write_text(stem.with_suffix(".tex"), tex))
    return out


# --- claims -----------------------------------------------------------------------------------

def _row(t2: pd.DataFrame, name: str) -> pd.Series | None:
    hit = t2[t2["row"] == name]
    return None if hit.empty else hit.iloc[0]


def _verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("holds" if ok else "does not hold")


def claims(t1: pd.DataFrame, t2: pd.DataFrame, analysis: dict, results: dict[str, pd.DataFrame]) -> list[dict]:
    """Each claim of FACTS §1 checked on our numbers; 'approximately' means within ±50 %."""
    out = []
    cls, si = _row(t2, "Ave Cls"), _row(t2, "Ave Si")
    both = [r for r in (cls, si) if r is not None]

    def add(cid, text, ours, ok, role):
        out.append({"claim": cid, "statement": text, "ours": ours, "verdict": _verdict(ok), "role": role})

    if both:
        beats = all(r["lstm"] < min(r[m] for m in BASELINES) for r in both)
        add("1a", "NN beats every baseline on both robots (Ave rows)",
            "; ".join(f"{r['row']}: NN {r['lstm']:.2f} vs best baseline "
                      f"{min(r[m] for m in BASELINES):.2f}" for r in both), beats, paper.ROLE["claims_1_4"])
        vs_best = all(r["vector_search"] < min(r["bias"], r["measured_only"]) for r in both)
        add("1b", "vector search is the best baseline (Ave rows)",
            "; ".join(f"{r['row']}: VS {r['vector_search']:.2f}, bias {r['bias']:.2f}, "
                      f"measured {r['measured_only']:.2f}" for r in both), vs_best, paper.ROLE["claims_1_4"])
    if cls is not None and si is not None:
        ratio = si["lstm"] / cls["lstm"]
        add("2a", "Si NN RMSE is 2–3× the Classic's", f"{ratio:.2f}×", 2.0 <= ratio <= 3.0,
            paper.ROLE["claims_1_4"])
    for r, target in ((cls, 3.07), (si, 5.21)):
        if r is not None:
            add("2b", f"NN error ≈ {target} % of range on {r['row'].split()[1]}",
                f"{r['pct_of_range']:.2f} %", 0.5 * target <= r["pct_of_range"] <= 1.5 * target,
                paper.ROLE["claims_1_4"])
    if si is not None:
        ratios = {m: si[m] / si["lstm"] for m in ("bias", "vector_search")}
        add("3a", "on the Si the NN is 2–4× better than the bias and vector-search baselines",
            ", ".join(f"{m} {v:.2f}×" for m, v in ratios.items()), all(v >= 2.0 for v in ratios.values()),
            paper.ROLE["claims_1_4"])
        frame = results["si"]
        worst = max(float(np.abs(frame[f"{m}_Fx"] - frame["truth_Fx"]).max()) for m in BASELINES)
        add("3b", "baseline errors on the Si reach 30–40 N on x", f"largest absolute error {worst:.1f} N",
            worst >= 30.0, paper.ROLE["claims_1_4"])
    t1si = t1[(t1["robot"] == "si") & (t1["row"] == "reduction %")]
    if not t1si.empty:
        red = t1si[list(AXES)].to_numpy()[0]
        ok = bool(np.all(np.abs(red - np.array(paper.SMA_REDUCTION_PCT)) <= 10.0))
        add("4", "SMA k=30 lowers the Si RMSE by 24 / 21 / 10 % on x / y / z (±10 points)",
            " / ".join(f"{v:.1f} %" for v in red), ok, paper.ROLE["table1"])
    tr = analysis.get("transient", {})
    if "classic" in tr and "si" in tr:
        c, s = tr["classic"], tr["si"]
        add("5a", "transient: Classic reaches steady state in ~30 ms, Si within ~10 ms",
            f"Classic {1e3 * c['t95']:.0f} ms, Si {1e3 * s['t95']:.0f} ms (95 %, fitted)",
            0.020 <= c["t95"] <= 0.045 and s["t95"] <= 0.015, paper.ROLE["transient"])
        add("5b", "Si holds ≈ −1.47 N·m at home, the Classic ≈ 0",
            f"Si {s['hold_torque']:.2f} N·m, Classic {c['hold_torque']:.3f} N·m",
            abs(s["hold_torque"] + 1.47) <= 0.2 and abs(c["hold_torque"]) <= 0.1, paper.ROLE["transient"])
    hm = analysis.get("homing", {})
    if "classic" in hm and "si" in hm:
        c, s = hm["classic"], hm["si"]
        add("6", "homing: Si overshoots ~1.5 N·m and settles in ~0.2 s; the Classic barely moves",
            f"Si overshoot {s['overshoot']:.2f} N·m, settles {s['settle_time']:.2f} s; Classic "
            f"excursion {c['excursion']:.2f} vs Si {s['excursion']:.2f} N·m",
            1.0 <= s["overshoot"] <= 2.0 and 0.1 <= s["settle_time"] <= 0.3
            and c["excursion"] < s["excursion"] / 3, paper.ROLE["homing"])
    ab = analysis.get("ablation")
    if ab:
        base = ab["si"]["force_noise"]
        ripple = base - ab["si_no_ripple"]["force_noise"]
        gains = base - ab["si_classic_gains"]["force_noise"]
        add("7", "the Si's extra noise comes more from its high PID gains (no gravity compensation) "
            "than from PWM ripple", f"removing ripple lowers the force-noise floor by {ripple:.2f} N, "
            f"Classic-level gains by {gains:.2f} N", gains > ripple, paper.ROLE["claim_7"])
    return out


def paper_comparison(t1: pd.DataFrame, t2: pd.DataFrame, claim_rows: list[dict],
                     analysis: dict | None = None) -> pd.DataFrame:
    """Every number of the paper beside ours with their ratio, then every claim's verdict."""
    from forceest.robots import spec_for

    rows = []

    def num(item, pv, ours, role):
        ratio = None if ours is None or pv == 0 else ours / pv
        rows.append({"item": item, "paper": pv, "ours": ours, "ratio": ratio, "verdict": "", "role": role})

    for name, values in paper.TABLE2.items():
        r = _row(t2, name)
        for col, pv in zip(paper.TABLE2_COLUMNS, values, strict=True):
            ours = None if r is None else float(r[col])
            role = paper.ROLE["table2_range"] if col == "range" else paper.ROLE["table2_rmse"]
            rows.append({"item": f"Table II {name} {col}", "paper": pv, "ours": ours,
                         "ratio": None if ours is None else ours / pv, "verdict": "", "role": role})
    for label, values in paper.TABLE1.items():
        hit = t1[(t1["robot"] == "si") & (t1["row"] == label)]
        for axis, pv in zip(AXES, values, strict=True):
            ours = None if hit.empty else float(hit[axis].iloc[0])
            rows.append({"item": f"Table I {label} {axis}", "paper": pv, "ours": ours,
                         "ratio": None if ours is None else ours / pv, "verdict": "",
                         "role": paper.ROLE["table1"]})
    for robot, gains in paper.TABLE3.items():
        spec = spec_for(robot)
        for j in range(3):
            num(f"Table III {robot} joint {j + 1} P", gains["kp"][j], float(spec.kp[j]), paper.ROLE["table3"])
            num(f"Table III {robot} joint {j + 1} D", gains["kd"][j], float(spec.kd[j]), paper.ROLE["table3"])
    red = t1[(t1["robot"] == "si") & (t1["row"] == "reduction %")]
    for axis, pv in zip(AXES, paper.SMA_REDUCTION_PCT, strict=True):
        num(f"Claim 4 SMA reduction {axis} [%]", pv, None if red.empty else float(red[axis].iloc[0]),
            paper.ROLE["table1"])
    tr, hm = (analysis or {}).get("transient", {}), (analysis or {}).get("homing", {})
    get = lambda d, r, k: float(d[r][k]) if r in d else None  # noqa: E731
    num("Claim 5 Classic time to steady state [s]", paper.TRANSIENT["classic_settle_s"], get(tr, "classic", "t95"),
        paper.ROLE["transient"])
    num("Claim 5 Si time to steady state [s]", paper.TRANSIENT["si_settle_s"], get(tr, "si", "t95"),
        paper.ROLE["transient"])
    num("Claim 5 Si holding torque at home [N·m]", paper.TRANSIENT["si_hold_nm"], get(tr, "si", "hold_torque"),
        paper.ROLE["transient"])
    num("Claim 5 Classic holding torque at home [N·m]", paper.TRANSIENT["classic_hold_nm"],
        get(tr, "classic", "hold_torque"), paper.ROLE["transient"])
    num("Claim 6 Si homing overshoot [N·m]", paper.HOMING["si_overshoot_nm"], get(hm, "si", "overshoot"),
        paper.ROLE["homing"])
    num("Claim 6 Si homing settling time [s]", paper.HOMING["si_settle_s"], get(hm, "si", "settle_time"),
        paper.ROLE["homing"])
    for c in claim_rows:
        rows.append({"item": f"Claim {c['claim']}: {c['statement']}", "paper": None, "ours": c["ours"],
                     "ratio": None, "verdict": c["verdict"], "role": c["role"]})
    return pd.DataFrame(rows, columns=["item", "paper", "ours", "ratio", "verdict", "role"])


def metrics(t1: pd.DataFrame, t2: pd.DataFrame, analysis: dict, claim_rows: list[dict]) -> dict:
    """The flat numbers DVC tracks (``dvc metrics show``)."""
    out: dict = {"table2": {}, "table1": {}, "claims": {}}
    for _, r in t2.iterrows():
        out["table2"][r["row"].replace(" ", "_")] = {c: round(float(r[c]), 4) for c in paper.TABLE2_COLUMNS}
    for _, r in t1.iterrows():
        out["table1"][f"{r['robot']}_{r['row'].replace(' ', '_').replace('%', 'pct')}"] = {
            a: round(float(r[a]), 4) for a in AXES}
    for c in claim_rows:
        out["claims"][c["claim"] + ("_" + c["statement"].split()[-1] if c["claim"] == "2b" else "")] = \
            c["verdict"]
    for key in ("transient", "homing"):
        for robot, vals in analysis.get(key, {}).items():
            out.setdefault(key, {})[robot] = {k: round(float(v), 4) for k, v in vals.items()}
    return out
