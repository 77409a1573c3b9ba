"""Config -> reference -> compiled kernel -> result. No Hydra here.

:func:`simulate` is the one call a notebook needs::

    from dualarm import Config, simulate
    res = simulate(Config().replace(controller=dict(kind="pd", name="pd")))
    df = res.to_pandas()

Column scheme of the result (one row per control step, ``t`` in seconds):

============================  ==========================================================
``q{i}{j}``, ``qd{i}{j}``     true joint angle [rad] and rate [rad/s], arm i, joint j
``q{i}{j}_ref``, ``qd{i}{j}_ref``, ``qdd{i}{j}_ref``  reference from the IK [rad, rad/s, rad/s^2]
``q{i}{j}_meas``, ``qd{i}{j}_meas``  what the controller measured
``e{i}{j}``                   true tracking error ``q_ref - q`` [rad]
``tau{i}{j}``                 commanded torque [N m], held over the following period
``s{i}{j}``                   sliding variable ``lam e + de`` on measurements [rad/s]
``ee{i}_{x,y,z}``, ``ee{i}_{x,y,z}_ref``  end-effector position and command [m]
``obj_{x,y,z}``, ``obj_{x,y,z}_ref``, ``obj_v{x,y,z}``  object position [m], velocity [m/s]
``f{i}_n``, ``f{i}_ty``, ``f{i}_tz``  normal and tangential (y, z) force of contact i [N]
``delta{i}``                  penetration of contact i [m]
``mu{i}``                     required friction coefficient ``|F_t| / F_n`` [-]
``obj_mass``                  object mass [kg]; ``fext_{x,y,z}`` external force [N]
============================  ==========================================================
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dualarm import kernel
from dualarm.config import Config, n_steps, reference_key  # noqa: F401  (re-exported)
from dualarm.model import arm as armmod
from dualarm.model.arm import KinematicsError
from dualarm.paths import sample

JOINTS = [f"{i}{j}" for i in (1, 2) for j in (1, 2, 3)]
#: The column scheme of every run's rows (see the module docstring).
COLUMNS = list(kernel.COLUMNS)

# Smallest |det J| / (l2 l3 (l2 + l3)) allowed along a reference: below this the
# joint rates q_d = J^-1 p_d are dominated by the singularity. det J = -r l2 l3 sin q3,
# so 0.02 means r sin q3 > 0.018 m for the default arm.
SINGULARITY_TOL = 0.02


class SimulationError(RuntimeError):
    """The simulation could not be set up (a reference that cannot be followed)."""


@dataclass
class SimResult:
    """The outcome of one run.

    Attributes
    ----------
    config : Config
        The configuration that was run.
    data : numpy.ndarray
        Shape (n_rows, len(columns)); one row per control step, up to a failure.
    columns : list of str
        Column names (see the module docstring).
    status : {"ok", "failed"}
    reason : str
        Empty when ok; what ended the run otherwise.
    fail_time : float or None
        Time [s] of the failure (e.g. the drop time).
    wall_time : float
        Seconds spent in the compiled kernel.
    failure : str
        What ended a failed run: ``contact_lost``, ``crossed`` or ``diverged``; empty if ok.
    metrics : dict
        Metrics of MODEL §8 (see :func:`dualarm.metrics.compute`).
    """

    config: Config
    data: np.ndarray
    columns: list[str]
    status: str
    reason: str = ""
    fail_time: float | None = None
    wall_time: float = 0.0
    metrics: dict[str, Any] = field(default_factory=dict)
    failure: str = ""

    @property
    def t(self) -> np.ndarray:
        """Time [s] of every row, shape (n_rows,)."""
        return self.data[:, 0]

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def __getitem__(self, name: str) -> np.ndarray:
        """One signal by column name, shape (n_rows,)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no signal {name!r}; see SimResult.columns") from None

    def to_pandas(self) -> Any:
        """The time series as a :class:`pandas.DataFrame` with the documented column names."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=self.columns)


def reference(cfg: Config, t: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Object path, end-effector commands and joint references (MODEL §1, §4).

    This is what :func:`simulate` computes before its first step; calling it alone
    checks that a configuration's path can be followed, without simulating.

    Parameters
    ----------
    cfg : Config
    t : ndarray, shape (n,), optional
        Times [s]; by default the run's control instants ``0, dt, ..., duration``.

    Returns
    -------
    dict of ndarray
        ``obj`` (n, 3) object path [m]; ``ee`` (n, 6) end-effector commands [m];
        ``q``, ``qd``, ``qdd`` (n, 6) joint references [rad, rad/s, rad/s^2], arm 1
        then arm 2; ``fdes`` (n, 6) desired force of each arm on the object [N].

    Raises
    ------
    KinematicsError
        If a target is out of reach or too close to a singularity; the message names
        the arm, the point, the time and the reason.
    """
    if t is None:
        t = np.arange(n_steps(cfg)) * cfg.sim.dt
    t = np.ascontiguousarray(t, dtype=np.float64)
    arm = cfg.arm
    g = cfg.sim.gravity
    path = sample(cfg.path, t)
    m_hat = cfg.payload.mass * cfg.uncertainty.payload_scale
    delta_d = cfg.object.squeeze_force / cfg.object.k_e
    reach = 0.5 * cfg.object.length - delta_d
    sag = m_hat * g / (2.0 * cfg.object.k_t)  # static stretch of each tangential spring
    n = t.shape[0]
    # The end-effector commands, and the desired force of each arm on the object: the
    # squeeze plus half the inertial and gravity load of the (estimated) payload.
    ee, fdes = np.empty((n, 6)), np.empty((n, 6))
    kernel.reference_targets(path.p, path.a, reach, sag, 0.5 * m_hat, g, float(cfg.object.squeeze_force), ee, fdes)
    q, qd, qdd = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    bx = np.array([-arm.base_separation / 2, arm.base_separation / 2])
    status, k, i = kernel.reference_joints(
        armmod.arm_params(arm, g), bx, float(arm.elbow), ee, path.v, path.a, SINGULARITY_TOL, q, qd, qdd
    )
    if status != kernel.REF_OK:
        target = ee[k, 3 * i : 3 * i + 3]
        where = f"arm {i + 1}: target {np.round(target, 4).tolist()} m at t = {t[k]:.3f} s"
        if status == kernel.REF_OUT_OF_REACH:
            rel = target - np.array([bx[i], 0.0, 0.0])
            try:
                armmod.ik(rel, arm)  # raises with the distance from the shoulder
            except KinematicsError as exc:
                raise KinematicsError(f"{where} is out of reach ({exc})", index=(int(k),)) from None
        scale = arm.l2 * arm.l3 * (arm.l2 + arm.l3)
        raise KinematicsError(
            f"{where} is too close to a singularity (|det J| below {SINGULARITY_TOL * scale:.2e} m^3, "
            "arm stretched, folded or over its yaw axis)",
            index=(int(k),),
        )
    return {"obj": path.p, "ee": ee, "q": q, "qd": qd, "qdd": qdd, "fdes": fdes}


#: Control instants checked at a time by :func:`check_reachable` (bounded memory).
REACH_CHUNK = 100_000


def check_reachable(cfg: Config) -> None:
    """Raise :class:`~dualarm.KinematicsError` if the path leaves the workspace (no simulation).

    The reference that :func:`simulate` computes first, checked in chunks of
    :data:`REACH_CHUNK` instants (bounded memory). After its lap the path rests where it
    ended (the timing law holds), so the instants after the lap are checked by the last one.
    """
    n = n_steps(cfg)
    lap = min(n, int(math.ceil(cfg.path.lap_time / cfg.sim.dt)) + 1)
    for k0 in range(0, lap, REACH_CHUNK):
        reference(cfg, np.arange(k0, min(lap, k0 + REACH_CHUNK)) * cfg.sim.dt)
    if lap < n:
        reference(cfg, np.array([(n - 1) * cfg.sim.dt]))


def _pack(cfg: Config) -> dict[str, Any]:
    """Kernel parameter vectors from the config: the plant, the sensor and the controller's unit."""
    from dualarm import controllers

    arm, obj, unc = cfg.arm, cfg.object, cfg.uncertainty
    g = cfg.sim.gravity
    m_o = cfg.payload.mass
    c_e = obj.zeta * np.sqrt(2.0 * obj.k_e * m_o)
    c_t = obj.zeta * np.sqrt(2.0 * obj.k_t * m_o)
    W = np.array(
        [-arm.base_separation / 2, arm.base_separation / 2, obj.length, obj.k_e, c_e, obj.k_t, c_t, *unc.friction,
         obj.mu, 1.0 if obj.contact else 0.0, obj.slip_limit]
    )  # fmt: skip
    assert W.shape == (kernel.N_W,)
    c = cfg.controller
    unit = controllers.unit(c.kind)
    n = cfg.noise
    S = np.array(
        [
            0.0 if n.velocity == "ideal" else 1.0,
            1.0 - np.exp(-2.0 * np.pi * n.cutoff_hz * cfg.sim.dt),
        ]
    )
    return {
        "P": armmod.arm_params(arm, g),
        "Ph": armmod.arm_params(arm, g, unc.link_mass_scale),
        "W": W,
        "S": S,
        "law": unit.law,
        "G": np.ascontiguousarray(unit.pack(c), dtype=np.float64),
        "state_size": max(1, unit.state_size),
        "ff": controllers.FEEDFORWARD.index(c.force_feedforward),
    }


def _initial_state(cfg: Config, ref: dict[str, np.ndarray]) -> np.ndarray:
    """Arms at the reference start (plus any offset), at rest; object in equilibrium, hanging in its springs."""
    x0 = np.zeros(kernel.N_X)
    offset = np.tile(np.asarray(cfg.sim.initial_offset), 2)
    x0[0:6] = ref["q"][0] + offset
    arm = cfg.arm
    bx = arm.base_separation / 2
    ee1 = armmod.fk(x0[0:3], arm) + np.array([-bx, 0.0, 0.0])
    ee2 = armmod.fk(x0[3:6], arm) + np.array([bx, 0.0, 0.0])
    sag = cfg.payload.mass * cfg.sim.gravity / (2.0 * cfg.object.k_t)
    mid = 0.5 * (ee1 + ee2)
    x0[12:15] = mid - np.array([0.0, 0.0, sag])
    return anchored_state(cfg, x0)


def anchored_state(cfg: Config, x: np.ndarray) -> np.ndarray:
    """A full state whose contacts are anchored at the centres of the object's faces.

    Each tangential spring's stretch is set to its end-effector's offset from the object's
    centre in y and z, which is the stretch of a grasp that has never slid (MODEL §3's
    spring between the end-effector and its face).

    Parameters
    ----------
    cfg : Config
        The run (arm geometry).
    x : ndarray, shape (18,) or (22,)
        Arm angles and rates, object position and velocity (``x[0:18]``, see
        :mod:`dualarm.kernel`); any stretch entries are replaced.

    Returns
    -------
    ndarray, shape (22,)
    """
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros(kernel.N_X)
    out[:18] = x[:18]
    bx = cfg.arm.base_separation / 2
    for arm, (q, base) in enumerate(((out[0:3], -bx), (out[3:6], bx))):
        ee = armmod.fk(q, cfg.arm) + np.array([base, 0.0, 0.0])
        out[kernel.X_Z + 2 * arm : kernel.X_Z + 2 * arm + 2] = (ee - out[12:15])[1:]
    return out


def _disturbances(cfg: Config, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Object mass [kg] and external force [N] over each control period, shape (n,), (n, 3)."""
    d = cfg.disturbance
    dt = cfg.sim.dt
    m = np.full(t.shape, cfg.payload.mass)
    # Periods are identified by index so a step at 2.3 s starts at step 2300 exactly.
    k = np.arange(t.shape[0])
    if d.payload_step_weight > 0:
        m[k >= round(d.payload_step_time / dt)] += d.payload_step_weight / cfg.sim.gravity
    f = np.zeros((t.shape[0], 3))
    if any(d.pulse_force):
        on = (k >= round(d.pulse_start / dt)) & (k < round((d.pulse_start + d.pulse_duration) / dt))
        f[on] = d.pulse_force
    return m, f


def noise_key(cfg: Config) -> tuple:
    """What a run's sensor noise depends on: runs with the same key draw the same noise.

    The noise of a seed is the same for every controller, path and disturbance (the
    comparisons are paired), so a sweep's runs of one seed can share one draw.
    """
    return (cfg.sim.seed, cfg.noise.sigma, n_steps(cfg))


def _given_noise(cfg: Config, noise: Any, n: int) -> np.ndarray:
    """A caller's noise for the run, checked: (n, 6) finite reals, with noise in the run's config.

    Returned as float64 in C order, what the compiled loop takes (anything else would
    compile the loop again for its type).
    """
    if cfg.noise.sigma == 0.0:
        raise ValueError(
            "noise was given but the run's config has none (noise.sigma = 0): the config would not "
            "describe the data; set noise.sigma, or do not pass noise"
        )
    arr = np.asarray(noise)
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"noise must be real numbers [rad], got an array of {arr.dtype}")
    if arr.shape != (n, 6):
        raise ValueError(f"noise has shape {arr.shape}; this run needs ({n}, 6)")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise ValueError("noise holds NaN or infinite values")
    return arr


def _noise(cfg: Config, n: int, rng: np.random.Generator | None) -> np.ndarray:
    """Angle noise [rad], shape (n, 6): the same sequence for every controller of a seed."""
    if cfg.noise.sigma == 0.0:
        return np.zeros((n, 6))
    rng = rng if rng is not None else np.random.default_rng(cfg.sim.seed)
    return rng.normal(0.0, cfg.noise.sigma, size=(n, 6))


#: Kernel status -> (failure kind, reason); the kind goes into the metrics (``failure``).
_FAILURES = {
    kernel.LOST_CONTACT_1: ("contact_lost", "object dropped: contact 1 lost (penetration <= 0)"),
    kernel.LOST_CONTACT_2: ("contact_lost", "object dropped: contact 2 lost (penetration <= 0)"),
    kernel.NONFINITE: ("diverged", "state became non-finite (the integration diverged)"),
    kernel.CROSSED: ("crossed", "object dropped: the end-effectors crossed inside the object (delta1 + delta2 >= L_o)"),
    kernel.SLIPPED_1: ("slipped", "object slipped: the slip at contact 1 passed object.slip_limit (the grasp is lost)"),
    kernel.SLIPPED_2: ("slipped", "object slipped: the slip at contact 2 passed object.slip_limit (the grasp is lost)"),
}


@dataclass
class Prepared:
    """Everything the kernel needs for one run, built from its configuration.

    Attributes
    ----------
    ref : dict of ndarray
        :func:`reference` at the control instants.
    params : dict of ndarray
        The kernel's parameter vectors (``P``, ``Ph``, ``W``, ``K``, ``S``).
    x0 : ndarray, shape (18,)
        Initial state.
    m_obj : ndarray, shape (n,)
        Object mass [kg] over each control period.
    fext : ndarray, shape (n, 3)
        External force on the object [N] over each control period.
    noise : ndarray, shape (n, 6)
        Angle noise [rad] at each control instant.
    k_after : int
        First control instant at or after the first disturbance (n when there is none),
        for the metrics the step loop sums (:func:`dualarm.metrics.after_index`).
    """

    cfg: Config
    ref: dict[str, np.ndarray]
    params: dict[str, np.ndarray]
    x0: np.ndarray
    m_obj: np.ndarray
    fext: np.ndarray
    noise: np.ndarray
    k_after: int

    @property
    def n(self) -> int:
        return self.m_obj.shape[0]

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A fresh ``(x, aux, controller state)`` for a run from its start."""
        return self.x0.copy(), np.zeros(kernel.N_AUX), np.zeros(self.params["state_size"])

    def run(
        self, x: np.ndarray, aux: np.ndarray, cstate: np.ndarray, k0: int, k1: int, out: np.ndarray
    ) -> tuple[int, int, float]:
        """Steps k0 .. k1-1 through :func:`dualarm.kernel.run`; returns (status, rows, t_fail)."""
        p, r, s = self.params, self.ref, self.cfg.sim
        return kernel.run(
            p["P"], p["Ph"], p["W"], p["law"], p["G"], cstate, p["ff"], p["S"], x, aux, k0, k1, r["q"], r["qd"],
            r["qdd"], r["ee"], r["obj"], r["fdes"], self.noise, self.m_obj, self.fext, s.dt, s.substeps,
            float(self.cfg.object.squeeze_force), self.k_after, out,
        )  # fmt: skip


def prepare(
    cfg: Config,
    rng: np.random.Generator | None = None,
    ref: dict[str, np.ndarray] | None = None,
    noise: np.ndarray | None = None,
) -> Prepared:
    """Build the kernel's inputs for one run (see :class:`Prepared`).

    Parameters
    ----------
    cfg : Config
    rng : numpy.random.Generator, optional
        Noise generator; ``numpy.random.default_rng(cfg.sim.seed)`` by default.
    ref : dict, optional
        ``reference(cfg)``, if already computed (for a run with the same
        :func:`reference_key`); computed here otherwise.
    noise : ndarray, shape (n, 6), optional
        The run's angle noise [rad], if already drawn (for a run with the same
        :func:`noise_key`, and no ``rng``); drawn here otherwise. Only read.
    """
    n = n_steps(cfg)
    t = np.arange(n) * cfg.sim.dt
    ref = reference(cfg, t) if ref is None else ref
    m_obj, fext = _disturbances(cfg, t)
    if noise is None or rng is not None:
        noise = _noise(cfg, n, rng)
    else:
        noise = _given_noise(cfg, noise, n)
    from dualarm.metrics import after_index

    k_after = after_index(t, cfg)  # on the rows' times, k dt, as a pass over stored rows finds it
    return Prepared(cfg, ref, _pack(cfg), _initial_state(cfg, ref), m_obj, fext, noise, k_after)


def simulate(
    config: Config | None = None,
    rng: np.random.Generator | None = None,
    on_chunk: Callable[[np.ndarray], None] | None = None,
    chunk_steps: int | None = None,
    ref: dict[str, np.ndarray] | None = None,
    noise: np.ndarray | None = None,
) -> SimResult:
    """Run one simulation.

    Parameters
    ----------
    config : Config, optional
        The run; defaults to ``Config()`` (nominal circle, paper's SMC).
    rng : numpy.random.Generator, optional
        Noise generator; by default ``numpy.random.default_rng(config.sim.seed)``.
    on_chunk : callable, optional
        Called after every chunk with the new rows, shape (rows, len(COLUMNS)), in the
        column order of :data:`COLUMNS` (live streaming to a viewer). The rows are a
        view of the result's buffer: copy them to keep them past the call.
    chunk_steps : int, optional
        Control steps per chunk; the whole run in one chunk if omitted. Chunking does
        not change the result.
    ref : dict, optional
        ``reference(config)`` if already computed, e.g. shared by the runs of a sweep
        that have the same :func:`reference_key`.
    noise : ndarray, shape (n, 6), optional
        The run's angle noise [rad] if already drawn, e.g. shared by the runs of a sweep
        that have the same :func:`noise_key` (ignored when ``rng`` is given).

    Returns
    -------
    SimResult
        Status ``"failed"`` with ``reason`` and ``fail_time`` if the object was dropped
        or the state diverged; the rows up to that point are kept.

    Raises
    ------
    KinematicsError
        If the path leaves the workspace or passes near a singularity (before any
        step is simulated).
    """
    from dualarm.metrics import compute

    cfg = config if config is not None else Config()
    prep = prepare(cfg, rng, ref, noise)
    n = prep.n
    out = np.empty((n, kernel.N_COLS))
    x, aux, cstate = prep.state()
    step = n if chunk_steps is None else max(1, int(chunk_steps))
    status, rows, t_fail = kernel.OK, 0, -1.0
    wall = 0.0
    for k0 in range(0, n, step):
        k1 = min(n, k0 + step)
        t0 = time.perf_counter()
        status, rows, t_fail = prep.run(x, aux, cstate, k0, k1, out)
        wall += time.perf_counter() - t0
        if on_chunk is not None:
            on_chunk(out[k0 : int(rows)])
        if status != kernel.OK:
            break
    failure, why = _FAILURES.get(int(status), ("", ""))
    res = SimResult(
        config=cfg,
        data=out[: int(rows)],
        columns=list(COLUMNS),
        status="ok" if status == kernel.OK else "failed",
        reason="" if status == kernel.OK else f"{why} at t = {t_fail:.4f} s",
        fail_time=None if status == kernel.OK else float(t_fail),
        wall_time=wall,
        failure=failure,
    )
    res.metrics = compute(
        res.data, cfg, status=res.status, reason=res.reason, fail_time=res.fail_time, failure=res.failure,
        acc=aux[kernel.A_ACC : kernel.A_ACC + kernel.N_ACC],  # the step loop's pass over the rows it wrote
    )  # fmt: skip
    return res


def _compiled() -> list[Any]:
    """The compiled functions a run calls (:data:`dualarm.model.cache.COMPILED`)."""
    import importlib

    from dualarm.model.cache import COMPILED

    return [getattr(importlib.import_module(f"dualarm.{m}"), f) for m, names in COMPILED.items() for f in names]


def kernel_cached() -> bool:
    """Whether numba's on-disk cache holds the compiled kernel for this source.

    Reads numba's cache index (a private API); when it cannot, answers True (nothing to say).
    """
    try:
        return all(bool(f._cache._cache_file._load_index()) for f in _compiled())
    except Exception:
        return True


def warm_up() -> None:
    """Compile (or load from the cache) everything a run calls, with a two-step run."""
    simulate(Config().replace(sim=dict(duration=0.002)))
