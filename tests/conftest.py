"""Shared fixtures: small simulated recordings, cached per session."""

from __future__ import annotations

import pytest

from forceest.base.compute import SCHEDULER_ENV
from forceest.robots import PSM
from forceest.sim import simulate


@pytest.fixture(autouse=True)
def _no_cluster(monkeypatch):
    """A developer's FORCEEST_SCHEDULER stays out of the tests: each that wants a cluster sets its own."""
    monkeypatch.delenv(SCHEDULER_ENV, raising=False)


@pytest.fixture(scope="session", params=["classic", "si"])
def robot(request) -> PSM:
    return PSM.from_name(request.param)


@pytest.fixture(scope="session")
def classic() -> PSM:
    return PSM.from_name("classic")


@pytest.fixture(scope="session")
def si() -> PSM:
    return PSM.from_name("si")


@pytest.fixture(scope="session")
def contact_si():
    return simulate("si", "contact", 20.0, seed=3)


@pytest.fixture(scope="session")
def freespace_si():
    return simulate("si", "freespace", 12.0, seed=5)
