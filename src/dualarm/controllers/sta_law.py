"""The compiled law of :mod:`dualarm.controllers.sta` (kept apart so that its gains load without numba)."""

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
def _twist(G, sv, state, dt, i, j):
    """``k1 |s|^(1/2) sign(s) + w`` of joint ``i + j``; then ``w += dt k2 sign(s)`` (explicit Euler)."""
    s = sv[i + j]
    sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    u = G[3 + j] * math.sqrt(abs(s)) * sgn + state[i + j]
    state[i + j] += dt * G[6 + j] * sgn
    return u


@compiled_law
def sta_law(Ph, G, qm, qdm, qr, qdr, qddr, fhat, state, dt, tau, sv):
    for a in range(2):
        i = 3 * a
        m11, m22, m23, m33 = sliding_model(Ph, G, 0, qm, qdm, qr, qdr, qddr, fhat, i, tau, sv)  # lam = G[0:3]
        u1 = _twist(G, sv, state, dt, i, 0)
        u2 = _twist(G, sv, state, dt, i, 1)
        u3 = _twist(G, sv, state, dt, i, 2)
        tau[i] += m11 * u1
        tau[i + 1] += m22 * u2 + m23 * u3
        tau[i + 2] += m23 * u2 + m33 * u3
