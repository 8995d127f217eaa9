"""forceest: sensorless tool-tip force estimation for dVRK PSMs (Classic and Si)."""

__version__ = "0.1.0"
