"""The planner's fast composition (:mod:`dualarm.cli.compose`) is exactly Hydra's.

The planner composes each combination of choices once and merges value overrides into
the typed group nodes itself; every job must still get the configuration Hydra composes
for it from scratch (the config hash, the run folder and resume all depend on it).
"""

from __future__ import annotations

import itertools

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from dualarm.cli.compose import Planner
from dualarm.cli.compose import compose as compose_config
from dualarm.cli.errors import BadInput
from dualarm.cli.loader import VERSION_BASE
from dualarm.cli.schema import to_app_config
from dualarm.config import ConfigError
from dualarm.locations import CONF_DIR
from dualarm.store import config_hash

OPTIONS = sorted(
    (group.name, opt.stem)
    for group in CONF_DIR.iterdir()
    if group.is_dir()
    for opt in group.glob("*.yaml")
    if (group.name, opt.stem) != ("object", "paper_literal")  # refused by design (test_config_groups)
)


@pytest.fixture(scope="module")
def hydra_compose():
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), **VERSION_BASE):
        yield lambda overrides: to_app_config(compose("config", overrides=list(overrides)))
    GlobalHydra.instance().clear()


@pytest.fixture(scope="module")
def planner():
    return Planner()


@pytest.mark.parametrize(("group", "option"), OPTIONS)
def test_every_option_matches_hydra(planner, hydra_compose, group, option):
    overrides = [f"{group}={option}"]
    app, values, _ = planner.resolve(overrides)
    assert app == hydra_compose(overrides) and values == []


VALUES = [
    ["controller.eps=0.01"],
    ["controller=pd", "controller.kp=[1000,1000,200]"],  # ints in a list of floats: converted like Hydra
    ["sim.seed=12", "sim.duration=2"],  # an int for a float field
    ["path=square", "path.corner_radius=0.05", "payload.mass=2"],
    ["sensor=encoder", "sensor.cutoff_hz=25"],
    ["uncertainty=model_error", "uncertainty.friction=[0.1,0,0]"],
    ["rerun=off", "study=x", "out_root=/tmp/y", "timeseries=false", "force=true"],
    ["controller=smc_sat", "controller.name=custom"],
    ["++payload.mass=3"],
    ["limits.max_runs=7", "rerun.chunk_steps=50"],
    # plain values of plain fields (the planner's fast path): bool, str, int, float, int -> float
    ["object.contact=false", "sensor.velocity=ideal", "sim.substeps=4", "object.mu=0.8", "object.k_e=600"],
]


@pytest.mark.parametrize("overrides", VALUES, ids=[" ".join(v) for v in VALUES])
def test_value_overrides_match_hydra(planner, hydra_compose, overrides):
    app, values, _ = planner.resolve(overrides)
    assert app == hydra_compose(overrides)
    simulation_values = [o.lstrip("+") for o in overrides if "." in o.split("=")[0] and o.split("=")[0].lstrip("+")
                         .split(".")[0] not in ("rerun", "limits")]  # fmt: skip
    assert values == sorted(simulation_values)


def test_combinations_match_hydra(planner, hydra_compose):
    """Options of several groups together, with values on top (the cache is per option, the merge per job)."""
    for path, ctrl, noise, dist in itertools.product(
        ("circle", "square"), ("smc", "pd", "smc_tanh"), ("ideal", "gaussian_paper"), ("none", "force_pulse")
    ):
        ovs = [f"path={path}", f"controller={ctrl}", f"sensor={noise}", f"disturbance={dist}", "sim.seed=3"]
        assert planner.resolve(ovs)[0] == hydra_compose(ovs), ovs
    # the plant-side groups, one option extending another (servo_delayed: servo's values, then its own)
    for act, sensor, fric in itertools.product(("ideal", "servo_delayed"), ("enc12", "ideal"), ("none", "stribeck")):
        ovs = [f"actuator={act}", f"sensor={sensor}", f"joint_friction={fric}", "actuator.delay=2"
               if act != "ideal" else "sensor.sigma=0.001", "uncertainty=friction_unknown"]  # fmt: skip
        assert planner.resolve(ovs)[0] == hydra_compose(ovs), ovs


def test_the_python_api_composes_like_the_command_line(hydra_compose):
    import dualarm
    from dualarm import Config, ConfigError

    cfg = compose_config(["path=square", "controller=pd", "sensor=encoder"])
    assert cfg == hydra_compose(["path=square", "controller=pd", "sensor=encoder"]).config
    # the package's own entry point, and presets by name in replace()
    assert dualarm.compose(["path=square", "controller=pd", "sensor=encoder"]) == cfg
    assert Config().replace(path="square", controller="pd", sensor="encoder") == cfg
    assert Config().replace(path=dict(kind="square")).path.name == "square"  # named by its kind, not "circle"
    with pytest.raises(ConfigError, match="controller: no such option; available: .*pd_tuned"):
        Config().replace(controller="nosuch")


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["path=triangle"], "path=triangle: no such option; available: circle, square"),
        (["payload.mas=2"], "payload.mas: unknown key 'mas'; known keys of payload: name, mass"),
        (["+payload.extra=1"], "payload.extra: unknown key 'extra'; known keys of payload: name, mass"),
        (["+foo=bar"], "foo: unknown key 'foo'; known keys: arm, object"),
        (["++foo=1"], "foo: unknown key 'foo'"),
        (["+bogus_group=x"], "bogus_group: unknown key 'bogus_group'"),
        (["+payload.mass=2"], "+payload.mass=2: payload.mass exists; drop the '+'"),
        (["~payload.mass"], "deleting a key is not supported"),
        (["sim.seed=1180591620717411303424"], "sim.seed: must be >= 0 and below 2**63"),
        (["sim.substeps=two"], "sim.substeps"),
        (["hydra/launcher=nope"], "hydra/launcher=nope: no such option; available: basic, dualarm"),
        (["hydra.foo=1"], "hydra.foo: unknown key 'foo'"),
        (["hydra.launcher.n_jobs=0"], "hydra.launcher.n_jobs: must be >= 1 (or -1 for one per core), got 0"),
        (["hydra.launcher.n_jobs=abc"], "hydra.launcher.n_jobs"),
        (["path.name=é"], "path.name"),
    ],
)
def test_bad_overrides_name_the_key(planner, overrides, message):
    from dualarm.cli.compose import split_hydra

    hydra_ovs, task = split_hydra(overrides)
    with pytest.raises((BadInput, ConfigError)) as info:
        planner.job(task, hydra_ovs)
    assert message in str(info.value), str(info.value)


def test_a_value_that_takes_the_path_out_of_reach_is_named(planner):
    """``payload.mass=1000`` takes the path out of reach: the message names the value, not only 'path'."""
    with pytest.raises(BadInput) as info:
        planner.job(["payload.mass=1000"])
    assert str(info.value).startswith("payload.mass=1000: with this value the path goes out of reach")


def test_glob_sweeps_every_option(planner):
    jobs = planner.expand(["controller=glob(*)"], multirun=True)
    assert sorted(j[0] for j in jobs) == sorted(
        f"controller={o.stem}" for o in (CONF_DIR / "controller").glob("*.yaml")
    )


def test_too_many_runs_are_refused_before_they_are_listed(planner):
    with pytest.raises(
        BadInput, match=r"limits.max_runs: the sweep has 1,000,000 runs, more than the limit of 100,000"
    ):
        planner.expand(["sim.seed=range(0,1000000)"], multirun=True)
    assert len(planner.expand(["sim.seed=range(0,20)", "limits.max_runs=20"], multirun=True)) == 20


PLAIN = [
    ["sim.seed=7"],
    ["sim.dt=1"],  # an int for a float field: a float, as OmegaConf converts it
    ["sim.duration=2.5", "sim.substeps=3"],
    ["object.contact=false"],
    ["sensor.velocity=ideal"],
    ["payload.mass=0"],  # the dataclass's own check refuses it, on both paths
    ["sim.seed=3.5"],  # not plain for an int field: OmegaConf says why
    ["sim.seed=abc"],
    ["object.contact=1"],  # an int for a bool field: OmegaConf's rule, not ours
    ["sim.seed=true"],  # a bool for an int field (a bool is an int in Python)
    ["sim.initial_offset=[0.01,0,0]"],  # a list: OmegaConf
    ["controller.lam=[5,5,5]"],
    ["payload.mass=1" + "0" * 400],  # an int beyond any float, for a float field
]


@pytest.mark.parametrize("overrides", PLAIN, ids=[" ".join(v) for v in PLAIN])
def test_the_fast_merge_of_plain_values_is_omegaconfs(monkeypatch, overrides):
    """Plain values merged without OmegaConf give the same dataclass, or the same error, as OmegaConf's merge."""
    from dualarm.cli import compose as mod

    def outcome(planner):
        try:
            app = planner.resolve(overrides)[0]
            return app, config_hash(app.config)  # the hash too: 1 and 1.0 are equal, their JSON is not
        except (BadInput, ConfigError) as exc:
            return f"{type(exc).__name__}: {exc}"

    fast = outcome(Planner())
    monkeypatch.setattr(mod, "_plain_values", lambda current, ovs: None)  # always OmegaConf's merge
    assert outcome(Planner()) == fast


def test_the_fast_merge_takes_only_plain_values():
    from dualarm.cli.compose import _plain_values
    from dualarm.config import ObjectConfig, SimSettings

    planner = Planner()
    parse = planner.parse
    assert _plain_values(SimSettings(), [parse("sim.seed=4")]) == SimSettings(seed=4)
    dt = _plain_values(SimSettings(), [parse("sim.dt=1")]).dt
    assert dt == 1.0 and type(dt) is float
    assert _plain_values(SimSettings(), [parse("sim.seed=3.5")]) is None
    assert _plain_values(ObjectConfig(), [parse("object.contact=1")]) is None
    assert _plain_values(SimSettings(), [parse("sim.initial_offset=[0.01,0,0]")]) is None


def _count_compositions(monkeypatch, argv, tmp_path) -> int:
    """Hydra compositions the ``dualarm`` command makes for ``argv``.

    Counted where every composition of Hydra's config loader goes through, whoever asks for it
    (the planner, ``hydra.main``, a launcher's ``load_sweep_config``): its private
    ``_load_configuration_impl``, the same in Hydra 1.3 and 1.4.
    """
    from dualarm.cli import main
    from dualarm.cli.loader import config_loader

    calls = []
    impl = type(config_loader())  # Hydra's ConfigLoader class: the one hydra.main uses too
    original = impl._load_configuration_impl

    def counted(self, *args, **kwargs):
        calls.append(kwargs.get("overrides"))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(impl, "_load_configuration_impl", counted)
    with pytest.raises(SystemExit) as exit_:
        main([*argv, f"out_root={tmp_path}", "sim.duration=0.02", "rerun=off", "timeseries=false"])
    assert exit_.value.code == 0
    return len(calls)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        ([], 0),  # one run: read from conf/ by the presets, run on the engine
        (["-m", "controller=smc,pd", "path=circle,square"], 0),  # a sweep: likewise, every job
        (["-m", "controller=smc,pd", "path=circle,square", "hydra.launcher.n_jobs=1"], 0),  # the engine's own setting
        # Hydra's own settings: composed once to check them, then hydra.main's (two in Hydra 1.3, which
        # reads hydra.mode first; one in 1.4)
        (["hydra.job.chdir=false"], 3),
        (
            ["-m", "controller=smc,pd", "path=circle,square", "hydra.job.chdir=false"],
            3,
        ),  # the dualarm launcher: 0 a job
        # Hydra's basic launcher composes each job once to run it; the choice itself is checked by listing
        (["-m", "controller=smc,pd", "path=circle,square", "hydra/launcher=basic"], 2 + 4),
    ],
    ids=["one run", "sweep", "sweep n_jobs", "one run via hydra", "sweep via hydra", "sweep basic launcher"],
)
def test_each_job_is_composed_at_most_once(monkeypatch, tmp_path, argv, expected):
    # a ceiling: the counts are Hydra 1.3's, and a newer Hydra may compose less often on its side
    assert _count_compositions(monkeypatch, argv, tmp_path) <= expected


@pytest.mark.parametrize(
    "line",
    ["sim.seed=0", "sim.seed=17", "sim.seed=-3", "controller.k=10", "a.b.c=12345678901234567890",
     "sim.seed=007", "sim.seed=1_0", "+sim.seed=3", "sim.seed=5 ", "sim.seed=1.0", "seed=4"],
)  # fmt: skip
def test_an_integer_override_is_parsed_as_hydra_parses_it(line):
    """``group.key=<int>`` is made without Hydra's grammar (a seed sweep has one string per seed): the same
    Override as Hydra's parser gives, and every other string goes to that parser."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from dualarm.cli import loader

    assert loader.parse(line) == OverridesParser.create().parse_overrides([line])[0]
