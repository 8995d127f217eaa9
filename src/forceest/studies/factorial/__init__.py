"""The factorial study: why our Table II and claims differ from the paper's, six factors varied together.

Read in this order:

1. :mod:`~forceest.studies.factorial.design` — the six factors, their meaning, the 2^(6−1) half fraction's 32
   corners (corner 0: every factor at the main run's level), and the files a run writes, read back;
2. :mod:`~forceest.studies.factorial.analysis` — the ``factorial@{robot}`` stage: every corner is the main run
   redone at the corner's levels, kept per corner (resumable), written as ``results/factorial/{robot}/``;
3. :mod:`~forceest.studies.factorial.tables` — the report's fit of main effects and two-factor interactions with
   intervals, Holm-adjusted, and the conclusion tables (``results/tables/factorial_*.csv``);
4. :mod:`~forceest.studies.factorial.chapter` and ``chapter.md`` — the book's section: the values, then the
   sentences that print them.

Simulated data only: a lab's own recordings have no corners to run."""
