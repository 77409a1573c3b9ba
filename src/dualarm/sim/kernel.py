"""The compiled step loop: both arms, the object, the frictional contacts, the control law, RK4.

This is the only hot code in the package. Everything is scalar arithmetic on
preallocated arrays so numba compiles it to tight machine code; with
``NUMBA_DISABLE_JIT=1`` the same functions run as plain Python for debugging.

State vector x, shape (26,)::

    x[0:3]   q of arm 1 [rad]        x[3:6]   q of arm 2 [rad]
    x[6:9]   qd of arm 1 [rad/s]     x[9:12]  qd of arm 2 [rad/s]
    x[12:15] object position [m]     x[15:18] object velocity [m/s]
    x[18:20] stretch (y, z) of contact 1's tangential element [m]
    x[20:22] stretch (y, z) of contact 2's tangential element [m]
    x[22:24] slip accumulated at contact 1, 2 [m]
    x[24:26] energy dissipated by sliding at contact 1, 2 [J]

Contacts (MODEL §3): penetration ``d1 = (p_e1 - f1).x``, ``d2 = (f2 - p_e2).x`` with the
faces ``f1,2 = p_o -/+ (L/2) x``. Normal force ``max(0, k_e d + c_e dd)`` while d > 0.

Friction: each contact is a Kelvin-Voigt element (the tangential spring and damper k_t, c_t)
in series with a Coulomb slider, between the end-effector and an anchor on the object's face:
the elasto-plastic model of Dupont, Hayward, Armstrong and Altpeter ("Single state
elastoplastic friction models", IEEE TAC 47(5), 2002) with its damper on the element. Its
stretch z (in y, z) carries ``F_t = k_t z + c_t dz/dt``, limited by the Coulomb cone
``|F_t| <= mu F_n``. While the trial force ``k_t z + c_t v`` (v the relative tangential
velocity) is inside the cone the contact sticks: dz/dt = v. Outside it slides: F_t is on the
cone along the trial force, and the slider's velocity is ``s = (|F_trial| - mu F_n) / c_t``
along it too, so dz/dt = v - s; friction dissipates ``mu F_n |s|``. The right-hand side is
continuous at the cone, so RK4 integrates stick and slip alike; the slip and the dissipated
work are states, so a row's force, its sliding flag, its slip and its work are of one
instant. With F_n = 0 the element carries no force and relaxes. With a large mu it never
slides and is the firm grasp spring of MODEL §3.

Kernel parameter vectors (packed by :mod:`dualarm.sim.inputs`):

- ``P``, ``Ph``: plant and controller arm parameters (see :func:`dualarm.model.arm.arm_params`).
- ``W``: see the ``W_*`` indices: base x positions [m], object length [m], contact gains,
  plant joint friction [N m s/rad], mu [-], contact on/off, slip limit [m].
- the control law and its gains (a :mod:`dualarm.controllers` unit), and ``S``, the sensor.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dualarm import schema
from dualarm.model import arm as _arm_module
from dualarm.model.arm import FASTMATH, _cmul, _fk, _grav, _jac, _jdot_qd, _mass, _solve_m, _with_sum
from dualarm.model.cache import drop_if_stale
from dualarm.schema import (
    C_DELTA,
    C_E,
    C_EE,
    C_EEREF,
    C_F,
    C_FEXT,
    C_LIMITED,
    C_MARGIN,
    C_MASS,
    C_MU,
    C_OBJ,
    C_OBJREF,
    C_OBJV,
    C_PEL,
    C_Q,
    C_QD,
    C_QDDREF,
    C_QDM,
    C_QDREF,
    C_QM,
    C_QREF,
    C_S,
    C_SLIDING,
    C_SLIP,
    C_T,
    C_TAU,
    C_TAUA,
    C_WSLIP,
    M_DROPS,
    M_EE_MAX,
    M_EE_SQ,
    M_EFFORT,
    M_ENERGY,
    M_F_MAX,
    M_F_SQ,
    M_FA_MAX,
    M_FA_SQ,
    M_FN_MIN,
    M_IAE,
    M_ISE,
    M_ITAE,
    M_LIMITED,
    M_MARGIN_MIN,
    M_MAXE,
    M_MU_MAX,
    M_N_AFTER,
    M_OBJ_MAX,
    M_OBJ_SQ,
    M_P_MAX,
    M_RATE_MAX,
    M_SLIDING,
    M_SQ,
    M_TV,
    M_TV_A,
    N_ACC,
    N_COLS,
)  # fmt: skip


def _probe() -> None:
    """Locates this module's numba cache (:func:`dualarm.model.cache.drop_if_stale`)."""


# The compiled functions inline the arm's and read the schema's constants: recompile when either changes.
drop_if_stale(_probe, [_arm_module.__file__, schema.__file__])

# State
N_X = 26
X_Z = 18  # first stretch entry (contact 1: 18, 19; contact 2: 20, 21)
X_SLIP = 22  # 2: slip accumulated at contact 1, 2 [m]
X_WORK = 24  # 2: energy dissipated by sliding at contact 1, 2 [J]

# W indices
W_BX1, W_BX2, W_LEN, W_KE, W_CE, W_KT, W_CT, W_B1, W_B2, W_B3, W_MU, W_CONTACT, W_SLIP = range(13)
N_W = 13

# Sensor vector S indices
S_VEL = 0  # 0 = ideal velocity, 1 = filtered difference, 2 = difference
S_ALPHA = 1  # low-pass coefficient over the nominal sampling interval
S_QD = 2  # quantisation step [rad] (0: not quantised)
S_RTS = 3  # 1 / the nominal sampling interval [1/s]
S_NOM = 4  # nominal sampling interval [RK4 substeps]
S_FC = 5  # filter cut-off [Hz], for an interval other than the nominal one
N_S = 6
VEL_IDEAL, VEL_FILTERED, VEL_DIFFERENCE = 0, 1, 2

# Actuator vector AC indices (per joint: 6 values, arm 1's joints then arm 2's)
AC_ON = 0  # 1 if any stage acts
AC_DELAY = 1  # transport delay [control periods]
AC_TMAX = 2  # 6: torque limit [N m]
AC_RATE = 8  # 6: torque-rate limit [N m/s]
AC_STALL = 14  # 6: stall torque at the joint [N m]
AC_INL = 20  # 6: 1 / the no-load speed at the joint [s/rad] (0: no envelope)
AC_KI = 26  # 6: joint torque per winding ampere [N m/A]
AC_RES = 32  # 6: winding resistance [ohm]
AC_ENV = 38  # 1 if the torque-speed envelope acts
AC_POW = 39  # 1 if the motor constants give the electrical power
N_AC = 40

# Joint-friction vector F indices (per joint: 6 values, arm 1's joints then arm 2's)
F_ON = 0  # 1 if the plant has joint friction
F_TC = 1  # 6: Coulomb friction [N m]
F_TS = 7  # 6: breakaway torque [N m]
F_IVS = 13  # 6: 1 / the Stribeck velocity [s/rad]
F_B = 19  # 6: viscous friction [N m s/rad]
F_VE = 25  # 6: Karnopp's stick band [rad/s]
F_KNOWN = 31  # 1 if the controller's model includes it (a feed-forward at the reference rate)
N_FP = 32  # one block: the plant's friction, F[0:N_FP]
# The controller's model of the friction, laid out as the plant's block and read by the feed-forward:
# F[F_MODEL:F_MODEL + N_FP] (the nominal friction, which a drawn plant's departs from).
F_MODEL = N_FP
N_F = 2 * N_FP
# (qd / v_S)^2 beyond which exp(-(qd / v_S)^2) < 5e-18: the Stribeck term is then below half an ulp of any
# tau_C >= tau_S - tau_C times 1e-1 (the curve's own values), and is left out.
STRIBECK_TAIL = 40.0

# Force feed-forward codes (dualarm.controllers.FEEDFORWARD)
FF_MEASURED, FF_DESIRED, FF_NONE = 0, 1, 2

# The state the loop carries from one chunk to the next besides x, shape (N_AUX,):
A_FILT = 0  # 12: estimated joint rates (6), then the last measured angles (6)
A_NS = 12  # samples the sensor has taken
A_LAST = 13  # the RK4 substep (counted from t = 0) of the sensor's last sample
A_TC = 14  # 6: the actuator's torque after the rate limit and saturation, held over the period [N m]
A_TM = 20  # 6: the motor lag's output at the start of the period [N m]
A_ACC = 26  # N_ACC: the metrics' running sums over the rows written (accumulate_row)

N_AUX = A_ACC + N_ACC

# Per-arm block of what kin() gives the step loop at a control instant, shape (2 * KC,)
KC = 10
K_P = 0  # 3: end-effector position, world frame [m]
K_F = 3  # 3: force the arm applies to the object [N]
K_D = 6  # penetration [m]
K_FN = 7  # normal force [N]
K_FT2 = 8  # squared tangential force |F_t|^2 applied (on or inside the cone) [N^2]
K_SL = 9  # 1 if the contact slides (its force on the cone), else 0

# The sines and cosines of the six joint angles, shape (N_TG,): (sin q_j, cos q_j) at 2 j.
N_TG = 12

# Largest joint-angle increment [rad] (from a control instant to an RK4 stage) taken by
# angle addition in :func:`_rotate`; the series' truncation error is below 1e-17 there.
ROT_MAX = 0.02


# Status codes returned by run()
OK = 0
LOST_CONTACT_1 = 1
LOST_CONTACT_2 = 2
NONFINITE = 3
CROSSED = 4  # d1 + d2 >= L: the end-effectors have passed through the object
SLIPPED_1 = 5  # the accumulated slip of contact 1 passed the slip limit
SLIPPED_2 = 6


@njit(cache=True)
def accumulate_start(acc):
    """Reset the metrics' accumulator ``acc`` (N_ACC,) before a run's first row."""
    for i in range(N_ACC):
        acc[i] = 0.0
    acc[M_FN_MIN] = math.inf
    acc[M_MARGIN_MIN] = math.inf
    acc[M_P_MAX] = -math.inf


@njit(cache=True)
def accumulate_row(d, k, fd, k_after, acc):
    """Add row k of ``d`` (rows, N_COLS) to the metrics' accumulator ``acc`` (N_ACC,).

    Sums, maxima and trapezoidal integrals (over the interval from row k - 1) of the
    metrics of :mod:`dualarm.sim.metrics`; ``fd`` is the desired squeeze [N], and rows
    ``k >= k_after`` form the window after the disturbance. The step loop calls this as
    it writes each row, and :func:`dualarm.sim.metrics.compute` over stored rows: compiled
    apart, without fast-math (not inlined into the loop), both give the same sums, bit
    for bit.
    """
    t = d[k, C_T]
    for c in range(2):
        margin = d[k, C_MARGIN + c]
        if margin < acc[M_MARGIN_MIN]:
            acc[M_MARGIN_MIN] = margin
    if k > 0:
        h = t - d[k - 1, C_T]
        for c in range(2):  # the flag of a row: the contact slides at its instant (trapezoidal rule)
            acc[M_SLIDING + c] += 0.5 * h * (d[k - 1, C_SLIDING + c] + d[k, C_SLIDING + c])
        for j in range(6):
            e0 = d[k - 1, C_E + j]
            e1 = d[k, C_E + j]
            acc[M_ISE + j] += 0.5 * h * (e0 * e0 + e1 * e1)
            acc[M_IAE + j] += 0.5 * h * (abs(e0) + abs(e1))
            acc[M_ITAE + j] += 0.5 * h * (d[k - 1, C_T] * abs(e0) + t * abs(e1))
        p0 = 0.0
        p1 = 0.0
        for j in range(6):
            a0 = d[k - 1, C_TAU + j]
            a1 = d[k, C_TAU + j]
            p0 += a0 * a0
            p1 += a1 * a1
            acc[M_TV] += abs(a1 - a0)
        acc[M_EFFORT] += 0.5 * h * (p0 + p1)
        for j in range(6):
            step = abs(d[k, C_TAUA + j] - d[k - 1, C_TAUA + j])
            acc[M_TV_A] += step
            if step / h > acc[M_RATE_MAX]:
                acc[M_RATE_MAX] = step / h
        if d[k - 1, C_LIMITED] > 0.0:  # the flag of row k - 1: the period that follows it
            acc[M_LIMITED] += h
        acc[M_ENERGY] += 0.5 * h * (d[k - 1, C_PEL] + d[k, C_PEL])
    if d[k, C_PEL] > acc[M_P_MAX]:
        acc[M_P_MAX] = d[k, C_PEL]
    for j in range(6):
        e = d[k, C_E + j]
        acc[M_SQ + j] += e * e
        if abs(e) > acc[M_MAXE + j]:
            acc[M_MAXE + j] = abs(e)
    for arm in range(2):
        s = 0.0
        for c in range(3):
            diff = d[k, C_EE + 3 * arm + c] - d[k, C_EEREF + 3 * arm + c]
            s += diff * diff
        acc[M_EE_SQ + arm] += s
        if math.sqrt(s) > acc[M_EE_MAX + arm]:
            acc[M_EE_MAX + arm] = math.sqrt(s)
    s = 0.0
    for c in range(3):
        diff = d[k, C_OBJ + c] - d[k, C_OBJREF + c]
        s += diff * diff
    acc[M_OBJ_SQ] += s
    if math.sqrt(s) > acc[M_OBJ_MAX]:
        acc[M_OBJ_MAX] = math.sqrt(s)
    f1 = d[k, C_F]
    f2 = d[k, C_F + 3]
    after = k >= k_after
    if after:
        acc[M_N_AFTER] += 1.0
    for m in range(3):
        if m == 0:
            err = 0.5 * (f1 + f2) - fd
        elif m == 1:
            err = f1 - fd
        else:
            err = f2 - fd
        acc[M_F_SQ + m] += err * err
        if abs(err) > acc[M_F_MAX + m]:
            acc[M_F_MAX + m] = abs(err)
        if after:
            acc[M_FA_SQ + m] += err * err
            if abs(err) > acc[M_FA_MAX + m]:
                acc[M_FA_MAX + m] = abs(err)
    for c in range(2):
        mu = d[k, C_MU + c]
        if mu > acc[M_MU_MAX]:
            acc[M_MU_MAX] = mu
    if f1 < acc[M_FN_MIN]:
        acc[M_FN_MIN] = f1
    if f2 < acc[M_FN_MIN]:
        acc[M_FN_MIN] = f2
    if (f1 == 0.0 and d[k, C_DELTA] > 0.0) or (f2 == 0.0 and d[k, C_DELTA + 1] > 0.0):
        acc[M_DROPS] += 1.0


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _penetration(W, ex, ox, side):
    """Penetration d [m] of an end-effector at x = ex into its face of the object at ox (``side`` -1: arm 1)."""
    half = 0.5 * W[W_LEN]
    return ex - (ox - half) if side < 0 else (ox + half) - ex


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _contact(W, mu, ex, evx, evy, evz, ox, ovx, ovy, ovz, zy, zz, side):
    """The contact of one end-effector: its force on the object, d, F_n, |F_t|^2 and the slip velocity.

    ``side`` is -1 for arm 1 (presses face 1 from -x) and +1 for arm 2; (zy, zz) is the
    tangential element's stretch. The element (the module docstring) carries
    ``F = k_t z + c_t dz/dt``: sticking, dz/dt is the relative velocity v and F its trial value
    ``k_t z + c_t v``; a trial force outside the cone mu F_n slides, F on the cone along it and
    the slip velocity ``s = (|F_trial| - mu F_n) / c_t`` along it too, so that dz/dt = v - s.
    Returns (Fx, Fy, Fz, d, F_n, |F_t|^2, s_y, s_z); s = 0 while sticking or apart.
    """
    d = _penetration(W, ex, ox, side)
    if d <= 0.0:
        return 0.0, 0.0, 0.0, d, 0.0, 0.0, 0.0, 0.0
    fn = W[W_KE] * d + W[W_CE] * side * (ovx - evx)  # d's rate
    if fn < 0.0:
        fn = 0.0
    fy = W[W_KT] * zy + W[W_CT] * (evy - ovy)
    fz = W[W_KT] * zz + W[W_CT] * (evz - ovz)
    ft2 = fy * fy + fz * fz
    cap = mu * fn
    sy = sz = 0.0
    if ft2 > cap * cap:  # outside the cone: the force is on the cone, and the contact slides
        ft = math.sqrt(ft2)
        scale = cap / ft
        slide = (1.0 - scale) / W[W_CT]  # |s| / |F_trial|
        sy = fy * slide
        sz = fz * slide
        fy *= scale
        fz *= scale
        ft2 = cap * cap  # sqrt(fl(cap^2)) == cap exactly (IEEE round to nearest)
    return -side * fn, fy, fz, d, fn, ft2, sy, sz


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _kin(P, W, x, kc, tg):
    """End-effector positions and contact forces of both arms at state x into ``kc`` (2 KC,).

    What the step loop records and checks at a control instant; the same arithmetic as
    :func:`_deriv`. The sines and cosines of the
    joint angles, evaluated here, go into ``tg`` (see :func:`_trig_all`) for the RK4 step
    that starts from x.
    """
    mu = W[W_MU]
    _trig_all(x, tg)
    for arm in range(2):
        i = 3 * arm
        o = KC * arm
        w1 = x[6 + i]
        w2 = x[7 + i]
        w3 = x[8 + i]
        s1, c1, s2, c2, s3, c3, s23, c23 = _arm_trig(tg, i)
        px, py, pz = _fk(P, s1, c1, s2, c2, s23, c23)
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = _jac(P, s1, c1, s2, c2, s23, c23)
        px += W[W_BX1 + arm]
        side = -1.0 if arm == 0 else 1.0
        sy = sz = 0.0
        if W[W_CONTACT] != 0.0:
            fx, fy, fz, d, fn, ft2, sy, sz = _contact(W, mu, px, j00 * w1 + j01 * w2 + j02 * w3,
                                                 j10 * w1 + j11 * w2 + j12 * w3, j20 * w1 + j21 * w2 + j22 * w3,
                                                 x[12], x[15], x[16], x[17], x[X_Z + 2 * arm], x[X_Z + 2 * arm + 1],
                                                 side)  # fmt: skip
        else:
            fx = fy = fz = fn = ft2 = 0.0
            d = _penetration(W, px, x[12], side)
        kc[o + K_P] = px
        kc[o + K_P + 1] = py
        kc[o + K_P + 2] = pz
        kc[o + K_F] = fx
        kc[o + K_F + 1] = fy
        kc[o + K_F + 2] = fz
        kc[o + K_D] = d
        kc[o + K_FN] = fn
        kc[o + K_FT2] = ft2
        kc[o + K_SL] = 1.0 if (sy != 0.0 or sz != 0.0) else 0.0


@njit(cache=True, fastmath=FASTMATH)
def kin(P, W, x, kc):
    """End-effector positions and contact forces of both arms at state x into ``kc`` (2 KC,).

    The step loop's record of a control instant (see the ``K_*`` indices), for tests and checks.
    """
    _kin(P, W, x, kc, np.empty(N_TG))


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _trig_all(x, tg):
    """Sines and cosines of the joint angles x[0:6] into ``tg`` (N_TG,)."""
    for j in range(6):
        tg[2 * j] = math.sin(x[j])
        tg[2 * j + 1] = math.cos(x[j])


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _arm_trig(tg, i):
    """(s1, c1, s2, c2, s3, c3, s23, c23) of the arm whose joints start at ``i``, from ``tg``."""
    return _with_sum(tg[2 * i], tg[2 * i + 1], tg[2 * i + 2], tg[2 * i + 3], tg[2 * i + 4], tg[2 * i + 5])


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _rotate(x0, tg0, x, tg):
    """Sines and cosines of the joint angles x[0:6] from those at x0 (``tg0``), into ``tg``.

    Angle addition, ``sin(q0 + d) = s0 + (s0 (cos d - 1) + c0 sin d)`` and likewise for
    the cosine, with ``d = q - q0`` (exact in floating point) and the Taylor series of
    ``sin d`` to d^7 and of ``cos d - 1`` to d^6: their truncation errors are below
    d^9/9! and d^8/8!, under 1e-17 for |d| <= ROT_MAX, so the result is as accurate as
    ``math.sin`` and ``math.cos`` (to rounding) at a tenth of their cost. A larger
    increment (a diverging run) is evaluated directly.
    """
    for j in range(6):
        d = x[j] - x0[j]
        if abs(d) > ROT_MAX:
            tg[2 * j] = math.sin(x[j])
            tg[2 * j + 1] = math.cos(x[j])
        else:
            d2 = d * d
            sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)))
            cm = -0.5 * d2 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0))
            s = tg0[2 * j]
            c = tg0[2 * j + 1]
            tg[2 * j] = s + (s * cm + c * sd)
            tg[2 * j + 1] = c + (c * cm - s * sd)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _slide(F, jj, v):
    """Sliding friction [N m] of joint ``jj`` (0 .. 5) at rate v (Stribeck's curve; 0 at v = 0)."""
    if v == 0.0:
        return 0.0
    r = v * F[F_IVS + jj]
    level = F[F_TC + jj]
    if r * r < STRIBECK_TAIL:  # beyond, the Stribeck term is below the rounding of tau_C
        level += (F[F_TS + jj] - F[F_TC + jj]) * math.exp(-r * r)
    return (level if v > 0.0 else -level) + F[F_B + jj] * v


@njit(cache=True, fastmath=FASTMATH)
def sliding_friction(F, jj, v):
    """:func:`_slide` from Python (for tests and checks): the friction torque [N m] at rate v [rad/s]."""
    return _slide(F, jj, v)


@njit(cache=True, fastmath=FASTMATH)
def _stick_reset(P, x, tg, mask):
    """Bring the sticking joints (``mask``: bit j, joint j) that still turn inside the band to rest, in x.

    The plastic impulse that stops them, on their own arm: joint 1 is decoupled from joints 2
    and 3 in M; stopping one of those two alone changes the other's rate by ``M23/M33`` (or
    ``M23/M22``) times its own, so that the arm's momentum in the unstopped joint is kept.
    Returns whether a rate changed.
    """
    changed = False
    for i in (0, 3):
        if (mask >> i) & 1 and x[6 + i] != 0.0:
            x[6 + i] = 0.0
            changed = True
        s2 = (mask >> (i + 1)) & 1 and x[7 + i] != 0.0
        s3 = (mask >> (i + 2)) & 1 and x[8 + i] != 0.0
        if not (s2 or s3):
            continue
        changed = True
        w2 = x[7 + i]
        w3 = x[8 + i]
        if (mask >> (i + 1)) & 1 and (mask >> (i + 2)) & 1:
            x[7 + i] = 0.0
            x[8 + i] = 0.0
            continue
        c2 = tg[2 * i + 3]
        c3 = tg[2 * i + 5]
        _, m22, m23, m33 = _mass(P, c2, c3, c2 * c3 - tg[2 * i + 2] * tg[2 * i + 4])
        if s2:
            x[7 + i] = 0.0
            x[8 + i] = w3 + w2 * m23 / m33
        else:
            x[7 + i] = w2 + w3 * m23 / m22
            x[8 + i] = 0.0
    return changed


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _friction_solve(F, i, m11, m22, m23, m33, b1, b2, b3, w1, w2, w3):
    """Joint accelerations of one arm whose joints inside Karnopp's band stick or break away.

    ``i`` is the arm's first joint (0 or 3). ``b`` holds every torque on the joints, the sliding
    friction of the joints outside the band included (:func:`_friction_torque`), but not the
    friction of those inside. A joint inside
    sticks (a = 0, its friction whatever holds it) while the friction that takes is within its
    breakaway torque, solved with the arm's other joints. The joint that would need the most
    (relative to its breakaway torque) breaks away first, its friction then the breakaway
    torque against the torque that was needed; the others are solved again. Returns the
    accelerations and the joints that stick, as bits (bit j: joint j of the arm).
    """
    stuck1 = abs(w1) <= F[F_VE + i]
    stuck2 = abs(w2) <= F[F_VE + i + 1]
    stuck3 = abs(w3) <= F[F_VE + i + 2]
    # joint 1: decoupled from joints 2 and 3
    if stuck1:
        ts = F[F_TS + i]
        if abs(b1) <= ts:
            a1 = 0.0
        else:
            a1 = (b1 - (ts if b1 > 0.0 else -ts)) / m11
            stuck1 = False
    else:
        a1 = b1 / m11
    # joints 2 and 3: the friction a stuck joint needs, until every stuck joint can hold
    ts2 = F[F_TS + i + 1]
    ts3 = F[F_TS + i + 2]
    for _ in range(2):
        if not (stuck2 or stuck3):
            break
        if stuck2 and stuck3:
            f2 = b2
            f3 = b3
        elif stuck2:
            f2 = b2 - m23 * (b3 / m33)
            f3 = 0.0
        else:
            f2 = 0.0
            f3 = b3 - m23 * (b2 / m22)
        over2 = abs(f2) / ts2 if stuck2 else 0.0
        over3 = abs(f3) / ts3 if stuck3 else 0.0
        if over2 <= 1.0 and over3 <= 1.0:
            break
        if over2 >= over3:
            b2 -= ts2 if f2 > 0.0 else -ts2
            stuck2 = False
        else:
            b3 -= ts3 if f3 > 0.0 else -ts3
            stuck3 = False
    mask = (1 if stuck1 else 0) | (2 if stuck2 else 0) | (4 if stuck3 else 0)
    if stuck2 and stuck3:
        return a1, 0.0, 0.0, mask
    if stuck2:
        return a1, 0.0, b3 / m33, mask
    if stuck3:
        return a1, b2 / m22, 0.0, mask
    _, a2, a3 = _solve_m(m11, m22, m23, m33, 0.0, b2, b3)
    return a1, a2, a3, mask


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _deriv(P, W, x, tg, tau, m_obj, fext, dx):
    """Time derivative of the state into ``dx``, without joint friction; returns the penetrations (d1, d2) [m] at x.

    ``tg`` holds the sines and cosines of x's joint angles (:func:`_trig_all`). Joint friction
    corrects the accelerations afterwards (:func:`_friction_fix`).
    """
    g = P[7]
    ox = x[12]
    ovx = x[15]
    ovy = x[16]
    ovz = x[17]
    mu = W[W_MU]
    contact = W[W_CONTACT] != 0.0
    d1 = 0.0
    d2 = 0.0
    fox = fext[0]
    foy = fext[1]
    foz = fext[2] - m_obj * g
    for arm in range(2):
        i = 3 * arm
        w1 = x[6 + i]
        w2 = x[7 + i]
        w3 = x[8 + i]
        s1, c1, s2, c2, s3, c3, s23, c23 = _arm_trig(tg, i)
        px, py, pz = _fk(P, s1, c1, s2, c2, s23, c23)
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = _jac(P, s1, c1, s2, c2, s23, c23)
        vx = j00 * w1 + j01 * w2 + j02 * w3
        vy = j10 * w1 + j11 * w2 + j12 * w3
        vz = j20 * w1 + j21 * w2 + j22 * w3
        side = -1.0 if arm == 0 else 1.0
        ex = px + W[W_BX1 + arm]
        sy = sz = fn = 0.0
        if contact:
            fx, fy, fz, d, fn, _, sy, sz = _contact(W, mu, ex, vx, vy, vz, ox, ovx, ovy, ovz, x[X_Z + 2 * arm],
                                                 x[X_Z + 2 * arm + 1], side)  # fmt: skip
        else:
            d = _penetration(W, ex, ox, side)
            fx = fy = fz = 0.0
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
        # tau - C qd - G - B qd - J^T F (the object pushes back on the arm with -F)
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
        # the element stretches with the relative tangential velocity less the slip; friction
        # dissipates mu F_n times the slip's speed
        dx[X_Z + 2 * arm] = vy - ovy - sy
        dx[X_Z + 2 * arm + 1] = vz - ovz - sz
        slip = math.sqrt(sy * sy + sz * sz)
        dx[X_SLIP + arm] = slip
        dx[X_WORK + arm] = mu * fn * slip
    dx[12] = ovx
    dx[13] = ovy
    dx[14] = ovz
    dx[15] = fox / m_obj
    dx[16] = foy / m_obj
    dx[17] = foz / m_obj
    return d1, d2


@njit(cache=True, fastmath=FASTMATH)
def rhs_friction(P, W, F, x, tau, m_obj, fext, dx):
    """Time derivative of the state (the plant, MODEL §2-3, §11).

    Parameters
    ----------
    P : ndarray, shape (8,)
        Plant arm parameters.
    W : ndarray, shape (13,)
        Bases, object and contact parameters, plant friction, mu, contact flag, slip limit.
    F : ndarray, shape (N_F,)
        The joint friction (the ``F_*`` indices; ``F[F_ON] = 0``: none).
    x : ndarray, shape (22,)
        State.
    tau : ndarray, shape (6,)
        Joint torques [N m] of arm 1 then arm 2 (held over the control period).
    m_obj : float
        Object mass [kg].
    fext : ndarray, shape (3,)
        External force on the object [N].
    dx : ndarray, shape (22,)
        Output: dx/dt.

    Returns
    -------
    d1, d2 : float
        Penetration of contacts 1 and 2 at x [m].
    """
    tg = np.empty(N_TG)
    _trig_all(x, tg)
    level = np.empty(6)
    if F[F_ON] != 0.0:
        _friction_level(F, x, level)
    d1, d2, _ = _stage(P, W, F, x, tg, tau, m_obj, fext, dx, np.zeros(N_AUX), False, np.zeros(1), np.zeros((1, 6)), 0,
                       np.zeros(1), np.empty(6), level)  # fmt: skip
    return d1, d2


@njit(cache=True, fastmath=FASTMATH)
def rhs(P, W, x, tau, m_obj, fext, dx):
    """:func:`rhs_friction` without joint friction: the time derivative of the state into ``dx``."""
    return rhs_friction(P, W, np.zeros(N_F), x, tau, m_obj, fext, dx)


@njit(cache=True, fastmath=FASTMATH)
def contacts(P, W, x, out):
    """Contact forces and end-effector positions at state x.

    ``out`` (shape (16,)) receives, for contact i = 0, 1 at ``5 i``: the force
    (Fx, Fy, Fz) [N] that arm i applies to the object, the penetration d [m] and the
    normal force Fn [N]; then both end-effector positions [m] in ``out[10:16]``.
    """
    kc = np.empty(2 * KC)
    _kin(P, W, x, kc, np.empty(N_TG))
    for arm in range(2):
        o = KC * arm
        for c in range(3):
            out[5 * arm + c] = kc[o + K_F + c]
            out[10 + 3 * arm + c] = kc[o + K_P + c]
        out[5 * arm + 3] = kc[o + K_D]
        out[5 * arm + 4] = kc[o + K_FN]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _applied(AC, Dm, m, tauc, tm, x, out):
    """The actuator's output torque [N m] at ``m`` half substeps into the period, into ``out`` (6,).

    The motor lag's exact solution with its input ``tauc`` held, from ``tm`` at the period's
    start (``Dm[m]`` its decay, 0 without a lag), then the torque-speed envelope at the rates
    of x. Returns the joints the envelope limits, as bits (bit j: joint j).
    """
    env = AC[AC_ENV] != 0.0
    limited = 0
    for j in range(6):
        t = tauc[j] + (tm[j] - tauc[j]) * Dm[m, j]
        if env:
            cap = AC[AC_STALL + j] * (1.0 - abs(x[6 + j]) * AC[AC_INL + j])
            if cap < 0.0:
                cap = 0.0
            if t > cap:
                t = cap
                limited |= 1 << j
            elif t < -cap:
                t = -cap
                limited |= 1 << j
        out[j] = t
    return limited


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _stage_torque(AC, Dm, m, aux, x, taud, tau):
    """The torque on the joints at an RK4 stage: the actuator's output plus the disturbance, into ``tau``.

    The same as :func:`_applied` (without its record of the limited joints), plus ``taud``.
    """
    env = AC[AC_ENV] != 0.0
    for j in range(6):
        c = aux[A_TC + j]
        t = c + (aux[A_TM + j] - c) * Dm[m, j]
        if env:
            cap = max(AC[AC_STALL + j] * (1.0 - abs(x[6 + j]) * AC[AC_INL + j]), 0.0)
            t = min(max(t, -cap), cap)
        tau[j] = t + taud[j]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _friction_level(F, x, level):
    """Stribeck's level ``tau_C + (tau_S - tau_C) exp(-(qd / v_S)^2)`` [N m] at x's joint rates, into ``level`` (6,)."""
    for j in range(6):
        r = x[6 + j] * F[F_IVS + j]
        lv = F[F_TC + j]
        if r * r < STRIBECK_TAIL:  # beyond, the Stribeck term is below the rounding of tau_C
            lv += (F[F_TS + j] - F[F_TC + j]) * math.exp(-r * r)
        level[j] = lv


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _friction_torque(F, x, tau, level, out):
    """``tau`` less the sliding friction of every joint outside Karnopp's band at x's rates, into ``out``.

    The friction is ``level`` (:func:`_friction_level`) against the rate, plus the viscous ``b qd``.
    Returns whether a joint is inside the band (its stick or breakaway is then solved after the
    plant's derivative, :func:`_friction_fix`).
    """
    inside = False
    for j in range(6):
        v = x[6 + j]
        band = abs(v) <= F[F_VE + j]
        inside = inside or band
        out[j] = tau[j] - (0.0 if band else math.copysign(level[j], v) + F[F_B + j] * v)  # a select, no branch
    return inside


@njit(cache=True, fastmath=FASTMATH)
def _friction_fix(P, F, tg, x, dx):
    """The joint accelerations in ``dx`` (from :func:`_deriv`) with the band's joints solved (:func:`_friction_solve`).

    Every torque on the joints is ``M a`` of the accelerations ``dx`` holds, M at the angles
    whose sines and cosines are ``tg``: recomputed here, so that the derivative without
    friction is the same arithmetic whether or not friction follows. Returns the joints that
    stick, as bits (bit j: joint j, arm 1's then arm 2's).
    """
    mask = 0
    for arm in range(2):
        i = 3 * arm
        c2 = tg[2 * i + 3]
        c3 = tg[2 * i + 5]
        m11, m22, m23, m33 = _mass(P, c2, c3, c2 * c3 - tg[2 * i + 2] * tg[2 * i + 4])
        a1 = dx[6 + i]
        a2 = dx[7 + i]
        a3 = dx[8 + i]
        a1, a2, a3, stuck = _friction_solve(F, i, m11, m22, m23, m33, m11 * a1, m22 * a2 + m23 * a3,
                                            m23 * a2 + m33 * a3, x[6 + i], x[7 + i], x[8 + i])  # fmt: skip
        dx[6 + i] = a1
        dx[7 + i] = a2
        dx[8 + i] = a3
        mask |= stuck << i
    return mask


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _stage(P, W, F, xs, tgs, tau, m_obj, fext, dx, aux, act, AC, Dm, m, taud, tf, level):
    """One RK4 stage's derivative at ``xs``: the torque, the joint friction, the plant.

    With ``act`` the torque is the actuator's at ``m`` half substeps into the period
    (:func:`_stage_torque`, written into ``tau``), otherwise ``tau`` as given. Joint friction
    (``F``) takes the sliding friction off the torque (into the scratch ``tf``; Stribeck's level
    as ``level`` holds it, the sign and the viscous part at ``xs``) and, where a
    joint is inside the stick band, solves it after the plant's derivative: the plant without
    friction is the same arithmetic whether or not friction exists. Returns the penetrations
    (d1, d2) [m] at ``xs`` and the joints that stick, as bits.
    """
    if act:
        _stage_torque(AC, Dm, m, aux, xs, taud, tau)
    torque = tau
    inside = False
    if F[F_ON] != 0.0:
        inside = _friction_torque(F, xs, tau, level, tf)
        torque = tf
    d1, d2 = _deriv(P, W, xs, tgs, torque, m_obj, fext, dx)
    stuck = 0
    if inside:
        stuck = _friction_fix(P, F, tgs, xs, dx)
    return d1, d2, stuck


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _rk4(P, W, F, x, tg0, tau, m_obj, fext, h, aux, k1, k2, k3, k4, xt, tg, act, AC, Dm, m0, taud, tf, level):
    """:func:`rk4_step_friction` with the sines and cosines of x's angles given (``tg0``); the rest is scratch.

    The stages' sines and cosines come from ``tg0`` by angle addition (:func:`_rotate`); each
    stage's torque and friction are :func:`_stage`'s, the first stage ``m0`` half substeps into
    the control period. With joint friction, Stribeck's level is evaluated at the substep's start
    and held through its stages (the friction's sign and viscous part follow each stage: at a
    constant rate it is the curve itself); a joint that sticks at the substep's start comes to rest
    there (:func:`_stick_reset`), and the first stage is taken again from that state.
    """
    n = x.shape[0]
    if F[F_ON] != 0.0:
        _friction_level(F, x, level)
    d1 = d2 = 0.0
    for _ in range(2):  # a joint that sticks comes to rest (in x): then the first stage again, from there
        d1, d2, stuck = _stage(P, W, F, x, tg0, tau, m_obj, fext, k1, aux, act, AC, Dm, m0, taud, tf, level)
        if not (stuck and _stick_reset(P, x, tg0, stuck)):
            break
    for j in range(n):
        xt[j] = x[j] + 0.5 * h * k1[j]
    _rotate(x, tg0, xt, tg)
    _stage(P, W, F, xt, tg, tau, m_obj, fext, k2, aux, act, AC, Dm, m0 + 1, taud, tf, level)
    for j in range(n):
        xt[j] = x[j] + 0.5 * h * k2[j]
    _rotate(x, tg0, xt, tg)
    _stage(P, W, F, xt, tg, tau, m_obj, fext, k3, aux, act, AC, Dm, m0 + 1, taud, tf, level)
    for j in range(n):
        xt[j] = x[j] + h * k3[j]
    _rotate(x, tg0, xt, tg)
    _stage(P, W, F, xt, tg, tau, m_obj, fext, k4, aux, act, AC, Dm, m0 + 2, taud, tf, level)
    for j in range(n):
        x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return d1, d2


@njit(cache=True, fastmath=FASTMATH)
def rk4_step_friction(P, W, F, x, tau, m_obj, fext, h, aux, k1, k2, k3, k4, xt):
    """Advance x in place by one RK4 step of length h [s] with held torque, joint friction ``F``.

    A joint that sticks at the step's start comes to rest first (:func:`_stick_reset`).
    Returns the penetrations (d1, d2) [m] at the step's start; ``aux`` is the loop's carried
    state (read by the actuator's stages only, which this step leaves off). The step loop takes this step
    (:func:`_rk4`), with the sines and cosines at a later substep's start carried from the
    control instant by angle addition (:func:`_rotate`).
    """
    tg0 = np.empty(N_TG)
    _trig_all(x, tg0)
    no = np.zeros(1)
    return _rk4(P, W, F, x, tg0, tau, m_obj, fext, h, aux, k1, k2, k3, k4, xt, np.empty(N_TG), False, no,
                np.zeros((1, 6)), 0, no, np.empty(6), np.empty(6))  # fmt: skip


@njit(cache=True, fastmath=FASTMATH)
def rk4_step(P, W, x, tau, m_obj, fext, h, aux, k1, k2, k3, k4, xt):
    """:func:`rk4_step_friction` without joint friction."""
    return rk4_step_friction(P, W, np.zeros(N_F), x, tau, m_obj, fext, h, aux, k1, k2, k3, k4, xt)


@njit(cache=True, fastmath=FASTMATH)
def actuator_response(AC, Dm, nsub, dt, u, qd, out):
    """The actuator chain alone, driven by commands ``u`` (n, 6) at joint rates ``qd`` (n, 6): for tests.

    The step loop's stages (:func:`_actuate`, :func:`_applied`), period by period; ``out``
    (n, 2 nsub + 1, 6) receives the applied torque [N m] at every half substep of each period
    (the RK4 stages' times), the rate held over the period.
    """
    aux = np.zeros(N_AUX)
    rows = np.empty((u.shape[0], N_COLS))
    x = np.zeros(N_X)
    for k in range(u.shape[0]):
        for j in range(6):
            rows[k, C_TAU + j] = u[k, j]
            x[6 + j] = qd[k, j]
        _actuate(AC, rows, k, dt, aux)
        for m in range(2 * nsub + 1):
            _applied(AC, Dm, m, aux[A_TC : A_TC + 6], aux[A_TM : A_TM + 6], x, out[k, m])
        _lag_end(Dm, nsub, aux)


@njit(cache=True, fastmath=FASTMATH)
def sensor_response(S, q, qd, noise, out_q, out_qd):
    """The sensor alone, sampling joint angles ``q`` and rates ``qd`` (n, 6) at its nominal interval: for tests.

    Row k is the state at the k-th sample; ``out_q``, ``out_qd`` (n, 6) receive what the
    sensor reports (:func:`_sample`, the step loop's function).
    """
    aux = np.zeros(N_AUX)
    x = np.zeros(N_X)
    nom = S[S_NOM]
    h = 1.0 / (S[S_RTS] * nom)
    for k in range(q.shape[0]):
        for j in range(6):
            x[j] = q[k, j]
            x[6 + j] = qd[k, j]
        _sample(S, x, noise, aux, k * nom, h)
        for j in range(6):
            out_q[k, j] = aux[A_FILT + 6 + j]
            out_qd[k, j] = aux[A_FILT + j]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _actuate(AC, out, k, dt, aux):
    """The period's discrete stages: delay, rate limit, saturation (MODEL §11); returns the joints they limit.

    The delayed command is the law's output of row ``k - d`` of ``out`` (row 0 before d outputs
    exist); the result, held over period k, goes to ``aux[A_TC:]``. At k = 0 the chain starts in
    steady state: no rate limit on the first command, and the motor lag at it. Returns the
    joints the rate limit or the saturation limits, as bits (bit j: joint j).
    """
    d = int(AC[AC_DELAY])
    kd = k - d if k >= d else 0
    limited = 0
    for j in range(6):
        u = out[kd, C_TAU + j]
        prev = aux[A_TC + j] if k > 0 else u
        step = u - prev
        r = AC[AC_RATE + j] * dt
        if step > r:
            step = r
            limited |= 1 << j
        elif step < -r:
            step = -r
            limited |= 1 << j
        c = prev + step
        cap = AC[AC_TMAX + j]
        if c > cap:
            c = cap
            limited |= 1 << j
        elif c < -cap:
            c = -cap
            limited |= 1 << j
        aux[A_TC + j] = c
        if k == 0:
            aux[A_TM + j] = c
    return limited


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _lag_end(Dm, nsub, aux):
    """The motor lag's output at the end of the period (its exact solution), for the next period's start."""
    m = 2 * nsub
    for j in range(6):
        c = aux[A_TC + j]
        aux[A_TM + j] = c + (aux[A_TM + j] - c) * Dm[m, j]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _sample(S, x, noise, aux, sub_index, h):
    """The sensor takes a sample of state x at RK4 substep ``sub_index`` (counted from t = 0), into ``aux``.

    The angle: the true one plus its noise row (one row per sample, in order), quantised
    to ``S[S_QD]``; the rate: the true one, the backward difference of the samples or that
    difference low-pass filtered (MODEL §11). Both are held in ``aux`` until the next sample.
    """
    count = int(aux[A_NS])
    row = count if count < noise.shape[0] else noise.shape[0] - 1
    q_d = S[S_QD]
    vel = S[S_VEL]
    first = count == 0
    gap = sub_index - aux[A_LAST]
    rate = S[S_RTS]
    alpha = S[S_ALPHA]
    if gap != S[S_NOM] and not first:  # an interval off the nominal one (the first after t = 0, or rounded)
        span = gap * h
        rate = 1.0 / span
        alpha = 1.0 - math.exp(-2.0 * math.pi * S[S_FC] * span)
    for j in range(6):
        qm = x[j] + noise[row, j]
        if q_d > 0.0:
            qm = q_d * math.floor(qm / q_d + 0.5)
        if vel == VEL_IDEAL:
            aux[A_FILT + j] = x[6 + j]
        elif vel == VEL_FILTERED and not first:  # the difference times the reciprocal interval, then the filter
            aux[A_FILT + j] += alpha * ((qm - aux[A_FILT + 6 + j]) * rate - aux[A_FILT + j])
        elif not first:
            aux[A_FILT + j] = (qm - aux[A_FILT + 6 + j]) * rate
        aux[A_FILT + 6 + j] = qm
    aux[A_NS] = count + 1.0
    aux[A_LAST] = sub_index


@njit(cache=True, fastmath=FASTMATH)
def run(params, law, inputs, x, aux, cstate, k0, k1, dt, nsub, ff, fdes_sq, k_after, out):
    """Simulate control steps k0 .. k1-1; write one row per step into ``out``.

    The run can be split into chunks (for live streaming): ``x``, ``aux`` and ``cstate``
    carry the state from one call to the next, so calling ``run`` on [0, a) then [a, n)
    gives bit-identical rows to one call on [0, n).

    Parameters
    ----------
    params : tuple of ndarray
        ``(P, Ph, W, S, AC, Dm, F, G)``: plant and controller arm parameters (8,) each
        (:func:`dualarm.model.arm.arm_params`); bases, object, contacts, plant viscous friction,
        mu, contact flag and slip limit (N_W,); the sensor (N_S,); the actuator (N_AC,) and its
        motor lag's decay at every half substep of a period, shape (2 nsub + 1, 6) (zeros
        without a lag); the joint friction (N_F,: the plant's block, then the controller's model's,
        ``F_MODEL``); the law's gains.
    law : cfunc
        The control law (:data:`dualarm.controllers.law.LAW_SIG`).
    inputs : tuple of ndarray
        Per control instant (n rows each): ``(qref, qdref, qddref, eeref, objref, fdes,
        noise, m_obj, fext, tau_d, samp)``: reference joint angles [rad], rates, accelerations
        (n, 6); end-effector commands [m] (n, 6) and the object path [m] (n, 3), copied into
        the rows; the desired force of each arm on the object [N] (n, 6), used with
        ``ff = FF_DESIRED``; angle noise [rad] (n, 6), one row per sensor sample; the object's
        mass [kg] (n,), the external force on it [N] (n, 3) and the joint torque disturbance
        [N m] (n, 6), each held over its control period (:mod:`dualarm.disturbances`); the RK4
        substep of period k at which the sensor samples (n,) int (-1: none; the sensor also
        reads at t = 0).
    x : ndarray, shape (22,)
        State at step k0; advanced in place to step k1.
    aux : ndarray, shape (N_AUX,)
        Sensor, slip and dissipation, actuator, and the metrics' accumulator of the rows
        written (see the ``A_*`` indices and :func:`accumulate_row`); zeros at k0 = 0.
    cstate : ndarray
        The law's own state (zeros at k0 = 0); updated in place.
    k0, k1 : int
        First step and one past the last step of this chunk.
    dt : float
        Control period [s].
    nsub : int
        RK4 substeps per control period.
    ff : int
        Force feed-forward: FF_MEASURED, FF_DESIRED or FF_NONE.
    fdes_sq : float
        The desired squeeze [N], for the metrics (:func:`accumulate_row`).
    k_after : int
        First row of the window after the disturbance (n when there is none), for the metrics.
    out : ndarray, shape (n, N_COLS)
        The run's rows from its start, columns as :data:`dualarm.schema.COLUMNS` (rows before
        k0 are read: the actuator's delay takes the law's earlier outputs from them).

    Returns
    -------
    status : int
        OK, LOST_CONTACT_1, LOST_CONTACT_2, NONFINITE, CROSSED, SLIPPED_1 or SLIPPED_2.
    rows : int
        Rows written so far in total (k1 unless the run failed).
    t_fail : float
        Time [s] of the failure (the RK4 substep where it was detected), or -1.
    """
    P, Ph, W, S, AC, Dm, F, G = params
    qref, qdref, qddref, eeref, objref, fdes, noise, m_obj, fext, tau_d, samp = inputs
    n = qref.shape[0]
    nx = x.shape[0]
    k1s = np.empty(nx)
    k2s = np.empty(nx)
    k3s = np.empty(nx)
    k4s = np.empty(nx)
    xt = np.empty(nx)
    kc = np.empty(2 * KC)
    tgs = np.empty(N_TG)  # sines and cosines of the joint angles at the control instant
    tg0 = np.empty(N_TG)  # ... at a later substep's start
    tg = np.empty(N_TG)
    xs = np.empty(6)
    tau = np.zeros(6)
    tau_in = np.empty(6)  # the torque the joints get: the actuator's plus the disturbance's
    tau_a = np.empty(6)  # the actuator's output at the control instant
    tf = np.empty(6)  # the torque less the joints' sliding friction
    level = np.empty(6)  # Stribeck's level at a substep's start
    sv = np.zeros(6)
    qm = np.empty(6)
    qdm = np.empty(6)
    fhat = np.zeros(6)
    fe = np.empty(3)
    h = dt / nsub
    acc = aux[A_ACC : A_ACC + N_ACC]
    contact = W[W_CONTACT] != 0.0
    act = AC[AC_ON] != 0.0
    power = AC[AC_POW] != 0.0
    known = F[F_ON] != 0.0 and F[F_KNOWN] != 0.0
    for k in range(k0, k1):
        t = k * dt
        _kin(P, W, x, kc, tgs)
        if k > 0:
            # state at the end of the previous period: check finiteness, the grasp, the slip
            for j in range(nx):
                if not math.isfinite(x[j]):
                    return NONFINITE, k, t
            if contact:
                if kc[K_D] <= 0.0:
                    return LOST_CONTACT_1, k, t
                if kc[KC + K_D] <= 0.0:
                    return LOST_CONTACT_2, k, t
                if kc[K_D] + kc[KC + K_D] >= W[W_LEN]:
                    return CROSSED, k, t
                if x[X_SLIP] > W[W_SLIP]:
                    return SLIPPED_1, k, t
                if x[X_SLIP + 1] > W[W_SLIP]:
                    return SLIPPED_2, k, t
        # measurement: the latest sample, held (the sensor samples at this instant, and at t = 0)
        if samp[k] == 0 or aux[A_NS] == 0.0:
            _sample(S, x, noise, aux, k * nsub, h)
        for j in range(6):
            qm[j] = aux[A_FILT + 6 + j]
            qdm[j] = aux[A_FILT + j]
        if ff == FF_MEASURED:
            for c in range(3):
                fhat[c] = kc[K_F + c]
                fhat[3 + c] = kc[KC + K_F + c]
        elif ff == FF_DESIRED:
            for j in range(6):
                fhat[j] = fdes[k, j]
        law(Ph, G, qm, qdm, qref[k], qdref[k], qddref[k], fhat, cstate, dt, tau, sv)
        if known:  # the model's joint friction (its own block of F), fed forward at the reference rate
            for j in range(6):
                tau[j] += _slide(F, F_MODEL + j, qdref[k, j])
        # record
        row = out[k]
        row[C_T] = t
        for j in range(6):
            row[C_Q + j] = x[j]
            row[C_QD + j] = x[6 + j]
            row[C_QM + j] = qm[j]
            row[C_QDM + j] = qdm[j]
            row[C_TAU + j] = tau[j]
            row[C_S + j] = sv[j]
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
            o = KC * arm
            for c in range(3):
                row[C_EE + 3 * arm + c] = kc[o + K_P + c]
            fn = kc[o + K_FN]
            ft = math.sqrt(kc[o + K_FT2])
            row[C_F + 3 * arm] = fn
            row[C_F + 3 * arm + 1] = kc[o + K_F + 1]
            row[C_F + 3 * arm + 2] = kc[o + K_F + 2]
            row[C_DELTA + arm] = kc[o + K_D]
            row[C_MU + arm] = ft / fn if fn > 0.0 else (math.inf if ft > 0.0 else 0.0)
            row[C_SLIP + arm] = x[X_SLIP + arm]
            row[C_SLIDING + arm] = kc[o + K_SL]
            row[C_MARGIN + arm] = W[W_MU] * fn - ft
            row[C_WSLIP + arm] = x[X_WORK + arm]
        row[C_MASS] = m_obj[k]
        # the actuator: the torque held over this period, and its output at this instant
        if act:
            bits = _actuate(AC, out, k, dt, aux) | _applied(AC, Dm, 0, aux[A_TC : A_TC + 6], aux[A_TM : A_TM + 6], x,
                                                             tau_a)  # fmt: skip
            count = 0
            for j in range(6):
                count += (bits >> j) & 1
            row[C_LIMITED] = count
        else:
            for j in range(6):
                tau_a[j] = tau[j]
            row[C_LIMITED] = 0.0
        p_el = 0.0 if power else math.nan
        for j in range(6):
            row[C_TAUA + j] = tau_a[j]
            if power:
                amps = tau_a[j] / AC[AC_KI + j]
                p_el += amps * amps * AC[AC_RES + j] + tau_a[j] * x[6 + j]
        row[C_PEL] = p_el
        if k == 0:
            accumulate_start(acc)
        accumulate_row(out, k, fdes_sq, k_after, acc)
        if k == n - 1:
            break
        # integrate the control period: the torque held, or the actuator's at every RK4 stage
        for j in range(3):
            fe[j] = fext[k, j]
        if not act:
            for j in range(6):
                tau_in[j] = tau[j] + tau_d[k, j]
        # sin and cos of the joint angles: exact at the control instant (kin), carried
        # from there to a later substep's start by angle addition
        for j in range(6):
            xs[j] = x[j]
        for sub in range(nsub):
            start = tgs
            if sub > 0:
                _rotate(xs, tgs, x, tg0)
                start = tg0
                if samp[k] == sub:
                    _sample(S, x, noise, aux, k * nsub + sub, h)
            d1, d2 = _rk4(P, W, F, x, start, tau_in, m_obj[k], fe, h, aux, k1s, k2s, k3s, k4s, xt, tg, act, AC, Dm,
                          2 * sub, tau_d[k], tf, level)  # fmt: skip
            if contact and sub > 0 and (d1 <= 0.0 or d2 <= 0.0 or d1 + d2 >= W[W_LEN]):
                # the grasp was lost at the start of this substep
                code = LOST_CONTACT_1 if d1 <= 0.0 else (LOST_CONTACT_2 if d2 <= 0.0 else CROSSED)
                return code, k + 1, t + sub * h
        if act:
            _lag_end(Dm, nsub, aux)
    return OK, min(k1, n), -1.0


# Status codes returned by reference_joints()
REF_OK = 0
REF_OUT_OF_REACH = 1
REF_SINGULAR = 2


@njit(cache=True, inline="always")
def _same_instant(pe, pv, pa, o, k):
    """Whether instant k has the same target (arm at ``o``), velocity and acceleration as k - 1."""
    for c in range(3):
        if pe[k, o + c] != pe[k - 1, o + c] or pv[k, c] != pv[k - 1, c] or pa[k, c] != pa[k - 1, c]:
            return False
    return True


@njit(cache=True)
def reference_targets(p, a, reach, sag, half_mass, g, squeeze, ee, fdes):
    """End-effector commands and desired forces along the object path (MODEL §1, §4).

    Plain IEEE arithmetic (no fast-math), the same operations as the numpy expressions
    they replace.

    Parameters
    ----------
    p, a : ndarray, shape (n, 3)
        Object path [m] and its acceleration [m/s^2].
    reach : float
        Each end-effector's x offset from the object's centre [m] (half the length less
        the squeeze's compression).
    sag : float
        Height offset [m]: the static stretch of the tangential springs under the payload.
    half_mass : float
        Half the (estimated) payload mass [kg]: each arm carries half.
    g : float
        Gravity [m/s^2].
    squeeze : float
        Squeeze force [N].
    ee : ndarray, shape (n, 6)
        Output: end-effector commands [m], arm 1 then arm 2.
    fdes : ndarray, shape (n, 6)
        Output: desired force of each arm on the object [N], ``half_mass (a + g e_z)``
        plus the squeeze along +x (arm 1) and -x (arm 2).
    """
    for k in range(p.shape[0]):
        for c in range(3):
            pc = p[k, c]
            ee[k, c] = pc
            ee[k, 3 + c] = pc
            load = half_mass * (a[k, c] + (g if c == 2 else 0.0))
            fdes[k, c] = load
            fdes[k, 3 + c] = load
        ee[k, 0] -= reach
        ee[k, 3] += reach
        ee[k, 2] += sag
        ee[k, 5] += sag
        fdes[k, 0] += squeeze
        fdes[k, 3] -= squeeze


@njit(cache=True, fastmath=FASTMATH)
def reference_joints(P, bx, elbow, pe, pv, pa, sing_tol, q, qd, qdd):
    """Joint references of both arms from their end-effector targets (MODEL §1).

    Closed-form IK, then ``qd = J^-1 v`` and ``qdd = J^-1 (a - Jdot qd)`` at every
    instant. Both end-effector targets are the object path plus a constant offset, so
    they share its velocity and acceleration. An instant whose target, velocity and
    acceleration equal the previous instant's (the path at rest after its lap) takes the
    previous instant's result, which is what solving it again would give.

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
            if k > 0 and _same_instant(pe, pv, pa, o, k):
                for j in range(3):
                    q[k, o + j] = q[k - 1, o + j]
                    qd[k, o + j] = qd[k - 1, o + j]
                    qdd[k, o + j] = qdd[k - 1, o + j]
                continue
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
