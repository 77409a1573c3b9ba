"""Disturbances as units: what acts on the plant from outside, over each control period (MODEL §6).

A disturbance is a kind of the ``disturbance`` group: a frozen subclass of
:class:`DisturbanceConfig` (its own parameters, with units) that says when it starts
(:attr:`~DisturbanceConfig.start_time`, the start of the metrics' window after the
disturbance) and drives one or more of the plant's input channels (:class:`Channels`) in
:meth:`~DisturbanceConfig.apply`, registered with :func:`register`. A YAML file in
``conf/disturbance/`` names a preset (``defaults: [/schema/disturbance/<kind>@_here_, _self_]``
then the values).

The channels, sampled at the control rate and held over each period:

- ``mass`` (n,): the object's mass [kg] (a payload step changes weight and inertia);
- ``force`` (n, 3): an external force on the object [N], world frame;
- ``torque`` (n, 6): a torque on every joint [N m] (arm 1's joints, then arm 2's), added to
  the torque the controller commands: a disturbance in the input channel (matched).

Built in: ``none``, ``payload_step``, ``force_pulse`` and ``joint_torque``
(:mod:`dualarm.disturbances.builtin`).
Other packages add kinds through the entry-point group ``dualarm.disturbances``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from dualarm.params import KindConfig
from dualarm.units import KindedGroup, Registry

if TYPE_CHECKING:
    import numpy as np

#: The plant inputs a disturbance can drive (see :class:`Channels`).
CHANNELS = ("mass", "force", "torque")


@dataclass
class Channels:
    """The plant's disturbance inputs over each control period of a run, filled in place.

    Attributes
    ----------
    dt : float
        Control period [s].
    gravity : float
        [m/s^2], to turn a weight into a mass.
    mass : ndarray, shape (n,)
        Object mass [kg]; the payload's at the start.
    force : ndarray, shape (n, 3)
        External force on the object [N]; zeros at the start.
    torque : ndarray, shape (n, 6)
        Joint torque disturbance [N m]; zeros at the start.
    """

    dt: float
    gravity: float
    mass: np.ndarray
    force: np.ndarray
    torque: np.ndarray

    @property
    def n(self) -> int:
        return self.mass.shape[0]

    @property
    def periods(self) -> np.ndarray:
        """The index k of every control period, shape (n,): period k covers [k dt, (k + 1) dt)."""
        import numpy as np

        return np.arange(self.n)

    def period(self, time: float) -> int:
        """The control period that starts at ``time`` [s] (by index, so that 2.3 s is period 2300 exactly)."""
        return round(time / self.dt)

    def during(self, start: float, duration: float = math.inf) -> np.ndarray:
        """The periods from the one that starts at ``start`` [s] for ``duration`` [s] (inf: to the end), (n,) bool."""
        k = self.periods
        on = k >= self.period(start)
        if math.isfinite(duration):
            on &= k < self.period(start + duration)
        return on


@dataclass(frozen=True)
class DisturbanceConfig(KindConfig):
    """What every disturbance has: its preset name and its kind (MODEL §6)."""

    group = "disturbance"
    name: str = "none"
    kind: str = "none"
    #: The channels this kind drives (a subset of :data:`CHANNELS`).
    drives: ClassVar[tuple[str, ...]] = ()

    @property
    def start_time(self) -> float | None:
        """Time [s] at which the disturbance starts, or None when it never acts."""
        return None

    def apply(self, ch: Channels) -> None:
        """Drive the channels of a run (in place)."""


#: Disturbance kinds by kind.
REGISTRY: Registry[type] = Registry(
    "disturbance",
    "disturbance.kind",
    {k: "dualarm.disturbances.builtin" for k in ("none", "payload_step", "force_pulse", "joint_torque")},
    "dualarm.disturbances",
)


def register(cls: type) -> type:
    """Make a disturbance selectable by ``disturbance.kind``: its kind is the default of its ``kind`` field.

    Use it as a class decorator on a frozen subclass of :class:`DisturbanceConfig` that sets
    ``drives`` and defines ``apply`` (and ``start_time`` when it acts).
    """
    return GROUP.register(cls, "a disturbance", _check_channels)


def _check_channels(cls: type) -> None:
    unknown = set(cls.drives) - set(CHANNELS)
    if unknown:
        raise TypeError(f"disturbance {cls.__name__}: unknown channel {sorted(unknown)[0]!r}; known: {CHANNELS}")


#: The ``disturbance`` group: its base dataclass and its kinds.
GROUP = KindedGroup("disturbance", DisturbanceConfig, REGISTRY)


def build(values: dict[str, Any]) -> DisturbanceConfig:
    """A disturbance from plain values (``kind`` picks the class; missing fields take its defaults)."""
    return GROUP.build(values)


def default() -> DisturbanceConfig:
    """The default: no disturbance."""
    return GROUP.default()


__all__ = ["CHANNELS", "GROUP", "REGISTRY", "Channels", "DisturbanceConfig", "build", "default", "register"]
