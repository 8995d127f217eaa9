"""What the chapter templates see as ``c``: the results (read once) and one object per chapter, each composed from
those results and the chapters it quotes (``c.paper.claims_md(...)``, ``c.results.headline``)."""

from __future__ import annotations

from pathlib import Path

from forceest.book.anatomy_chapter import AnatomyChapter
from forceest.book.beyond_chapter import BeyondChapter
from forceest.book.boxes import Boxes
from forceest.book.lab_chapter import LabChapter
from forceest.book.manual_chapters import ManualChapters
from forceest.book.methods_chapter import MethodsChapter
from forceest.book.paper_chapters import PaperChapters
from forceest.book.results import Results
from forceest.book.seeds_chapter import SeedsChapter
from forceest.book.world_chapter import WorldChapter
from forceest.studies.factorial.chapter import FactorialChapter
from forceest.studies.sensitivity.chapter import SensitivityChapter


class Context:
    """The results and the chapters the templates format them with.

    No chapter decides anything: every ratio, threshold and verdict is a row of ``results/tables/readings.csv``
    (:mod:`forceest.report.readings`) or a column of the table it prints."""

    def __init__(self, root: Path, params, params_file: Path = Path("params.yaml")):
        self.results = r = Results(root, params, params_file)
        self.params = r.params
        self.boxes = Boxes(r)
        self.world = WorldChapter(r)
        self.lab = LabChapter(r, self.boxes)
        self.paper = PaperChapters(r, self.boxes, self.lab, self.world)
        self.beyond = BeyondChapter(r, self.boxes)
        self.seeds = SeedsChapter(r)
        self.anatomy = AnatomyChapter(r)
        self.sensitivity = SensitivityChapter(r)
        self.factorial = FactorialChapter(r)
        #: the studies' chapters, each with its section's template in its folder
        self.studies = (self.sensitivity, self.factorial)
        self.methods = MethodsChapter(r)
        self.manual = ManualChapters(r)
