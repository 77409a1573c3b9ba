"""dualarm's Hydra plugins: the engine as a launcher, and a sweeper that plans each sweep once.

``hydra/launcher=dualarm`` and ``hydra/sweeper=dualarm`` are the defaults of the
``dualarm`` command (``conf/config.yaml``). Hydra finds them because this package lives
in the ``hydra_plugins`` namespace package (see Hydra's plugin development docs); the
modules import no simulation code until a sweep runs.
"""
