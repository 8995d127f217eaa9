"""Closed-loop simulator of both PSMs and the paper's recorded experiments."""

from forceest.sim.experiments import KINDS, SimConfig, simulate
from forceest.sim.plant import ClosedLoop, Contact, SimOptions

__all__ = ["KINDS", "ClosedLoop", "Contact", "SimConfig", "SimOptions", "simulate"]
