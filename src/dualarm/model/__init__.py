"""The physical model: one arm (:mod:`dualarm.model.arm`)."""
