"""Independent units of a study (replicate seeds, sensitivity levels, learning-curve points) over processes."""

from __future__ import annotations

import dataclasses

from forceest.base.config import Params


def over_cores(params: Params, fn, jobs: list[tuple]) -> list:
    """``fn(params, *job)`` for every job, a job per process over the ``lstm.threads`` cores (its fits then on
    one core: :func:`forceest.base.compute.split_cores`), results in order: the same numbers as one job at a time."""
    from forceest.base.compute import process_map, split_cores
    from forceest.estimators.lstm import device

    outer, inner = split_cores(len(jobs), params.lstm.threads, gpu=device().type == "cuda")
    p = dataclasses.replace(params, lstm=dataclasses.replace(params.lstm, threads=inner))
    return process_map(fn, [p] * len(jobs), *zip(*jobs, strict=True), workers=outer) if jobs else []
