"""The compiled law of :mod:`dualarm.controllers.ctc` (kept apart so that its gains load without numba)."""

from __future__ import annotations

from dualarm.controllers import law
from dualarm.controllers.law import compiled_law, model_torques
from dualarm.model import arm
from dualarm.model.cache import drop_if_stale


def _probe() -> None:
    """Locates this module's numba cache (:func:`dualarm.model.cache.drop_if_stale`)."""


drop_if_stale(_probe, [arm.__file__, law.__file__])


@compiled_law
def ctc_law(Ph, G, qm, qdm, qr, qdr, qddr, fhat, state, dt, tau, sv):
    for a in range(2):
        i = 3 * a
        e1, e2, e3 = qr[i] - qm[i], qr[i + 1] - qm[i + 1], qr[i + 2] - qm[i + 2]
        de1, de2, de3 = qdr[i] - qdm[i], qdr[i + 1] - qdm[i + 1], qdr[i + 2] - qdm[i + 2]
        sv[i] = G[0] / G[3] * e1 + de1
        sv[i + 1] = G[1] / G[4] * e2 + de2
        sv[i + 2] = G[2] / G[5] * e3 + de3
        # M^ (qdd_d + Kd de + Kp e) + C^ qd^ + G^ + J^T F^: the velocity in C is the measured one.
        model_torques(
            Ph, qm, qdm, qdm[i], qdm[i + 1], qdm[i + 2],
            qddr[i] + G[3] * de1 + G[0] * e1, qddr[i + 1] + G[4] * de2 + G[1] * e2,
            qddr[i + 2] + G[5] * de3 + G[2] * e3, fhat, i, tau,
        )  # fmt: skip
