"""Hydra through its public API: the config loader, the override parser, a sweep's expansion.

- :func:`config_loader`: Hydra's :class:`~hydra.core.config_loader.ConfigLoader` for dualarm's
  ``conf/`` (from :func:`hydra.initialize_config_dir`), or the one of the Hydra run this
  process is in;
- :func:`parse`: override strings -> Hydra's :class:`~hydra.core.override_parser.types.Override`;
- :func:`expand`: a sweep's jobs, as Hydra's basic sweeper makes them (the cartesian product
  of every override's values, in the order the overrides are given).
"""

from __future__ import annotations

import functools
import itertools
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import hydra
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, OverrideType, ValueType

from dualarm.cli.errors import BadInput, describe
from dualarm.locations import CONF_DIR


def _base() -> dict[str, str]:
    """The ``version_base`` to give Hydra's entry points: Hydra 1.3 asks for one, 1.4 deprecates it."""
    major, minor = (int(x) for x in hydra.__version__.split(".")[:2])
    return {"version_base": "1.3"} if (major, minor) < (1, 4) else {}


#: Keyword arguments for :func:`hydra.main`, :func:`hydra.initialize_config_dir`: the behaviour of
#: Hydra 1.3 on 1.3, the current one on later releases (which deprecate the argument).
VERSION_BASE = _base()


def config_loader(conf_dir: Path = CONF_DIR) -> Any:
    """Hydra's config loader for ``conf_dir``: the running Hydra's when there is one, else a new one.

    The schema is stored first (:func:`dualarm.cli.schema.register`), so that the primary config's
    ``dualarm_schema`` and the kinds' ``schema/<group>/<kind>`` resolve.
    """
    from dualarm.cli import schema

    schema.register()
    hydra = GlobalHydra.instance()
    if hydra.is_initialized():
        return hydra.config_loader()
    with initialize_config_dir(config_dir=str(conf_dir), job_name="dualarm", **VERSION_BASE):
        return GlobalHydra.instance().config_loader()


@functools.cache
def _parser(with_loader: bool) -> OverridesParser:
    return OverridesParser.create(config_loader=config_loader() if with_loader else None)


#: ``group.key=<integer>`` (``sim.seed=17``): the override of every job of a seed sweep, one string per seed.
_INT_VALUE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)+)=(-?(?:0|[1-9][0-9]*))")


def parse(override: str) -> Override:
    """One override string, parsed by Hydra's grammar (a ``glob`` over a group's options asks Hydra's loader).

    ``group.key=<integer>`` is made here, as the grammar makes it: Hydra's parser takes milliseconds a
    string, and a study of a thousand seeds has a thousand such strings.

    Raises
    ------
    BadInput
        Naming the override and what is wrong with it.
    """
    plain = _INT_VALUE.fullmatch(override)
    if plain is not None:
        key, value = plain.groups()
        return Override(type=OverrideType.CHANGE, key_or_group=key, value_type=ValueType.ELEMENT,
                        _value=int(value), input_line=override)  # fmt: skip
    try:
        return _parser("glob(" in override).parse_overrides([override])[0]
    except Exception as exc:
        raise BadInput(f"{override}: {describe(exc)}") from None


def count(o: Override, cap: int) -> int:
    """The number of values of an override (1 for a plain one), counting no further than ``cap + 1``."""
    if not o.is_sweep_override():
        return 1
    return sum(1 for _ in itertools.islice(o.sweep_string_iterator(), cap + 1))


def expand(overrides: Sequence[Override]) -> list[list[str]]:
    """The task overrides of every job of a sweep, as Hydra's basic sweeper makes them.

    Each key keeps its first position and its last values; the jobs are the cartesian product
    of every key's values, the first key varying slowest.

    Raises
    ------
    BadInput
        For a sweep that is not a list of values (an interval, say: Hydra's basic sweeper does
        not take those either).
    """
    values: dict[str, list[str]] = {}
    for o in overrides:
        key = o.get_key_element()
        if o.is_sweep_override():
            if not o.is_discrete_sweep():
                raise BadInput(f"{o.input_line}: a sweep over an interval needs a sampler; give values or range()")
            try:
                values[key] = [f"{key}={v}" for v in o.sweep_string_iterator()]
            except Exception as exc:
                raise BadInput(f"{o.input_line}: {describe(exc)}") from None
        else:
            values[key] = [f"{key}={o.get_value_element_as_str()}"]
    return [list(job) for job in itertools.product(*values.values())]
