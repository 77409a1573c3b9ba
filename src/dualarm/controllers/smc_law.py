"""The compiled law of :mod:`dualarm.controllers.smc` (kept apart so that its gains load without numba)."""

from __future__ import annotations

import math

from numba import njit

from dualarm.controllers import law
from dualarm.controllers.law import compiled_law, sliding_model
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
        sliding_model(Ph, G, 2, qm, qdm, qr, qdr, qddr, fhat, i, tau, sv)  # lam = G[2:5]
        for j in range(3):
            tau[i + j] += G[5 + j] * _phi(kind, sv[i + j], eps)
