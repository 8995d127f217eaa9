"""The applications: the command line, the pipeline's stages and their runner, the calibration's command, the parallel
`make repro`, the cluster worker and the manual.
"""
