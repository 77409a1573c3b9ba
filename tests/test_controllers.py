"""The compiled control law (kernel.control) against the formulas of MODEL §5 in numpy.

The reference side is built only from the public one-arm functions (mass_matrix,
coriolis_matrix, gravity, jacobian), which are themselves checked against Pinocchio in
test_pinocchio.py, so an error in the compiled controller cannot hide behind them.
"""

import numpy as np
import pytest

from dualarm import ArmConfig, Config, kernel
from dualarm.model import arm as armmod
from dualarm.simulation import _pack

RNG = np.random.default_rng(7)
# Both sides compute the same sums in a different order; torques are O(10) N m, so
# round-off is ~1e-14 N m. 1e-9 leaves room for fast-math reassociation.
ATOL = 1e-9


def _phi(kind: str, s: np.ndarray, eps: float) -> np.ndarray:
    if kind == "sign":
        return np.sign(s)
    if kind == "sat":
        return np.clip(s / eps, -1.0, 1.0)
    return np.tanh(s / eps)


def _reference_torque(cfg: Config, qm, qdm, qr, qdr, qddr, fhat):
    """tau of both arms from MODEL §5, with the controller's (scaled) model."""
    c = cfg.controller
    model = ArmConfig(m2=cfg.arm.m2 * cfg.uncertainty.link_mass_scale, m3=cfg.arm.m3 * cfg.uncertainty.link_mass_scale)
    tau = np.zeros(6)
    for a in range(2):
        sl = slice(3 * a, 3 * a + 3)
        q, qd = qm[sl], qdm[sl]
        e, de = qr[sl] - q, qdr[sl] - qd
        G = armmod.gravity(q, model, cfg.sim.gravity)
        if c.kind == "pd":
            tau[sl] = np.asarray(c.kp) * e + np.asarray(c.kd) * de + G
            continue
        lam = np.asarray(c.lam)
        s = lam * e + de
        vr = qdr[sl] + lam * e
        ar = qddr[sl] + lam * de
        M = armmod.mass_matrix(q, model)
        C = armmod.coriolis_matrix(q, qd, model)
        J = armmod.jacobian(q, model)
        tau[sl] = M @ ar + C @ vr + G + J.T @ fhat[sl] + np.asarray(c.k) * _phi(c.switching, s, c.eps)
    return tau


@pytest.mark.parametrize(
    "controller",
    [
        dict(kind="smc", switching="sign"),
        dict(kind="smc", switching="sat"),
        dict(kind="smc", switching="tanh"),
        dict(kind="pd"),
    ],
)
@pytest.mark.parametrize("mass_scale", [1.0, 0.8])
def test_control_law_matches_model_section_5(controller: dict, mass_scale: float) -> None:
    cfg = Config().replace(controller=controller, uncertainty=dict(link_mass_scale=mass_scale))
    packed = _pack(cfg)
    for _ in range(20):
        qm = RNG.uniform(-1.5, 1.5, 6)
        qdm = RNG.normal(0.0, 1.0, 6)
        qr = qm + RNG.normal(0.0, 0.01, 6)  # errors straddle the 0.05 rad/s boundary layer
        qdr = qdm + RNG.normal(0.0, 0.05, 6)
        qddr = RNG.normal(0.0, 1.0, 6)
        fhat = RNG.normal(0.0, 5.0, 6)
        tau = np.zeros(6)
        sv = np.zeros(6)
        kernel.control(packed["Ph"], packed["K"], qm, qdm, qr, qdr, qddr, fhat, tau, sv)
        expected = _reference_torque(cfg, qm, qdm, qr, qdr, qddr, fhat)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=ATOL)
        np.testing.assert_allclose(sv, np.tile(cfg.controller.lam, 2) * (qr - qm) + (qdr - qdm), atol=1e-12)


def test_pd_ignores_force_feedforward() -> None:
    """PD has no model of the load: a measured force must not change its torque."""
    cfg = Config().replace(controller=dict(kind="pd"))
    packed = _pack(cfg)
    q = RNG.uniform(-1, 1, 6)
    args = (q, np.zeros(6), q + 0.01, np.zeros(6), np.zeros(6))
    t0, t1, sv = np.zeros(6), np.zeros(6), np.zeros(6)
    kernel.control(packed["Ph"], packed["K"], *args, np.zeros(6), t0, sv)
    kernel.control(packed["Ph"], packed["K"], *args, np.full(6, 50.0), t1, sv)
    assert np.array_equal(t0, t1)
