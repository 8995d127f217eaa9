"""What the chapter templates see as ``c``: the results (read once), the boxes and the chapters' text."""

from __future__ import annotations

from forceest.book.anatomy_chapter import AnatomyChapter
from forceest.book.beyond_chapter import BeyondChapter
from forceest.book.boxes import Boxes
from forceest.book.factorial_chapter import FactorialChapter
from forceest.book.lab_chapter import LabChapter
from forceest.book.manual_chapters import ManualChapters
from forceest.book.paper_chapters import PaperChapters
from forceest.book.results import Results
from forceest.book.seeds_chapter import SeedsChapter
from forceest.book.world_chapter import WorldChapter


class Context(Results, Boxes, PaperChapters, BeyondChapter, WorldChapter, LabChapter, SeedsChapter, AnatomyChapter,
              FactorialChapter, ManualChapters):
    """Everything the chapter templates can use: :class:`Results` loads, the others format.

    No method decides anything: every ratio, threshold and verdict is a row of ``results/tables/readings.csv``
    (:mod:`forceest.report.readings`) or a column of the table it prints."""
