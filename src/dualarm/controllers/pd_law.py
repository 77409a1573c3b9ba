"""The compiled law of :mod:`dualarm.controllers.pd` (kept apart so that its gains load without numba)."""

from __future__ import annotations

from dualarm.controllers import law
from dualarm.controllers.law import compiled_law
from dualarm.model import arm
from dualarm.model.cache import drop_if_stale


def _probe() -> None:
    """Locates this module's numba cache (:func:`dualarm.model.cache.drop_if_stale`)."""


drop_if_stale(_probe, [arm.__file__, law.__file__])


@compiled_law
def pd_law(Ph, G, qm, qdm, qr, qdr, qddr, fhat, state, dt, tau, sv):
    for a in range(2):
        i = 3 * a
        s1, c1, s2, c2, s3, c3, s23, c23 = arm._trig(qm[i], qm[i + 1], qm[i + 2])
        g1, g2, g3 = arm._grav(Ph, c2, c23)
        for j in range(3):
            e = qr[i + j] - qm[i + j]
            de = qdr[i + j] - qdm[i + j]
            sv[i + j] = G[j] / G[3 + j] * e + de
            tau[i + j] = G[j] * e + G[3 + j] * de
        tau[i] += g1
        tau[i + 1] += g2
        tau[i + 2] += g3
