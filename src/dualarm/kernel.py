"""The compiled step loop: both arms, the object, the contacts, the controller, RK4.

This is the only hot code in the package. Everything is scalar arithmetic on
preallocated arrays so numba compiles it to tight machine code; with
``NUMBA_DISABLE_JIT=1`` the same functions run as plain Python for debugging.

State vector x, shape (18,)::

    x[0:3]   q of arm 1 [rad]        x[3:6]   q of arm 2 [rad]
    x[6:9]   qd of arm 1 [rad/s]     x[9:12]  qd of arm 2 [rad/s]
    x[12:15] object position [m]     x[15:18] object velocity [m/s]

Contacts (MODEL §3): penetration ``d1 = (p_e1 - f1).x``, ``d2 = (f2 - p_e2).x`` with the
faces ``f1,2 = p_o -/+ (L/2) x``. Normal force ``max(0, k_e d + c_e dd)`` while d > 0;
tangential spring and damper (k_t, c_t) between end-effector and face in y, z while
d > 0. ``F_i`` is the force arm i applies to the object; the arm feels ``-J^T F_i``.

Kernel parameter vectors (packed by :mod:`dualarm.simulation`):

- ``P``, ``Ph``: plant and controller arm parameters (see :func:`dualarm.model.arm.arm_params`).
- ``W``: ``[bx1, bx2, L, k_e, c_e, k_t, c_t, B1, B2, B3]``: base x positions [m],
  object length [m], contact gains, plant joint friction [N m s/rad].
- ``K``: controller, see the ``K_*`` indices below.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dualarm.model.arm import FASTMATH, _cmul, _fk, _grav, _jac, _jdot_qd, _mass, _solve_m, _trig

# W indices
W_BX1, W_BX2, W_LEN, W_KE, W_CE, W_KT, W_CT, W_B1, W_B2, W_B3 = range(10)
N_W = 10

# Controller vector K indices
K_KIND = 0  # 0 = SMC, 1 = PD
K_SWITCH = 1  # 0 = sign, 1 = sat, 2 = tanh
K_LAM = 2  # 3 entries
K_GAIN = 5  # 3 entries (SMC switching gain)
K_EPS = 8
K_FF = 9  # 0 = measured force, 1 = desired force, 2 = none
K_KP = 10  # 3 entries
K_KD = 13  # 3 entries
N_K = 16

# Sensor vector S indices
S_VEL = 0  # 0 = ideal velocity, 1 = filtered difference
S_ALPHA = 1  # low-pass coefficient per control period
N_S = 2

# Status codes returned by run()
OK = 0
LOST_CONTACT_1 = 1
LOST_CONTACT_2 = 2
NONFINITE = 3
CROSSED = 4  # d1 + d2 >= L: the end-effectors have passed through the object

# Columns written by run(), one row per control step: the package-wide column scheme
# (dualarm.simulation.COLUMNS). The kernel copies each step's reference into the row and
# writes the true tracking error, so a run's rows need no assembly afterwards.
_IJ = [f"{i}{j}" for i in (1, 2) for j in (1, 2, 3)]
COLUMNS = (
    ["t"]
    + [f"q{ij}" for ij in _IJ]
    + [f"qd{ij}" for ij in _IJ]
    + [f"q{ij}_meas" for ij in _IJ]
    + [f"qd{ij}_meas" for ij in _IJ]
    + [f"tau{ij}" for ij in _IJ]
    + [f"s{ij}" for ij in _IJ]
    + [f"ee{i}_{c}" for i in (1, 2) for c in "xyz"]
    + [f"obj_{c}" for c in "xyz"]
    + [f"obj_v{c}" for c in "xyz"]
    + [f"f{i}_{c}" for i in (1, 2) for c in ("n", "ty", "tz")]
    + ["delta1", "delta2", "mu1", "mu2", "obj_mass"]
    + [f"fext_{c}" for c in "xyz"]
    + [f"q{ij}_ref" for ij in _IJ]
    + [f"qd{ij}_ref" for ij in _IJ]
    + [f"qdd{ij}_ref" for ij in _IJ]
    + [f"ee{i}_{c}_ref" for i in (1, 2) for c in "xyz"]
    + [f"obj_{c}_ref" for c in "xyz"]
    + [f"e{ij}" for ij in _IJ]
)
C_T = 0
C_Q = 1
C_QD = 7
C_QM = 13
C_QDM = 19
C_TAU = 25
C_S = 31
C_EE = 37
C_OBJ = 43
C_OBJV = 46
C_F = 49
C_DELTA = 55
C_MU = 57
C_MASS = 59
C_FEXT = 60
C_QREF = 63
C_QDREF = 69
C_QDDREF = 75
C_EEREF = 81
C_OBJREF = 87
C_E = 90
N_COLS = 96
assert len(COLUMNS) == N_COLS


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _contact(W, ex, ey, ez, evx, evy, evz, ox, oy, oz, ovx, ovy, ovz, side):
    """Force (Fx, Fy, Fz) that an end-effector applies to the object, and d.

    ``side`` is -1 for arm 1 (presses face 1 from -x) and +1 for arm 2.
    Returns (Fx, Fy, Fz, delta, normal_force).
    """
    half = 0.5 * W[W_LEN]
    if side < 0:
        d = ex - (ox - half)
        dd = evx - ovx
    else:
        d = (ox + half) - ex
        dd = ovx - evx
    if d <= 0.0:
        return 0.0, 0.0, 0.0, d, 0.0
    fn = W[W_KE] * d + W[W_CE] * dd
    if fn < 0.0:
        fn = 0.0
    fy = W[W_KT] * (ey - oy) + W[W_CT] * (evy - ovy)
    fz = W[W_KT] * (ez - oz) + W[W_CT] * (evz - ovz)
    return -side * fn, fy, fz, d, fn


@njit(cache=True, fastmath=FASTMATH)
def rhs(P, W, x, tau, m_obj, fext, dx):
    """Time derivative of the state.

    Parameters
    ----------
    P : ndarray, shape (8,)
        Plant arm parameters.
    W : ndarray, shape (10,)
        Bases, object and contact parameters, plant friction.
    x : ndarray, shape (18,)
        State.
    tau : ndarray, shape (6,)
        Joint torques [N m] of arm 1 then arm 2 (held over the control period).
    m_obj : float
        Object mass [kg].
    fext : ndarray, shape (3,)
        External force on the object [N].
    dx : ndarray, shape (18,)
        Output: dx/dt.

    Returns
    -------
    d1, d2 : float
        Penetration of contacts 1 and 2 at x [m].
    """
    g = P[7]
    ox = x[12]
    oy = x[13]
    oz = x[14]
    ovx = x[15]
    ovy = x[16]
    ovz = x[17]
    d1 = 0.0
    d2 = 0.0
    fox = fext[0]
    foy = fext[1]
    foz = fext[2] - m_obj * g
    for arm in range(2):
        i = 3 * arm
        q1 = x[i]
        q2 = x[i + 1]
        q3 = x[i + 2]
        w1 = x[6 + i]
        w2 = x[7 + i]
        w3 = x[8 + i]
        s1, c1, s2, c2, s3, c3, s23, c23 = _trig(q1, q2, q3)
        px, py, pz = _fk(P, s1, c1, s2, c2, s23, c23)
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = _jac(P, s1, c1, s2, c2, s23, c23)
        vx = j00 * w1 + j01 * w2 + j02 * w3
        vy = j10 * w1 + j11 * w2 + j12 * w3
        vz = j20 * w1 + j21 * w2 + j22 * w3
        side = -1.0 if arm == 0 else 1.0
        fx, fy, fz, d, fn = _contact(W, px + W[W_BX1 + arm], py, pz, vx, vy, vz, ox, oy, oz, ovx, ovy, ovz, side)
        if arm == 0:
            d1 = d
        else:
            d2 = d
        fox += fx
        foy += fy
        foz += fz
        m11, m22, m23, m33 = _mass(P, c2, c3, c23)
        cv1, cv2, cv3 = _cmul(P, s2, c2, s3, s23, c23, w1, w2, w3, w1, w2, w3)
        g1, g2, g3 = _grav(P, c2, c23)
        # tau - C qd - G - B qd - J^T F
        b1 = tau[i] - cv1 - g1 - W[W_B1] * w1 - (j00 * fx + j10 * fy + j20 * fz)
        b2 = tau[i + 1] - cv2 - g2 - W[W_B2] * w2 - (j01 * fx + j11 * fy + j21 * fz)
        b3 = tau[i + 2] - cv3 - g3 - W[W_B3] * w3 - (j02 * fx + j12 * fy + j22 * fz)
        a1, a2, a3 = _solve_m(m11, m22, m23, m33, b1, b2, b3)
        dx[i] = w1
        dx[i + 1] = w2
        dx[i + 2] = w3
        dx[6 + i] = a1
        dx[7 + i] = a2
        dx[8 + i] = a3
    dx[12] = ovx
    dx[13] = ovy
    dx[14] = ovz
    dx[15] = fox / m_obj
    dx[16] = foy / m_obj
    dx[17] = foz / m_obj
    return d1, d2


@njit(cache=True, fastmath=FASTMATH)
def contacts(P, W, x, out):
    """Contact forces and end-effector positions at state x.

    ``out`` (shape (16,)) receives, for contact i = 0, 1 at ``5 i``: the force
    (Fx, Fy, Fz) [N] that arm i applies to the object, the penetration d [m] and the
    normal force Fn [N]; then both end-effector positions [m] in ``out[10:16]``.
    """
    for arm in range(2):
        i = 3 * arm
        s1, c1, s2, c2, s3, c3, s23, c23 = _trig(x[i], x[i + 1], x[i + 2])
        px, py, pz = _fk(P, s1, c1, s2, c2, s23, c23)
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = _jac(P, s1, c1, s2, c2, s23, c23)
        w1 = x[6 + i]
        w2 = x[7 + i]
        w3 = x[8 + i]
        vx = j00 * w1 + j01 * w2 + j02 * w3
        vy = j10 * w1 + j11 * w2 + j12 * w3
        vz = j20 * w1 + j21 * w2 + j22 * w3
        side = -1.0 if arm == 0 else 1.0
        px += W[W_BX1 + arm]
        fx, fy, fz, d, fn = _contact(W, px, py, pz, vx, vy, vz, x[12], x[13], x[14], x[15], x[16], x[17], side)
        o = 5 * arm
        out[o] = fx
        out[o + 1] = fy
        out[o + 2] = fz
        out[o + 3] = d
        out[o + 4] = fn
        out[10 + i] = px
        out[11 + i] = py
        out[12 + i] = pz


@njit(cache=True, inline="always", fastmath=FASTMATH)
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


@njit(cache=True, fastmath=FASTMATH)
def control(Ph, K, qm, qdm, qr, qdr, qddr, fhat, tau, sv):
    """Joint torques of both arms from measurements and the reference (MODEL §5).

    Parameters
    ----------
    Ph : ndarray, shape (8,)
        The controller's model of the arm.
    K : ndarray, shape (16,)
        Controller parameters.
    qm, qdm : ndarray, shape (6,)
        Measured joint angles [rad] and rates [rad/s].
    qr, qdr, qddr : ndarray, shape (6,)
        Reference angles, rates and accelerations.
    fhat : ndarray, shape (6,)
        Force feed-forward: force [N] that each arm should apply to the object.
    tau : ndarray, shape (6,)
        Output torques [N m].
    sv : ndarray, shape (6,)
        Output sliding variable s = lam e + de [rad/s] (also written for PD).
    """
    for arm in range(2):
        i = 3 * arm
        s1, c1, s2, c2, s3, c3, s23, c23 = _trig(qm[i], qm[i + 1], qm[i + 2])
        g1, g2, g3 = _grav(Ph, c2, c23)
        e1 = qr[i] - qm[i]
        e2 = qr[i + 1] - qm[i + 1]
        e3 = qr[i + 2] - qm[i + 2]
        de1 = qdr[i] - qdm[i]
        de2 = qdr[i + 1] - qdm[i + 1]
        de3 = qdr[i + 2] - qdm[i + 2]
        l1 = K[K_LAM]
        l2 = K[K_LAM + 1]
        l3 = K[K_LAM + 2]
        sv[i] = l1 * e1 + de1
        sv[i + 1] = l2 * e2 + de2
        sv[i + 2] = l3 * e3 + de3
        if K[K_KIND] == 1.0:
            tau[i] = K[K_KP] * e1 + K[K_KD] * de1 + g1
            tau[i + 1] = K[K_KP + 1] * e2 + K[K_KD + 1] * de2 + g2
            tau[i + 2] = K[K_KP + 2] * e3 + K[K_KD + 2] * de3 + g3
            continue
        vr1 = qdr[i] + l1 * e1
        vr2 = qdr[i + 1] + l2 * e2
        vr3 = qdr[i + 2] + l3 * e3
        ar1 = qddr[i] + l1 * de1
        ar2 = qddr[i + 1] + l2 * de2
        ar3 = qddr[i + 2] + l3 * de3
        m11, m22, m23, m33 = _mass(Ph, c2, c3, c23)
        cv1, cv2, cv3 = _cmul(Ph, s2, c2, s3, s23, c23, qdm[i], qdm[i + 1], qdm[i + 2], vr1, vr2, vr3)
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = _jac(Ph, s1, c1, s2, c2, s23, c23)
        fx = fhat[i]
        fy = fhat[i + 1]
        fz = fhat[i + 2]
        kind = int(K[K_SWITCH])
        eps = K[K_EPS]
        tau[i] = m11 * ar1 + cv1 + g1 + (j00 * fx + j10 * fy + j20 * fz) + K[K_GAIN] * _phi(kind, sv[i], eps)
        tau[i + 1] = (
            m22 * ar2
            + m23 * ar3
            + cv2
            + g2
            + (j01 * fx + j11 * fy + j21 * fz)
            + K[K_GAIN + 1] * _phi(kind, sv[i + 1], eps)
        )
        tau[i + 2] = (
            m23 * ar2
            + m33 * ar3
            + cv3
            + g3
            + (j02 * fx + j12 * fy + j22 * fz)
            + K[K_GAIN + 2] * _phi(kind, sv[i + 2], eps)
        )


@njit(cache=True, fastmath=FASTMATH)
def rk4_step(P, W, x, tau, m_obj, fext, h, k1, k2, k3, k4, xt):
    """Advance x in place by one RK4 step of length h [s] with held torque.

    Returns the penetrations (d1, d2) [m] at the step's starting state.
    """
    n = x.shape[0]
    d1, d2 = rhs(P, W, x, tau, m_obj, fext, k1)
    for j in range(n):
        xt[j] = x[j] + 0.5 * h * k1[j]
    rhs(P, W, xt, tau, m_obj, fext, k2)
    for j in range(n):
        xt[j] = x[j] + 0.5 * h * k2[j]
    rhs(P, W, xt, tau, m_obj, fext, k3)
    for j in range(n):
        xt[j] = x[j] + h * k3[j]
    rhs(P, W, xt, tau, m_obj, fext, k4)
    for j in range(n):
        x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return d1, d2


@njit(cache=True, fastmath=FASTMATH)
def run(P, Ph, W, K, S, x, filt, k0, k1, qref, qdref, qddref, eeref, objref, fdes, noise, m_obj, fext, dt, nsub, out):
    """Simulate control steps k0 .. k1-1; write one row per step into ``out``.

    The run can be split into chunks (for live streaming): ``x`` and ``filt`` carry
    the state from one call to the next, so calling ``run`` on [0, a) then [a, n)
    gives bit-identical rows to one call on [0, n).

    Parameters
    ----------
    P, Ph : ndarray, shape (8,)
        Plant and controller arm parameters.
    W : ndarray, shape (10,)
        Bases, object, contacts, plant friction.
    K : ndarray, shape (16,)
        Controller parameters.
    S : ndarray, shape (2,)
        Sensor parameters.
    x : ndarray, shape (18,)
        State at step k0; advanced in place to step k1.
    filt : ndarray, shape (12,)
        Velocity-estimator state: estimated rates (6) then last measured angles (6);
        updated in place. Zeros at k0 = 0.
    k0, k1 : int
        First step and one past the last step of this chunk.
    qref, qdref, qddref : ndarray, shape (n, 6)
        Reference joint angles [rad], rates, accelerations at the control instants.
    eeref : ndarray, shape (n, 6)
        End-effector commands [m] (copied into the rows).
    objref : ndarray, shape (n, 3)
        Object path [m] (copied into the rows).
    fdes : ndarray, shape (n, 6)
        Desired force of each arm on the object [N] (used with ``K_FF = 1``).
    noise : ndarray, shape (n, 6)
        Additive angle noise [rad] at each control instant.
    m_obj : ndarray, shape (n,)
        Object mass [kg] over each control period (payload step).
    fext : ndarray, shape (n, 3)
        External force on the object [N] over each control period.
    dt : float
        Control period [s].
    nsub : int
        RK4 substeps per control period.
    out : ndarray, shape (n, 96)
        Output rows, columns as :data:`COLUMNS` (references and errors included).

    Returns
    -------
    status : int
        OK, LOST_CONTACT_1, LOST_CONTACT_2, NONFINITE or CROSSED.
    rows : int
        Rows written so far in total (k1 unless the run failed).
    t_fail : float
        Time [s] of the failure (the RK4 substep where it was detected), or -1.
    """
    n = qref.shape[0]
    k1s = np.empty(18)
    k2s = np.empty(18)
    k3s = np.empty(18)
    k4s = np.empty(18)
    xt = np.empty(18)
    tau = np.zeros(6)
    sv = np.zeros(6)
    qm = np.empty(6)
    fhat = np.zeros(6)
    cs = np.empty(16)
    fe = np.empty(3)
    h = dt / nsub
    ideal = S[S_VEL] == 0.0
    alpha = S[S_ALPHA]
    ff = int(K[K_FF])
    for k in range(k0, k1):
        t = k * dt
        contacts(P, W, x, cs)
        if k > 0:
            # state at the end of the previous period: check the grasp and finiteness
            for j in range(18):
                if not math.isfinite(x[j]):
                    return NONFINITE, k, t
            if cs[3] <= 0.0:
                return LOST_CONTACT_1, k, t
            if cs[8] <= 0.0:
                return LOST_CONTACT_2, k, t
            if cs[3] + cs[8] >= W[W_LEN]:
                return CROSSED, k, t
        # measurement
        for j in range(6):
            qm[j] = x[j] + noise[k, j]
        if ideal:
            for j in range(6):
                filt[j] = x[6 + j]
        elif k > 0:
            for j in range(6):
                raw = (qm[j] - filt[6 + j]) / dt
                filt[j] += alpha * (raw - filt[j])
        for j in range(6):
            filt[6 + j] = qm[j]
        if ff == 0:
            fhat[0] = cs[0]
            fhat[1] = cs[1]
            fhat[2] = cs[2]
            fhat[3] = cs[5]
            fhat[4] = cs[6]
            fhat[5] = cs[7]
        elif ff == 1:
            for j in range(6):
                fhat[j] = fdes[k, j]
        control(Ph, K, qm, filt[:6], qref[k], qdref[k], qddref[k], fhat, tau, sv)
        # record
        row = out[k]
        row[C_T] = t
        for j in range(6):
            row[C_Q + j] = x[j]
            row[C_QD + j] = x[6 + j]
            row[C_QM + j] = qm[j]
            row[C_QDM + j] = filt[j]
            row[C_TAU + j] = tau[j]
            row[C_S + j] = sv[j]
            row[C_EE + j] = cs[10 + j]
            row[C_QREF + j] = qref[k, j]
            row[C_QDREF + j] = qdref[k, j]
            row[C_QDDREF + j] = qddref[k, j]
            row[C_EEREF + j] = eeref[k, j]
            row[C_E + j] = qref[k, j] - x[j]
        for j in range(3):
            row[C_OBJ + j] = x[12 + j]
            row[C_OBJV + j] = x[15 + j]
            row[C_FEXT + j] = fext[k, j]
            row[C_OBJREF + j] = objref[k, j]
        for arm in range(2):
            fn = cs[5 * arm + 4]
            row[C_F + 3 * arm] = fn
            row[C_F + 3 * arm + 1] = cs[5 * arm + 1]
            row[C_F + 3 * arm + 2] = cs[5 * arm + 2]
            row[C_DELTA + arm] = cs[5 * arm + 3]
            ft = math.sqrt(cs[5 * arm + 1] ** 2 + cs[5 * arm + 2] ** 2)
            row[C_MU + arm] = ft / fn if fn > 0.0 else (math.inf if ft > 0.0 else 0.0)
        row[C_MASS] = m_obj[k]
        if k == n - 1:
            break
        # integrate the control period with the torque held
        for j in range(3):
            fe[j] = fext[k, j]
        for sub in range(nsub):
            d1, d2 = rk4_step(P, W, x, tau, m_obj[k], fe, h, k1s, k2s, k3s, k4s, xt)
            if sub > 0 and (d1 <= 0.0 or d2 <= 0.0 or d1 + d2 >= W[W_LEN]):
                # the grasp was lost at the start of this substep
                code = LOST_CONTACT_1 if d1 <= 0.0 else (LOST_CONTACT_2 if d2 <= 0.0 else CROSSED)
                return code, k + 1, t + sub * h
    return OK, min(k1, n), -1.0


# Status codes returned by reference_joints()
REF_OK = 0
REF_OUT_OF_REACH = 1
REF_SINGULAR = 2


@njit(cache=True, fastmath=FASTMATH)
def reference_joints(P, bx, elbow, pe, pv, pa, sing_tol, q, qd, qdd):
    """Joint references of both arms from their end-effector targets (MODEL §1).

    Closed-form IK, then ``qd = J^-1 v`` and ``qdd = J^-1 (a - Jdot qd)`` at every
    instant. Both end-effector targets are the object path plus a constant offset, so
    they share its velocity and acceleration.

    Parameters
    ----------
    P : ndarray, shape (8,)
        Arm parameters (:func:`dualarm.model.arm.arm_params`).
    bx : ndarray, shape (2,)
        Base x positions of arm 1 and arm 2 [m].
    elbow : float
        IK branch: -1 elbow up, +1 elbow down.
    pe : ndarray, shape (n, 6)
        End-effector targets [m] in the world frame, arm 1 then arm 2.
    pv, pa : ndarray, shape (n, 3)
        Their velocity [m/s] and acceleration [m/s^2].
    sing_tol : float
        Smallest ``|det J| / (l2 l3 (l2 + l3))`` allowed.
    q, qd, qdd : ndarray, shape (n, 6)
        Output joint references [rad, rad/s, rad/s^2].

    Returns
    -------
    status, index, arm : int
        REF_OK, or REF_OUT_OF_REACH / REF_SINGULAR with the first bad instant and the arm
        (0 or 1) where it happened.
    """
    l1 = P[0]
    l2 = P[1]
    l3 = P[2]
    scale = l2 * l3 * (l2 + l3)
    n = pe.shape[0]
    for arm in range(2):
        o = 3 * arm
        for k in range(n):
            x = pe[k, o] - bx[arm]
            y = pe[k, o + 1]
            h = pe[k, o + 2] - l1
            r = math.sqrt(x * x + y * y)
            rho2 = r * r + h * h
            D = (rho2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
            if D > 1.0 or D < -1.0:
                return REF_OUT_OF_REACH, k, arm
            # The angles by atan2; their sines and cosines from the same triangle, without
            # evaluating sin and cos again: cos q3 = D, and q2 = alpha - beta with
            # alpha = atan2(h, r), beta = atan2(l3 sin q3, l2 + l3 cos q3), both of length rho.
            c3 = D
            s3 = elbow * math.sqrt(1.0 - D * D)
            q1 = math.atan2(y, x)
            q3 = math.atan2(s3, c3)
            kb1 = l2 + l3 * c3
            kb2 = l3 * s3
            q2 = math.atan2(h, r) - math.atan2(kb2, kb1)
            c2 = (r * kb1 + h * kb2) / rho2  # kb1^2 + kb2^2 = rho2
            s2 = (h * kb1 - r * kb2) / rho2
            if r > 0.0:
                c1 = x / r
                s1 = y / r
            else:
                c1 = 1.0
                s1 = 0.0
            s23 = s2 * c3 + c2 * s3
            c23 = c2 * c3 - s2 * s3
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = _jac(P, s1, c1, s2, c2, s23, c23)
            c00 = j11 * j22 - j12 * j21
            c01 = j12 * j20 - j10 * j22
            c02 = j10 * j21 - j11 * j20
            det = j00 * c00 + j01 * c01 + j02 * c02
            if abs(det) / scale < sing_tol:
                return REF_SINGULAR, k, arm
            # inverse by the adjugate: inv[i][j] = cofactor[j][i] / det
            i00 = c00 / det
            i01 = (j02 * j21 - j01 * j22) / det
            i02 = (j01 * j12 - j02 * j11) / det
            i10 = c01 / det
            i11 = (j00 * j22 - j02 * j20) / det
            i12 = (j02 * j10 - j00 * j12) / det
            i20 = c02 / det
            i21 = (j01 * j20 - j00 * j21) / det
            i22 = (j00 * j11 - j01 * j10) / det
            vx = pv[k, 0]
            vy = pv[k, 1]
            vz = pv[k, 2]
            w1 = i00 * vx + i01 * vy + i02 * vz
            w2 = i10 * vx + i11 * vy + i12 * vz
            w3 = i20 * vx + i21 * vy + i22 * vz
            ax, ay, az = _jdot_qd(P, s1, c1, s2, c2, s23, c23, w1, w2, w3)
            ax = pa[k, 0] - ax
            ay = pa[k, 1] - ay
            az = pa[k, 2] - az
            q[k, o] = q1
            q[k, o + 1] = q2
            q[k, o + 2] = q3
            qd[k, o] = w1
            qd[k, o + 1] = w2
            qd[k, o + 2] = w3
            qdd[k, o] = i00 * ax + i01 * ay + i02 * az
            qdd[k, o + 1] = i10 * ax + i11 * ay + i12 * az
            qdd[k, o + 2] = i20 * ax + i21 * ay + i22 * az
    return REF_OK, 0, 0


def _flush_stale_caches() -> None:
    """Drop the on-disk numba cache of these kernels when ``model/arm.py`` changed.

    numba keys each cached function on its own file only. The kernels here inline the
    scalar arm functions of ``model/arm.py``, so an edit there would otherwise leave
    the cached kernels running the old physics. This uses numba's private ``_cache``
    attribute; if it is absent, nothing happens (a fresh clone has no stale cache).
    """
    import hashlib
    from pathlib import Path

    from dualarm.model import arm as _arm

    digest = hashlib.sha256(Path(_arm.__file__).read_bytes()).hexdigest()
    for f in (rhs, contacts, control, rk4_step, run, reference_joints):
        cache_dir = getattr(getattr(f, "_cache", None), "_cache_path", None)
        if not cache_dir:
            continue
        stamp = Path(cache_dir) / f"{f.__name__}.arm_sha256"
        try:
            if stamp.read_text() == digest:
                continue
        except OSError:
            pass
        f._cache.flush()
        try:
            stamp.write_text(digest)
        except OSError:
            pass


_flush_stale_caches()
