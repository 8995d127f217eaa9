"""forceest: sensorless tool-tip force estimation for dVRK PSMs (Classic and Si)."""

from forceest.base.compute import pin_libraries as _pin_libraries

__version__ = "0.1.0"

_pin_libraries()  # numpy's, OpenBLAS's and FAISS's kernels, before any of them loads (forceest.base.compute)
