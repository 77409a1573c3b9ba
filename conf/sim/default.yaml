# Time stepping: duration, dt, substeps and seed from dualarm.config.SimSettings.
# Override them on the command line, e.g. sim.duration=8 sim.seed=3.
