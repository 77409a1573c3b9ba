"""Sliding-mode control, the paper's controller in the standard robot form (MODEL §5).

``tau = M^ qdd_r + C^ qd_r + G^ + J^T F^ + K phi(s)``, with the sliding surface
``s = lam e + de``, the reference velocity ``qd_r = qd_d + lam e`` and its derivative
``qdd_r = qdd_d + lam de`` (Slotine and Li, *Applied Nonlinear Control*, 1991, §9.1).
``phi`` is ``sign`` (the paper), ``sat(s / eps)`` (a boundary layer), ``tanh(s / eps)`` or
``implicit``: the backward-Euler discretisation of ``sign`` (Acary and Brogliato, "Implicit
Euler numerical scheme and chattering-free implementation of sliding mode systems", Systems
& Control Letters 59, 2010), ``phi = clip(s / (T_s g K), -1, 1)`` per joint, with ``g`` the
joint's entry on the diagonal of the model's inverse inertia ``M^-1``: the switching value
that brings the predicted ``s`` of the next period to zero when the gain can, the sign
otherwise (MODEL §13). Its layer ``T_s g K`` shrinks with ``T_s``, and it ignores ``eps``.
With ``dM/dt - 2C`` skew-symmetric, ``V = s^T M s / 2`` gives ``dV/dt <= -eta |s|_1``
when ``K`` exceeds the bound of the model error (the paper's eq. 18-19).

Default gains: ``lam`` = 30 1/s puts the surface's time constant at 33 ms, well below the
4 s lap and well above T_s. ``k`` = 1 N m exceeds the torque a 20 % model error makes on the
nominal circle (about 0.4 N m at the shoulder) and keeps ``k T_s / (M_min eps)`` =
1e-3 / (0.03 * 0.05) = 0.67 below 1, so the boundary layer (``eps`` = 0.05 rad/s) does
not chatter at 1 ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dualarm.controllers import ControllerConfig, Tuning, Vec3, register
from dualarm.params import _choice, _positive, _vec3

SWITCHING = ("sign", "sat", "tanh", "implicit")


@dataclass(frozen=True)
class SMCConfig(ControllerConfig):
    """SMC gains per joint (the same for both arms)."""

    name: str = "smc"
    kind: str = "smc"
    switching: str = "sign"  # sign (paper) | sat | tanh | implicit
    lam: Vec3 = (30.0, 30.0, 30.0)  # [1/s] sliding surface slope Lambda
    k: Vec3 = (1.0, 1.0, 1.0)  # [N m] switching gain K
    eps: float = 0.05  # [rad/s] boundary layer width for sat and tanh

    def __post_init__(self) -> None:
        super().__post_init__()
        _choice(self, "controller", "switching", SWITCHING)
        for name in ("lam", "k"):
            _vec3(self, name, "controller")
        _positive(self, "controller", "lam", "eps")
        _positive(self, "controller", "k", allow_zero=True)

    def error_rate(self) -> tuple[str, float]:
        """The surface's slope: on ``s = 0`` the error decays as ``exp(-lam t)``."""
        return "controller.lam", max(self.lam)


def pack(c: SMCConfig) -> np.ndarray:
    """``[switching (0 sign, 1 sat, 2 tanh, 3 implicit), eps, lam (3), k (3)]``."""
    return np.array([float(SWITCHING.index(c.switching)), c.eps, *c.lam, *c.k], dtype=np.float64)


def _tuned(p: dict[str, float]) -> dict:
    return {"lam": (p["lam"],) * 3, "k": (p["k"],) * 3, "eps": p["eps"]}


#: dualarm-tune's search space: one surface slope and one switching gain for every joint, and
#: the boundary layer (inert for ``sign`` and ``implicit``), around the defaults (30 1/s, 1 N m,
#: 0.05 rad/s); lam T_s <= 0.2.
TUNING = Tuning({"lam": (5.0, 200.0, True), "k": (0.05, 5.0, True), "eps": (0.005, 0.5, True)}, _tuned,
                ("lam", "k", "eps"))  # fmt: skip

UNIT = register(
    "smc",
    SMCConfig,
    "dualarm.controllers.smc_law:smc_law",
    pack,
    doc="sliding-mode control: sign (the paper's), sat, tanh or implicit switching",
    tuning=TUNING,
)
