"""The compiled law of :mod:`dualarm.controllers.smc` (kept apart so that its gains load without numba)."""

from __future__ import annotations

import math

from numba import njit

from dualarm.controllers import law
from dualarm.controllers.law import compiled_law, model_torques
from dualarm.model import arm
from dualarm.model.cache import drop_if_stale


def _probe() -> None:
    """Locates this module's numba cache (:func:`dualarm.model.cache.drop_if_stale`)."""


drop_if_stale(_probe, [arm.__file__, law.__file__])


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _phi(kind, s, eps):
    if kind == 0:
        if s > 0.0:
            return 1.0
        if s < 0.0:
            return -1.0
        return 0.0
    if kind == 1:
        v = s / eps
        if v > 1.0:
            return 1.0
        if v < -1.0:
            return -1.0
        return v
    return math.tanh(s / eps)


@compiled_law
def smc_law(Ph, G, qm, qdm, qr, qdr, qddr, fhat, state, dt, tau, sv):
    kind = int(G[0])
    eps = G[1]
    for a in range(2):
        i = 3 * a
        e1, e2, e3 = qr[i] - qm[i], qr[i + 1] - qm[i + 1], qr[i + 2] - qm[i + 2]
        de1, de2, de3 = qdr[i] - qdm[i], qdr[i + 1] - qdm[i + 1], qdr[i + 2] - qdm[i + 2]
        sv[i] = G[2] * e1 + de1
        sv[i + 1] = G[3] * e2 + de2
        sv[i + 2] = G[4] * e3 + de3
        model_torques(
            Ph, qm, qdm, qdr[i] + G[2] * e1, qdr[i + 1] + G[3] * e2, qdr[i + 2] + G[4] * e3,
            qddr[i] + G[2] * de1, qddr[i + 1] + G[3] * de2, qddr[i + 2] + G[4] * de3, fhat, i, tau,
        )  # fmt: skip
        for j in range(3):
            tau[i + j] += G[5 + j] * _phi(kind, sv[i + j], eps)
