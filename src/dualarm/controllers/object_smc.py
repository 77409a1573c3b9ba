"""Object-level sliding-mode control: the structure of :mod:`dualarm.controllers.object_impedance`
with sliding-mode laws on the object's motion and on the internal force.

- Object: the surface ``s = de + lam e`` on the midpoint's error, and ``a_a = xdd_d + lam de +
  k phi(s / eps)``; with an exact model ``ds/dt = -k phi``, so s reaches zero and the error
  then decays as ``exp(-lam t)`` (Slotine and Li, *Applied Nonlinear Control*, 1991, §7.1).
  An error in the model enters ``ds/dt`` as an acceleration, rejected while it is below k.
- Internal force: the surface ``s_f = e_f + lam_f int e_f`` and the force rate
  ``r = lam_f e_f + k_f phi(s_f / eps_f)``, which the relative acceleration imposes as in the
  impedance unit, so ``ds_f/dt = -k_f phi``: on the surface ``e_f`` decays as ``exp(-lam_f t)``.

``phi`` is sign, sat (the default: a boundary layer) or tanh. Default gains: ``lam`` = 60
1/s per axis (the impedance's bandwidth), ``k`` = 5 m/s^2 with ``eps`` = 0.02 m/s
(``k T_s / eps`` = 0.25, below 1: the sampled boundary layer does not chatter). The 20 %
model error of ``uncertainty=model_error`` puts 1-3 m/s^2 of unmodelled acceleration on the
end-effectors: with ``k`` = 1 m/s^2 the surface is never reached and the object sinks by
0.16 m on the circle, with 3 m/s^2 by 14 mm, with 5 m/s^2 the worst error is 0.5 mm;
``lam_f`` = 20 1/s, ``k_f`` = 20 N/s with ``eps_f`` = 0.05 N (``k_f T_s / eps_f`` = 0.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dualarm.controllers import Tuning, Vec3, register
from dualarm.controllers.object_impedance import ObjectLevelConfig, model
from dualarm.params import _choice, _positive, _vec3

SWITCHING = ("sign", "sat", "tanh")


@dataclass(frozen=True)
class ObjectSMCConfig(ObjectLevelConfig):
    """Sliding surfaces and switching gains of the object's motion and of the internal force."""

    name: str = "object_smc"
    kind: str = "object_smc"
    switching: str = "sat"  # sign | sat | tanh
    lam: Vec3 = (60.0, 60.0, 60.0)  # [1/s] object surface slope
    k: Vec3 = (5.0, 5.0, 5.0)  # [m/s^2] object switching gain
    eps: float = 0.02  # [m/s] object boundary layer
    lam_f: float = 20.0  # [1/s] internal force surface slope
    k_f: float = 20.0  # [N/s] internal force switching gain
    eps_f: float = 0.05  # [N] internal force boundary layer

    def __post_init__(self) -> None:
        super().__post_init__()
        _choice(self, "controller", "switching", SWITCHING)
        for name in ("lam", "k"):
            _vec3(self, name, "controller")
        _positive(self, "controller", "lam", "eps", "lam_f", "eps_f")
        _positive(self, "controller", "k", "k_f", allow_zero=True)

    def error_rate(self) -> tuple[str, float]:
        """The larger surface slope [1/s]."""
        if self.lam_f > max(self.lam):
            return "controller.lam_f", self.lam_f
        return "controller.lam", max(self.lam)


def pack(c: ObjectSMCConfig) -> np.ndarray:
    """Gains 0-18 of :mod:`dualarm.controllers.object_law` (mode 1)."""
    return np.array(
        [
            1.0,
            *c.common(),
            *c.lam,
            *c.k,
            c.eps,
            c.lam_f,
            c.k_f,
            c.eps_f,
            float(SWITCHING.index(c.switching)),
            *c.distribution_code(),
        ],
        dtype=np.float64,
    )


def _tuned(p: dict[str, float]) -> dict:
    return {"lam": (p["lam"],) * 3, "k": (p["k"],) * 3, "eps": p["eps"], "lam_f": p["lam_f"], "k_f": p["k_f"]}


#: dualarm-tune's search space: one object surface slope and switching gain for every axis, its
#: boundary layer, and the internal force surface's slope and gain; lam T_s <= 0.3.
TUNING = Tuning(
    {"lam": (10.0, 300.0, True), "k": (0.5, 20.0, True), "eps": (0.002, 0.2, True), "lam_f": (2.0, 100.0, True),
     "k_f": (1.0, 100.0, True)},
    _tuned,
    ("lam", "k", "eps", "lam_f", "k_f"),
)  # fmt: skip

UNIT = register(
    "object_smc",
    ObjectSMCConfig,
    "dualarm.controllers.object_law:object_law",
    pack,
    state_size=3,
    doc="object-level sliding mode: on the object's motion and on the measured internal force",
    tuning=TUNING,
    model=model,
)
