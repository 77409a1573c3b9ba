"""Hydra structured-config schema: the dataclasses of :mod:`dualarm.config` in a ConfigStore.

The primary config (``conf/config.yaml``) lists ``dualarm_schema`` first in its defaults,
so every group option and every command-line override is merged into a typed node:

- an unknown key (``payload.mas=2``) or a wrong type (``sim.dt=abc``) fails when the
  config is composed, with OmegaConf's error naming the key;
- an out-of-range value (``payload.mass=-1``, ``sim.dt=0``) fails in
  :func:`to_app_config`: ``OmegaConf.to_object`` builds the frozen dataclasses, whose
  ``__post_init__`` raises :class:`dualarm.config.ConfigError`.

No default value is written here: the schema *is* the dataclasses (:class:`AppConfig`
adds the run settings, each default written once below).

The ``controller`` group has one schema per controller kind (its gains dataclass, see
:mod:`dualarm.controllers`), stored as ``schema/controller/<kind>``; a controller option
starts from its kind's schema (``defaults: [/schema/controller/pd@_here_, _self_]``). In the
primary schema the ``controller`` node is typed as the base
:class:`~dualarm.controllers.ControllerConfig`, which the option's node (a subclass)
replaces when Hydra merges it, so a key of another kind (``controller.kp`` under an SMC)
is an unknown key. OmegaConf marks the nodes of a
frozen dataclass read-only; :func:`schema_node` clears that flag so that Hydra can merge
the YAML options and overrides into it (the dataclasses themselves stay frozen, and
``to_object`` still builds and validates them).
"""

from __future__ import annotations

import dataclasses
import sys
import typing
from dataclasses import field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, ListConfig, OmegaConf

from dualarm import controllers
from dualarm.config import Config, ConfigError
from dualarm.controllers import ControllerConfig
from dualarm.engine.plan import Limits
from dualarm.sinks import RerunConfig

SCHEMA_NAME = "dualarm_schema"

#: Config groups of :class:`dualarm.config.Config` (one folder each in ``conf/``).
GROUPS = tuple(f.name for f in dataclasses.fields(Config))
#: Top-level keys that say where and how runs are written, not what is simulated.
SETTINGS = ("out_root", "study", "force", "timeseries", "rerun", "limits")


def _config(self: Any) -> Config:
    """The simulation part, as the :class:`dualarm.config.Config` that ``simulate`` takes."""
    return Config(**{g: getattr(self, g) for g in GROUPS})


def _study_dir(self: Any) -> Path:
    """``<out_root>/<study>``: where the runs are written."""
    return Path(self.out_root) / self.study


def _check(self: Any) -> None:
    for key in ("out_root", "study"):
        value = getattr(self, key)
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(key, f"must be a non-empty folder name, got {value!r}")
    if "/" in self.study or self.study in (".", "..") or self.study.startswith("."):
        raise ConfigError("study", f"must be one folder name (no '/', not hidden), got {self.study!r}")


_GROUP_TYPES = typing.get_type_hints(Config, localns={"ControllerConfig": ControllerConfig})
_GROUP_DEFAULTS = {f.name: f.default_factory for f in dataclasses.fields(Config)}

#: Everything the ``dualarm`` command composes: one option per group plus the run settings.
#: The groups are taken from :class:`dualarm.config.Config`, so a group added there is in
#: the schema too.
AppConfig = dataclasses.make_dataclass(
    "AppConfig",
    [(g, _GROUP_TYPES[g], field(default_factory=_GROUP_DEFAULTS[g])) for g in GROUPS]
    + [
        ("rerun", RerunConfig, field(default_factory=RerunConfig)),
        ("limits", Limits, field(default_factory=Limits)),
        ("out_root", str, "results"),  # results go to <out_root>/<study>/<run name>/
        ("study", str, "runs"),  # the study folder (runs for ad-hoc runs)
        ("force", bool, False),  # re-run runs that are already complete
        ("timeseries", bool, True),  # also write timeseries.parquet
    ],
    namespace={
        "__module__": __name__,
        "__doc__": "Everything the ``dualarm`` command composes: one option per group plus the run settings.",
        "config": property(_config),
        "study_dir": property(_study_dir),
        "__post_init__": _check,
    },
)


def _writable(node: Any) -> None:
    """Clear the read-only flag that OmegaConf sets on nodes of frozen dataclasses."""
    node._set_flag("readonly", None)
    if isinstance(node, DictConfig):
        children = [node._get_node(k) for k in node.keys()]
    elif isinstance(node, ListConfig):
        children = [node._get_node(i) for i in range(len(node))]
    else:
        return
    for child in children:
        if isinstance(child, (DictConfig, ListConfig)):
            _writable(child)


def schema_node() -> DictConfig:
    """The typed, writable OmegaConf node of :class:`AppConfig` (its ``controller`` typed as the base)."""
    node = OmegaConf.structured(AppConfig)
    node.controller = OmegaConf.structured(ControllerConfig)
    _writable(node)
    return node


def controller_node(kind: str) -> DictConfig:
    """The typed, writable schema of one controller kind (its gains dataclass and defaults)."""
    node = OmegaConf.structured(controllers.config_class(kind))
    _writable(node)
    return node


def _store_kind(unit: controllers.Unit, cs: ConfigStore | None = None) -> None:
    (cs or ConfigStore.instance()).store(group="schema/controller", name=unit.kind, node=controller_node(unit.kind))


def register(cs: ConfigStore | None = None) -> None:
    """Store the schema in Hydra's ConfigStore (idempotent).

    ``dualarm_schema`` is the primary schema; ``schema/controller/<kind>`` the schema of each
    controller kind known now. A kind registered later is stored when it registers.
    """
    cs = cs or ConfigStore.instance()
    cs.store(name=SCHEMA_NAME, node=schema_node())
    for kind in controllers.kinds():
        try:
            unit = controllers.unit(kind)
        except Exception as exc:  # another package's controller that does not import: say so, go on
            if kind in controllers.BUILTIN:
                raise
            print(f"dualarm: warning: controller {kind!r} (entry point) not loaded: {exc}", file=sys.stderr)
            continue
        _store_kind(unit, cs)


controllers.on_register(_store_kind)


def to_app_config(cfg: DictConfig) -> Any:
    """Validate a composed config (without its ``hydra`` node): build the frozen dataclasses.

    Raises
    ------
    dualarm.config.ConfigError
        An out-of-range value (from a dataclass ``__post_init__``), naming the key.
    """
    if "hydra" in cfg:
        cfg = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
    obj = OmegaConf.to_object(cfg)
    if not isinstance(obj, AppConfig):  # composed without the schema (e.g. another primary config)
        raise TypeError(f"expected a config built on {SCHEMA_NAME}, got {type(obj).__name__}")
    return obj


register()
