"""The paper's figures, each saved as PNG + SVG + the CSV of the data it plots.

Every figure states its data source (simulated or real) in its title.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from forceest import io  # noqa: E402
from forceest.metrics import AXES  # noqa: E402

plt.rcParams.update({"svg.hashsalt": "forceest", "figure.dpi": 110, "font.size": 9,
                     "axes.grid": True, "grid.alpha": 0.3})
METHOD_LABELS = {"measured_only": "measured only", "bias": "bias comp.", "vector_search": "vector search",
                 "lstm": "NN (LSTM)", "lstm_sma": "NN + SMA"}
ROBOT_LABELS = {"classic": "dVRK Classic", "si": "dVRK-Si"}


def source_label(source: str | None) -> str:
    return "SIMULATED data (forceest PSM simulator)" if source == "sim" else "REAL recordings"


def save(fig, stem: Path, data: pd.DataFrame) -> list[Path]:
    """Write ``stem``.png/.svg/.csv atomically."""
    stem = Path(stem)
    out = []
    for ext, kw in ((".png", {"metadata": {"Software": None}}), (".svg", {"metadata": {"Date": None}})):
        with io.atomic(stem.with_suffix(ext)) as tmp:
            fig.savefig(tmp, format=ext[1:], bbox_inches="tight", **kw)
        out.append(stem.with_suffix(ext))
    out.append(io.write_csv(stem.with_suffix(".csv"), data))
    plt.close(fig)
    return out


def fig_setup(robots: dict, contact_q: dict, anchors: dict, source: str, stem: Path) -> list[Path]:
    """Fig. 1: the arm at the contact pose, the shaft on the F/T sensor, gravity; two views."""
    rows = []
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6))
    for name, robot in robots.items():
        import pinocchio as pin

        q = np.asarray(contact_q[name])
        pin.framesForwardKinematics(robot.model, robot.data, q)
        pts = [np.zeros(3)] + [robot.data.oMi[j].translation.copy() for j in range(1, 7)]
        pts.append(robot.data.oMf[robot.tool_frame].translation.copy())
        pts = np.array(pts)
        for i, p in enumerate(pts):
            rows.append({"robot": name, "point": "RCM" if i == 0 else ("tip" if i == 7 else f"joint{i}"),
                         "x": p[0], "y": p[1], "z": p[2]})
        for ax, (a, b) in zip(axes, ((0, 2), (1, 2)), strict=True):
            ax.plot(pts[:, a], pts[:, b], "o-", label=ROBOT_LABELS[name], ms=3)
            if name in anchors:
                anc = np.asarray(anchors[name])
                ax.plot(anc[a], anc[b], "s", ms=9, mfc="none", color="k")
                ax.annotate("shaft on ATI sensor", (anc[a], anc[b]), fontsize=7, xytext=(5, -12),
                            textcoords="offset points")
        g = robot.model.gravity.linear
    for ax, (a, b), lab in zip(axes, ((0, 2), (1, 2)), ("x–z", "y–z"), strict=True):
        ax.annotate("", xy=(0.06 * g[a] / 9.81, 0.06 * g[b] / 9.81), xytext=(0, 0),
                    arrowprops={"arrowstyle": "->", "color": "tab:red"})
        ax.text(0.065 * g[a] / 9.81, 0.065 * g[b] / 9.81, "g", color="tab:red")
        ax.set_xlabel(f"{lab[0]} [m] (PSM base frame)")
        ax.set_ylabel(f"{lab[-1]} [m]")
        ax.set_aspect("equal")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Fig. 1 — set-up: PSM at the contact pose, shaft on the F/T sensor — {source_label(source)}",
                 fontsize=9)
    return save(fig, stem, pd.DataFrame(rows))


def fig_lstm(logs: dict, source: str, stem: Path) -> list[Path]:
    """Fig. 2: the per-joint LSTM and its validation curves."""
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 3.4), gridspec_kw={"width_ratios": [1, 1.4]})
    a0.axis("off")
    boxes = ["(q, q̇) of 6 joints\n12 inputs", "LSTM 12→128", "Linear 128→64\nReLU", "Linear 64→1",
             "Tanh × max_torque_j", "τ̂_j (one net per joint)"]
    for i, txt in enumerate(boxes):
        y = 0.92 - i * 0.17
        a0.text(0.5, y, txt, ha="center", va="center", fontsize=8,
                bbox={"boxstyle": "round", "fc": "#e8f0fe" if i else "#fff3e0"})
        if i:
            a0.annotate("", xy=(0.5, y + 0.06), xytext=(0.5, y + 0.11), arrowprops={"arrowstyle": "->"})
    rows = []
    for robot, jl in logs.items():
        for lg in jl:
            curve = np.array(lg["val_curve"]) if lg["val_curve"] else np.zeros((0, 3))
            if not len(curve):
                continue
            rel = curve[:, 1] / max(curve[0, 1], 1e-12)
            a1.plot(curve[:, 0], rel, ls="-" if robot == "si" else "--",
                    label=f"{ROBOT_LABELS[robot]} j{lg['joint']}")
            rows += [{"robot": robot, "joint": lg["joint"], "epoch": e, "val_rmse": v, "lr": lr}
                     for e, v, lr in curve]
    a1.set_yscale("log")
    a1.set_xlabel("epoch")
    a1.set_ylabel("validation RMSE / first value")
    a1.legend(fontsize=6, ncol=2)
    fig.suptitle(f"Fig. 2 — per-joint LSTM and its training — {source_label(source)}", fontsize=9)
    return save(fig, stem, pd.DataFrame(rows))


def _window(frame: pd.DataFrame, seconds: float = 20.0) -> pd.DataFrame:
    """The 20 s with the largest force activity, for readable time plots."""
    t = frame["t"].to_numpy()
    if t[-1] - t[0] <= seconds:
        return frame
    mag = np.linalg.norm(frame[[f"truth_{a}" for a in AXES]].to_numpy(), axis=1)
    rate = 1.0 / np.median(np.diff(t))
    n = int(seconds * rate)
    c = np.concatenate([[0], np.cumsum(mag)])
    start = int(np.argmax(c[n:] - c[:-n]))
    return frame.iloc[start:start + n]


def fig_filter(frame: pd.DataFrame, meta: dict, stem: Path) -> list[Path]:
    """Fig. 3: Si LSTM estimate before and after the causal SMA, against the F/T sensor."""
    w = _window(frame)
    fig, axes = plt.subplots(3, 1, figsize=(8, 5.5), sharex=True)
    for ax, a in zip(axes, AXES, strict=True):
        ax.plot(w["t"], w[f"truth_{a}"], "k", lw=1.2, label="F/T sensor")
        ax.plot(w["t"], w[f"lstm_{a}"], lw=0.7, alpha=0.7, label="NN")
        ax.plot(w["t"], w[f"lstm_sma_{a}"], lw=1.0, label=f"NN + SMA k={meta['sma_k']}")
        ax.set_ylabel(f"{a} [N]")
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Fig. 3 — causal SMA on the {ROBOT_LABELS[meta['robot']]} NN estimate "
                 f"(+{1e3 * meta['sma_delay_s']:.1f} ms delay) — {source_label(meta.get('source'))}",
                 fontsize=9)
    cols = ["t"] + [f"{p}_{a}" for p in ("truth", "lstm", "lstm_sma") for a in AXES]
    return save(fig, stem, w[cols])


def fig_methods(frame: pd.DataFrame, meta: dict, stem: Path, number: str = "4") -> list[Path]:
    """Fig. 4: every method against the F/T sensor on one robot's contact set."""
    from forceest.report.claims import protocol_column

    w = _window(frame)
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    nn = protocol_column(meta["robot"], "lstm")  # the NN as Table II scores it on this robot
    series = [("measured_only", "measured_only"), ("bias", "bias"), ("vector_search", "vector_search"), (nn, nn)]
    for ax, a in zip(axes, AXES, strict=True):
        ax.plot(w["t"], w[f"truth_{a}"], "k", lw=1.4, label="F/T sensor")
        for label, col in series:
            ax.plot(w["t"], w[f"{col}_{a}"], lw=0.8, label=METHOD_LABELS[label])
        ax.set_ylabel(f"{a} [N] ({meta['frame']} frame)")
    axes[0].legend(fontsize=7, ncol=5)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Fig. {number} — force estimates, {ROBOT_LABELS[meta['robot']]} — "
                 f"{source_label(meta.get('source'))}", fontsize=9)
    cols = ["t"] + [f"{p}_{a}" for p in ("truth", "measured_only", "bias", "vector_search", nn) for a in AXES]
    return save(fig, stem, w[cols])


def fig_transient(recs: dict, results: dict, stem: Path) -> list[Path]:
    """Fig. 5: measured joint-1 effort after a 0.1 N·m torque step at 30 ms (100 Hz)."""
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    rows = []
    source = None
    for ax, (name, rec) in zip(axes, recs.items(), strict=False):
        from forceest.analysis.transient import mean_trial

        f = rec.frame
        source = rec.meta.get("source")
        rel = f["t"] - f.groupby("episode")["t"].transform("first")
        for _, g in f.assign(rel=rel).groupby("episode"):
            ax.plot(g["rel"] * 1e3, g["tau1"], color="tab:blue", lw=0.5, alpha=0.25)
        t, cmd = mean_trial(rec, "tau_cmd1")
        _, meas = mean_trial(rec, "tau1")
        ax.step(t * 1e3, cmd, where="post", color="0.4", label="command")
        ax.plot(t * 1e3, meas, "o-", ms=3, color="tab:blue", label=f"measured, mean of {f.episode.nunique()}")
        r = results[name]
        ax.set_title(f"{ROBOT_LABELS[name]}: hold {r['hold_torque']:.2f} N·m, 95 % in "
                     f"{1e3 * r['t95']:.0f} ms", fontsize=8)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("joint 1 effort [N·m]")
        rows += [{"robot": name, "trial": e, "t": tt, "tau_cmd1": c, "tau1": m}
                 for e, tt, c, m in zip(f["episode"], rel, f["tau_cmd1"], f["tau1"], strict=True)]
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Fig. 5 — torque-step transient at home — {source_label(source)}", fontsize=9)
    return save(fig, stem, pd.DataFrame(rows))


def fig_pid_position(recs: dict, results: dict, stem: Path) -> list[Path]:
    """Fig. 6: effort and position of joint 1 during homing (command at 0.1 s, 100 Hz)."""
    fig, axes = plt.subplots(2, 1, figsize=(7, 4.8), sharex=True)
    rows = []
    source = None
    for name, rec in recs.items():
        f = rec.frame
        source = rec.meta.get("source")
        r = results[name]
        axes[0].plot(f["t"], f["tau1"], "o-", ms=2.5,
                     label=f"{ROBOT_LABELS[name]} (overshoot {r['overshoot']:.2f} N·m, settles "
                           f"{r['settle_time']:.2f} s)")
        axes[1].plot(f["t"], 1e3 * f["q1"], label=ROBOT_LABELS[name])
        rows += [{"robot": name, "t": t, "tau1": a, "q1": b, "qsp1": c}
                 for t, a, b, c in zip(f["t"], f["tau1"], f["q1"], f["qsp1"], strict=True)]
    axes[0].set_ylabel("joint 1 effort [N·m]")
    axes[1].set_ylabel("joint 1 position [mrad]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.suptitle(f"Fig. 6 — PID homing of joint 1 (command at 0.1 s) — {source_label(source)}", fontsize=9)
    return save(fig, stem, pd.DataFrame(rows))


def fig_pid_structure(gains: pd.DataFrame, ablation: dict, stem: Path) -> list[Path]:
    """Fig. 7: the joint servo loop both arms share, and the Si ablations' force-noise floor."""
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 3.2), gridspec_kw={"width_ratios": [1.3, 1]})
    a0.axis("off")
    blocks = [(0.05, "q_sp"), (0.25, "Σ → PID\nKp, Ki, Kd"), (0.47, "current loop\n(linear | PWM)"),
              (0.7, "arm\n+ friction"), (0.92, "encoder\n+ q̇ est.")]
    for x, txt in blocks:
        a0.text(x, 0.6, txt, ha="center", va="center", fontsize=7, bbox={"boxstyle": "round", "fc": "#eef"})
    for (x0, _), (x1, _) in zip(blocks[:-1], blocks[1:], strict=True):
        a0.annotate("", xy=(x1 - 0.08, 0.6), xytext=(x0 + 0.08, 0.6), arrowprops={"arrowstyle": "->"})
    a0.annotate("", xy=(0.25, 0.45), xytext=(0.92, 0.45),
                arrowprops={"arrowstyle": "->", "connectionstyle": "bar,fraction=-0.15"})
    a0.text(0.58, 0.3, "feedback: measured position q (−)", ha="center", fontsize=7)
    a0.text(0.47, 0.12, "recorded effort τ = current loop output (+ PWM ripple, sense noise)", ha="center", fontsize=7)
    lines = [f"j{int(r.joint)}: P {r['P classic']:g} / {r['P si']:g}, D {r['D classic']:g} / {r['D si']:g}"
             for _, r in gains.head(3).iterrows()]
    a0.text(0.02, 0.98, "Classic / Si gains:\n" + "\n".join(lines), fontsize=6.5, va="top")
    labels = {"si": "Si as recorded", "si_no_ripple": "Si, PWM ripple off", "si_gravity_ff": "Si, gravity feed-fwd",
              "si_classic_gains": "Si, Classic gains", "si_all": "Si, all three", "classic": "Classic"}
    names = list(ablation)
    vals = np.array([ablation[n]["force_noise"] for n in names])
    lo = np.array([ablation[n].get("ci_low", v) for n, v in zip(names, vals, strict=True)])
    hi = np.array([ablation[n].get("ci_high", v) for n, v in zip(names, vals, strict=True)])
    a1.barh([labels.get(n, n) for n in names], vals, xerr=np.vstack([vals - lo, hi - vals]).clip(0), capsize=2,
            color=["tab:red" if n.startswith("si") else "tab:blue" for n in names])
    a1.invert_yaxis()
    a1.set_xlabel("force-noise floor [N RMS] (95 % bootstrap interval)")
    fig.suptitle("Fig. 7 — PID structure (both arms) and what drives the Si's noise — "
                 f"{source_label('sim')}", fontsize=9)
    data = pd.DataFrame([{"variant": n, "force_noise": ablation[n]["force_noise"],
                          "ci_low": ablation[n].get("ci_low"), "ci_high": ablation[n].get("ci_high"),
                          **{f"torque_noise_j{j + 1}": v for j, v in enumerate(ablation[n]["torque_noise"])}}
                         for n in names])
    return save(fig, stem, data)
