"""The method: estimating the tool-tip force from joint torques (estimation, forces, filters, metrics, scoring against
the sensor, streaming).
"""
