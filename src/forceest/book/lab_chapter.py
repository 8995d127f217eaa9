"""What the book shows for a lab's contact run without an F/T sensor: which outputs were not made and why, and
the tables that stand in for Table II (each method against the reference run and against the known load)."""

from __future__ import annotations

import pandas as pd

from forceest.base.text import md_code
from forceest.book.boxes import Boxes
from forceest.book.results import Chapter, Results
from forceest.report.fmt import _md, words

#: the outputs that score against the F/T sensor, as the book names them
NEEDS_SENSOR = ("Table I and Fig. 3 (the filter's effect on the NN)", "Table II and Fig. 4 (the benchmark)",
                "the extended Table II (every method, the bootstrap intervals)", "claims 1–4 (the RMSE claims)",
                "the filter study (Fig. 9)")
#: stand-in table → (its caption, what it scores against)
STAND_IN_CAPTIONS = {
    "reference_run": "RMSE [N] of every method against the reference: the loaded run's measured-only force minus "
                     "the unloaded run's, the two aligned in q (over their overlap)",
    "known_load": "RMSE [N] of every method against the known load (data.known_force), in the estimates' frame "
                  "(the next table's frame column)",
    "stand_ins": "how the stand-ins were made: the runs' alignment, the reference's mean force beside the load [N]",
}


class LabChapter(Chapter):
    """A lab's own recordings: their files, the stand-ins for a missing sensor, the units recorded."""

    def __init__(self, r: Results, boxes: Boxes):
        super().__init__(r)
        self.boxes = boxes

    def contact_files(self) -> str:
        return "; ".join(md_code(f) for r in self.r.params.robots for f in self.r.files.get((r, "contact"), [])) or "—"

    def no_sensor_md(self) -> str:
        """Why the sensor's outputs are absent from this build (an admonition), or nothing when they are made."""
        if self.r.sensor:
            return ""
        items = "\n".join(f"- {x}" for x in NEEDS_SENSOR)
        return (f"```{{admonition}} Not made in this build: no F/T sensor\n:class: warning\n"
                f"The contact recording ({self.contact_files()}) has no F/T sensor columns (Fx … Tz), and these "
                f"outputs score each method against the sensor's force, so they were not made:\n\n{items}\n\n"
                "Their figures are in the book as images saying so. What stands in for the sensor — each method "
                "against the reference run and against the known load, and the torque-space check on held-out "
                "free space — is in chapter {doc}`results`.\n```\n")

    def stand_in_table(self, name: str) -> str:
        df = self.r.tab(name)
        if not len(df):
            return (f"*{STAND_IN_CAPTIONS[name].split(':')[0]}: not made — "
                    + ("no reference run was given (`data.reference`)*" if name == "reference_run"
                       else "no known load was given (`data.known_force`)*" if name == "known_load"
                       else "neither a reference run nor a known load was given*") + "\n")
        df = df.drop(columns=["reference_files"], errors="ignore")  # named in the page's first line
        if "filtered" in df.columns:
            df["filtered"] = df["filtered"].map({True: "+ SMA", False: "unfiltered"})
        return (f":::{{table}} (ours; the paper has no counterpart) {STAND_IN_CAPTIONS[name]} — "
                f"{self.r.source_label} data\n:name: {name}\n\n{_md(df, '.4g')}\n:::\n\n"
                + self.boxes.reproduce("report", [f"tables/{name}.csv"], "notebooks/07_report", what=name))

    def stand_in_text(self, first_only: bool = False) -> str:
        """The best method against each stand-in (the ``reference_run_best`` / ``known_load_best`` readings), and
        how far the two stand-ins lie apart (``stand_ins_agree``); ``first_only``: the reference run's, or else
        the known load's, best (the intro's line)."""
        out = []
        for reading, what in (("reference_run_best", "the reference run"), ("known_load_best", "the known load")):
            if first_only and out:
                break
            rd = self.r.readings
            for k in rd.keys(reading):
                v = rd.value(reading, **k)
                out.append(f"{k['robot']}, against {what}: lowest error **{words(rd.result(reading, **k))}**"
                           + ("" if v != v else f" ({100 * v:.0f} % of measured only's)") + ".")
        if not first_only:
            for k in self.r.readings.keys("stand_ins_agree"):
                out.append(f"On {k['robot']} the reference run's mean force lies within "
                           f"{self.r.readings.value('stand_ins_agree', **k):.2g} N of the known load on every axis, so "
                           "the two tables below score against nearly the same force and read alike.")
        return " ".join(out) or "Neither a reference run nor a known load was given: only the torque-space check."

    def recorded_units_md(self) -> str:
        """The unit-to-unit table of a lab's units of one kind (``recorded_units.csv``), or why there is none."""
        df = self.r.tab("recorded_units")
        if not len(df):
            return ("This build has no two units of one kind (`robots:` lists "
                    f"{', '.join(self.r.params.robots)}): the table of a lab's units — each unit's estimators used on "
                    "the others, on their held-out free space and their contact runs — is made when `robots:` lists, "
                    "say, `si_a` and `si_b` with their files (page {doc}`own_data`, 'Several arms').\n")
        df["pair"] = df["train_unit"] + " → " + df["test_unit"]
        df["cell"] = [f"{v:.4g}" if sc == "matched" else f"{v:.4g} ({r:.2f}×)" for v, r, sc in
                      zip(df["value"], df["ratio_to_matched"], df["scenario"], strict=True)]
        df["measure"] = df["measure"] + " vs " + df["against"]
        wide = df.pivot_table(index=["measure", "method"], columns="pair", values="cell", aggfunc="first",
                              sort=False).reset_index()
        wide.columns.name = None
        text = ("Each unit's estimators (fitted on its own free space by the train stage) used on every unit of its "
                "kind: `torque` is τ̂ against the unit's measured effort on its held-out free space (mean over the "
                "rotary joints, N·m), `force` the tip force on its contact run against what it has to compare with "
                "(`against`: its F/T sensor, its reference run or its known load; mean of the axes, N); "
                "in brackets, each transferred value over the scored unit's own estimators' (A → B over B → B). "
                "Columns: the unit fitted → the unit scored. A ratio below 1: the other unit's estimators did better "
                "on this unit than its own (their data differ, not only their arms).\n\n")
        return text + self.boxes.beyond_table(
            wide, "recorded_units", "unit to unit on the recordings, [N·m] and [N]",
            "units", "notebooks/13_units", ["tables/recorded_units.csv"])

    def files_md(self) -> str:
        """The lab's recordings of this build: per robot and set, the minutes read and the files."""
        kinds = {"freespace": "free space", "contact": "contact", "reference": "unloaded reference"}
        rows = [{"robot": r, "set": name, "minutes": self.r.minutes.get((r, k)),
                 "files": ", ".join(md_code(f) for f in self.r.files[(r, k)])}
                for r in self.r.params.robots for k, name in kinds.items() if self.r.files.get((r, k))]
        return _md(pd.DataFrame(rows), ".2f")

    def minutes_text(self, kind: str) -> str:
        """The minutes of one set per robot as read from the files: '1.0 min (classic), 0.5 min (classic_b)'."""
        return ", ".join(f"{self.r.minutes[(r, kind)]:.1f} min ({r})" for r in self.r.params.robots)
