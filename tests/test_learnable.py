"""The learnable share's twin (``forceest.analysis.learnable``): the main run's free-space recording again, with the
hidden processes off, on the same setpoints and rows."""

from __future__ import annotations

import dataclasses

import numpy as np

from forceest.analysis import learnable
from forceest.base.config import params_from_dict
from forceest.base.names import stream_seed
from forceest.data import preprocess, schema
from forceest.sim import SimConfig, SimOptions, simulate


def _params():
    return params_from_dict({"sim": {"freespace_s": 12.0, "episode_s": 6.0}, "data": {"window": 100}}, "<test>")


def _recording_test_split(params, world):
    """The test split as the data and prepare stages make it (pipeline._record, prepare_robot), in ``world``."""
    rec = simulate("si", "freespace", params.sim.freespace_s, seed=stream_seed(params.seed, "freespace"),
                   options=SimOptions.from_params(params.sim, world), config=SimConfig(episode_s=params.sim.episode_s))
    fs = preprocess.resample(rec, params.data.rate_hz)
    return preprocess.split(fs, params.data.split_fractions, params.data.window).test


def test_the_twin_runs_the_recordings_setpoints_without_the_hidden_processes():
    p = _params()
    rec, twin = _recording_test_split(p, p.world), learnable.twin_test_split(p, "si")
    assert len(rec.frame) == len(twin.frame) > 0
    np.testing.assert_array_equal(rec.array(schema.QSP), twin.array(schema.QSP))  # the same operator
    diff = rec.array(schema.TAU)[:, :3] - twin.array(schema.TAU)[:, :3]
    power = np.mean(rec.array(schema.TAU)[:, :3] ** 2, axis=0)
    assert np.all(np.mean(diff**2, axis=0) > 0) and np.all(np.mean(diff**2, axis=0) < power)
    # what the twin switches off, and nothing else
    w = learnable.twin_world(p.world)
    assert not w.friction.drift and w.drive.sense_noise_scale == 0.0
    assert dataclasses.replace(w, friction=p.world.friction, drive=p.world.drive) == p.world


def test_a_twin_of_a_world_without_hidden_processes_is_the_recording_itself():
    p = _params()
    quiet = learnable.twin_world(p.world)
    p = dataclasses.replace(p, world=quiet, sim=dataclasses.replace(p.sim, pwm_ripple=False))
    rec, twin = _recording_test_split(p, quiet), learnable.twin_test_split(p, "si")
    np.testing.assert_array_equal(rec.array(schema.TAU), twin.array(schema.TAU))


def test_the_world_chapter_reads_the_searchs_generations_from_the_trace():
    """The calibration's text counts CMA-ES generations (11 trials for 12 parameters) and says whether the last two
    still lowered the best, from the record: no hard-coded "about four generations"."""
    from forceest.book.world_chapter import WorldChapter

    chapter = WorldChapter(None)
    space = {f"p{i}": [0, 1, False] for i in range(12)}
    values = [10.0] * 11 + [6.0] * 11 + [5.99] * 11 + [5.98] * 11
    chapter._world_record = {"trace": [[i, v] for i, v in enumerate(values)], "space": space}
    text = chapter.search_md()
    assert text.startswith("4 CMA-ES generations of 11 trials for 12 parameters")
    assert "10, 6, 5.99, 5.98" in text and "levelled off: its last two generations lowered the best by 0.3 %" in text
    chapter._world_record = {"trace": [[i, v] for i, v in enumerate(values[:33])], "space": space}
    assert "still improving: its last two generations lowered the best by 40 %" in chapter.search_md()


def test_the_reasons_for_missed_targets_are_shown_only_for_the_calibration_they_were_written_for():
    """``WHY`` explains one calibration's misses; another record (a recalibration) shows them unexplained."""
    import pandas as pd

    from forceest.book import world_chapter

    class Results:
        def tab(self, name):
            return pd.DataFrame({"target": ["hold_si"], "group": ["claims 5–6"], "reached": [False]})

    chapter = world_chapter.WorldChapter(Results())
    chapter._world_record = {"inputs_hash": world_chapter.WHY_FOR}
    assert world_chapter.WHY["claims 5–6"] in chapter.calibration_missed()
    chapter._world_record = {"inputs_hash": "another"}
    text = chapter.calibration_missed()
    assert "not yet explained for this calibration" in text and world_chapter.WHY["claims 5–6"] not in text


def test_the_reasons_were_written_for_the_committed_calibration():
    """After a recalibration, ``world_chapter.WHY`` is read against its results and rewritten, and ``WHY_FOR`` set to
    the new record's inputs hash (a stale reason would otherwise explain another calibration's misses)."""
    from forceest.base import world
    from forceest.book import world_chapter

    assert world_chapter.WHY_FOR == (world.calibration_record() or {}).get("inputs_hash")
