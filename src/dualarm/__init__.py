"""dualarm: two cooperating 3-DOF arms carrying an object, and the controllers that do it.

The public API needs no Hydra::

    from dualarm import Config, simulate
    result = simulate(Config())
    df = result.to_pandas()
"""

from importlib.metadata import PackageNotFoundError, version

from dualarm.config import (
    ArmConfig,
    Config,
    ConfigError,
    ControllerConfig,
    DisturbanceConfig,
    NoiseConfig,
    ObjectConfig,
    PathConfig,
    PayloadConfig,
    SimSettings,
    UncertaintyConfig,
)
from dualarm.model.arm import KinematicsError
from dualarm.simulation import COLUMNS, SimResult, simulate

try:
    __version__ = version("dualarm")
except PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+unknown"

__all__ = [
    "COLUMNS",
    "ArmConfig",
    "Config",
    "ConfigError",
    "ControllerConfig",
    "DisturbanceConfig",
    "KinematicsError",
    "NoiseConfig",
    "ObjectConfig",
    "PathConfig",
    "PayloadConfig",
    "SimResult",
    "SimSettings",
    "UncertaintyConfig",
    "__version__",
    "simulate",
]
