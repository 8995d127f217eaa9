"""Analyses that explain the Si's noise: transient, PID homing, ablations."""
