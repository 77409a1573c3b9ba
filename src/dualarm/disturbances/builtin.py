"""The built-in disturbances: none, the paper's payload step, a force pulse on the object and a
torque step on the joints (MODEL §6, §13)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dualarm.disturbances import Channels, DisturbanceConfig, register
from dualarm.params import Vec3, _positive, _vec, _vec3

Vec6 = tuple[float, float, float, float, float, float]


@register
@dataclass(frozen=True)
class NoDisturbance(DisturbanceConfig):
    """Nothing acts on the plant."""

    name: str = "none"
    kind: str = "none"


@register
@dataclass(frozen=True)
class PayloadStep(DisturbanceConfig):
    """The object gets ``payload_step_weight`` newtons heavier at ``payload_step_time``.

    The mass and the inertia both change (``weight / g``), and no controller is told. The
    paper's "mass disturbance 1 N" (``payload_step``); a weight of 0 is no disturbance.
    """

    name: str = "payload_step"
    kind: str = "payload_step"
    payload_step_weight: float = 1.0  # [N] paper: 1 N
    payload_step_time: float = 2.3  # [s] paper: "around the time of 2.3 seconds"
    drives = ("mass",)

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "disturbance", "payload_step_weight", "payload_step_time", allow_zero=True)

    @property
    def start_time(self) -> float | None:
        return self.payload_step_time if self.payload_step_weight > 0 else None

    def apply(self, ch: Channels) -> None:
        if self.payload_step_weight > 0:
            ch.mass[ch.during(self.payload_step_time)] += self.payload_step_weight / ch.gravity


@register
@dataclass(frozen=True)
class ForcePulse(DisturbanceConfig):
    """A force ``pulse_force`` on the object from ``pulse_start`` for ``pulse_duration``; a zero force is none."""

    name: str = "force_pulse"
    kind: str = "force_pulse"
    pulse_force: Vec3 = (0.0, 0.0, -5.0)  # [N] world frame
    pulse_start: float = 2.0  # [s]
    pulse_duration: float = 0.1  # [s]
    drives = ("force",)

    def __post_init__(self) -> None:
        super().__post_init__()
        _vec3(self, "pulse_force", "disturbance")
        _positive(self, "disturbance", "pulse_start", allow_zero=True)
        _positive(self, "disturbance", "pulse_duration")

    @property
    def start_time(self) -> float | None:
        return self.pulse_start if any(self.pulse_force) else None

    def apply(self, ch: Channels) -> None:
        if any(self.pulse_force):
            ch.force[ch.during(self.pulse_start, self.pulse_duration)] = self.pulse_force


@register
@dataclass(frozen=True)
class JointTorque(DisturbanceConfig):
    """A torque ``joint_torque`` [N m] on the joints (arm 1's three, then arm 2's) from
    ``joint_torque_start`` [s] for ``joint_torque_duration`` [s] (inf: to the run's end).

    It is added to the torque the actuator applies, so it enters through the input channel: a
    matched disturbance, which a sliding mode whose switching gain exceeds it rejects on the
    surface (MODEL §13). All zeros is no disturbance.
    """

    name: str = "joint_torque"
    kind: str = "joint_torque"
    joint_torque: Vec6 = (0.5, 0.5, 0.5, 0.5, 0.5, 0.5)  # [N m] half the SMC's switching gain K
    joint_torque_start: float = 2.0  # [s]
    joint_torque_duration: float = math.inf  # [s] inf: to the end
    drives = ("torque",)

    def __post_init__(self) -> None:
        super().__post_init__()
        _vec(self, "joint_torque", "disturbance", 6)
        _positive(self, "disturbance", "joint_torque_start", allow_zero=True)
        _positive(self, "disturbance", "joint_torque_duration", allow_inf=True)

    @property
    def start_time(self) -> float | None:
        return self.joint_torque_start if any(self.joint_torque) else None

    def apply(self, ch: Channels) -> None:
        if any(self.joint_torque):
            ch.torque[ch.during(self.joint_torque_start, self.joint_torque_duration)] += self.joint_torque
