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

from forceest.base import io  # noqa: E402
from forceest.base.names import MIXED, SIM, source_label  # noqa: E402
from forceest.core.metrics import AXES  # noqa: E402

plt.rcParams.update({"svg.hashsalt": "forceest", "figure.dpi": 110, "font.size": 9,
                     "axes.grid": True, "grid.alpha": 0.3})
METHOD_LABELS = {"measured_only": "measured only", "bias": "bias comp.", "vector_search": "vector search",
                 "lstm": "NN (LSTM)", "lstm_sma": "NN + SMA"}
class _ArmLabels(dict):
    """Arm kind → its label; a unit of a kind (``si_b``) reads as the kind's label and the unit's (``dVRK-Si b``)."""

    def __missing__(self, robot: str) -> str:
        head, _, unit = str(robot).partition("_")
        return f"{self[head]} {unit}" if unit and head in self else str(robot)


ROBOT_LABELS = _ArmLabels({"classic": "dVRK Classic", "si": "dVRK-Si"})


def source_words(source: str | None) -> str:  # a figure title's words for a source or a source_label
    return {SIM: "SIMULATED data (forceest PSM simulator)", MIXED: "MIXED simulated and real data"}.get(
        source, "REAL recordings")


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


#: why a figure scored against the F/T sensor is not made on a lab's contact run without one
NO_SENSOR = ("the contact recording has no F/T sensor columns (Fx..Tz), and this figure plots the methods against "
             "the sensor; the reference-run and known-load tables stand in for it")


def not_made(stem: Path, title: str, why: str = NO_SENSOR) -> list[Path]:
    """A figure this build could not make: the image says so and why; its CSV holds the one line ``why``."""
    fig, ax = plt.subplots(figsize=(7, 1.6))
    ax.axis("off")
    ax.text(0.5, 0.62, f"{title}: not made in this build", ha="center", va="center", fontsize=11, weight="bold")
    ax.text(0.5, 0.25, why, ha="center", va="center", fontsize=8, wrap=True)
    return save(fig, stem, pd.DataFrame({"why": [why]}))


def fig_setup(robots: dict, contact_q: dict, anchors: dict, source: str, stem: Path) -> list[Path]:
    """Fig. 1: each arm at the contact pose, the shaft on the F/T sensor, gravity; two views per arm."""
    import pinocchio as pin
    from matplotlib.ticker import MaxNLocator

    rows = []
    fig, axes = plt.subplots(len(robots), 2, figsize=(8, 3.6 * len(robots)), squeeze=False, sharex=True,
                             sharey=True)
    for i, (name, robot) in enumerate(robots.items()):
        q = np.asarray(contact_q[name])
        pin.framesForwardKinematics(robot.model, robot.data, q)
        pts = [np.zeros(3)] + [robot.data.oMi[j].translation.copy() for j in range(1, 7)]
        pts.append(robot.data.oMf[robot.tool_frame].translation.copy())
        pts = np.array(pts)
        for k, p in enumerate(pts):
            rows.append({"robot": name, "point": "RCM" if k == 0 else ("tip" if k == 7 else f"joint{k}"),
                         "x": p[0], "y": p[1], "z": p[2]})
        g = robot.model.gravity.linear
        for ax, (a, b), lab in zip(axes[i], ((0, 2), (1, 2)), ("xz", "yz"), strict=True):
            ax.plot(pts[:, a], pts[:, b], "o-", color="C0" if name == "classic" else "C3", ms=3)
            ax.plot(pts[0, a], pts[0, b], "k+", ms=10)
            ax.annotate("RCM", (pts[0, a], pts[0, b]), fontsize=7, xytext=(4, 4), textcoords="offset points")
            if name in anchors:
                anc = np.asarray(anchors[name])
                ax.plot(anc[a], anc[b], "s", ms=9, mfc="none", color="k")
                ax.annotate("shaft on the F/T sensor", (anc[a], anc[b]), fontsize=7, xytext=(6, -12),
                            textcoords="offset points")
            gv = np.array([g[a], g[b]]) / (np.linalg.norm([g[a], g[b]]) or 1.0)
            ax.annotate("", xy=(0.9 + 0.12 * gv[0], 0.86 + 0.12 * gv[1]), xytext=(0.9, 0.86),
                        xycoords="axes fraction", arrowprops={"arrowstyle": "->", "color": "tab:red"})
            ax.text(0.93, 0.9, "g", color="tab:red", fontsize=10, transform=ax.transAxes)  # a corner, off the arm
            ax.set_aspect("equal", adjustable="box")
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(5))
            ax.set_xlabel(f"{lab[0]} [m]")
            ax.set_ylabel(f"{lab[1]} [m]")
            ax.set_title(f"{ROBOT_LABELS[name]}, {lab[0]}–{lab[1]} view (PSM base frame)", fontsize=8)
    lim = 1.25 * max(float(np.abs(pd.DataFrame(rows)[list("xyz")]).to_numpy().max()), 0.06)
    axes[0, 0].set_xlim(-lim, lim)  # shared by every panel: the arms compare at one scale
    axes[0, 0].set_ylim(-lim, lim)
    fig.suptitle(f"Set-up: each PSM at its contact pose — {source_words(source)}", fontsize=9)
    fig.tight_layout()
    return save(fig, stem, pd.DataFrame(rows))


def fig_lstm(logs: dict, source: str, stem: Path, hp: dict | None = None) -> list[Path]:
    """Fig. 2: the per-joint LSTM (sizes from its hyper-parameters) and its validation curves
    (each normalised by its first value)."""
    hidden, head = (hp or {}).get("hidden", 128), (hp or {}).get("head", 64)
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 3.4), gridspec_kw={"width_ratios": [1, 1.4]})
    a0.axis("off")
    boxes = ["(q, q̇) of 6 joints\n12 inputs", f"LSTM 12→{hidden}", f"Linear {hidden}→{head}\nReLU",
             f"Linear {head}→1", "Tanh × max_torque_j", "τ̂_j (one net per joint)"]
    for i, txt in enumerate(boxes):
        y = 0.92 - i * 0.17
        a0.text(0.5, y, txt, ha="center", va="center", fontsize=9.5,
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
            rows += [{"robot": robot, "joint": lg["joint"], "epoch": int(e), "val_rmse_over_first": r}
                     for e, r in zip(curve[:, 0], rel, strict=True)]
    a1.set_yscale("log")
    a1.set_xlabel("epoch")
    a1.set_ylabel("validation RMSE / its first value")
    a1.legend(fontsize=8, ncol=1, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(f"The per-joint LSTM and its training — {source_words(source)}", fontsize=9)
    return save(fig, stem, pd.DataFrame(rows))


def _window(frame: pd.DataFrame, seconds: float = 20.0) -> pd.DataFrame:
    """The ``seconds`` with the largest force activity, for readable time plots."""
    t = frame["t"].to_numpy()
    if t[-1] - t[0] <= seconds:
        return frame
    mag = np.linalg.norm(frame[[f"truth_{a}" for a in AXES]].to_numpy(), axis=1)
    rate = 1.0 / np.median(np.diff(t))
    n = int(seconds * rate)
    c = np.concatenate([[0], np.cumsum(mag)])
    start = int(np.argmax(c[n:] - c[:-n]))
    return frame.iloc[start:start + n]


def _zoom(w: pd.DataFrame, seconds: float = 2.0) -> pd.DataFrame:
    """The ``seconds`` of ``w`` where the sensor force changes fastest (where the SMA's lag shows)."""
    t = w["t"].to_numpy()
    rate = 1.0 / np.median(np.diff(t))
    n = min(len(w), int(seconds * rate))
    change = np.abs(np.diff(w[[f"truth_{a}" for a in AXES]].to_numpy(), axis=0)).sum(axis=1)
    c = np.concatenate([[0], np.cumsum(change)])
    start = int(np.argmax(c[n - 1:] - c[:len(c) - n + 1])) if len(c) > n else 0
    return w.iloc[start:start + n]


def fig_filter(frame: pd.DataFrame, meta: dict, stem: Path) -> list[Path]:
    """Fig. 3: the NN estimate before and after the causal SMA, against the F/T sensor, with a zoom."""
    w = _window(frame)
    z = _zoom(w)
    fig, axes = plt.subplots(3, 2, figsize=(9, 6), sharex="col", gridspec_kw={"width_ratios": [2, 1]})
    for row, a in zip(axes, AXES, strict=True):
        for ax, part in zip(row, (w, z), strict=True):
            ax.plot(part["t"], part[f"truth_{a}"], "k", lw=1.4, label="F/T sensor")
            ax.plot(part["t"], part[f"lstm_{a}"], color="C0", lw=0.7, alpha=0.8, label="NN")
            ax.plot(part["t"], part[f"lstm_sma_{a}"], color="C3", lw=1.1, label=f"NN + SMA (k = {meta['sma_k']})")
        row[0].axvspan(z["t"].iloc[0], z["t"].iloc[-1], color="0.85", zorder=0)
        row[0].set_ylabel(f"{a} [N]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, bbox_to_anchor=(0.5, 0.965), frameon=False)
    axes[0, 0].set_title("20 s of the most force (grey: the zoom)", fontsize=8)
    axes[0, 1].set_title("zoom: 2 s of the fastest force change", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.suptitle(f"Causal SMA on the {ROBOT_LABELS[meta['robot']]} NN estimate "
                 f"(+{1e3 * meta['sma_delay_s']:.1f} ms delay) — {source_words(meta.get('source'))}",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    cols = ["t"] + [f"{p}_{a}" for p in ("truth", "lstm", "lstm_sma") for a in AXES]
    # the CSV names the F/T sensor's columns for what they are (the recordings' schema still says truth_)
    data = w[cols].rename(columns=lambda c: c.replace("truth_", "sensor_"))
    return save(fig, stem, data.assign(in_zoom=w.index.isin(z.index)))


def _log_axis(ax) -> None:
    from matplotlib.ticker import LogLocator, ScalarFormatter

    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(plt.NullFormatter())


def fig_methods(frames: dict, stem: Path) -> list[Path]:
    """Fig. 4: on each arm, the F/T sensor's force (top), each method's error on each axis against it (one panel
    per axis: on the Classic the estimates lie within a newton of a ±40 N force, so the force traces alone cannot
    tell the methods apart), and each method's error norm (bottom); each method as Table II scores it
    (``paper.protocol_column``)."""
    from forceest.base.paper import protocol_column

    robots = list(frames)
    fig, axes = plt.subplots(5, len(robots), figsize=(3.7 * len(robots), 9.6), squeeze=False, sharex="col",
                             gridspec_kw={"height_ratios": [1.1, 1, 1, 1, 1.1]})
    data = []
    source = source_label(frames[r][1].get("source") for r in robots)
    for c, robot in enumerate(robots):
        frame, meta = frames[robot]
        w = _window(frame)
        # each method as Table II scores it on this robot (on the Si: vector search and the NN after the SMA)
        series = [(m, protocol_column(robot, m)) for m in ("measured_only", "bias", "vector_search", "lstm")]
        col = {"t": w["t"].to_numpy()}
        truth = w[[f"truth_{a}" for a in AXES]].to_numpy()
        for j, a in enumerate(AXES):
            axes[0, c].plot(w["t"], w[f"truth_{a}"], color=("k", "0.45", "0.7")[j], lw=1.0, label=f"{a}")
            col[f"sensor_{a}"] = w[f"truth_{a}"].to_numpy()
        axes[0, c].set_ylabel(f"F/T sensor [N]\n({meta['frame']} frame)")
        for r, a in enumerate(AXES, start=1):
            ax = axes[r, c]
            for i, (label, name) in enumerate(series):
                ax.plot(w["t"], w[f"{name}_{a}"] - w[f"truth_{a}"], color=f"C{i}", lw=0.7, label=METHOD_LABELS[label])
                col[f"{name}_{a}"] = w[f"{name}_{a}"].to_numpy()
            ax.axhline(0, color="k", lw=0.6)
            ax.set_ylabel(f"{a} error [N]\n(estimate − sensor)")
        ax = axes[4, c]
        rate = 1.0 / np.median(np.diff(w["t"].to_numpy()))
        k = max(1, int(round(0.5 * rate)))
        for i, (label, name) in enumerate(series):
            err = np.linalg.norm(w[[f"{name}_{a}" for a in AXES]].to_numpy() - truth, axis=1)
            smooth = pd.Series(err).rolling(k, min_periods=1).mean().to_numpy()
            ax.plot(w["t"], smooth, color=f"C{i}", lw=1.0, label=METHOD_LABELS[label])
            col[f"{name}_error_norm_0.5s"] = smooth
        _log_axis(ax)
        ax.set_ylabel("$\\|\\hat F - F_\\mathrm{sensor}\\|$ [N]\n(0.5 s causal mean)")
        ax.set_xlabel("time [s]")
        axes[0, c].set_title(f"{ROBOT_LABELS[robot]} (its own 20 s of most force)", fontsize=9)
        data.append(pd.DataFrame(col).assign(robot=robot))
    # one legend for the whole figure, above the panels: the sensor's three axes and the four methods
    handles = axes[0, 0].get_lines()[:3] + axes[1, 0].get_lines()[:len(series)]
    fig.legend(handles, [f"sensor {a}" for a in AXES] + [h.get_label() for h in handles[3:]], loc="upper center",
               ncol=4, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.97))
    fig.suptitle(f"Force estimates on the contact set (20 s of the most force) — {source_words(source)}", fontsize=9,
                 y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.925))
    out = pd.concat(data, ignore_index=True)
    return save(fig, stem, out[["robot"] + [c for c in out.columns if c != "robot"]])


def fig_transient(recs: dict, results: dict, stem: Path) -> list[Path]:
    """Fig. 5: measured joint-1 effort after a 0.1 N·m torque step at 30 ms (100 Hz)."""
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    rows = []
    source = None
    for ax in axes[len(recs):]:  # a build of one arm kind: no second panel
        ax.set_visible(False)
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
        hold = r["hold_torque"] if abs(r["hold_torque"]) >= 0.005 else 0.0
        ax.set_title(f"{ROBOT_LABELS[name]}: hold {hold:.2f} N·m, 95 % in "
                     f"{1e3 * r['t95']:.0f} ms", fontsize=8)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("joint 1 effort [N·m]")
        rows += [{"robot": name, "trial": e, "t": round(float(tt), 9), "tau_cmd1": c, "tau1": m}
                 for e, tt, c, m in zip(f["episode"], rel, f["tau_cmd1"], f["tau1"], strict=True)]
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Torque-step transient at home — {source_words(source)}", fontsize=9)
    fig.tight_layout()  # the right panel's label clear of the left panel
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
                     label=f"{ROBOT_LABELS[name]}: overshoot {r['overshoot']:.2f} N·m, excursion "
                           f"{r['excursion']:.2f} N·m, effort settles in {r['settle_time']:.2f} s")
        axes[1].plot(f["t"], 1e3 * f["q1"], label=ROBOT_LABELS[name])
        if name == next(iter(recs)):  # the same command for both arms: drawn once, as the step it is
            axes[1].step(f["t"], 1e3 * f["qsp1"], where="post", ls=":", color="0.3", label="set-point")
        rows += [{"robot": name, "t": round(float(t), 9), "tau1": a, "q1_mrad": 1e3 * b, "qsp1_mrad": 1e3 * c}
                 for t, a, b, c in zip(f["t"], f["tau1"], f["q1"], f["qsp1"], strict=True)]
    axes[0].set_ylabel("joint 1 effort [N·m]")
    axes[1].set_ylabel("joint 1 position [mrad]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.suptitle(f"PID homing of joint 1 (command at 0.1 s) — {source_words(source)}", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return save(fig, stem, pd.DataFrame(rows))


def _block(ax, x, y, text, w=0.15, h=0.16, fc="#eef"):
    from matplotlib.patches import FancyBboxPatch

    ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.01", fc=fc, ec="0.3", lw=0.8))
    ax.text(x, y, text, ha="center", va="center", fontsize=9)


def _arrow(ax, xy_from, xy_to, text=None, offset=(0, 0.03)):
    ax.annotate("", xy=xy_to, xytext=xy_from, arrowprops={"arrowstyle": "->", "lw": 0.9})
    if text:
        ax.text((xy_from[0] + xy_to[0]) / 2 + offset[0], (xy_from[1] + xy_to[1]) / 2 + offset[1], text,
                ha="center", fontsize=9)


def fig_pid_structure(gains: pd.DataFrame, ablation: dict, stem: Path) -> list[Path]:
    """Fig. 7: the joint servo loop both arms share (position feedback through a summing junction,
    the recorded effort tapped after the current loop), and the Si ablations' force-noise floor."""
    from matplotlib.patches import Circle

    fig, (a0, a1) = plt.subplots(2, 1, figsize=(9.5, 8.2), gridspec_kw={"height_ratios": [1.2, 1]})
    a0.set_xlim(0, 1)
    a0.set_ylim(0, 1)
    a0.axis("off")
    y = 0.62
    a0.text(0.03, y, "$q_{sp}$", ha="center", va="center", fontsize=12)
    a0.add_patch(Circle((0.12, y), 0.03, fc="white", ec="0.2", lw=0.9))
    a0.text(0.12, y, "Σ", ha="center", va="center", fontsize=11)
    a0.text(0.09, y + 0.05, "+", fontsize=11)
    a0.text(0.13, y - 0.09, "−", fontsize=11)
    _arrow(a0, (0.055, y), (0.09, y))
    blocks = [(0.27, "PID\n$K_p, K_i, K_d$"), (0.47, "current loop\n(linear | PWM)"),
              (0.67, "arm dynamics\n+ friction"), (0.87, "encoder\n+ $\\dot q$ estimate")]
    for x, txt in blocks:
        _block(a0, x, y, txt)
    _arrow(a0, (0.15, y), (0.195, y), "e")
    _arrow(a0, (0.345, y), (0.395, y), "$\\tau_{cmd}$", offset=(0, 0.1))
    _arrow(a0, (0.545, y), (0.595, y), "$\\tau$", offset=(0.012, 0.1))
    _arrow(a0, (0.745, y), (0.795, y), "q")
    # position feedback: encoder → back under the blocks → the junction's minus input
    a0.plot([0.95, 0.97, 0.97, 0.12], [y, y, 0.36, 0.36], color="0.2", lw=0.9)
    _arrow(a0, (0.12, 0.36), (0.12, y - 0.03))
    a0.text(0.55, 0.39, "feedback: measured position q (and $\\dot q$ for D)", ha="center", fontsize=9)
    # the logged effort is a tap, not a feedback path
    a0.plot([0.57, 0.57], [y, 0.2], color="tab:red", lw=0.9, ls="--")
    _block(a0, 0.57, 0.14, "recorded effort τ\n(+ ripple, sense noise)", w=0.24, h=0.13, fc="#fde8e8")
    lines = [f"joint {int(r.joint)}: P {r['P Classic']:g} / {r['P Si']:g}, D {r['D Classic']:g} / {r['D Si']:g}, "
             f"I {r['I Classic']:g} / {r['I Si']:g}" for _, r in gains.head(3).iterrows()]
    a0.text(0.0, 0.99, "PID gains, Classic / Si (P, D: the paper's Table III; I: calibrated):\n" + "\n".join(lines),
            fontsize=9, va="top")
    labels = {"si": "Si as recorded", "si_no_ripple": "Si, PWM ripple off", "si_gravity_ff": "Si, gravity feed-forward",
              "si_classic_gains": "Si, Classic gains", "si_all": "Si, all three changes", "classic": "Classic"}
    names = list(ablation)
    vals = np.array([ablation[n]["force_noise"] for n in names])
    lo = np.array([ablation[n].get("ci_low", v) for n, v in zip(names, vals, strict=True)])
    hi = np.array([ablation[n].get("ci_high", v) for n, v in zip(names, vals, strict=True)])
    a1.barh([labels.get(n, n.replace("_", " ")) for n in names], vals, xerr=np.vstack([vals - lo, hi - vals]).clip(0),
            capsize=2, color=["tab:red" if n.startswith("si") else "tab:blue" for n in names])
    a1.invert_yaxis()
    a1.set_xlabel("force-noise floor [N RMS] (95 % bootstrap interval)")
    a1.tick_params(axis="y", labelsize=9)
    fig.suptitle("The servo loop both arms share, and what drives the Si's noise — "
                 f"{source_words(SIM)}", fontsize=10)
    fig.tight_layout()
    data = pd.DataFrame([{"variant": n, "label": labels.get(n, n), "force_noise": ablation[n]["force_noise"],
                          "ci_low": ablation[n].get("ci_low"), "ci_high": ablation[n].get("ci_high")}
                         for n in names])
    return save(fig, stem, data)


def fig_calibration(trace: pd.DataFrame, stem: Path) -> list[Path]:
    """The calibration's trace: the objective of every CMA-ES trial and the best so far (SIMULATED)."""
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    ax.semilogy(trace["trial"], trace["objective"], "o", ms=3, color="0.55", label="trial")
    ax.semilogy(trace["trial"], trace["best_so_far"], "-", color="tab:blue", label="best so far")
    ax.axhline(1.0, color="tab:green", ls="--", lw=0.8, label="every target at its tolerance")
    ax.set_xlabel("trial (trial 0: the world before calibration)")
    ax.set_ylabel("objective (mean z² over target groups)")
    ax.set_title("Calibration of the simulated world on the calibration targets — SIMULATED data", fontsize=8)
    ax.legend(fontsize=7)
    return save(fig, stem, trace)
