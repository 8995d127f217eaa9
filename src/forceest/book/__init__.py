"""Build the Jupyter Book from the pipeline's results: ``python -m forceest.book build``.

1. ``book/generated/`` is made anew: figures, tables and executed notebooks are copied in,
   and every chapter template in ``book/templates/`` is rendered with the computed numbers.
2. ``jupyter-book build book`` renders it (no notebook is executed again; no network).

The book formats; it does not decide: every ratio, threshold and verdict it prints is computed by the
``report`` stage (:mod:`forceest.report.readings`, ``results/tables/readings.csv``) and only looked up here.

Modules: :mod:`~forceest.book.results` (what is read), :mod:`~forceest.report.fmt` (Markdown helpers),
:mod:`~forceest.book.boxes` (numbered figures and tables, reproduce boxes), :mod:`~forceest.book.paper_chapters`
and :mod:`~forceest.book.beyond_chapter` (the chapters' text), :mod:`~forceest.book.context` (all of them as the
templates' ``c``), :mod:`~forceest.book.graph` (the stages of dvc.yaml), :mod:`~forceest.book.provenance`
(the provenance page) and :mod:`~forceest.book.builder` (render, HTML, PDF, manifest).
"""

from forceest.book.boxes import TABLES
from forceest.book.builder import PDF_NAME, PROVENANCE, build, build_pdf, main, manifest, render
from forceest.book.context import Context
from forceest.book.graph import StageGraph
from forceest.report.fmt import SIM_LABEL, _md, _short

__all__ = ["PDF_NAME", "PROVENANCE", "SIM_LABEL", "TABLES", "Context", "StageGraph", "_md", "_short", "build",
           "build_pdf", "main", "manifest", "render"]
