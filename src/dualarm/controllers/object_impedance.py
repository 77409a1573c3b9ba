"""Object-level impedance control of the two arms with a regulated internal force (MODEL §14).

The pair is controlled in the object's task space rather than joint by joint (Uchiyama and
Dauchez's symmetric formulation; Caccavale et al., "Six-DOF impedance control of dual-arm
cooperative manipulators", IEEE/ASME TMech 13(5), 2008), with the contacts' midpoint
``x_a = (p_1 + p_2) / 2`` as the object's estimate (:func:`dualarm.model.grasp.object_estimate`
without its constant sag) and the relative position ``x_r = p_2 - p_1``:

- **object impedance**: ``a_a = xdd_d + (D de + K e) / M_d`` on ``e = x_a,d - x_a``, the
  reference midpoint from the arms' reference (the object's path, raised by the sag);
- **internal force**, measured by the wrist force sensors (``force_feedforward = measured``
  is required): ``f_I = (f_1 - f_2) / 2``. Its set point is the squeeze along the normal x
  and, tangentially, the difference of the shares of the object's force ``m^ (a_a + g e_z)``
  (:func:`dualarm.model.grasp.distribute`: arm 1 carries ``share`` of it). A contact's force
  is ``-(k x_r + c dx_r) / 2 + const`` along each axis (k_e, c_e along x; k_t, c_t across),
  so the relative acceleration ``a_r = (-2 r - k dx_r) / c`` gives ``df_I / dt = r``, and the
  PI ``r = k_p e_f + k_i int e_f`` on ``e_f = f_I,d - f_I`` makes ``e_f'' + k_p e_f' + k_i e_f = 0``:
  a double pole at ``force_omega`` (``k_p = 2 omega_f``, ``k_i = omega_f^2``). After a step
  of the set point the error is ``e_0 (1 - omega_f t) exp(-omega_f t)``;
- each arm's end-effector is driven at ``a_1 = a_a - a_r / 2``, ``a_2 = a_a + a_r / 2`` by
  ``tau_i = M^ J_i^-1 (a_i - Jdot_i qd^) + C^ qd^ + G^ + J_i^T f^_i``: the arm's dynamics and
  its measured contact force compensated, so each end-effector follows its acceleration.

The object's force is the one its motion needs (two contacts cannot push it otherwise);
what the controller chooses is the internal force: the squeeze and the sharing of the load.

Load distribution (``distribution``): ``share`` gives arm 1 the fixed fraction ``share`` of the
load across the normal (0.5: equal, the minimum norm); ``capacity`` shares it in proportion to
each arm's force transmission ratio along the load, ``1 / |J_i^T u|`` (Chiu, "Task compatibility
of manipulator postures", IJRR 7(5), 1988); ``peak_torque`` chooses, at every step, the share
that minimises the largest joint torque ``|G^ + J_i^T f_i|`` of the two arms holding their shares
at the set point. Both keep each arm's share within its friction cone, ``mu (F_n,i - margin)``.
The squeeze is the same whatever the choice.

Across the normal (``tangential``): ``force`` regulates the tangential internal force to the
shares above; ``position`` holds the end-effectors' relative position there to the reference's,
``a_r = xdd_r,d + (D de_r + K e_r) / M_d`` on ``e_r = x_r,d - x_r`` (the object loop's law and
gains; for object_smc its surface), and the shares fall where the grasp puts them (``share``
at 0.5 is required). The squeeze is regulated along the normal either way: a hybrid of force
and position control in the internal subspace. When a contact slides (at the square's corners),
``force`` keeps the shares and lets the relative position move by the slip, for good;
``position`` brings the end-effectors back, and the shares change by ``k_t`` times the slip.

Squeeze: ``fixed`` holds the task's ``object.squeeze_force``; ``adaptive`` follows the load,
the least ``f_int >= F_d`` with ``F_n,i >= |f_t,i| / mu + margin`` at both contacts
(``F_n,1,2 = f_int +/- w_x / 2``, ``w_x = f_1,x + f_2,x`` the object's measured x force),
bounded by ``squeeze_max``, so that each friction cone keeps ``mu F_n - |f_t| >= mu margin``.

Default gains: the object impedance ``M_d`` = 1 kg, ``K`` = 3600 N/m, ``D`` = 120 N s/m (60
rad/s, critically damped: twice computed torque's 30 rad/s, since the loop sees no joint
coupling); ``force_omega`` = 20 rad/s (50 ms, fast against the 4 s lap, slow against the
contact's k_e / c_e = 23 1/s that ``a_r`` inverts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dualarm.controllers import ControllerConfig, Tuning, Vec3, register
from dualarm.params import ConfigError, _choice, _positive, _vec3

SQUEEZE = ("fixed", "adaptive")
#: What the relative motion across the normal holds: its force (the load's sharing) or its position.
TANGENTIAL = ("force", "position")
#: How the load across the normal is shared (docs/model.md §14).
DISTRIBUTION = ("share", "capacity", "peak_torque")


@dataclass(frozen=True)
class ObjectLevelConfig(ControllerConfig):
    """What the object-level controllers share: the load's sharing and the squeeze's set point."""

    name: str = "object_level"
    kind: str = "object_level"
    distribution: str = "share"  # share (fixed, below) | capacity | peak_torque
    share: float = 0.5  # [-] arm 1's share of the object's force (0.5: equal, the minimum norm)
    squeeze: str = "fixed"  # fixed (object.squeeze_force) | adaptive (follows the load)
    mu: float = 1.5  # [-] friction coefficient the adaptive squeeze assumes
    squeeze_margin: float = 1.0  # [N] adaptive squeeze above |f_t| / mu
    squeeze_max: float = 15.0  # [N] adaptive squeeze's bound
    tangential: str = "force"  # force (the shares, distribution) | position (the end-effectors' relative position)

    def __post_init__(self) -> None:
        super().__post_init__()
        _choice(self, "controller", "squeeze", SQUEEZE)
        _choice(self, "controller", "distribution", DISTRIBUTION)
        _choice(self, "controller", "tangential", TANGENTIAL)
        if self.tangential == "position" and (self.distribution != "share" or self.share != 0.5):
            raise ConfigError(
                "controller.distribution",
                "with tangential=position the grasp shares the load (the relative position is held, not the "
                f"shares): must be share at 0.5, got {self.distribution!r} at {self.share!r}",
            )
        _positive(self, "controller", "mu", "squeeze_max")
        _positive(self, "controller", "squeeze_margin", allow_zero=True)
        if not 0.0 <= self.share <= 1.0:
            raise ConfigError("controller.share", f"must be in [0, 1], got {self.share!r}")
        if self.force_feedforward != "measured":
            raise ConfigError(
                "controller.force_feedforward",
                f"the object-level controllers regulate the measured internal force: must be measured, "
                f"got {self.force_feedforward!r}",
            )

    def common(self) -> list[float]:
        """Gains 1-5 of :mod:`dualarm.controllers.object_law`."""
        return [self.share, float(SQUEEZE.index(self.squeeze)), self.mu, self.squeeze_margin, self.squeeze_max]

    def distribution_code(self) -> list[float]:
        """Gains 17-18 of :mod:`dualarm.controllers.object_law`: the distribution and the tangential mode."""
        return [float(DISTRIBUTION.index(self.distribution)), float(TANGENTIAL.index(self.tangential))]


def model(cfg: Any) -> np.ndarray:
    """The controller's model of the object and the task (gains 19-24 of the law).

    ``[m^, k_e, c_e, k_t, c_t, F_d]``: the payload it believes (``payload.mass`` times
    ``uncertainty.payload_scale``), the contact's stiffnesses and its dampers on that mass
    (as :mod:`dualarm.sim.inputs` builds the plant's), and the task's squeeze.
    """
    obj = cfg.object
    m_hat = cfg.payload.mass * cfg.uncertainty.payload_scale
    c_e = obj.zeta * math.sqrt(2.0 * obj.k_e * m_hat)
    c_t = obj.zeta * math.sqrt(2.0 * obj.k_t * m_hat)
    return np.array([m_hat, obj.k_e, c_e, obj.k_t, c_t, obj.squeeze_force], dtype=np.float64)


@dataclass(frozen=True)
class ObjectImpedanceConfig(ObjectLevelConfig):
    """Object impedance (per axis) and the internal force loop's bandwidth."""

    name: str = "object_impedance"
    kind: str = "object_impedance"
    mass: float = 1.0  # [kg] desired apparent mass M_d of the object
    damping: Vec3 = (120.0, 120.0, 120.0)  # [N s/m] desired damping D
    stiffness: Vec3 = (3600.0, 3600.0, 3600.0)  # [N/m] desired stiffness K
    force_omega: float = 20.0  # [rad/s] double pole of the internal force loop

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("damping", "stiffness"):
            _vec3(self, name, "controller")
        _positive(self, "controller", "mass", "damping", "stiffness", "force_omega")

    def error_rate(self) -> tuple[str, float]:
        """The fastest pole of ``M_d e'' + D e' + K e = 0`` per axis, or of the force loop [1/s]."""
        rates = []
        for d, k in zip(self.damping, self.stiffness, strict=True):
            w, z = math.sqrt(k / self.mass), d / (2.0 * math.sqrt(k * self.mass))
            rates.append(w if z <= 1 else w * (z + math.sqrt(z * z - 1.0)))
        if self.force_omega > max(rates):
            return "controller.force_omega", self.force_omega
        return "controller.stiffness", max(rates)


def pack(c: ObjectImpedanceConfig) -> np.ndarray:
    """Gains 0-18 of :mod:`dualarm.controllers.object_law` (mode 0)."""
    k = np.asarray(c.stiffness) / c.mass
    d = np.asarray(c.damping) / c.mass
    w = c.force_omega
    return np.array([0.0, *c.common(), *k, *d, 0.0, 2.0 * w, w * w, 0.0, 0.0, *c.distribution_code()], dtype=np.float64)


def _tuned(p: dict[str, float]) -> dict:
    w, z, m = p["omega"], p["zeta"], ObjectImpedanceConfig.mass
    return {"stiffness": (m * w * w,) * 3, "damping": (2.0 * z * w * m,) * 3, "force_omega": p["force_omega"]}


#: dualarm-tune's search space: the object impedance's bandwidth and damping ratio (one for every
#: axis, M_d kept at 1 kg) and the internal force loop's bandwidth; omega T_s <= 0.3.
TUNING = Tuning(
    {"omega": (10.0, 300.0, True), "zeta": (0.3, 2.0, False), "force_omega": (2.0, 100.0, True)},
    _tuned,
    ("stiffness", "damping", "force_omega"),
)

UNIT = register(
    "object_impedance",
    ObjectImpedanceConfig,
    "dualarm.controllers.object_law:object_law",
    pack,
    state_size=3,
    doc="object-level impedance with a PI loop on the measured internal force",
    tuning=TUNING,
    model=model,
)
