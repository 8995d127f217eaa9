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
