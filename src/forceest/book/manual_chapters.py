"""The manual's pages that read no result: the variants and their measured cost (``book/variants.yaml``, sizes
from the params files themselves), and what a lab's recording must hold (the plausibility checks' own constants)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from forceest.base import yamlio
from forceest.base.config import load_params
from forceest.base.text import md_text
from forceest.book.results import Chapter
from forceest.report.fmt import _md

VARIANTS = Path("book") / "variants.yaml"  #: the measured cost of each variant (machine, day, how)


def _minutes(seconds: float | None) -> str:
    return "not measured" if seconds is None else f"{seconds / 60:.0f} min ({seconds:.0f} s)"


class ManualChapters(Chapter):
    """The page "Variants and studies"."""

    def variants_record(self) -> dict:
        return yamlio.read_yaml(self.r.root / VARIANTS, what="the variants' measurements")

    def variant_sizes(self) -> pd.DataFrame:
        """Each variant's sizes, read from its own params file (what it runs, not what a sentence says)."""
        rows = []
        for name, v in self.variants_record()["variants"].items():
            p = load_params(self.r.root / v["file"])
            # a variant copied over params.yaml (the way to run one) is that variant's row, not the default's
            shown = name if p.variant == name else f"{name}'s file, now {md_text(p.variant)}"
            rows.append({"variant": shown, "params": f"`{v['file']}`", "robots": ", ".join(p.robots),
                         "free space [min]": p.sim.freespace_s / 60, "contact [min]": p.sim.contact_s / 60,
                         "epochs": p.lstm.epochs, "run seeds": 1 + p.replicates.count,
                         "curve up to [min]": max(p.curve.minutes),
                         "factorial corners": 32 * p.factorial.replicates})
        return pd.DataFrame(rows)

    def variants_sizes_md(self) -> str:
        return _md(self.variant_sizes(), floatfmt=".3g")

    def variants_cost_md(self) -> str:
        rec = self.variants_record()
        rows = [{"variant": name, "what it runs": v["what"], "wall time": _minutes(v["wall_s"]),
                 "CPU time": "not measured" if v["cpu_s"] is None else f"{v['cpu_s']:.0f} CPU-s",
                 "how it was measured": v["how"], "day": v["day"] or "—"}
                for name, v in rec["variants"].items()]
        return _md(pd.DataFrame(rows)) + f"\n\nMachine: {rec['machine']}."

    @staticmethod
    def plausibility_md() -> str:
        """What every route checks in a recording beyond each value's range, with the thresholds it uses
        (:mod:`forceest.data.plausible`)."""
        from forceest.data import plausible

        lo, hi = plausible.VELOCITY_SLOPE
        rows = [("a joint effort 0 in every row", "refused", "—"),
                ("a hole in time inside an episode", "refused",
                 f"a step over {plausible.GAP_STEPS} × the median and 0.5 s"),
                ("a rate that changes inside an episode", "refused",
                 f"{plausible.RATE_BLOCK}-step medians {plausible.RATE_FACTOR:g}× off the recording's for "
                 f"{plausible.RATE_SPAN_S:g} s"),
                ("velocities that do not integrate to the positions' change", "refused",
                 f"∫q̇ over {plausible.VELOCITY_BLOCK_S:g} s blocks outside {lo:g} .. {hi:g} × Δq, for a joint moving "
                 f"over {plausible.MOVES:g} rad (m) RMS a block"),
                ("a joint's velocity that follows another joint", "refused",
                 f"correlation above {plausible.SWAP_CORR:g} with another joint's Δq, {plausible.SWAP_MARGIN:g} "
                 "above its own"),
                ("contact in a free-space recording", "refused",
                 f"a simulated tip force, or an F/T axis varying over {plausible.FREESPACE_FORCE_RMS:g} N RMS about "
                 "its median"),
                ("a joint that never moves in free space", "warning", "one value in every row"),
                ("efforts far below the arm's friction", "warning",
                 f"RMS under {plausible.EFFORT_FLOOR:g} × the Coulomb level in each of joints 1-3 while they move")]
        return _md(pd.DataFrame(rows, columns=["what", "verdict", "threshold"]))
