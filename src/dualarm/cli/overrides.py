"""Override strings as Hydra reads them: their key, and whether Hydra or the task owns them.

Plain string helpers with no Hydra import, so that the command line can decide things
(e.g. whether to start the engine's workers) before it loads Hydra.
"""

from __future__ import annotations

from collections.abc import Sequence


def override_key(override: str) -> str:
    """``+controller.eps=1`` -> ``controller.eps``."""
    return override.lstrip("+~").split("=", 1)[0]


def is_hydra(override: str) -> bool:
    """An override of Hydra itself (``hydra.x=...``, ``hydra/launcher=...``)."""
    key = override_key(override)
    return key == "hydra" or key.startswith(("hydra.", "hydra/"))


def split_hydra(overrides: Sequence[str]) -> tuple[list[str], list[str]]:
    """(Hydra's own overrides, the task's overrides), as Hydra splits them."""
    hydra_ovs = [o for o in overrides if is_hydra(o)]
    return hydra_ovs, [o for o in overrides if not is_hydra(o)]


def max_runs(overrides: Sequence[str], default: int) -> int:
    """The sweep's run limit: ``limits.max_runs=N`` among the overrides, else ``default``.

    Raises
    ------
    dualarm.cli.errors.BadInput
        When the value given is no integer.
    """
    cap = default
    for o in overrides:
        if override_key(o) == "limits.max_runs":
            try:
                cap = int(o.split("=", 1)[1])
            except ValueError:
                from dualarm.cli.errors import BadInput

                raise BadInput(f"limits.max_runs: must be an integer, got {o.split('=', 1)[1]!r}") from None
    return cap
