"""Frozen parameter dataclasses for every configuration group.

Each dataclass is the *schema* of one Hydra config group (``conf/<group>/``) and,
at the same time, the plain Python configuration that :func:`dualarm.simulate`
takes. Every default value is written exactly once: here. The YAML options in
``conf/`` only state what an option changes relative to these defaults.

Units are SI throughout: metres, kilograms, seconds, radians, newtons.
Sources are given as "MODEL §n" (the project's model specification, summarised in
the README) or "paper Table 1" (Ramezani, Shahbazian and Salahshoor, "Position-force
control of a 3-DOF dual cooperative arm using the sliding mode approach").

Validation runs in ``__post_init__``: a bad value raises :class:`ConfigError` naming
the key (``payload.mass``) and the problem, before any simulation starts.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from dualarm.controllers import ControllerConfig

Vec3 = tuple[float, float, float]


class ConfigError(ValueError):
    """A configuration value is invalid.

    Parameters
    ----------
    key : str
        Dotted key of the offending value, e.g. ``"payload.mass"``.
    problem : str
        What is wrong and, where useful, what to do instead.
    """

    def __init__(self, key: str, problem: str) -> None:
        self.key = key
        self.problem = problem
        super().__init__(f"{key}: {problem}")


class KinematicsError(ValueError):
    """A target point is out of reach, or too close to a singular configuration.

    ``index`` is the position, in the batch of targets, of the first bad one (``()``
    for a single target, ``None`` when not known). Defined here, beside
    :class:`ConfigError`, so that the command line can catch it without loading numba
    (``dualarm.model.arm`` re-exports it).
    """

    def __init__(self, message: str, index: tuple[int, ...] | None = None) -> None:
        super().__init__(message)
        self.index = index


@functools.lru_cache(maxsize=4096)
def _group_dict(group: Any) -> dict[str, Any]:
    """One group's fields as plain values (tuples as lists); cached per (frozen, hashable) group."""
    return {f.name: list(v) if isinstance(v := getattr(group, f.name), tuple) else v for f in dataclasses.fields(group)}


def _vec3(obj: Any, name: str, key: str) -> None:
    """Coerce a list-like field to a tuple of three floats (in place, frozen-safe)."""
    value = getattr(obj, name)
    try:
        vec = tuple(float(v) for v in value)
    except TypeError as exc:
        raise ConfigError(f"{key}.{name}", f"expected a list of 3 numbers, got {value!r}") from exc
    if len(vec) != 3:
        raise ConfigError(f"{key}.{name}", f"expected 3 values, got {len(vec)}")
    if not all(math.isfinite(v) for v in vec):
        raise ConfigError(f"{key}.{name}", f"values must be finite, got {vec}")
    object.__setattr__(obj, name, vec)


def _positive(obj: Any, key: str, *names: str, allow_zero: bool = False) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, tuple):
            bad = [v for v in value if (v < 0 if allow_zero else v <= 0) or not math.isfinite(v)]
        else:
            bad = [] if math.isfinite(value) and (value >= 0 if allow_zero else value > 0) else [value]
        if bad:
            need = "must be >= 0" if allow_zero else "must be > 0"
            raise ConfigError(f"{key}.{name}", f"{need}, got {value}")


def _choice(obj: Any, key: str, name: str, options: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in options:
        raise ConfigError(f"{key}.{name}", f"must be one of {', '.join(options)}; got {value!r}")


@dataclass(frozen=True)
class ArmConfig:
    """Geometry and inertia of each of the two identical 3-DOF arms (MODEL §1-2).

    Links 2 and 3 are uniform slender rods; link 1 is a column on the yaw axis that
    adds only the yaw inertia ``I1``. ``Jm`` is the rotor (armature) inertia added to
    every diagonal entry of M.
    """

    l1: float = 0.2  # [m] column height, shoulder above base (paper Table 1, L1)
    l2: float = 0.4  # [m] upper arm (paper Table 1, L2)
    l3: float = 0.5  # [m] forearm (paper Table 1, L3)
    m1: float = 0.2  # [kg] column; only enters through I1 (paper Table 1, m1)
    m2: float = 0.5  # [kg] upper arm (paper Table 1, m2)
    m3: float = 0.5  # [kg] forearm (paper Table 1, m3)
    I1: float = 0.0  # [kg m^2] column yaw inertia (paper gives none; MODEL §2)
    Jm: float = 1e-3  # [kg m^2] rotor inertia per joint (MODEL §2)
    base_separation: float = 0.1  # [m] distance d between the two bases (paper Table 1, d)
    elbow: int = -1  # IK branch: -1 elbow up, +1 elbow down (MODEL §1)

    def __post_init__(self) -> None:
        _positive(self, "arm", "l1", "l2", "l3", "m2", "m3", "base_separation")
        _positive(self, "arm", "m1", "I1", "Jm", allow_zero=True)
        if self.elbow not in (-1, 1):
            raise ConfigError("arm.elbow", f"must be -1 (elbow up) or +1 (elbow down); got {self.elbow}")


@dataclass(frozen=True)
class ObjectConfig:
    """The carried object and the grasp contacts (MODEL §3): a unilateral normal spring-damper and a
    tangential spring-damper limited by a Coulomb cone, ``|F_t| <= mu F_n`` (stick-slip, see
    :mod:`dualarm.kernel`). A contact whose accumulated slip passes ``slip_limit`` has let the object
    go: the run fails with "object slipped".

    Damping is not given by the paper. It is set from a damping ratio ``zeta`` on the
    object's modes between the two end-effectors held fixed: normal mode
    ``c_e = zeta * sqrt(2 k_e m_o)`` per contact and tangential mode
    ``c_t = zeta * sqrt(2 k_t m_o)`` per contact (``m_o`` the payload mass at start),
    so that the damping scales with the stiffness as the presets change it.
    """

    name: str = "default"
    length: float = 0.1  # [m] distance between the two end faces L_o (MODEL §3)
    k_e: float = 500.0  # [N/m] normal contact stiffness (MODEL §3: 500, not the literal 50)
    k_t: float = 5000.0  # [N/m] tangential grasp spring; 1 kg sags 1 mm (pre-compensated)
    zeta: float = 0.7  # [-] damping ratio of the object's grasp modes (MODEL §3)
    squeeze_force: float = 5.0  # [N] desired normal force F_d per contact (paper §4)
    # [-] Coulomb friction at each contact (|F_t| <= mu F_n). Holding 1 kg with 5 N per side needs
    # mu >= m g / (2 F_d) = 0.98 at rest, and more while the object accelerates (measured mu_req:
    # 1.2 on the circle, about 2 on the square). 1.5 is a soft elastomer fingertip pad (silicone,
    # polyurethane) on a dry rigid object, mu = 1-2: half again the static need, short of the square's.
    mu: float = 1.5
    slip_limit: float = 0.005  # [m] slip at a contact that loses the object (half the 10 mm squeeze compression)
    contact: bool = True  # false: the arms move without touching the object (no contact forces, no grasp checks)

    def __post_init__(self) -> None:
        _positive(self, "object", "length", "k_e", "k_t", "squeeze_force", "mu", "slip_limit")
        _positive(self, "object", "zeta", allow_zero=True)
        if self.squeeze_force / self.k_e >= self.length / 2:
            raise ConfigError(
                "object.k_e",
                f"a squeeze of {self.squeeze_force} N needs {self.squeeze_force / self.k_e:.3f} m of "
                f"compression at k_e={self.k_e} N/m, which is at least half the object "
                f"length {self.length} m; the end-effectors would cross. Raise k_e.",
            )


@dataclass(frozen=True)
class PayloadConfig:
    """Mass of the carried object m_o (paper Table 1: 1 kg)."""

    name: str = "nominal"
    mass: float = 1.0  # [kg]

    def __post_init__(self) -> None:
        _positive(self, "payload", "mass")


@dataclass(frozen=True)
class PathConfig:
    """The object's desired path (MODEL §4). The paper gives no geometry or timing.

    ``kind`` is ``circle`` (radius ``radius``) or ``square`` (side ``side`` with
    corners rounded to ``corner_radius``), both horizontal, centred at ``center``,
    run counter-clockwise seen from above over one lap of ``lap_time`` with a
    quintic rest-to-rest timing law, then held.
    """

    name: str = "circle"
    kind: str = "circle"
    center: Vec3 = (0.0, 0.5, 0.3)  # [m] world frame
    radius: float = 0.1  # [m] circle radius
    side: float = 0.2  # [m] square side
    corner_radius: float = 0.03  # [m] square corner rounding
    lap_time: float = 4.0  # [s] one lap, rest to rest

    def __post_init__(self) -> None:
        _choice(self, "path", "kind", ("circle", "square"))
        _vec3(self, "center", "path")
        # corner_radius > 0: sharp corners would make the reference velocity jump
        _positive(self, "path", "radius", "side", "lap_time", "corner_radius")
        if 2 * self.corner_radius > self.side:
            raise ConfigError(
                "path.corner_radius", f"must be at most side/2 = {self.side / 2}; got {self.corner_radius}"
            )


@dataclass(frozen=True)
class DisturbanceConfig:
    """Disturbances on the object (MODEL §6), sampled at the control rate.

    A payload step adds ``payload_step_weight`` newtons of weight (mass and inertia
    ``weight / g``) at ``payload_step_time``. A force pulse adds ``pulse_force`` on the
    object from ``pulse_start`` for ``pulse_duration``. Zero values mean no
    disturbance.
    """

    name: str = "none"
    payload_step_weight: float = 0.0  # [N] paper: 1 N
    payload_step_time: float = 2.3  # [s] paper: "around the time of 2.3 seconds"
    pulse_force: Vec3 = (0.0, 0.0, 0.0)  # [N] world frame
    pulse_start: float = 2.0  # [s]
    pulse_duration: float = 0.1  # [s]

    def __post_init__(self) -> None:
        _vec3(self, "pulse_force", "disturbance")
        _positive(self, "disturbance", "payload_step_weight", "payload_step_time", "pulse_start", allow_zero=True)
        _positive(self, "disturbance", "pulse_duration")

    @property
    def start_time(self) -> float | None:
        """Time [s] of the first disturbance, or None when there is none."""
        times = []
        if self.payload_step_weight > 0:
            times.append(self.payload_step_time)
        if any(self.pulse_force):
            times.append(self.pulse_start)
        return min(times) if times else None


@dataclass(frozen=True)
class NoiseConfig:
    """Joint-angle sensor (MODEL §6).

    ``sigma`` is the standard deviation of Gaussian noise on every measured angle.
    ``velocity`` is ``ideal`` (the true joint rate) or ``filtered_difference``: the
    backward difference of the measured angles through a first-order low-pass
    filter with cut-off ``cutoff_hz``. With ``sigma = 0`` and ``ideal`` the sensor is
    ideal.
    """

    name: str = "none"
    sigma: float = 0.0  # [rad]
    velocity: str = "ideal"  # ideal | filtered_difference
    cutoff_hz: float = 50.0  # [Hz] velocity filter cut-off

    def __post_init__(self) -> None:
        _positive(self, "noise", "sigma", allow_zero=True)
        _positive(self, "noise", "cutoff_hz")
        _choice(self, "noise", "velocity", ("ideal", "filtered_difference"))


@dataclass(frozen=True)
class UncertaintyConfig:
    """Parametric model error (MODEL §6): the controller's model against the plant.

    The controller's link masses are ``link_mass_scale`` times the plant's, and its
    payload estimate (used to pre-compensate the grasp sag and in the desired force)
    is ``payload_scale`` times the plant's. ``friction`` is the plant's viscous joint
    friction B, which no controller models.
    """

    name: str = "none"
    link_mass_scale: float = 1.0  # [-]
    payload_scale: float = 1.0  # [-]
    friction: Vec3 = (0.0, 0.0, 0.0)  # [N m s/rad] plant viscous friction per joint

    def __post_init__(self) -> None:
        _vec3(self, "friction", "uncertainty")
        _positive(self, "uncertainty", "link_mass_scale", "payload_scale")
        _positive(self, "uncertainty", "friction", allow_zero=True)


@dataclass(frozen=True)
class SimSettings:
    """Time stepping (MODEL §7) and the run's seed."""

    duration: float = 5.0  # [s] one 4 s lap, then a hold
    dt: float = 1e-3  # [s] control period T_s (zero-order hold); belongs to the controller
    substeps: int = (
        2  # RK4 substeps per control period; doubling it changes every ISE < 1 % (tests/test_convergence.py)
    )
    seed: int = 0  # seeds the sensor-noise generator
    initial_offset: Vec3 = (0.0, 0.0, 0.0)  # [rad] initial joint error added to both arms
    gravity: float = 9.81  # [m/s^2]

    def __post_init__(self) -> None:
        _positive(self, "sim", "duration", "dt", "gravity")
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise ConfigError("sim.substeps", f"must be an integer >= 1, got {self.substeps!r}")
        if self.dt > self.duration:
            raise ConfigError("sim.dt", f"must not exceed sim.duration ({self.duration} s); got {self.dt}")
        if not 0 <= self.seed < 2**63:  # numpy's generator takes any, but the metrics table stores int64
            raise ConfigError("sim.seed", f"must be >= 0 and below 2**63 (a 64-bit integer), got {self.seed}")
        _vec3(self, "initial_offset", "sim")


def _default_controller() -> Any:
    from dualarm import controllers

    return controllers.default()


@dataclass(frozen=True)
class Config:
    """A whole simulation: one option of every group."""

    arm: ArmConfig = field(default_factory=ArmConfig)
    object: ObjectConfig = field(default_factory=ObjectConfig)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    path: PathConfig = field(default_factory=PathConfig)
    controller: ControllerConfig = field(default_factory=_default_controller)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    uncertainty: UncertaintyConfig = field(default_factory=UncertaintyConfig)
    sim: SimSettings = field(default_factory=SimSettings)

    def replace(self, **groups: Any) -> Config:
        """Return a copy with some fields of some groups changed, or some groups replaced.

        Parameters
        ----------
        **groups
            ``group=dict(field=value, ...)``, ``group=<dataclass instance>``, or
            ``group="<preset>"``: the option of ``conf/<group>/`` by that name, as the
            command line composes it (``replace(controller="pd")``). A dict that changes a
            group's ``kind`` and not its ``name`` names it by its kind; a controller of
            another kind takes that kind's gains dataclass and defaults.

        Raises
        ------
        ConfigError
            For an unknown group, an unknown key or a bad value, naming it.

        Examples
        --------
        >>> cfg = Config().replace(controller="pd", sim=dict(duration=1.0))
        >>> cfg = Config().replace(path=dict(kind="square"))  # named "square"
        """
        names = {f.name for f in dataclasses.fields(self)}
        changes = {}
        for group, value in groups.items():
            if group not in names:
                raise ConfigError(group, f"unknown group; known: {', '.join(sorted(names))}")
            current = getattr(self, group)
            if isinstance(value, str):
                from dualarm.cli.compose import compose  # the presets are Hydra's YAML options
                from dualarm.cli.errors import BadInput

                try:
                    changes[group] = getattr(compose([f"{group}={value}"]), group)
                except BadInput as exc:  # an unknown preset: a ConfigError like every bad value here
                    raise ConfigError(group, str(exc).split(": ", 1)[-1]) from None
            elif dataclasses.is_dataclass(value):
                changes[group] = value
            elif isinstance(value, dict):
                value = dict(value)
                if "kind" in value and value["kind"] != current.kind and "name" not in value:
                    value["name"] = value["kind"]
                if group == "controller" and value.get("kind", current.kind) != current.kind:
                    from dualarm import controllers

                    changes[group] = controllers.build(value)
                    continue
                known = {f.name for f in dataclasses.fields(current)}
                unknown = sorted(set(value) - known)
                if unknown:
                    raise ConfigError(f"{group}.{unknown[0]}", f"unknown key; known: {', '.join(sorted(known))}")
                changes[group] = dataclasses.replace(current, **value)
            else:
                raise ConfigError(
                    group, f"give a dict of fields, a {type(current).__name__}, or a preset name; got {value!r}"
                )
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain nested dicts and lists (JSON-serialisable)."""
        out = {}
        for f in dataclasses.fields(self):
            cached = _group_dict(getattr(self, f.name))  # groups repeat across the runs of a sweep
            out[f.name] = {k: list(v) if isinstance(v, list) else v for k, v in cached.items()}
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        """Build a validated Config from nested dicts (as :meth:`to_dict` gives).

        Unknown groups or keys raise :class:`ConfigError`.
        """
        groups = {f.name: f.type for f in dataclasses.fields(cls)}
        kwargs = {}
        for group, values in data.items():
            if group not in groups:
                raise ConfigError(group, f"unknown group; known: {', '.join(groups)}")
            if group == "controller":
                from dualarm import controllers

                kwargs[group] = controllers.build(values)
                continue
            schema = type(getattr(cls(), group))
            known = {f.name for f in dataclasses.fields(schema)}
            unknown = set(values) - known
            if unknown:
                raise ConfigError(f"{group}.{sorted(unknown)[0]}", f"unknown key; known: {', '.join(sorted(known))}")
            kwargs[group] = schema(**values)
        return cls(**kwargs)

    @property
    def choices(self) -> dict[str, str]:
        """The option name of every group, e.g. ``{"path": "circle", ...}``."""
        return {
            "path": self.path.name,
            "controller": self.controller.name,
            "disturbance": self.disturbance.name,
            "noise": self.noise.name,
            "payload": self.payload.name,
            "uncertainty": self.uncertainty.name,
            "object": self.object.name,
            "seed": str(self.sim.seed),
        }


def n_steps(cfg: Config) -> int:
    """Control instants of a run: ``round(duration / dt) + 1`` (t = 0 included)."""
    return int(round(cfg.sim.duration / cfg.sim.dt)) + 1


def reference_key(cfg: Config) -> tuple:
    """What a run's reference (:func:`dualarm.simulation.reference`) depends on.

    Runs with equal keys share one reference: the path, the arms, the object and the
    (estimated) payload, the time grid and gravity; not the controller, the noise, the
    disturbance or the seed.
    """
    s = cfg.sim
    return (cfg.path, cfg.arm, cfg.object, cfg.payload, cfg.uncertainty.payload_scale, s.duration, s.dt, s.gravity)
