"""dualarm: two cooperating 3-DOF arms carrying an object, and the controllers that do it.

The public API needs no Hydra::

    from dualarm import Config, simulate
    result = simulate(Config())
    df = result.to_pandas()

The presets of ``conf/`` by name, exactly as ``dualarm`` composes them::

    from dualarm import compose
    cfg = compose(["path=square", "controller=pd_tuned", "noise=encoder"])
"""

from typing import TYPE_CHECKING, Any

from dualarm.config import (
    ArmConfig,
    Config,
    ConfigError,
    DisturbanceConfig,
    KinematicsError,
    NoiseConfig,
    ObjectConfig,
    PathConfig,
    PayloadConfig,
    SimSettings,
    UncertaintyConfig,
)
from dualarm.controllers import ControllerConfig

if TYPE_CHECKING:
    from dualarm.cli.compose import compose
    from dualarm.simulation import COLUMNS, SimResult, simulate

# Imported on first use (PEP 562), so that a process that needs only the configuration or
# the sinks (the Rerun writer process) does not load numba and the compiled kernel.
_LAZY = {
    "COLUMNS": "dualarm.simulation",
    "SimResult": "dualarm.simulation",
    "simulate": "dualarm.simulation",
    "compose": "dualarm.cli.compose",  # the presets by name, as the command line composes them
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # 35 ms: not at every command's start

    try:
        return version("dualarm")
    except PackageNotFoundError:  # running from a source tree without an install
        return "0.0.0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()[name] = value = _version()
        return value
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'dualarm' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | {"__version__"})


__all__ = [
    "COLUMNS",
    "compose",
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
