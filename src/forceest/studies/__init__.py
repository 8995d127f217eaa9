"""The studies, one folder each, read top to bottom: ``design`` (the factors, the levels, what a run writes),
``analysis`` (the stage that runs it), ``tables`` (what the report computes from its outputs), ``chapter`` (the
values its book section prints) and ``chapter.md`` (that section's sentences, a Jinja template the book includes);
within a file a helper comes before the functions that use it.
The shared machinery stays on the floors below (``forceest.analysis.replicates`` runs a main run again,
``forceest.report`` scores claims and formats); the layer contracts in ``pyproject.toml`` keep each file of a study
on its floor. So far the factorial design and the sensitivity sweep; the other studies (curve, transfer, replicates,
anatomy) still spread over ``forceest.analysis``, ``forceest.report`` and ``forceest.book``."""
