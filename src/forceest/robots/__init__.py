"""PSM Classic and Si models: MDH → Pinocchio, Jacobians, gravity, friction, parameters."""

from forceest.robots.params import SOURCES, PSMSpec, spec_for
from forceest.robots.psm import PSM, calibrated_spec

ROBOTS = ("classic", "si")

__all__ = ["PSM", "PSMSpec", "ROBOTS", "SOURCES", "calibrated_spec", "spec_for"]
