"""The manual's pages that read no result: the variants and their measured cost (``book/variants.yaml``, sizes
from the params files themselves)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from forceest import yamlio
from forceest.book.fmt import _md
from forceest.config import load_params

VARIANTS = Path("book") / "variants.yaml"  #: the measured cost of each variant (machine, day, how)


def _minutes(seconds: float | None) -> str:
    return "not measured" if seconds is None else f"{seconds / 60:.0f} min ({seconds:.0f} s)"


class ManualChapters:
    """The page "Variants and studies" (a mixin of :class:`forceest.book.context.Context`)."""

    def variants_record(self) -> dict:
        return yamlio.read_yaml(self.root / VARIANTS, what="the variants' measurements")

    def variant_sizes(self) -> pd.DataFrame:
        """Each variant's sizes, read from its own params file (what it runs, not what a sentence says)."""
        rows = []
        for name, v in self.variants_record()["variants"].items():
            p = load_params(self.root / v["file"])
            rows.append({"variant": name, "params": f"`{v['file']}`", "robots": ", ".join(p.robots),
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
