"""Metrics of one run, computed from its time series alone (MODEL §8).

:func:`compute` takes the rows of a run in the column scheme of
:mod:`dualarm.simulation` (an array in :data:`dualarm.COLUMNS` order, or a DataFrame
with those columns), so any metric can be recomputed from a Parquet file without
simulating. One compiled pass over the rows (:func:`_accumulate`) does the arithmetic.

Names and units of the metrics (``ij`` = arm i, joint j, e.g. ``ise11``):

- ``ise{ij}`` [rad^2 s], ``iae{ij}`` [rad s], ``itae{ij}`` [rad s^2], ``rms{ij}`` [rad],
  ``maxerr{ij}`` [rad]: of the true joint error ``e = q_ref - q``; integrals by the
  trapezoidal rule over the control instants.
- ``ee{i}_rms_mm``, ``ee{i}_max_mm``, ``ee_max_mm``: end-effector position error [mm].
- ``obj_rms_mm``, ``obj_max_mm``: object position error [mm].
- ``squeeze_rms_N``, ``squeeze_max_N``: error of the mean squeeze
  ``(f1_n + f2_n)/2 - F_d`` [N]; ``f{i}_rms_N``, ``f{i}_max_N`` for each contact. With
  the suffix ``_after`` the same over the window after the first disturbance
  (NaN when there is none).
- ``chattering`` [N m/s]: total variation of all six torques per second.
- ``effort`` [N^2 m^2 s]: integral of ``|tau|^2``.
- ``mu_req_max`` [-], ``fn_min_N`` [N], ``force_dropouts`` (control instants with
  penetration but zero normal force), ``lost_contact`` (bool: the object was dropped).
- ``slip{i}_mm`` [mm]: slip accumulated at contact i (the anchor's travel on the object's
  face); ``sliding{i}_s`` [s]: time contact i spent sliding (control periods in which it
  slid); ``friction_margin_min_N`` [N]: the smallest ``mu F_n - |F_t|`` over both
  contacts (0 when a contact slides or opens); ``friction_work_J`` [J]: energy
  dissipated by sliding at both contacts (never negative).
- ``status`` ("ok"/"failed"), ``failure`` (what ended a failed run: ``contact_lost``,
  ``crossed``, ``slipped``, ``diverged``; empty when ok), ``reason``, ``fail_time`` [s] (NaN if ok),
  ``t_end`` [s].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from dualarm import kernel as K
from dualarm.config import Config
from dualarm.model.cache import drop_if_stale


def _probe() -> None:
    """Locates this module's numba cache (:func:`dualarm.model.cache.drop_if_stale`)."""


# The compiled pass reads the column indices of dualarm.kernel: recompile when it changes.
drop_if_stale(_probe, [K.__file__])

JOINTS = [f"{i}{j}" for i in (1, 2) for j in (1, 2, 3)]

#: Failure kinds that mean the object was dropped (``lost_contact``).
DROPPED = ("contact_lost", "crossed", "slipped")

# Layout of the accumulator vector of _accumulate (per joint blocks of 6).
_ISE, _IAE, _ITAE, _SQ, _MAXE = 0, 6, 12, 18, 24
_EE_SQ, _EE_MAX = 30, 32  # per arm
_OBJ_SQ, _OBJ_MAX = 34, 35
_F_SQ, _F_MAX, _FA_SQ, _FA_MAX = 36, 39, 42, 45  # (squeeze, f1, f2) each
_TV, _EFFORT, _MU_MAX, _FN_MIN, _DROPS, _N_AFTER = 48, 49, 50, 51, 52, 53
_SLIDING, _MARGIN_MIN = 54, 56  # sliding time per contact, then the smallest friction margin
_N_ACC = 57


@njit(cache=True)
def _accumulate(d, fd, k_after, acc):
    """One pass over the rows ``d`` (n, N_COLS): sums, maxima and integrals into ``acc``.

    ``fd`` is the desired squeeze [N]; rows ``k >= k_after`` form the window after the
    disturbance (``k_after = n`` when there is none). Integrals use the trapezoidal rule.
    """
    n = d.shape[0]
    for i in range(_N_ACC):
        acc[i] = 0.0
    acc[_FN_MIN] = math.inf
    acc[_MARGIN_MIN] = math.inf
    for k in range(n):
        t = d[k, K.C_T]
        for c in range(2):
            margin = d[k, K.C_MARGIN + c]
            if margin < acc[_MARGIN_MIN]:
                acc[_MARGIN_MIN] = margin
        if k > 0:
            h = t - d[k - 1, K.C_T]
            for c in range(2):  # the flag of row k: the contact slid in the period that ends there
                acc[_SLIDING + c] += h * d[k, K.C_SLIDING + c]
            for j in range(6):
                e0 = d[k - 1, K.C_E + j]
                e1 = d[k, K.C_E + j]
                acc[_ISE + j] += 0.5 * h * (e0 * e0 + e1 * e1)
                acc[_IAE + j] += 0.5 * h * (abs(e0) + abs(e1))
                acc[_ITAE + j] += 0.5 * h * (d[k - 1, K.C_T] * abs(e0) + t * abs(e1))
            p0 = 0.0
            p1 = 0.0
            for j in range(6):
                a0 = d[k - 1, K.C_TAU + j]
                a1 = d[k, K.C_TAU + j]
                p0 += a0 * a0
                p1 += a1 * a1
                acc[_TV] += abs(a1 - a0)
            acc[_EFFORT] += 0.5 * h * (p0 + p1)
        for j in range(6):
            e = d[k, K.C_E + j]
            acc[_SQ + j] += e * e
            if abs(e) > acc[_MAXE + j]:
                acc[_MAXE + j] = abs(e)
        for arm in range(2):
            s = 0.0
            for c in range(3):
                diff = d[k, K.C_EE + 3 * arm + c] - d[k, K.C_EEREF + 3 * arm + c]
                s += diff * diff
            acc[_EE_SQ + arm] += s
            if math.sqrt(s) > acc[_EE_MAX + arm]:
                acc[_EE_MAX + arm] = math.sqrt(s)
        s = 0.0
        for c in range(3):
            diff = d[k, K.C_OBJ + c] - d[k, K.C_OBJREF + c]
            s += diff * diff
        acc[_OBJ_SQ] += s
        if math.sqrt(s) > acc[_OBJ_MAX]:
            acc[_OBJ_MAX] = math.sqrt(s)
        f1 = d[k, K.C_F]
        f2 = d[k, K.C_F + 3]
        after = k >= k_after
        if after:
            acc[_N_AFTER] += 1.0
        for m in range(3):
            if m == 0:
                err = 0.5 * (f1 + f2) - fd
            elif m == 1:
                err = f1 - fd
            else:
                err = f2 - fd
            acc[_F_SQ + m] += err * err
            if abs(err) > acc[_F_MAX + m]:
                acc[_F_MAX + m] = abs(err)
            if after:
                acc[_FA_SQ + m] += err * err
                if abs(err) > acc[_FA_MAX + m]:
                    acc[_FA_MAX + m] = abs(err)
        for c in range(2):
            mu = d[k, K.C_MU + c]
            if mu > acc[_MU_MAX]:
                acc[_MU_MAX] = mu
        if f1 < acc[_FN_MIN]:
            acc[_FN_MIN] = f1
        if f2 < acc[_FN_MIN]:
            acc[_FN_MIN] = f2
        if (f1 == 0.0 and d[k, K.C_DELTA] > 0.0) or (f2 == 0.0 and d[k, K.C_DELTA + 1] > 0.0):
            acc[_DROPS] += 1.0


def ise(t: np.ndarray, e: np.ndarray) -> float:
    """Integral of squared error by the trapezoidal rule.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times [s].
    e : ndarray, shape (n,)
        Error samples.

    Returns
    -------
    float
        ``int e^2 dt``; 0 for fewer than two samples.
    """
    if len(t) < 2:
        return 0.0
    return float(np.trapezoid(np.asarray(e) ** 2, t))


def _rows(data: Any) -> np.ndarray:
    """The rows as a C-contiguous float array in :data:`dualarm.kernel.COLUMNS` order."""
    if hasattr(data, "columns"):  # a DataFrame: select the scheme's columns by name
        data = data[list(K.COLUMNS)].to_numpy(dtype=np.float64)
    return np.ascontiguousarray(data, dtype=np.float64)


def compute(
    data: Any,
    config: Config,
    status: str = "ok",
    reason: str = "",
    fail_time: float | None = None,
    failure: str = "",
) -> dict[str, Any]:
    """All metrics of one run.

    Parameters
    ----------
    data : numpy.ndarray or pandas.DataFrame
        The run's rows (up to a failure): shape (n, N_COLS) in :data:`dualarm.COLUMNS`
        order, or a DataFrame holding those columns.
    config : Config
        The run's configuration (for F_d and the disturbance time).
    status, reason, fail_time, failure
        The run's outcome, copied into the result; ``failure`` is the kind of failure
        (see the module docstring).

    Returns
    -------
    dict
        Metric name -> value; see the module docstring.
    """
    d = _rows(data)
    n = d.shape[0]
    t_dist = config.disturbance.start_time
    t = d[:, K.C_T]
    k_after = int(np.searchsorted(t, t_dist, side="left")) if t_dist is not None else n  # first t >= t_dist
    acc = np.zeros(_N_ACC)
    if n:
        _accumulate(d, float(config.object.squeeze_force), k_after, acc)
    nan = math.nan
    m: dict[str, Any] = {}
    for j, ij in enumerate(JOINTS):
        m[f"ise{ij}"] = float(acc[_ISE + j])
        m[f"iae{ij}"] = float(acc[_IAE + j])
        m[f"itae{ij}"] = float(acc[_ITAE + j])
        m[f"rms{ij}"] = math.sqrt(acc[_SQ + j] / n) if n else nan
        m[f"maxerr{ij}"] = float(acc[_MAXE + j]) if n else nan
    for arm in (0, 1):
        m[f"ee{arm + 1}_rms_mm"] = 1e3 * math.sqrt(acc[_EE_SQ + arm] / n) if n else nan
        m[f"ee{arm + 1}_max_mm"] = 1e3 * float(acc[_EE_MAX + arm]) if n else nan
    m["ee_max_mm"] = max(m["ee1_max_mm"], m["ee2_max_mm"])
    m["obj_rms_mm"] = 1e3 * math.sqrt(acc[_OBJ_SQ] / n) if n else nan
    m["obj_max_mm"] = 1e3 * float(acc[_OBJ_MAX]) if n else nan
    n_after = acc[_N_AFTER]
    for i, name in enumerate(("squeeze", "f1", "f2")):
        m[f"{name}_rms_N"] = math.sqrt(acc[_F_SQ + i] / n) if n else nan
        m[f"{name}_max_N"] = float(acc[_F_MAX + i]) if n else nan
        has_after = t_dist is not None and n_after > 0
        m[f"{name}_rms_after_N"] = math.sqrt(acc[_FA_SQ + i] / n_after) if has_after else nan
        m[f"{name}_max_after_N"] = float(acc[_FA_MAX + i]) if has_after else nan
    span = float(t[-1] - t[0]) if n > 1 else 0.0
    m["chattering"] = float(acc[_TV]) / span if span > 0 else 0.0
    m["effort"] = float(acc[_EFFORT])
    m["mu_req_max"] = float(acc[_MU_MAX]) if n else nan
    m["fn_min_N"] = float(acc[_FN_MIN]) if n else nan
    m["force_dropouts"] = int(acc[_DROPS])
    for c in range(2):
        m[f"slip{c + 1}_mm"] = 1e3 * float(d[-1, K.C_SLIP + c]) if n else nan
        m[f"sliding{c + 1}_s"] = float(acc[_SLIDING + c])
    m["friction_margin_min_N"] = float(acc[_MARGIN_MIN]) if n else nan
    m["friction_work_J"] = float(d[-1, K.C_WSLIP] + d[-1, K.C_WSLIP + 1]) if n else nan
    m["lost_contact"] = bool(status != "ok" and failure in DROPPED)
    m["status"] = status
    m["failure"] = failure if status != "ok" else ""
    m["reason"] = reason
    m["fail_time"] = nan if fail_time is None else float(fail_time)
    m["t_end"] = float(t[-1]) if n else 0.0
    return m
