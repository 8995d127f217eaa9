"""The chapter on the simulated world: its physics beyond the rigid body, the pre-registered split of the
paper's numbers, and the calibration (its parameters, its trace, its targets re-measured on fresh seeds).
Every value is read from ``forceest.base.world``, ``forceest.base.paper`` and the calibration stage's tables."""

from __future__ import annotations

import pandas as pd

from forceest.book.results import Chapter
from forceest.report.fmt import SIM_LABEL, _md, _short, words

#: Why a group of calibration targets may stay out of reach, written after the calibration ran (an explanation,
#: never a change of a target or its tolerance). The chapter prints the entry of every group it reports missed —
#: only while the committed record is the calibration they were written for (:data:`WHY_FOR`, its inputs hash):
#: a new calibration shows its misses unexplained until someone has read its results and written them again.
WHY_FOR = "800a311925619880"
#: Read from ``python benchmarks/calibration_tradeoffs.py`` (each target's range over the study's 220 trials and the
#: parameters it moves with); "never" below means no trial of the study reached it on the calibration seeds.
WHY = {
    "bias vectors (authors' code)": "each bias joint follows one mass parameter (correlation ≥ 0.97 over the "
    "trials) that other targets pull the other way: the Si's yaw bias and its pitch COM, which the Si's Table II "
    "measured-only cells and free-space ranges also follow; its insertion bias and the insertion mass, whose "
    "free-space range wants more mass where the bias wants less; the Classic's pitch bias and its counter-mass, "
    "which the Classic's measured-only Fx and Fy cells (never above 1.2 and 3.0 N, paper 3.1 and 3.9) want larger",
    "Si free-space torque ranges": "the ranges were seen during the dVRK's identification runs, excitation "
    "trajectories faster and wider than teleoperation, while our operator is declared and never fitted; the yaw's "
    "range and the pitch's both follow the pitch COM, and no trial put the yaw below 11 N·m (target 7.9) or the "
    "pitch above 14.6 N·m (target 23.6): one COM cannot give both, and the insertion's range trades against its "
    "bias (above)",
    "Classic effort noise": "the yaw's and pitch's noise follow the sensing-noise scale (correlation 0.91), which "
    "ended at 7.3 of its bound 8 and is shared with the Si, whose 0.1 N·m torque rise it slows (correlation 0.98); "
    "no trial went above 0.011 N·m (target 0.015 and 0.0135): the real runs behind the target are excitation "
    "trajectories that never rest, while a third of our free space is at rest, where the PID adds no noise",
    "claims 5–6": "the Si's homing settles in 0.03–0.17 s over every trial (paper ~0.2 s), following the pitch COM "
    "that the bias and Table II cells hold; the Si's 0.1 N·m torque rise follows the sensing-noise scale "
    "(correlation 0.98), which the Classic's effort noise asks to be large: the 95 % crossing of the step's 100 Hz "
    "trial mean then moves between seeds by one to three samples (10–14 ms on the calibration seeds, 25 ms on these "
    "fresh ones; claim 5a reads the same statistic on the run's seeds)",
    "Table II range column": "each arm's force range follows its stroke depths (Classic sides 0.93, Si top 0.90), "
    "and it varies widely between seeds (the 95 % intervals); on the Si the side depth also raises "
    "the bias error along z, which no trial brought below 9.1 N (paper 3.0), so the side ranges stay short",
    "Table II measured_only column": "on the Classic no trial's measured-only error reached the paper's along x and "
    "y (at most 1.2 and 3.0 N against 3.1 and 3.9): the error the real arm shows in contact is larger than any "
    "gravity residual of the counter-mass range; on the Si the three axes follow the pitch COM together "
    "(correlation ≥ 0.86), so z comes out high where y comes out low",
    "Table II bias column": "on the Classic no trial reached the paper's bias errors (at most 0.73 / 1.01 / 0.83 N "
    "against 1.42 / 1.57 / 1.52): whatever makes the real arm's error after a constant bias is missing from the "
    "world (the identification's constant friction offsets are a candidate); on the Si the error along z is the "
    "pitch's and insertion's gravity at the contact pose, which one bias vector removes only where it was measured",
}


class WorldChapter(Chapter):
    """The simulated world: its parameters, the calibration and the split of the paper's numbers."""

    @staticmethod
    def split_md() -> str:
        """Every calibration target of the pre-registered split, with its tolerance and source."""
        from forceest.base import paper

        rows = [{"target": f"`{k}`", "target value": t.value, "reached within": "×/÷ 1.2 (log ratio)" if t.kind == "log"
                 else f"±max(20 %, {t.floor:g})", "source": t.source}
                for k, t in paper.CALIBRATION_TARGETS.items()]
        return _md(pd.DataFrame(rows), floatfmt=".4g")

    @staticmethod
    def split_count() -> int:
        from forceest.base import paper

        return len(paper.CALIBRATION_TARGETS)

    @staticmethod
    def out_of_sample_md() -> str:
        from forceest.base import paper

        return "\n".join(f"- {words(x)}" for x in paper.OUT_OF_SAMPLE)

    def world_md(self) -> str:
        """The run's world: every switch and number with its physical range and provenance."""
        from forceest.base import world
        from forceest.base.config import field_docs

        rows = []
        for section in ("teleop", "friction", "drive", "mass"):
            obj = getattr(self.r.params.world, section)
            for key, _default, doc in field_docs(type(obj)):
                lo, hi, src = world.RANGES.get(f"{section}.{key}", (None, None, "switch"))
                rng = "on / off" if lo is None else f"[{lo:g}, {hi:g}]"
                rows.append({"key": f"world.{section}.{key}", "value": _short(getattr(obj, key)), "range": rng,
                             "provenance": src, "meaning": doc.replace("(calibrated)", "").strip()})
        for r in ("classic", "si"):
            rows.append({"key": f"world.contact.{r}", "value": _short(getattr(self.r.params.world.contact, r)),
                         "range": f"[{world.DEPTH_RANGE[0]:g}, {world.DEPTH_RANGE[1]:g}] m each",
                         "provenance": "calibrated",
                         "meaning": "operator stroke depth in contact (sides, top) [m]"})
        for key in ("backlash", "backlash_rad"):
            lo, hi, src = world.RANGES.get(key, (None, None, "switch"))
            rows.append({"key": f"world.{key}", "value": _short(getattr(self.r.params.world, key)),
                         "range": "on / off" if lo is None else f"[{lo:g}, {hi:g}]", "provenance": src,
                         "meaning": "cable play between the wrist's motor encoders and joints 4–6"})
        return _md(pd.DataFrame(rows))

    def calibration_md(self) -> str:
        df = self.r.tab("calibration")
        return _md(df[["parameter", "low", "high", "before", "after", "log_scale"]], floatfmt=".4g")

    def calibration_targets_md(self) -> str:
        """The re-measured targets; the tolerance as the objective uses it (±20 % for positive targets, compared
        as a log ratio; ± an absolute value for signed ones)."""
        df = self.r.tab("calibration_targets")
        df["95 % CI (seeds)"] = [f"[{lo:.4g}, {hi:.4g}]" for lo, hi in zip(df["ci_low"], df["ci_high"], strict=True)]
        df["reached"] = df["reached"].map({True: "yes", False: "**no**"})
        df["within"] = [f"±{t:.3g}" if k == "signed" else "×/÷ 1.2" for k, t in zip(df["kind"], df["tolerance"],
                                                                                      strict=True)]
        df = df.rename(columns={"paper": "target value"})
        return _md(df[["target", "target value", "ours", "95 % CI (seeds)", "within", "reached"]], floatfmt=".4g")

    def calibration_count(self) -> str:
        """'N of M' calibration targets reached on the fresh seeds (the table's ``reached`` column)."""
        df = self.r.tab("calibration_targets")
        return f"{int(df['reached'].sum())} of {len(df)}"

    def calibration_missed(self) -> str:
        """The targets not reached, by group, each group with why it may stay out of reach (:data:`WHY`)."""
        df = self.r.tab("calibration_targets")
        missed = df[~df["reached"].astype(bool)]
        if missed.empty:
            return "none."
        current = self.world_record().get("inputs_hash") == WHY_FOR
        lines = []
        for g, grp in missed.groupby("group", sort=False):
            why = (WHY.get(g) if current else None) or ("no explanation recorded" if current else
                                                        "not yet explained for this calibration")
            lines.append(f"- **{words(g)}**: {', '.join(f'`{t}`' for t in grp['target'])} — {why}.")
        return "\n" + "\n".join(lines)

    def loop_vs_run_md(self) -> str:
        """The calibration loop's short runs against the main run's full-size ones, for the targets both measure
        (Table II's measured-only, bias and range cells; the bias vectors): side by side, no verdict."""
        targets = self.r.tab("calibration_targets").set_index("target")
        t2 = self.r.tab("table2_benchmark").set_index("row")
        rows = []
        for name, r in targets.iterrows():
            main = None
            if name.startswith("table2_"):
                col, robot, axis = name[len("table2_"):].rsplit("_", 2)
                row = f"{axis} {'Cls' if robot == 'classic' else 'Si'}"
                main = float(t2.loc[row, col]) if row in t2.index else None
            elif name.startswith("bias_"):
                _, robot, joint = name.split("_")
                if robot in self.r.params.robots:
                    main = float(self.r.model_config(robot, "bias")["bias"][int(joint[1:]) - 1])
            if main is not None:
                rows.append({"target": f"`{name}`", "target value": r["paper"], "loop (fresh seeds)": r["ours"],
                             "main run": main})
        return _md(pd.DataFrame(rows), floatfmt=".4g")

    @staticmethod
    def calibration_figure() -> str:
        return ("```{figure} figures/fig_calibration.svg\n:name: fig_calibration\n:width: 90%\n"
                ":alt: fig_calibration\n\n**Calibration trace** (ours; the paper has no counterpart). "
                f"**{SIM_LABEL} data.** The calibration's trace: the objective of every trial (trial 0 is the world "
                "before calibration) and the best so far. Data: `results/calibration/fig_calibration.csv`.\n```\n")

    def effort_bands_md(self) -> str:
        """The held-out free-space effort's RMS per band and joint (the diagnostics stage's ``effort_bands.csv``)."""
        df = self.r.tab("effort_bands")
        df = df[df["joint"] <= 3].rename(columns=lambda c: c.removeprefix("rms_").replace("_hz", " Hz").replace(
            "_", "–"))
        return _md(df, floatfmt=".3g")

    def search_md(self) -> str:
        """How far the search went, from the record's trace: CMA-ES generations (its population for this many
        parameters, cmaes' default 4 + ⌊3 ln n⌋), the best objective per generation, and whether the last
        generations still improved it."""
        import math

        rec = self.world_record()
        trace = [v for _, v in rec.get("trace", [])]
        n = len(rec.get("space", {}))
        if not trace or not n:
            return "no calibration recorded"
        pop = 4 + math.floor(3 * math.log(n))
        bests, best = [], math.inf
        for g in range(0, len(trace), pop):
            best = min(best, *trace[g:g + pop])
            bests.append(best)
        gain = 1 - bests[-1] / bests[-3] if len(bests) >= 3 else math.nan
        still = ("still improving: its last two generations lowered the best by "
                 f"{100 * gain:.0f} %" if gain > 0.01 else "levelled off: its last two generations lowered the best "
                 f"by {100 * max(gain, 0.0):.1f} %") if math.isfinite(gain) else "too short to tell"
        per = ", ".join(f"{b:.3g}" for b in bests)
        return (f"{len(bests)} CMA-ES generations of {pop} trials for {n} parameters; the best objective after each: "
                f"{per} — {still}")

    def world_record(self) -> dict:
        """The committed calibration record, read once per book (the chapter asks for it seven times)."""
        if not hasattr(self, "_world_record"):
            from forceest.base import world

            self._world_record = world.calibration_record() or {}
        return self._world_record

    def world_switches(self) -> str:
        w = self.r.params.world
        flags = {"teleop.rest": w.teleop.rest, "teleop.contact_hold": w.teleop.contact_hold,
                 "friction.lugre": w.friction.lugre, "friction.position": w.friction.position,
                 "friction.drift": w.friction.drift, "drive.noise_in_loop": w.drive.noise_in_loop,
                 "drive.adc_locked": w.drive.adc_locked, "backlash": w.backlash}
        return ", ".join(f"`world.{k}: {str(v).lower()}`" for k, v in flags.items())

