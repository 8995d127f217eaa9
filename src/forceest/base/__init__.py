"""The ground floor: configuration and its range table, closed sets of names, the paper's numbers, the world's
parameters and the calibration record, atomic I/O, process pins and errors.
"""
