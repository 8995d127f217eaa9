"""PSM Classic and Si models: MDH → Pinocchio, Jacobians, gravity, friction, parameters."""

from forceest.base.names import ROBOTS
from forceest.robots.params import PSMSpec, spec_for
from forceest.robots.psm import PSM, calibrated_spec
from forceest.robots.sources import SOURCES

__all__ = ["PSM", "PSMSpec", "ROBOTS", "SOURCES", "calibrated_spec", "spec_for"]
