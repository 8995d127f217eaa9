"""The book's text on what the verdicts rest on: Table II's protocol (``paper.SMA_IN_TABLE2``), the run seeds
(``claims.csv``'s seed columns, ``table2_seeds.csv``) and the authors' unrotated Si measured-only forces
(``unrotated.csv``), from the results it is given (:class:`forceest.book.results.Results`)."""

from __future__ import annotations

import pandas as pd

from forceest.base import paper
from forceest.book.results import Chapter
from forceest.report.fmt import _md, words


def _verb(n: int) -> str:
    return "holds" if n == 1 else "hold"


class SeedsChapter(Chapter):
    def seeds_text(self) -> str:
        """One paragraph: how many seeds the out-of-sample verdicts rest on, how many every seed agrees on."""
        h = self.r.headline
        n_lo, n_hi = h.get("seeds_min", 1), h.get("seeds_max", 1)
        if n_hi <= 1:
            return ("Every verdict rests on **one run seed** (this build has no replicates: `replicates.count: 0`, "
                    "or a lab's own recordings); its interval is the moving-block bootstrap within that one "
                    "recording, which a new seed can move by more than the interval admits (`params/seeds.yaml` "
                    "runs five).")
        seeds = f"{n_lo}" if n_lo == n_hi else f"{n_lo}–{n_hi}"
        oos = self.r.claims[self.r.claims["role"] == "out_of_sample"]
        flips = [f"{i} ({k} of {n})" for i, k, n in zip(oos["id"], oos["seeds_hold"], oos["seeds"], strict=True)
                 if 0 < k < n]
        n_all, n_flip, n_none = (h["out_of_sample_all_seeds_hold"], h["out_of_sample_flip"],
                                 h["out_of_sample_no_seed_holds"])
        return (f"Every out-of-sample verdict rests on **{seeds} run seeds** (the main run and its replicates, "
                f"each a new recording and a new fit: notebook 14). **{n_all}** {_verb(n_all)} in every seed, "
                f"**{n_flip}** {_verb(n_flip)} in some seeds and not in others (\"mixed\", never robust"
                f"{': ' + ', '.join(flips) if flips else ''}), **{n_none}** in none.")

    @staticmethod
    def sma_protocol() -> str:
        """Which cells of Table II are scored after the SMA, read from ``paper.SMA_IN_TABLE2`` (the one place the
        protocol is decided): 'on the Si, vector search and the NN after the SMA; every other cell unfiltered'."""
        arm = {"classic": "Classic", "si": "Si"}
        arms = [f"on the {arm.get(r, r)}, {' and '.join('the NN' if m == 'lstm' else words(m) for m in ms)}"
                for r, ms in paper.SMA_IN_TABLE2.items() if ms]
        return f"{'; '.join(arms)} after the SMA; every other cell unfiltered" if arms else "every cell unfiltered"

    @staticmethod
    def sma_cells() -> str:
        """The cells of Table II scored after the SMA, from ``paper.SMA_IN_TABLE2``: 'the Si's vector search and NN'."""
        arm = {"classic": "Classic", "si": "Si"}
        parts = [f"the {arm.get(r, r)}'s {' and '.join('NN' if m == 'lstm' else words(m) for m in ms)}"
                 for r, ms in paper.SMA_IN_TABLE2.items() if ms]
        return " and ".join(parts) or "none"

    def seeds_md(self) -> str:
        """Table II's Ave cells on every seed, with the between-seed and within-recording SDs."""
        df = self.r.tab("table2_seeds")
        if df.empty:
            return "*(no F/T sensor: Table II is not made, so neither is its spread over seeds)*"
        df = df[df["row"].str.startswith("Ave")].copy()
        seed_cols = [c for c in df.columns if c.startswith("seed") and c != "seeds"]
        df["method"] = df["method"].map(words)
        cols = ["robot", "method", "column", *seed_cols, "mean", "between_sd", "within_sd", "between_over_within"]
        names = {**{c: f"seed {c[4:]}" for c in seed_cols}, "column": "Table II column",
                 "between_sd": "SD between seeds", "within_sd": f"bootstrap SD (seed {self.r.params.seed})",
                 "between_over_within": "SD between ÷ bootstrap SD"}
        return _md(df[cols].rename(columns=names), floatfmt=".3f")

    def table2_seeds_md(self) -> str:
        """Table II cell by cell: the paper's number, the main run's (Table II above), the mean over the run seeds
        with its 95 % interval, the mean's factor to the paper and whether it lies within 1.5× either way."""
        df = self.r.tab("table2_seeds")
        if df.empty:
            return "*(no F/T sensor: Table II is not made, so neither is its spread over seeds)*"
        n = int(df["seeds"].max())
        df = df.assign(method=df["method"].map(words),
                       interval=[f"[{lo:.2f}, {hi:.2f}]" for lo, hi in zip(df["ci_low"], df["ci_high"], strict=True)],
                       band=["—" if pd.isna(r) else "yes" if ok else "no"
                             for r, ok in zip(df["ratio_to_paper"], df["within_1_5x"], strict=True)])
        band = self.r.headline["table2_band"]
        names = {"main": f"main run (seed {self.r.params.seed})", "mean": f"mean of {n} seed{'s' if n > 1 else ''}",
                 "interval": "95 % interval", "ratio_to_paper": "mean ÷ paper", "band": f"within {band:g}×"}
        cols = ["row", "method", "paper", "main", "mean", "interval", "ratio_to_paper", "band"]
        return _md(df[cols].rename(columns=names))

    def unrotated_text(self) -> str:
        """The authors' unrotated Si measured-only forces against ours, from ``unrotated.csv``."""
        df = self.r.tab("unrotated")
        if df.empty:
            return ("*(not made in this build: it needs a Si contact set with an F/T sensor and its sensor-to-base "
                    "transform)*")
        ours = df[df["axes"].str.startswith("sensor")].iloc[0]
        theirs = df[~df["axes"].str.startswith("sensor")].iloc[0]
        return (f"The authors left the Si measured-only forces unrotated (base axes, against the sensor's). Ours are "
                f"rotated into the sensor axes like every other method: Ave **{ours['Ave']:.2f} N**; left unrotated as "
                f"theirs, **{theirs['Ave']:.2f} N** (Fx {theirs['Fx']:.2f}, Fy {theirs['Fy']:.2f}, Fz "
                f"{theirs['Fz']:.2f} N; the paper's Ave {ours['paper_Ave']:.2f} N). Table II and the claims keep the "
                f"rotated forces: the Si measured-only cells are calibration targets, calibrated on the rotated "
                f"forces, so following the authors here would move a calibration target after the fact. "
                f"{{download}}`unrotated.csv <tables/unrotated.csv>`.")
