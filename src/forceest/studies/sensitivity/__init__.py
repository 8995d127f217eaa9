"""The sensitivity sweep: why our Table II differs from the paper's, one factor at a time around the main run.

Read in this order:

1. :mod:`~forceest.studies.sensitivity.design` — the four factors (the Si's friction, the current-sense noise, the
   contact stroke rate, the sensor calibration's error), the arms each applies to, its base level (the main run's),
   and which of them change the arm (a level refits) rather than the contact set;
2. :mod:`~forceest.studies.sensitivity.analysis` — the ``sensitivity@{robot}`` stage: every level is the main run
   again with that one thing changed, every method scored as in Table II, into ``results/sensitivity/{robot}.csv``
   (the base level is the main run's own cells, not recomputed; in a build of a lab's recordings, a simulated main
   run made in the stage);
3. :mod:`~forceest.studies.sensitivity.tables` — the report's reading (``sensitivity_reading.csv``: is the NN best,
   the Si baselines over the NN, the paper's ordering, ours / paper per arm) and Fig. 8;
4. :mod:`~forceest.studies.sensitivity.chapter` and ``chapter.md`` — the book's section: the values, then the
   sentences that print them.

One seed: a move smaller than the spread between run seeds is not a measured effect. The sweep is of the simulated
world in every build."""
