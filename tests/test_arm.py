"""Invariants of one arm's kinematics and dynamics (``dualarm.model.arm``, MODEL §1-2).

Each test checks a mathematical or physical property, not the formulas themselves:
M is symmetric positive definite, dM/dt - 2C is skew-symmetric, C qd is the Lagrangian
velocity product, G is the gradient of the potential energy, the Jacobians are the
derivatives of the forward kinematics, and IK inverts FK on both elbow branches.

Finite differences use central differences with step ``EPS``: the truncation error is
``EPS^2/6 |f'''|`` and the round-off ``~1e-16 |f| / EPS``. With |f| and its third
derivative of order 1 (lengths < 1 m, inertias < 1 kg m^2, rates of a few rad/s) and
EPS = 1e-6 both are below 1e-10, so 1e-8 (scaled by the magnitudes involved) is a safe
but still sharp tolerance: a wrong coefficient shows up at 1e-3 or more.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from dualarm import KinematicsError
from dualarm.config import ArmConfig
from dualarm.model import arm as armmod

EPS = 1e-6  # [rad] finite-difference step (module docstring)
FD_TOL = 1e-8  # finite-difference tolerance (module docstring)

ARMS = [
    ArmConfig(),
    ArmConfig(l1=0.27, l2=0.37, l3=0.53, m2=0.73, m3=0.41, I1=0.013, Jm=2.3e-3),
]
ARM_IDS = ["default", "perturbed"]


def random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    """Joint angles over the whole circle, shape (n, 3)."""
    return rng.uniform(-np.pi, np.pi, (n, 3))


def potential_energy(q: np.ndarray, arm: ArmConfig, g: float) -> float:
    """Potential energy [J] of links 2 and 3 from their centre heights (rods, mid-length)."""
    z2 = arm.l1 + 0.5 * arm.l2 * np.sin(q[1])
    z3 = arm.l1 + arm.l2 * np.sin(q[1]) + 0.5 * arm.l3 * np.sin(q[1] + q[2])
    return g * (arm.m2 * z2 + arm.m3 * z3)


def mdot(q: np.ndarray, qd: np.ndarray, arm: ArmConfig) -> np.ndarray:
    """dM/dt along qd by a central difference in time: M(q + h qd) - M(q - h qd) over 2h."""
    return (armmod.mass_matrix(q + EPS * qd, arm) - armmod.mass_matrix(q - EPS * qd, arm)) / (2 * EPS)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_mass_matrix_symmetric_positive_definite(arm):
    rng = np.random.default_rng(10)
    qs = list(random_q(rng, 200))
    # Upper arm straight up and straight down, forearm in line: every rod lies on the
    # yaw axis, so nothing but the rotor and the column resists yaw.
    qs += [np.array([0.4, np.pi / 2, 0.0]), np.array([-2.0, -np.pi / 2, 0.0])]
    for q in qs:
        M = armmod.mass_matrix(q, arm)
        np.testing.assert_array_equal(M, M.T)
        # M = Jm I + (a positive semi-definite link inertia), so its eigenvalues are >= Jm.
        # 1e-12 absorbs eigenvalue round-off on entries of order 0.5 kg m^2.
        assert np.linalg.eigvalsh(M).min() >= arm.Jm - 1e-12
    for q in qs[-2:]:
        # Slender rods have no inertia about their own axis: M11 = Jm + I1 exactly
        # (1e-15: cos(pi/2) is 6e-17, not 0, in floating point).
        assert abs(armmod.mass_matrix(q, arm)[0, 0] - (arm.Jm + arm.I1)) < 1e-15


def test_mass_matrix_is_kinetic_energy_of_the_rods():
    """qd^T M qd / 2 equals the kinetic energy integrated along both rods plus the rotor
    and column terms (independent of M's closed form): the velocity of each point of a
    rod is written from the geometry, squared and integrated over the rod's mass."""
    arm = ARMS[1]
    rng = np.random.default_rng(11)
    # The squared speed is quadratic in the position u along a rod, so 3-point
    # Gauss-Legendre quadrature (exact to degree 5) integrates it exactly.
    x, w = np.polynomial.legendre.leggauss(3)
    u, wu = (x + 1) / 2, w / 2
    for q, qd in zip(random_q(rng, 10), rng.normal(0, 2, (10, 3)), strict=True):
        s1, c1 = np.sin(q[0]), np.cos(q[0])
        ke = 0.5 * arm.Jm * qd @ qd + 0.5 * arm.I1 * qd[0] ** 2
        for link, (m, length) in enumerate(((arm.m2, arm.l2), (arm.m3, arm.l3))):
            # point at fraction u along the link, in the arm's vertical plane (r, z)
            if link == 0:
                r = u * length * np.cos(q[1])
                rd = -u * length * np.sin(q[1]) * qd[1]
                zd = u * length * np.cos(q[1]) * qd[1]
            else:
                a23 = q[1] + q[2]
                r = arm.l2 * np.cos(q[1]) + u * length * np.cos(a23)
                rd = -arm.l2 * np.sin(q[1]) * qd[1] - u * length * np.sin(a23) * (qd[1] + qd[2])
                zd = arm.l2 * np.cos(q[1]) * qd[1] + u * length * np.cos(a23) * (qd[1] + qd[2])
            vx = rd * c1 - r * s1 * qd[0]
            vy = rd * s1 + r * c1 * qd[0]
            ke += 0.5 * m * np.sum(wu * (vx**2 + vy**2 + zd**2))
        M = armmod.mass_matrix(q, arm)
        # 1e-12 relative: the quadrature is exact, so only round-off remains.
        assert 0.5 * qd @ M @ qd == pytest.approx(ke, rel=1e-12)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_mdot_minus_2c_is_skew_symmetric(arm):
    rng = np.random.default_rng(12)
    for q, qd in zip(random_q(rng, 50), rng.normal(0, 3, (50, 3)), strict=True):
        N = mdot(q, qd, arm) - 2 * armmod.coriolis_matrix(q, qd, arm)
        # FD tolerance scaled by |qd|^3 (the third derivative of M along qd).
        np.testing.assert_allclose(N + N.T, 0.0, atol=FD_TOL * (1 + np.abs(qd).max() ** 3))


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_coriolis_vector_is_the_lagrangian_velocity_product(arm):
    """C qd = dM/dt qd - 1/2 d(qd^T M qd)/dq, from the Euler-Lagrange equations."""
    rng = np.random.default_rng(13)
    for q, qd in zip(random_q(rng, 50), rng.normal(0, 3, (50, 3)), strict=True):
        grad = np.zeros(3)
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = EPS
            grad[k] = (qd @ armmod.mass_matrix(q + dq, arm) @ qd - qd @ armmod.mass_matrix(q - dq, arm) @ qd) / (
                2 * EPS
            )
        expected = mdot(q, qd, arm) @ qd - 0.5 * grad
        got = armmod.coriolis_matrix(q, qd, arm) @ qd
        np.testing.assert_allclose(got, expected, rtol=0, atol=FD_TOL * (1 + np.abs(qd).max() ** 3))


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
@pytest.mark.parametrize("g", [9.81, 3.7])
def test_gravity_is_the_gradient_of_the_potential(arm, g):
    rng = np.random.default_rng(14)
    for q in random_q(rng, 50):
        grad = np.zeros(3)
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = EPS
            grad[k] = (potential_energy(q + dq, arm, g) - potential_energy(q - dq, arm, g)) / (2 * EPS)
        np.testing.assert_allclose(armmod.gravity(q, arm, g), grad, rtol=0, atol=FD_TOL * g)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_jacobian_matches_finite_differences_of_fk(arm):
    rng = np.random.default_rng(15)
    q = random_q(rng, 100)
    J = armmod.jacobian(q, arm)  # batched, shape (100, 3, 3)
    assert J.shape == (100, 3, 3)
    for k in range(3):
        dq = np.zeros(3)
        dq[k] = EPS
        col = (armmod.fk(q + dq, arm) - armmod.fk(q - dq, arm)) / (2 * EPS)
        np.testing.assert_allclose(J[:, :, k], col, rtol=0, atol=FD_TOL)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_jacobian_dot_qd_matches_finite_differences(arm):
    """dJ/dt qd with dJ/dt = (J(q + h qd) - J(q - h qd)) / 2h."""
    rng = np.random.default_rng(16)
    q = random_q(rng, 100)
    qd = rng.normal(0, 3, (100, 3))
    jdot = (armmod.jacobian(q + EPS * qd, arm) - armmod.jacobian(q - EPS * qd, arm)) / (2 * EPS)
    expected = np.einsum("nij,nj->ni", jdot, qd)
    scale = 1 + np.abs(qd).max() ** 4  # third derivative of J along qd, times qd
    np.testing.assert_allclose(armmod.jacobian_dot_qd(q, qd, arm), expected, rtol=0, atol=FD_TOL * scale)


def reachable_points(rng: np.random.Generator, arm: ArmConfig, n: int) -> np.ndarray:
    """Random points relative to the base whose shoulder distance lies inside the
    annulus (|l2 - l3|, l2 + l3), kept 2 % away from its edges (where IK is singular)."""
    lo, hi = abs(arm.l2 - arm.l3), arm.l2 + arm.l3
    rho = rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo), n)
    elev = rng.uniform(-1.4, 1.4, n)
    az = rng.uniform(-np.pi, np.pi, n)
    return np.stack(
        [rho * np.cos(elev) * np.cos(az), rho * np.cos(elev) * np.sin(az), arm.l1 + rho * np.sin(elev)], axis=-1
    )


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
@pytest.mark.parametrize("elbow", [-1, 1])
def test_fk_of_ik_is_identity(arm, elbow):
    rng = np.random.default_rng(17 + elbow)
    p = reachable_points(rng, arm, 500)
    q = armmod.ik(p, arm, elbow=elbow)
    # 1e-12 m: the closed form is exact; the error is round-off through a few trig calls
    # (the 2 % margin keeps sqrt(1 - D^2) well conditioned).
    np.testing.assert_allclose(armmod.fk(q, arm), p, rtol=0, atol=1e-12)
    # The branch: sigma = -1 puts the elbow above the shoulder-wrist line (q3 < 0),
    # sigma = +1 below it (q3 > 0).
    assert np.all(np.sign(q[:, 2]) == elbow)
    r = np.hypot(p[:, 0], p[:, 1])
    h = p[:, 2] - arm.l1
    ex, ez = arm.l2 * np.cos(q[:, 1]), arm.l2 * np.sin(q[:, 1])
    above = r * ez - h * ex  # cross product (wrist) x (elbow) in the arm's plane
    assert np.all(np.sign(above) == -elbow)


def test_ik_uses_the_arm_default_elbow():
    arm = ArmConfig(elbow=1)
    p = np.array([0.3, 0.4, 0.35])
    np.testing.assert_array_equal(armmod.ik(p, arm), armmod.ik(p, arm, elbow=1))
    assert armmod.ik(p, ArmConfig())[2] < 0  # default: elbow up


@pytest.mark.parametrize(
    "point",
    [
        [1.0, 0.0, 0.2],  # 1.0 m from the shoulder, beyond l2 + l3 = 0.9 m
        [0.0, 0.05, 0.23],  # 0.058 m from the shoulder, inside |l2 - l3| = 0.1 m
    ],
)
def test_ik_unreachable_point_raises_naming_the_point(point):
    with pytest.raises(KinematicsError, match=re.escape(str(point))):
        armmod.ik(np.array(point))
    # Also when it is one point of a batch: the message names the offending one.
    batch = np.array([[0.3, 0.4, 0.35], point])
    with pytest.raises(KinematicsError, match=re.escape(str(point))):
        armmod.ik(batch)
