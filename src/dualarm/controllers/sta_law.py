"""The compiled law of :mod:`dualarm.controllers.sta` (kept apart so that its gains load without numba)."""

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
        e1, e2, e3 = qr[i] - qm[i], qr[i + 1] - qm[i + 1], qr[i + 2] - qm[i + 2]
        de1, de2, de3 = qdr[i] - qdm[i], qdr[i + 1] - qdm[i + 1], qdr[i + 2] - qdm[i + 2]
        sv[i] = G[0] * e1 + de1
        sv[i + 1] = G[1] * e2 + de2
        sv[i + 2] = G[2] * e3 + de3
        m11, m22, m23, m33 = model_torques(
            Ph, qm, qdm, qdr[i] + G[0] * e1, qdr[i + 1] + G[1] * e2, qdr[i + 2] + G[2] * e3,
            qddr[i] + G[0] * de1, qddr[i + 1] + G[1] * de2, qddr[i + 2] + G[2] * de3, fhat, i, tau,
        )  # fmt: skip
        u1 = _twist(G, sv, state, dt, i, 0)
        u2 = _twist(G, sv, state, dt, i, 1)
        u3 = _twist(G, sv, state, dt, i, 2)
        tau[i] += m11 * u1
        tau[i + 1] += m22 * u2 + m23 * u3
        tau[i + 2] += m23 * u2 + m33 * u3
