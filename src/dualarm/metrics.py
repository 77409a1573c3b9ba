"""Metrics of one run, computed from its time series alone (MODEL §8).

Everything here takes a DataFrame with the column scheme of :mod:`dualarm.simulation`,
so the report can recompute any metric from a Parquet file without simulating.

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
  penetration but zero normal force), ``lost_contact`` (bool).
- ``status`` ("ok"/"failed"), ``reason``, ``fail_time`` [s] (NaN if ok), ``t_end`` [s].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from dualarm.config import Config

JOINTS = [f"{i}{j}" for i in (1, 2) for j in (1, 2, 3)]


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


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if len(x) else math.nan


def _max(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if len(x) else math.nan


def compute(
    df: pd.DataFrame,
    config: Config,
    status: str = "ok",
    reason: str = "",
    fail_time: float | None = None,
) -> dict[str, Any]:
    """All metrics of one run.

    Parameters
    ----------
    df : pandas.DataFrame
        The run's time series (rows up to a failure).
    config : Config
        The run's configuration (for F_d and the disturbance time).
    status, reason, fail_time
        The run's outcome, copied into the result.

    Returns
    -------
    dict
        Metric name -> value; see the module docstring.
    """
    t = df["t"].to_numpy()
    m: dict[str, Any] = {}
    for ij in JOINTS:
        e = df[f"e{ij}"].to_numpy()
        m[f"ise{ij}"] = ise(t, e)
        m[f"iae{ij}"] = float(np.trapezoid(np.abs(e), t)) if len(t) > 1 else 0.0
        m[f"itae{ij}"] = float(np.trapezoid(t * np.abs(e), t)) if len(t) > 1 else 0.0
        m[f"rms{ij}"] = _rms(e)
        m[f"maxerr{ij}"] = _max(e)
    ee_all = []
    for i in (1, 2):
        err = np.linalg.norm(
            df[[f"ee{i}_{c}" for c in "xyz"]].to_numpy() - df[[f"ee{i}_{c}_ref" for c in "xyz"]].to_numpy(), axis=1
        )
        ee_all.append(err)
        m[f"ee{i}_rms_mm"] = 1e3 * _rms(err)
        m[f"ee{i}_max_mm"] = 1e3 * _max(err)
    m["ee_max_mm"] = max(m["ee1_max_mm"], m["ee2_max_mm"])
    obj = np.linalg.norm(
        df[[f"obj_{c}" for c in "xyz"]].to_numpy() - df[[f"obj_{c}_ref" for c in "xyz"]].to_numpy(), axis=1
    )
    m["obj_rms_mm"] = 1e3 * _rms(obj)
    m["obj_max_mm"] = 1e3 * _max(obj)

    fd = config.object.squeeze_force
    f1 = df["f1_n"].to_numpy()
    f2 = df["f2_n"].to_numpy()
    t_dist = config.disturbance.start_time
    after = t >= t_dist if t_dist is not None else np.zeros_like(t, dtype=bool)
    for name, err in (("squeeze", 0.5 * (f1 + f2) - fd), ("f1", f1 - fd), ("f2", f2 - fd)):
        m[f"{name}_rms_N"] = _rms(err)
        m[f"{name}_max_N"] = _max(err)
        m[f"{name}_rms_after_N"] = _rms(err[after]) if t_dist is not None else math.nan
        m[f"{name}_max_after_N"] = _max(err[after]) if t_dist is not None else math.nan

    tau = df[[f"tau{ij}" for ij in JOINTS]].to_numpy()
    span = t[-1] - t[0] if len(t) > 1 else 0.0
    m["chattering"] = float(np.abs(np.diff(tau, axis=0)).sum() / span) if span > 0 else 0.0
    m["effort"] = float(np.trapezoid((tau**2).sum(axis=1), t)) if len(t) > 1 else 0.0
    mu = df[["mu1", "mu2"]].to_numpy()
    m["mu_req_max"] = float(np.max(mu)) if len(mu) else math.nan
    m["fn_min_N"] = float(min(f1.min(), f2.min())) if len(f1) else math.nan
    dropout = ((f1 == 0) & (df["delta1"].to_numpy() > 0)) | ((f2 == 0) & (df["delta2"].to_numpy() > 0))
    m["force_dropouts"] = int(dropout.sum())
    m["lost_contact"] = bool(status != "ok" and "dropped" in reason)
    m["status"] = status
    m["reason"] = reason
    m["fail_time"] = math.nan if fail_time is None else float(fail_time)
    m["t_end"] = float(t[-1]) if len(t) else 0.0
    return m
