"""The compiled law of the object-level controllers (:mod:`dualarm.controllers.object_impedance`,
:mod:`dualarm.controllers.object_smc`); one law, the two kinds differ by their gains' mode.

Gains vector (``N_GAINS`` from the unit's ``pack``, then ``N_MODEL`` from its ``model``):

=====  ==================================================================================
0      mode: 0 impedance with a PI force loop, 1 sliding mode
1      arm 1's share of the object's force [-] (0.5: minimum norm)
2      squeeze: 0 fixed at the task's, 1 load-adaptive
3-5    friction coefficient assumed [-] (the cone; the adaptive squeeze), adaptive squeeze's
       margin [N] and maximum [N]
6-8    object loop: stiffness over mass [1/s^2] (impedance) or surface slope [1/s] (SMC)
9-11   object loop: damping over mass [1/s] (impedance) or switching gain [m/s^2] (SMC)
12     SMC: the object surface's boundary layer [m/s]
13     force loop: proportional gain [1/s] (PI) or surface slope [1/s] (SMC)
14     force loop: integral gain [1/s^2] (PI) or switching gain [N/s] (SMC)
15     SMC: the force surface's boundary layer [N]
16     SMC switching: 0 sign, 1 sat, 2 tanh
17     load distribution: 0 the fixed share (gain 1), 1 by capacity, 2 least peak torque
18     relative motion across the normal: 0 its force (the load's sharing), 1 its position
19-24  the model: payload mass [kg], contact k_e [N/m], c_e [N s/m], k_t [N/m], c_t [N s/m],
       the task's squeeze [N]
=====  ==================================================================================

State: the integral of the internal force's error [N s] per axis (3).
"""

from __future__ import annotations

import math

from numba import njit

from dualarm.controllers import law
from dualarm.controllers.law import compiled_law, model_torques
from dualarm.model import arm
from dualarm.model.cache import drop_if_stale

N_GAINS = 19
N_MODEL = 6
M_MASS, M_KE, M_CE, M_KT, M_CT, M_SQ = range(N_GAINS, N_GAINS + N_MODEL)
#: Relative tolerance of "on the cone": the plant puts a sliding contact's force on it to round-off.
CONE_TOL = 1e-9


def _probe() -> None:
    """Locates this module's numba cache (:func:`dualarm.model.cache.drop_if_stale`)."""


drop_if_stale(_probe, [arm.__file__, law.__file__])


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _switch(kind, s, eps):
    """The switching function: sign(s), sat(s / eps) or tanh(s / eps)."""
    if kind == 0.0:
        return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    if kind == 1.0:
        x = s / eps
        return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)
    return math.tanh(s / eps)


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _solve3(j00, j01, j02, j10, j11, j12, j20, j21, j22, b0, b1, b2):
    """``J^-1 b`` for a 3x3 J by cofactors."""
    c00 = j11 * j22 - j12 * j21
    c01 = j12 * j20 - j10 * j22
    c02 = j10 * j21 - j11 * j20
    det = j00 * c00 + j01 * c01 + j02 * c02
    x0 = (b0 * c00 + b1 * (j02 * j21 - j01 * j22) + b2 * (j01 * j12 - j02 * j11)) / det
    x1 = (b0 * c01 + b1 * (j00 * j22 - j02 * j20) + b2 * (j02 * j10 - j00 * j12)) / det
    x2 = (b0 * c02 + b1 * (j01 * j20 - j00 * j21) + b2 * (j00 * j11 - j01 * j10)) / det
    return x0, x1, x2


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _ee(Ph, q, qd, i):
    """Position, velocity and ``Jdot qd`` of the end-effector of the arm at ``i``, and its Jacobian."""
    s1, c1, s2, c2, s3, c3, s23, c23 = arm._trig(q[i], q[i + 1], q[i + 2])
    px, py, pz = arm._fk(Ph, s1, c1, s2, c2, s23, c23)
    j00, j01, j02, j10, j11, j12, j20, j21, j22 = arm._jac(Ph, s1, c1, s2, c2, s23, c23)
    w1, w2, w3 = qd[i], qd[i + 1], qd[i + 2]
    vx = j00 * w1 + j01 * w2 + j02 * w3
    vy = j10 * w1 + j11 * w2 + j12 * w3
    vz = j20 * w1 + j21 * w2 + j22 * w3
    ax, ay, az = arm._jdot_qd(Ph, s1, c1, s2, c2, s23, c23, w1, w2, w3)
    return px, py, pz, vx, vy, vz, ax, ay, az, j00, j01, j02, j10, j11, j12, j20, j21, j22


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _acc(r, qdd, i, c):
    """Component c of ``J qdd + Jdot qd`` from an :func:`_ee` tuple and the joint accelerations."""
    return r[6 + c] + r[9 + 3 * c] * qdd[i] + r[10 + 3 * c] * qdd[i + 1] + r[11 + 3 * c] * qdd[i + 2]


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _peak(a, b, x):
    """``max_j |a_j + b_j x|`` over the six joints."""
    m = 0.0
    for j in range(6):
        v = abs(a[j] + b[j] * x)
        if v > m:
            m = v
    return m


@njit(cache=True, fastmath=arm.FASTMATH)
def peak_torque_share(a, b, lo, hi):
    """The x in [lo, hi] that minimises ``max_j |a_j + b_j x|`` (``a``, ``b``: 6-tuples).

    The maximum of the lines is convex and piecewise linear in x, so its minimum is at an end
    or where two of the lines ``+/-(a_j + b_j x)`` cross; every crossing is tried, in a fixed
    order, and the first best one kept.
    """
    best = lo
    top = _peak(a, b, lo)
    v = _peak(a, b, hi)
    if v < top:
        best, top = hi, v
    for j in range(6):
        for k in range(j, 6):
            for sgn in (1.0, -1.0):
                den = b[j] - sgn * b[k]
                if den == 0.0:
                    continue
                x = (sgn * a[k] - a[j]) / den
                if lo < x < hi:
                    v = _peak(a, b, x)
                    if v < top:
                        best, top = x, v
    return best


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _dynamics(Ph, qm, qdm, mm, acc, i):
    """``M^ J^-1 (acc - Jdot qd^) + C^ qd^ + G^`` of the arm at ``i`` (``mm`` its :func:`_ee` tuple)."""
    s1, c1, s2, c2, s3, c3, s23, c23 = arm._trig(qm[i], qm[i + 1], qm[i + 2])
    g1, g2, g3 = arm._grav(Ph, c2, c23)
    m11, m22, m23, m33 = arm._mass(Ph, c2, c3, c23)
    w1, w2, w3 = qdm[i], qdm[i + 1], qdm[i + 2]
    cv1, cv2, cv3 = arm._cmul(Ph, s2, c2, s3, s23, c23, w1, w2, w3, w1, w2, w3)
    a1, a2, a3 = _solve3(mm[9], mm[10], mm[11], mm[12], mm[13], mm[14], mm[15], mm[16], mm[17],
                         acc[0] - mm[6], acc[1] - mm[7], acc[2] - mm[8])  # fmt: skip
    return m11 * a1 + cv1 + g1, m22 * a2 + m23 * a3 + cv2 + g2, m23 * a2 + m33 * a3 + cv3 + g3


@njit(cache=True, inline="always", fastmath=arm.FASTMATH)
def _share(Ph, G, qm, qdm, m1, m2, fhat, squeeze, wy, wz, a_abs):
    """Arm 1's share of the load (wy, wz) [N] by capacity (1) or for the least peak torque (2).

    Capacity: ``c_i = 1 / |J_i^T u|``, u the load's direction, the force along u each arm makes
    per N m of joint torque (Chiu's force transmission ratio), and ``share = c_1 / (c_1 + c_2)``.
    Peak torque: the share that minimises the largest of the six joint torques the law would
    command, ``M^ J^-1 (a_a - Jdot qd^) + C^ qd^ + G^ + J_i^T f_i``, with ``f_1 = (F_n1, share w)``
    and ``f_2 = (-F_n2, (1 - share) w)`` at the set point. Both stay within the friction cones:
    each arm's share at most ``mu^ (F_n,i - margin)``.
    """
    w = math.sqrt(wy * wy + wz * wz)
    if w == 0.0:
        return 0.5
    wx = fhat[0] + fhat[3]  # the object's x force, measured
    cap1 = G[3] * (squeeze + 0.5 * wx - G[4])
    cap2 = G[3] * (squeeze - 0.5 * wx - G[4])
    lo = max(0.0, 1.0 - cap2 / w)
    hi = min(1.0, cap1 / w)
    if lo > hi:  # more load than both cones hold: fill them in proportion
        return min(1.0, max(0.0, cap1 / (cap1 + cap2))) if cap1 + cap2 > 0.0 else 0.5
    if G[17] == 1.0:
        uy = wy / w
        uz = wz / w
        # J^T u = (J10 uy + J20 uz, J11 uy + J21 uz, J12 uy + J22 uz)
        n1 = math.sqrt((m1[12] * uy + m1[15] * uz) ** 2 + (m1[13] * uy + m1[16] * uz) ** 2
                       + (m1[14] * uy + m1[17] * uz) ** 2)  # fmt: skip
        n2 = math.sqrt((m2[12] * uy + m2[15] * uz) ** 2 + (m2[13] * uy + m2[16] * uz) ** 2
                       + (m2[14] * uy + m2[17] * uz) ** 2)  # fmt: skip
        x = n2 / (n1 + n2)  # c1 / (c1 + c2) with c_i = 1 / n_i
        return min(hi, max(lo, x))
    # the torques the law would command with the planned shares, affine in the share x:
    # tau = a + b x (arm 1's joints then arm 2's), a the inverse dynamics at the object's
    # commanded acceleration plus the squeeze's J^T F_n
    d10, d11, d12 = _dynamics(Ph, qm, qdm, m1, a_abs, 0)
    d20, d21, d22 = _dynamics(Ph, qm, qdm, m2, a_abs, 3)
    fn1 = squeeze + 0.5 * wx
    fn2 = -(squeeze - 0.5 * wx)
    a = (
        d10 + m1[9] * fn1, d11 + m1[10] * fn1, d12 + m1[11] * fn1,
        d20 + m2[9] * fn2 + m2[12] * wy + m2[15] * wz,
        d21 + m2[10] * fn2 + m2[13] * wy + m2[16] * wz,
        d22 + m2[11] * fn2 + m2[14] * wy + m2[17] * wz,
    )  # fmt: skip
    b = (
        m1[12] * wy + m1[15] * wz, m1[13] * wy + m1[16] * wz, m1[14] * wy + m1[17] * wz,
        -(m2[12] * wy + m2[15] * wz), -(m2[13] * wy + m2[16] * wz), -(m2[14] * wy + m2[17] * wz),
    )  # fmt: skip
    return peak_torque_share(a, b, lo, hi)


@compiled_law
def object_law(Ph, G, qm, qdm, qr, qdr, qddr, fhat, state, dt, tau, sv):
    sliding = G[0] != 0.0
    # the two end-effectors, measured and referenced (positions relative to each base: the
    # bases are symmetric about the origin, so they cancel in the midpoint and in every error)
    m1 = _ee(Ph, qm, qdm, 0)
    m2 = _ee(Ph, qm, qdm, 3)
    r1 = _ee(Ph, qr, qdr, 0)
    r2 = _ee(Ph, qr, qdr, 3)
    a_abs = [0.0, 0.0, 0.0]
    a_rel = [0.0, 0.0, 0.0]
    # the object's force demand m^ (a + g e_z), for the shares, and the squeeze set point
    m_o = G[M_MASS]
    squeeze = G[M_SQ]
    t1 = math.sqrt(fhat[1] * fhat[1] + fhat[2] * fhat[2])
    t2 = math.sqrt(fhat[4] * fhat[4] + fhat[5] * fhat[5])
    # a contact whose tangential force is on its cone mu^ F_n slides: no force can be added there
    on_cone = t1 >= G[3] * abs(fhat[0]) * (1.0 - CONE_TOL) or t2 >= G[3] * abs(fhat[3]) * (1.0 - CONE_TOL)
    if G[2] != 0.0:  # load-adaptive: F_n,i >= |f_t,i| / mu^ + margin at both contacts
        wx = fhat[0] + fhat[3]  # the object's x force: F_n1 = f_int + wx / 2, F_n2 = f_int - wx / 2
        need = max(t1 / G[3] - 0.5 * wx, t2 / G[3] + 0.5 * wx) + G[4]
        squeeze = min(max(need, squeeze), G[5])
    for c in range(3):
        # the object (the contacts' midpoint): its reference acceleration and error
        xd = 0.5 * (r1[c] + r2[c])
        vd = 0.5 * (r1[3 + c] + r2[3 + c])
        e = xd - 0.5 * (m1[c] + m2[c])
        de = vd - 0.5 * (m1[3 + c] + m2[3 + c])
        ad = 0.5 * (_acc(r1, qddr, 0, c) + _acc(r2, qddr, 3, c))
        if sliding:
            s = de + G[6 + c] * e
            a_abs[c] = ad + G[6 + c] * de + G[9 + c] * _switch(G[16], s, G[12])
        else:
            a_abs[c] = ad + G[9 + c] * de + G[6 + c] * e
    # the load across the normal, m^ (a + g e_z) in y, z, and arm 1's share of it
    wy = m_o * a_abs[1]
    wz = m_o * (a_abs[2] + Ph[arm.GRAV])
    share = G[1]
    if G[17] != 0.0:
        share = _share(Ph, G, qm, qdm, m1, m2, fhat, squeeze, wy, wz, a_abs)
    for c in range(3):
        if c > 0 and G[18] != 0.0:
            # across the normal, the end-effectors' relative position held to the reference's by the
            # object loop's law: the shares of the load are then the grasp's, not a set point
            e = (r2[c] - r1[c]) - (m2[c] - m1[c])
            de = (r2[3 + c] - r1[3 + c]) - (m2[3 + c] - m1[3 + c])
            ad = _acc(r2, qddr, 3, c) - _acc(r1, qddr, 0, c)
            if sliding:
                s = de + G[6 + c] * e
                a_rel[c] = ad + G[6 + c] * de + G[9 + c] * _switch(G[16], s, G[12])
            else:
                a_rel[c] = ad + G[9 + c] * de + G[6 + c] * e
            continue
        # the internal force: its set point, its measurement (the wrist sensors) and its loop
        if c == 0:
            fi_d = squeeze
        else:
            fi_d = (share - 0.5) * (wy if c == 1 else wz)
        ef = fi_d - 0.5 * (fhat[c] - fhat[3 + c])
        if c > 0 and on_cone:
            ef = 0.0  # hold the tangential loop (and its integral) while a contact slides
        state[c] += ef * dt
        if sliding:
            rate = G[13] * ef + G[14] * _switch(G[16], ef + G[13] * state[c], G[15])
        else:
            rate = G[13] * ef + G[14] * state[c]
        k = G[M_KE] if c == 0 else G[M_KT]
        cd = G[M_CE] if c == 0 else G[M_CT]
        # f_int = -(k x_r + c dx_r) / 2 + const along each axis, so this relative acceleration
        # makes d f_int / dt = rate (x_r = p2 - p1, measured)
        a_rel[c] = (-2.0 * rate - k * (m2[3 + c] - m1[3 + c])) / cd
    for a in range(2):
        i = 3 * a
        mm = m1 if a == 0 else m2
        half = -0.5 if a == 0 else 0.5
        b0 = a_abs[0] + half * a_rel[0] - mm[6]
        b1 = a_abs[1] + half * a_rel[1] - mm[7]
        b2 = a_abs[2] + half * a_rel[2] - mm[8]
        q1, q2, q3 = _solve3(mm[9], mm[10], mm[11], mm[12], mm[13], mm[14], mm[15], mm[16], mm[17], b0, b1, b2)
        # M^ qdd + C^ qd^ + G^ + J^T f^: the arm's dynamics and the measured contact force compensated
        model_torques(Ph, qm, qdm, qdm[i], qdm[i + 1], qdm[i + 2], q1, q2, q3, fhat, i, tau)
        lam = G[6] if sliding else G[6] / G[9]
        for j in range(3):
            sv[i + j] = lam * (qr[i + j] - qm[i + j]) + (qdr[i + j] - qdm[i + j])
