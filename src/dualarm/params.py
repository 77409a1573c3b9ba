"""The parameters of the simple config groups, the base of the kinded ones, and the checks they share.

Each dataclass is the *schema* of one Hydra config group (``conf/<group>/``) and, at the
same time, plain Python configuration. Every default value is written exactly once: here,
or in the dataclass of a kind (:mod:`dualarm.controllers`, :mod:`dualarm.paths`,
:mod:`dualarm.disturbances`). The YAML options in ``conf/`` only state what an option changes
relative to these defaults. :class:`dualarm.config.Config` puts one option of every group
together.

Units are SI throughout: metres, kilograms, seconds, radians, newtons.
Sources are given as "MODEL §n" (the project's model specification, summarised in
docs/model.md) or "paper Table 1" (Ramezani, Shahbazian and Salahshoor, "Position-force
control of a 3-DOF dual cooperative arm using the sliding mode approach").

Validation runs in ``__post_init__``: a bad value raises :class:`ConfigError` naming
the key (``payload.mass``) and the problem, before any simulation starts.

This module imports nothing of dualarm.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any, ClassVar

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


def _vec3(obj: Any, name: str, key: str, allow_inf: bool = False) -> None:
    """Coerce a list-like field to a tuple of three floats (in place, frozen-safe): :func:`_vec` with n = 3."""
    _vec(obj, name, key, 3, allow_inf)


def _vec(obj: Any, name: str, key: str, n: int, allow_inf: bool = False) -> None:
    """Coerce a list-like field to a tuple of ``n`` floats (in place, frozen-safe).

    ``allow_inf``: +inf is a value (a limit that is off); NaN and -inf never are.
    """
    value = getattr(obj, name)
    try:
        vec = tuple(float(v) for v in value)
    except TypeError as exc:
        hint = (
            f": one value per joint, e.g. {name}=({', '.join([repr(value)] * n)})"
            if isinstance(value, (int, float))
            else ""
        )
        raise ConfigError(f"{key}.{name}", f"expected a list of {n} numbers, got {value!r}{hint}") from exc
    if len(vec) != n:
        raise ConfigError(f"{key}.{name}", f"expected {n} values, got {len(vec)}")
    if not all(math.isfinite(v) or (allow_inf and v == math.inf) for v in vec):
        need = "finite or inf (off)" if allow_inf else "finite"
        raise ConfigError(f"{key}.{name}", f"values must be {need}, got {vec}")
    object.__setattr__(obj, name, vec)


def _positive(obj: Any, key: str, *names: str, allow_zero: bool = False, allow_inf: bool = False) -> None:
    """Check that fields (numbers or tuples of them) are > 0 (``allow_zero``: >= 0), finite (``allow_inf``: or inf)."""

    def ok(v: float) -> bool:
        return (v >= 0 if allow_zero else v > 0) and (math.isfinite(v) or (allow_inf and v == math.inf))

    for name in names:
        value = getattr(obj, name)
        bad = [v for v in value if not ok(v)] if isinstance(value, tuple) else ([] if ok(value) else [value])
        if bad:
            need = "must be >= 0" if allow_zero else "must be > 0"
            raise ConfigError(f"{key}.{name}", f"{need}{' (inf: off)' if allow_inf else ''}, got {value}")


def _choice(obj: Any, key: str, name: str, options: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in options:
        raise ConfigError(f"{key}.{name}", f"must be one of {', '.join(options)}; got {value!r}")


@dataclass(frozen=True)
class KindConfig:
    """What every option of a kinded group has: its preset name and its kind.

    A kinded group (``controller``, ``path``, ``disturbance``) has one dataclass per kind, a
    subclass of the group's base class (a direct subclass of this one) whose ``kind`` defaults
    to its own name; a registry (:class:`dualarm.units.Registry`) maps each kind to it. The
    group's base class is the schema the command line types the group with; an instance of a
    kind's class must carry that kind. A list given for a field (as OmegaConf gives a
    ``tuple`` field) becomes a tuple, so that the config stays hashable.
    """

    name: str = ""  # the preset's name (the group's option)
    kind: str = ""  # the kind of unit it builds (its registry's name)
    #: The config group, for the keys named in errors.
    group: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if isinstance(value := getattr(self, f.name), list):
                object.__setattr__(self, f.name, tuple(value))
        group = self.group or "kind"
        if not self.kind or not isinstance(self.kind, str):
            raise ConfigError(f"{group}.kind", f"must name a {group} kind, got {self.kind!r}")
        own = type(self).__dataclass_fields__["kind"].default
        if type(self).__mro__[1] is not KindConfig and self.kind != own:
            raise ConfigError(
                f"{group}.kind",
                f"is {self.kind!r}, but this is the {group} of kind {own!r}; choose the {group} by its preset "
                f"({group}={self.kind}) or replace({group}=dict(kind={self.kind!r})) instead",
            )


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
    :mod:`dualarm.sim.kernel`). A contact whose accumulated slip passes ``slip_limit`` has let the object
    go: the run fails with "object slipped".

    Damping is not given by the paper. It is set from a damping ratio ``zeta`` on the
    object's modes between the two end-effectors held fixed: normal mode
    ``c_e = zeta * sqrt(2 k_e m_o)`` per contact and tangential mode
    ``c_t = zeta * sqrt(2 k_t m_o)`` per contact (``m_o`` the payload mass at start),
    so that the damping scales with the stiffness as the presets change it.
    """

    name: str = "default"  # the preset's name (the group's option)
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
        # zeta > 0: the tangential element's damper sets the slip rate on the cone (MODEL §3)
        _positive(self, "object", "length", "k_e", "k_t", "squeeze_force", "mu", "slip_limit", "zeta")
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

    name: str = "nominal"  # the preset's name (the group's option)
    mass: float = 1.0  # [kg]

    def __post_init__(self) -> None:
        _positive(self, "payload", "mass")


@dataclass(frozen=True)
class UncertaintyConfig:
    """Parametric model error (MODEL §6): the controller's model against the plant.

    The controller's link masses are ``link_mass_scale`` times the plant's, and its
    payload estimate (used to pre-compensate the grasp sag and in the desired force)
    is ``payload_scale`` times the plant's. ``friction`` is the plant's viscous joint
    friction B, which no controller models. ``joint_friction_known``: whether the
    controller's model includes the plant's joint friction (the ``joint_friction`` group,
    MODEL §11); if it does, the loop adds that friction at the reference rate to every
    command (a feed-forward), otherwise nothing compensates it.
    """

    name: str = "none"  # the preset's name (the group's option)
    link_mass_scale: float = 1.0  # [-]
    payload_scale: float = 1.0  # [-]
    friction: Vec3 = (0.0, 0.0, 0.0)  # [N m s/rad] plant viscous friction per joint
    joint_friction_known: bool = True  # the controller compensates the joints' Stribeck friction (when it has a model)

    def __post_init__(self) -> None:
        _vec3(self, "friction", "uncertainty")
        _positive(self, "uncertainty", "link_mass_scale", "payload_scale")
        _positive(self, "uncertainty", "friction", allow_zero=True)
        if not isinstance(self.joint_friction_known, bool):
            raise ConfigError(
                "uncertainty.joint_friction_known", f"must be true or false, got {self.joint_friction_known!r}"
            )


@dataclass(frozen=True)
class SimSettings:
    """Time stepping (MODEL §7) and the run's seed."""

    duration: float = 5.0  # [s] one 4 s lap, then a hold
    dt: float = 1e-3  # [s] control period T_s (zero-order hold); belongs to the controller
    substeps: int = (
        2  # RK4 substeps per control period; doubling it changes every ISE < 1 % (tests/test_convergence.py)
    )
    seed: int = 0  # seeds the sensor-noise generator and, with population.seed, a population's plant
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
        if any(abs(v) > math.pi for v in self.initial_offset):
            raise ConfigError(
                "sim.initial_offset",
                f"must be joint errors of at most a half turn (|offset| <= pi rad) each, got {self.initial_offset}: a "
                "larger one is the same pose as a smaller one, and likely a mistake of units (radians)",
            )


#: The largest relative tolerance of a population: a factor stays within [0.5, 1.5], so that every
#: drawn value keeps its sign and its order of magnitude (a wider spread is another plant, not a tolerance).
MAX_RELATIVE_TOLERANCE = 0.5
#: The largest initial-offset tolerance [rad]: 0.1 rad (5.7 deg) is far beyond any homing error and
#: keeps the grasp's initial penetrations within the object.
MAX_OFFSET_TOLERANCE = 0.1
#: The largest base-separation tolerance [m]: beyond a centimetre the bases' error exceeds the squeeze's
#: whole compression (10 mm at k_e = 500 N/m).
MAX_BASE_TOLERANCE = 0.01


@dataclass(frozen=True)
class PopulationConfig:
    """A population of plants: each run's plant drawn within tolerances of the nominal (MODEL §12).

    The other groups (``arm``, ``object``, ``payload``, ``actuator``, ``joint_friction``,
    ``uncertainty.friction``, ``sim.initial_offset``) give the *nominal* plant, which is also what
    the controller's model, its reference and its feed-forward use. A population draws the plant a
    run meets from it: every value ``v`` becomes ``v (1 + tol u)`` with ``u`` uniform on [-1, 1],
    independently per parameter (and per joint where the value is per joint), the initial offset
    ``offset + tol u`` [rad]. The draw is a function of ``(sim.seed, population.seed)`` alone, so
    the runs of one seed meet the same plant whatever their controller (common random numbers), and
    a tolerance set to 0 leaves the other parameters' draws as they were. All tolerances 0 (the
    ``nominal`` option, the default) draws nothing: the run is the nominal plant's, bit for bit.

    Relative tolerances are half-widths, fractions of the nominal value (0.05 is +/- 5 %).
    """

    name: str = "nominal"  # the preset's name (the group's option)
    seed: int = 0  # the population's own seed: with sim.seed, it picks the plant of a run
    link_length: float = 0.0  # [-] on l1, l2, l3 (one draw each, shared by the two arms)
    link_mass: float = 0.0  # [-] on m2, m3 (shared by the two arms)
    base_separation: float = 0.0  # [m] absolute, on the distance d between the two bases
    payload_mass: float = 0.0  # [-] on the object's mass m_o
    contact_stiffness: float = 0.0  # [-] one factor on k_e and k_t (the pads' modulus)
    contact_friction: float = 0.0  # [-] on the Coulomb coefficient mu (both contacts alike)
    initial_offset: float = 0.0  # [rad] absolute, on each of the six joints' initial error
    actuator: float = 0.0  # [-] on each joint's motor lag, stall torque, no-load speed, torque/amp, resistance
    joint_friction: float = 0.0  # [-] on each joint's friction level (tau_C, tau_S), v_S and viscous b

    #: The relative tolerances (fractions of the nominal).
    RELATIVE: ClassVar[tuple[str, ...]] = (
        "link_length", "link_mass", "payload_mass", "contact_stiffness", "contact_friction", "actuator",
        "joint_friction",
    )  # fmt: skip

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ConfigError("population.seed", f"must be an integer >= 0 and below 2**63, got {self.seed!r}")
        for key in (*self.RELATIVE, "base_separation", "initial_offset"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"population.{key}", f"must be a finite number, got {value!r}")
            object.__setattr__(self, key, float(value))
        for key in self.RELATIVE:
            if not 0.0 <= getattr(self, key) <= MAX_RELATIVE_TOLERANCE:
                raise ConfigError(
                    f"population.{key}",
                    f"must be a relative tolerance in [0, {MAX_RELATIVE_TOLERANCE}] (0.05 is +/- 5 %), "
                    f"got {getattr(self, key)}",
                )
        if not 0.0 <= self.initial_offset <= MAX_OFFSET_TOLERANCE:
            raise ConfigError(
                "population.initial_offset",
                f"must be in [0, {MAX_OFFSET_TOLERANCE}] rad, got {self.initial_offset}",
            )
        if not 0.0 <= self.base_separation <= MAX_BASE_TOLERANCE:
            raise ConfigError(
                "population.base_separation", f"must be in [0, {MAX_BASE_TOLERANCE}] m, got {self.base_separation}"
            )

    @property
    def draws(self) -> bool:
        """Whether any tolerance is above zero (a run's plant then differs from the nominal)."""
        return any(getattr(self, k) > 0.0 for k in (*self.RELATIVE, "base_separation", "initial_offset"))
