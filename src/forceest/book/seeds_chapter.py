"""The book's text on what the verdicts rest on: the run seeds (``claims.csv``'s seed columns, ``table2_seeds.csv``)
and the authors' unrotated Si measured-only forces (``unrotated.csv``). A mixin of :class:`forceest.book.Context`."""

from __future__ import annotations

import pandas as pd

from forceest.book.fmt import _md, words


class SeedsChapter:
    def seeds_text(self) -> str:
        """One paragraph: how many seeds the out-of-sample verdicts rest on, how many every seed agrees on."""
        h = self.headline
        n_lo, n_hi = h.get("seeds_min", 1), h.get("seeds_max", 1)
        if n_hi <= 1:
            return ("Every verdict rests on **one run seed** (this build has no replicates: `replicates.count: 0`, "
                    "or a lab's own recordings); its interval is the moving-block bootstrap within that one "
                    "recording, which a new seed can move by more than the interval admits (`params/seeds.yaml` "
                    "runs five).")
        seeds = f"{n_lo}" if n_lo == n_hi else f"{n_lo}–{n_hi}"
        return (f"Every out-of-sample verdict rests on **{seeds} run seeds** (the main run and its replicates, "
                f"each a new recording and a new fit: notebook 14): a claim's ours is the mean over the seeds and its "
                f"interval the 95 % t interval of that mean. **{h['out_of_sample_all_seeds_hold']}** hold in every "
                f"seed, **{h['out_of_sample_flip']}** hold in some seeds and not in others (never called robust), "
                f"**{h['out_of_sample_no_seed_holds']}** hold in none.")

    def seeds_md(self) -> str:
        """Table II's Ave cells on every seed, with the between-seed and within-recording SDs."""
        df = self._tab("table2_seeds")
        if df.empty:
            return "*(no F/T sensor: Table II is not made, so neither is its spread over seeds)*"
        seed_cols = [c for c in df.columns if c.startswith("seed") and c != "seeds"]
        df["method"] = df["method"].map(words)
        for c in [*seed_cols, "mean", "between_sd", "within_sd"]:
            df[c] = [("—" if pd.isna(v) else f"{v:.3f}") for v in df[c]]
        df["between_over_within"] = [("—" if pd.isna(v) else f"{v:.1f}×") for v in df["between_over_within"]]
        cols = ["robot", "method", *seed_cols, "mean", "between_sd", "within_sd", "between_over_within"]
        return _md(df[cols].rename(columns={"between_sd": "SD between seeds", "within_sd": "bootstrap SD (main)",
                                            "between_over_within": "ratio"}))

    def unrotated_text(self) -> str:
        """The authors' unrotated Si measured-only forces against ours, from ``unrotated.csv``."""
        df = self._tab("unrotated")
        if df.empty:
            return ""
        ours = df[df["axes"].str.startswith("sensor")].iloc[0]
        theirs = df[~df["axes"].str.startswith("sensor")].iloc[0]
        return (f"The authors left the Si measured-only forces unrotated (base axes, against the sensor's). Ours are "
                f"rotated into the sensor axes like every other method: Ave **{ours['Ave']:.2f} N**; left unrotated as "
                f"theirs, **{theirs['Ave']:.2f} N** (Fx {theirs['Fx']:.2f}, Fy {theirs['Fy']:.2f}, Fz "
                f"{theirs['Fz']:.2f} N; the paper's Ave {ours['paper_Ave']:.2f} N). Table II and the claims keep the "
                f"rotated forces; {{download}}`unrotated.csv <tables/unrotated.csv>`.")
