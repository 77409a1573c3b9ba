"""Hydra overrides -> a plan of validated jobs, composing each combination of choices once.

Hydra's basic sweeper composes every job once to check the batch, and its basic launcher
composes it again to run it: tens of milliseconds a job, most of a short run's cost. The
:class:`Planner` gives the same configurations for a fraction of that:

- the overrides of each job are split into the ones that Hydra must compose (group
  choices ``controller=pd``, ``hydra...``, the run settings ``out_root``, ``rerun...``,
  ``limits...``, and any value with an interpolation) and the values of the simulation
  groups (``controller.eps=0.01``, ``sim.seed=3``);
- each distinct combination of the first kind is composed once, by Hydra's own config
  loader, and validated into an :class:`~dualarm.cli.schema.AppConfig`;
- the values are merged into that combination's typed group node by OmegaConf, as Hydra
  merges them (so types are checked and converted the same way), once per distinct set of
  values of a group, and the group's dataclass is built from it (its ranges checked);
- the reachability of the path is checked once per distinct reference.

A job's configuration is therefore exactly the one Hydra composes for it (tested), and its
config hash is the same. Errors name the key and, in a sweep, the job.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import shlex
import typing
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from dualarm.cli.errors import BadInput, describe, unknown_key
from dualarm.cli.overrides import is_hydra, max_runs, override_key, split_hydra  # noqa: F401  (re-exported)
from dualarm.cli.schema import GROUPS, SETTINGS, _writable, schema_node, to_app_config
from dualarm.config import Config, ConfigError, KinematicsError, reference_key
from dualarm.engine.plan import Job, Limits, Plan, check_run, name_parts, run_name
from dualarm.locations import CONF_DIR, CONFIG_NAME


def make_loader(conf_dir: Path = CONF_DIR) -> Any:
    """A Hydra config loader for ``conf_dir`` (what ``@hydra.main`` makes for the app)."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra._internal.utils import create_config_search_path

    from dualarm.cli import schema

    schema.register()
    return ConfigLoaderImpl(config_search_path=create_config_search_path(str(conf_dir)))


@dataclasses.dataclass
class _Combo:
    """One composed combination of group choices and settings."""

    cfg: DictConfig  # the composed config, hydra node included
    app: Any  # its AppConfig
    runtime: dict[str, str]  # Hydra's runtime choices


class Planner:
    """Builds plans from override lists; caches compositions and parsed overrides.

    Parameters
    ----------
    loader : hydra ConfigLoader, optional
        The loader to compose with; one for the project's ``conf/`` by default.
    config_name : str
        The primary config.
    """

    def __init__(self, loader: Any = None, config_name: str = CONFIG_NAME) -> None:
        self.loader = loader or make_loader()
        self.config_name = config_name
        self.parser = OverridesParser.create(config_loader=self.loader)
        self._parsed: dict[str, Override] = {}
        self._combos: dict[tuple[str, ...], _Combo] = {}
        self._options: dict[tuple, Any] = {}
        self._groups: dict[tuple, Any] = {}
        self._schema = schema_node()
        self._reach: set[tuple] = set()
        self._group_cache: dict[str, bool] = {}
        self.default = Config()

    # ------------------------------------------------------------------ parsing

    def parse(self, override: str) -> Override:
        """One override, parsed once (a sweep repeats the same strings many times)."""
        got = self._parsed.get(override)
        if got is None:
            try:
                got = self.parser.parse_overrides([override])[0]
            except Exception as exc:
                raise BadInput(f"{override}: {describe(exc)}") from None
            self._parsed[override] = got
        return got

    def expand(self, overrides: Sequence[str], multirun: bool, limits: Limits | None = None) -> list[list[str]]:
        """The task overrides of every job, as Hydra's basic sweeper makes them.

        Refuses (before generating them) more jobs than ``limits.max_runs``; the limit is
        read from the overrides themselves when they set it.
        """
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

        parsed = [self.parse(o) for o in overrides]
        if not multirun:
            for o in parsed:
                if o.is_sweep_override():
                    raise BadInput(f"{o.input_line}: a sweep needs -m (--multirun); to give a list, write key=[a,b]")
            return [list(overrides)]
        n = 1
        for o in parsed:
            if o.is_sweep_override():
                try:
                    n *= sum(1 for _ in o.sweep_string_iterator())
                except Exception as exc:
                    raise BadInput(f"{o.input_line}: {describe(exc)}") from None
        cap = max_runs(overrides, (limits or Limits()).max_runs)
        if n > cap:
            raise BadInput(
                f"limits.max_runs: the sweep has {n:,} runs, more than the limit of {cap:,}; "
                f"set limits.max_runs={n} to run it"
            )
        try:
            return BasicSweeper.split_arguments(parsed, None)[0]
        except Exception as exc:
            raise BadInput(describe(exc)) from None

    def _is_group(self, key: str) -> bool:
        got = self._group_cache.get(key)
        if got is None:
            got = "/" in key or self.loader.repository.group_exists(key)
            self._group_cache[key] = got
        return got

    # ------------------------------------------------------------------ composing

    def _compose(self, overrides: Sequence[str]) -> _Combo:
        """A full Hydra composition (hydra node included), validated into an AppConfig."""
        try:
            cfg = self.loader.load_configuration(self.config_name, overrides=list(overrides), run_mode=RunMode.RUN)
            _check_hydra(cfg)
            task = copy.deepcopy(cfg)
            with read_write(task), open_dict(task):
                del task["hydra"]
            app = to_app_config(task)
        except (BadInput, ConfigError):
            raise
        except Exception as exc:
            raise BadInput(describe(exc)) from None
        runtime = {k: str(v) for k, v in cfg.hydra.runtime.choices.items() if not k.startswith("hydra")}
        return _Combo(cfg, app, runtime)

    def _base(self, key: tuple[str, ...]) -> _Combo:
        """The composition of everything but the simulation groups' choices (cached)."""
        combo = self._combos.get(key)
        if combo is None:
            combo = self._combos[key] = self._compose(key)
        return combo

    def _option(self, base_key: tuple[str, ...], base: _Combo, group: str, line: str) -> Any:
        """The dataclass of one group option (``controller=pd``), or None if it needs a full composition.

        A plain option file (keys of its own group, and no defaults list but its schema's,
        see :meth:`_option_schema`) is merged into that schema node, as Hydra merges it; any
        other option is composed by Hydra with the base, and used alone only if it changed no
        other group.
        """
        option = line.split("=", 1)[1]
        key = (base_key, group, option)
        if key in self._options:
            return self._options[key]
        got = None
        result = None
        try:
            result = self.loader.repository.load_config(f"{group}/{option}")
        except Exception:
            result = None
        schema = self._option_schema(group, result)
        if schema is not None:
            node = copy.deepcopy(schema)
            try:
                node.merge_with(result.config)
                got = OmegaConf.to_object(node)
            except ConfigError:
                raise
            except Exception as exc:
                raise BadInput(f"{line}: {describe(exc)}") from None
        else:  # a missing option (Hydra says which exist), or one with its own defaults list
            combo = self._compose([*base_key, line])
            others = [g for g in GROUPS if g != group and getattr(combo.app, g) != getattr(base.app, g)]
            got = None if others else getattr(combo.app, group)
        self._options[key] = got
        return got

    def _option_schema(self, group: str, result: Any) -> DictConfig | None:
        """The node an option file merges into, when Hydra would merge it into nothing else.

        That is the group's node of the primary schema for an option without a defaults list,
        or the stored ``/schema/<group>/<name>`` for one whose defaults list is just that
        schema ``@_here_`` and then ``_self_`` (the controller options). None otherwise.
        """
        if result is None or result.header.get("package") not in (None, group):
            return None
        entries = [d for d in (result.defaults_list or []) if getattr(d, "path", None) != "_self_"]
        if not entries:
            return self._schema[group] if group != "controller" else None
        last = result.defaults_list[-1]
        if len(entries) != 1 or getattr(last, "path", None) != "_self_":
            return None
        entry = entries[0]
        path = getattr(entry, "path", None) or ""
        if not path.startswith(f"/schema/{group}/") or entry.package != "" or getattr(entry, "optional", False):
            return None
        key = ("schema", path)
        node = self._options.get(key)
        if node is None:
            try:
                node = self.loader.repository.load_config(path.lstrip("/")).config
            except Exception:
                return None
            self._options[key] = node
        return node

    def _group_value(self, group: str, current: Any, ovs: tuple[Override, ...]) -> Any:
        """The group's dataclass with its value overrides merged as Hydra merges them."""
        key = (group, current, tuple(o.input_line for o in ovs))
        got = self._groups.get(key)
        if got is None:
            got = _plain_values(current, ovs)
        if got is None:
            node = OmegaConf.structured(current)
            _writable(node)
            for o in ovs:
                sub = o.key_or_group.split(".", 1)[1]
                try:
                    OmegaConf.update(node, sub, o.value(), merge=True)
                except Exception as exc:
                    raise BadInput(_value_error(o, exc, current)) from None
            try:
                got = OmegaConf.to_object(node)
            except ConfigError:
                raise
            except Exception as exc:
                raise BadInput(_value_error(ovs[0], exc)) from None
            self._groups[key] = got
        return got

    def resolve(self, overrides: Sequence[str], hydra_overrides: Sequence[str] = ()) -> tuple[Any, list[str], dict]:
        """The validated AppConfig of one job, its value overrides, and Hydra's runtime choices.

        Raises
        ------
        BadInput
            For an override that does not compose, an unknown key, a value of the wrong
            type or out of range.
        """
        composed: list[str] = list(hydra_overrides)
        choices: dict[str, str] = {}
        values: dict[str, list[Override]] = {}
        value_lines: list[str] = []
        for line in overrides:
            o = self.parse(line)
            key = o.key_or_group
            head = key.split(".", 1)[0]
            group = self._is_group(key)
            if o.is_delete():
                raise BadInput(f"{line}: deleting a key is not supported; set it to a value instead")
            if (o.is_add() or o.is_force_add()) and not group and not is_hydra(line):
                if not _schema_has(key):
                    raise BadInput(unknown_key(key))
                if o.is_add():
                    raise BadInput(f"{line}: {key} exists; drop the '+' to change it ({line.lstrip('+')})")
            if group and key in GROUPS and not o.is_add() and "${" not in line:
                choices[key] = line.lstrip("+")
            elif group or head not in GROUPS or "." not in key or "${" in line:
                if head not in GROUPS and head not in SETTINGS and not group and not is_hydra(line):
                    raise BadInput(unknown_key(key))
                composed.append(line)
            else:
                values.setdefault(head, []).append(o)
                value_lines.append(line.lstrip("+"))
        base_key = tuple(composed)
        base = self._base(base_key)
        app, runtime = base.app, dict(base.runtime)
        if choices:
            opts = {g: self._option(base_key, base, g, line) for g, line in choices.items()}
            if any(v is None for v in opts.values()):  # an option that needs the whole composition
                combo = self._base(base_key + tuple(choices.values()))
                app, runtime = combo.app, dict(combo.runtime)
            else:
                app = dataclasses.replace(app, **opts)
                runtime.update({g: line.split("=", 1)[1] for g, line in choices.items()})
        if values:
            changes = {g: self._group_value(g, getattr(app, g), tuple(ovs)) for g, ovs in values.items()}
            app = dataclasses.replace(app, **changes)
        return app, sorted(value_lines), runtime

    def check_reachable(self, config: Config) -> None:
        """Raise KinematicsError if the path leaves the workspace (once per distinct reference)."""
        from dualarm.simulation import check_reachable

        key = reference_key(config)
        if key not in self._reach:
            check_reachable(config)
            self._reach.add(key)

    # ------------------------------------------------------------------ jobs

    def job(
        self,
        overrides: Sequence[str],
        hydra_overrides: Sequence[str] = (),
        *,
        scenario: str = "",
        expect_failure: bool = False,
        check: bool = True,
        pending: dict[tuple, tuple[Config, Sequence[str]]] | None = None,
    ) -> Job:
        """One validated job from its task overrides (see :meth:`resolve`).

        With ``pending``, the reachability check is not made here: the job's config is
        added to it, once per distinct reference, for :meth:`plan` to check them together.
        """
        app, value_lines, runtime = self.resolve(overrides, hydra_overrides)
        config = app.config
        check_run(config, app.limits)  # before the reference is computed: a huge run is refused at once
        if check and pending is not None:
            key = reference_key(config)
            if key not in self._reach:
                pending.setdefault(key, (config, list(overrides)))
        elif check:
            try:
                self.check_reachable(config)
            except KinematicsError as exc:
                raise BadInput(self._culprit(overrides, hydra_overrides, exc)) from None
        return make_job(app, value_lines, runtime, overrides, scenario=scenario, expect_failure=expect_failure)

    def _culprit(self, overrides: Sequence[str], hydra_overrides: Sequence[str], exc: KinematicsError) -> str:
        """Name the value override that takes the path out of reach, when one alone does."""
        for line in overrides:
            o = self.parse(line)
            if self._is_group(o.key_or_group) or "." not in o.key_or_group:
                continue
            rest = [x for x in overrides if x != line]
            try:
                app, _, _ = self.resolve(rest, hydra_overrides)
                from dualarm.simulation import check_reachable

                check_reachable(app.config)
            except Exception:
                continue
            return f"{line.lstrip('+')}: with this value the path goes out of reach or through a singularity: {exc}"
        return describe(exc)

    def plan(
        self,
        jobs: Sequence[Sequence[str]],
        hydra_overrides: Sequence[str] = (),
        *,
        scenarios: Sequence[str] | None = None,
        expected: Sequence[bool] | None = None,
        reach: Callable[[list[Config]], Callable[[], list[str | None]]] | None = None,
        defer: bool = False,
    ) -> Plan:
        """Every job validated, in order (the first bad one raises, naming it).

        ``reach``, if given, checks the paths instead of this process: it takes one config
        per distinct reference and returns a function that gives, for each, None or why its
        path cannot be followed (the command line passes the engine's workers, which have
        the compiled kernel loaded, so that this process never loads numba). With ``defer``
        the plan is returned before that answer, as :attr:`Plan.pending`:
        :meth:`Plan.confirm` waits for it and raises its first problem.
        """
        out = []
        pending: dict[tuple, tuple[Config, Sequence[str]]] | None = {} if reach is not None else None
        for i, job in enumerate(jobs):
            try:
                out.append(
                    self.job(
                        job,
                        hydra_overrides,
                        scenario=scenarios[i] if scenarios else "",
                        expect_failure=bool(expected[i]) if expected else False,
                        pending=pending,
                    )
                )
            except (BadInput, ConfigError) as exc:
                where = f" (in the job {' '.join(job)})" if len(jobs) > 1 else ""
                raise BadInput(str(exc) + where) from None
        if not pending:
            return Plan(out)
        answer = reach([config for config, _ in pending.values()])

        def confirm() -> None:
            for (key, (_, job)), problem in zip(pending.items(), answer(), strict=True):
                if problem is not None:
                    where = f" (in the job {' '.join(job)})" if len(jobs) > 1 else ""
                    raise BadInput(self._culprit(job, hydra_overrides, KinematicsError(problem)) + where)
                self._reach.add(key)

        plan = Plan(out, pending=confirm)
        if not defer:
            plan.confirm()
        return plan

    def dictconfig(self, overrides: Sequence[str], hydra_overrides: Sequence[str] = ()) -> DictConfig:
        """The full composed DictConfig of one job (hydra node included), for Hydra callbacks."""
        return self.loader.load_configuration(
            self.config_name, overrides=[*hydra_overrides, *overrides], run_mode=RunMode.RUN
        )


def make_job(
    app: Any,
    value_lines: Sequence[str],
    runtime: dict[str, str],
    overrides: Sequence[str],
    *,
    scenario: str = "",
    expect_failure: bool = False,
) -> Job:
    """The :class:`~dualarm.engine.Job` of a validated AppConfig (its folder name from its choices)."""
    config = app.config
    parts = name_parts(config, value_lines)
    # Groups of Config that are no choice column (arm, sim) are named when not their default option.
    extra = [f"{g}={runtime[g]}" for g in ("arm", "sim") if runtime.get(g, "default") != "default"]
    from dualarm.io import config_hash

    cfg_hash = config_hash(config)
    name = run_name(extra + parts, cfg_hash)
    shown = [o for o in overrides if not override_key(o).startswith(("hydra", "rerun.url"))]
    return Job(
        config=config,
        study_dir=Path(app.out_root) / app.study,
        name=name,
        timeseries=app.timeseries,
        rerun=app.rerun,
        force=app.force,
        scenario=scenario,
        overrides=tuple(value_lines),
        command=" ".join(["dualarm", *(shlex.quote(o) for o in shown)]),
        expect_failure=expect_failure,
        run_id=cfg_hash,
    )


#: Field types whose values :func:`_plain_values` sets without OmegaConf, and the value
#: types each takes (as OmegaConf converts them: an int into a float field becomes a float).
_PLAIN = {int: (int,), float: (float, int), str: (str,), bool: (bool,)}


@functools.cache
def _field_types(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _plain_values(current: Any, ovs: Sequence[Override]) -> Any:
    """``current`` with the overrides' values, when each is a plain value for a plain field; else None.

    The common case of a sweep (``sim.seed=range(0,1000)``, ``controller.k=0.5``): the
    result is what OmegaConf's merge gives (the same conversions, then the dataclass's own
    checks), for a fraction of its cost (creating the typed node takes ~1 ms). Anything
    else (a nested key, a list, an interpolation, a value OmegaConf would convert or
    refuse) returns None, for OmegaConf to merge.
    """
    types = _field_types(type(current))
    changes = {}
    for o in ovs:
        sub = o.key_or_group.split(".", 1)[1]
        value = o.value()
        kind = types.get(sub)
        accepted = _PLAIN.get(kind)
        if accepted is None or "." in sub or isinstance(value, bool) != (kind is bool):
            return None
        if not isinstance(value, accepted):
            return None
        try:
            changes[sub] = float(value) if kind is float else value
        except OverflowError:  # an int beyond any float: OmegaConf's merge says so, naming the key
            return None
    return dataclasses.replace(current, **changes)


def _schema_has(key: str) -> bool:
    from dualarm.cli.errors import known_keys

    parent, _, leaf = key.rpartition(".")
    return leaf in known_keys(parent)


def _value_error(o: Override, exc: BaseException, node: Any = None) -> str:
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError

    if isinstance(exc, (ConfigKeyError, ConfigAttributeError)):
        text = unknown_key(o.key_or_group, node)
        if o.key_or_group.startswith("controller.") and node is not None:
            text += (
                ". A sweep over several controllers can set only the keys they all have; "
                "give the others per controller (a study file's scenarios, or one sweep per controller)"
            )
        return text
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return f"{o.key_or_group}: {text}"


def _check_hydra(cfg: DictConfig) -> None:
    """Checks of Hydra's own settings that Hydra leaves to the launcher."""
    launcher = cfg.hydra.get("launcher")
    ours = launcher is not None and "dualarm_launcher" in str(launcher.get("_target_", ""))
    if launcher is not None and "n_jobs" in launcher:
        n = launcher.n_jobs
        if n is not None and (not isinstance(n, int) or n == 0 or n < -1):
            raise BadInput(f"hydra.launcher.n_jobs: must be >= 1 (or -1 for one per core), got {n}")
    if ours and launcher.backend not in ("local", "ray"):
        raise BadInput(f"hydra.launcher.backend: must be local or ray, got {launcher.backend!r}")


# One planner per process: the command line, the sweeper and the launcher share its caches.
_planner: Planner | None = None
_plans: dict[tuple, Plan] = {}


def planner(loader: Any = None) -> Planner:
    """The process's planner (made on first use)."""
    global _planner
    if _planner is None:
        _planner = Planner(loader)
    return _planner


def _plan_key(hydra_overrides: Sequence[str], jobs: Sequence[Sequence[str]]) -> tuple:
    # Hydra adds hydra.mode=MULTIRUN to the overrides of a multirun: it does not change a job.
    hydra_key = tuple(o for o in hydra_overrides if not o.startswith("hydra.mode="))
    return hydra_key, tuple(tuple(j) for j in jobs)


def cached_plan(hydra_overrides: Sequence[str], jobs: Sequence[Sequence[str]]) -> Plan | None:
    """The plan made earlier in this process for exactly these overrides, if any."""
    return _plans.get(_plan_key(hydra_overrides, jobs))


def remember_plan(hydra_overrides: Sequence[str], jobs: Sequence[Sequence[str]], plan: Plan) -> None:
    """Keep a plan for the sweeper and the launcher of this process."""
    _plans[_plan_key(hydra_overrides, jobs)] = plan


def compose(overrides: Sequence[str] = ()) -> Config:
    """The :class:`~dualarm.config.Config` that ``dualarm OVERRIDES`` would run.

    Examples
    --------
    >>> cfg = compose(["path=square", "controller=pd", "noise=encoder"])
    """
    _, task = split_hydra(overrides)
    app, _, _ = planner().resolve(task)
    return app.config
