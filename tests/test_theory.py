"""Sampled sliding modes (MODEL §13): the slope fit, the laws' orders on loops with known answers,
the harmonic balance of a sampled relay, the sliding-accuracy metric and the study's report section.

The known-answer loops are one sliding variable driven exactly over each control period (its
input held, the disturbance integrated in closed form), so that their orders are the theory's
and not an integrator's.
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dualarm import compose, simulate
from dualarm import schema as K
from dualarm.report.theory import (
    NEAR,
    layer_error_bound,
    loglog_slope,
    reaching_bound,
    reaching_time,
    relay_lag_cycle,
    settling_time,
    sta_decay_rate,
    sta_reaching_bound,
    verdict,
)
from dualarm.store import read_metrics

TS = np.array([2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3])  # [s] a factor 16, as the study sweeps
G, KGAIN = 20.0, 1.0  # [1/(kg m^2)], [N m]: g K = 20 rad/s^2, about the arm's shoulder
D0, W = 5.0, 3.0  # [rad/s^2], [rad/s]: a smooth disturbance d = D0 sin(W t), |d| < g K
T_END = 2.0  # [s] the loop's run; sup |s| over its second half


def _d_integral(t0: float, t1: float) -> float:
    """The integral of d = D0 sin(W t) over [t0, t1], in closed form."""
    return D0 / W * (math.cos(W * t0) - math.cos(W * t1))


def _loop(law: str, ts: float, d_scale: float = 1.0) -> float:
    """sup |s| over the second half of ds/dt = -u_k + d(t), u_k held over each period."""
    n = int(round(T_END / ts))
    s, w, worst = 0.05, 0.0, 0.0
    k1, k2 = 15.0, 110.0  # the sta preset's gains; k2 > |dd/dt| = D0 W = 15
    for k in range(n):
        if law == "sign":
            u = G * KGAIN * np.sign(s)
        elif law == "implicit":
            u = G * KGAIN * np.clip(s / (ts * G * KGAIN), -1.0, 1.0)
        else:  # super-twisting, w integrated at the control rate as the law does
            u = k1 * math.sqrt(abs(s)) * np.sign(s) + w
            w += ts * k2 * np.sign(s)
        s = s - ts * u + d_scale * _d_integral(k * ts, (k + 1) * ts)
        if k >= n // 2:
            worst = max(worst, abs(s))
    return worst


def test_slope_fit_recovers_a_power_law_and_its_interval_can_exclude_a_wrong_order() -> None:
    x = np.tile(TS, 3)
    group = np.repeat(["a", "b", "c"], len(TS))
    level = np.repeat([1.0, 3.0, 0.2], len(TS))  # one intercept per group
    exact = loglog_slope(x, level * x**1.5, group)
    assert exact.slope == pytest.approx(1.5, abs=1e-12) and exact.high - exact.low < 1e-9
    rng = np.random.default_rng(3)
    noisy = loglog_slope(x, level * x**1.5 * np.exp(rng.normal(0.0, 0.05, len(x))), group)
    # 5 % scatter over a factor 16: the slope's standard error is about 0.05 / (sd(log x) sqrt(n)) = 0.013
    assert noisy.contains(1.5) and not noisy.contains(1.0) and not noisy.contains(2.0)
    assert verdict(noisy, 1.5) == "holds" and verdict(noisy, 1.0) == "departs"
    assert verdict(exact, 1.5 + NEAR / 2) == f"holds to {NEAR:g}"
    # a single intercept for groups at different levels inflates the interval: the groups matter
    pooled = loglog_slope(x, level * x**1.5)
    assert pooled.high - pooled.low > 10 * (noisy.high - noisy.low)


def test_sampled_laws_have_the_theorys_orders_on_a_known_loop() -> None:
    """Sign: sup |s| = O(T_s); super-twisting: O(T_s^2) (Levant 2007); implicit: T_s |d| = O(T_s)
    against a disturbance that does not vanish, O(T_s^2) against one that scales with T_s (the
    zero-order hold's, MODEL §13)."""
    got = {law: loglog_slope(TS, [_loop(law, ts) for ts in TS]) for law in ("sign", "sta", "implicit")}
    assert got["sign"].contains(1.0), got["sign"]
    assert got["sta"].contains(2.0), got["sta"]
    # implicit: sup |s| is T_s times the largest |d| the samples meet, so the slope is 1 to the
    # sampling of the sine's peak (1e-3)
    assert abs(got["implicit"].slope - 1.0) < 1e-3, got["implicit"]
    scaled = loglog_slope(TS, [_loop("implicit", ts, d_scale=ts / 1e-3) for ts in TS])
    assert abs(scaled.slope - 2.0) < 1e-3, scaled
    # and a law that is not of order 1 is told apart from one that is
    assert not got["sta"].contains(1.0) and not got["sign"].contains(2.0)


def test_implicit_law_leaves_exactly_the_periods_disturbance() -> None:
    """Inside its layer the implicit law cancels s in one period, so s_{k+1} is the disturbance's
    integral over the period: T_s d for a constant d, to rounding."""
    ts, d = 1e-3, 3.0
    s = 0.01
    for _ in range(200):
        s = s - ts * G * KGAIN * np.clip(s / (ts * G * KGAIN), -1.0, 1.0) + ts * d
    assert s == pytest.approx(ts * d, rel=1e-12)
    sign, late = 0.01, []
    for _ in range(200):
        sign = sign - ts * G * KGAIN * np.sign(sign) + ts * d
        late.append(abs(sign))
    # while the explicit sign law chatters on steps of T_s (g K -+ d): half of one is 2.8 T_s d
    assert max(late[-20:]) > 0.5 * ts * (G * KGAIN - d) > 2 * ts * d


def test_reaching_time_meets_its_bound_on_a_known_loop() -> None:
    """M11 ds/dt = -K sign(s) + Delta, |Delta| <= D: from s(0) the surface is reached at
    |s(0)| M11 / (K - Delta) exactly for a constant Delta, within Slotine and Li's bound
    |s(0)| M11 / (K - D); the layer |s| <= eps is reached eps M11 / (K - Delta) earlier."""
    m11, k, d_bound, ts = 0.05, 1.0, 0.4, 1e-3
    s0 = -0.6
    for delta in (0.0, 0.25, -0.4):  # -0.4: the disturbance at its bound, against the reaching
        t = np.arange(0.0, 0.2, ts)
        rate = (k + delta) / m11  # s < 0: the switching term pushes s up at K / M11, Delta adds to it
        s = s0 + rate * t
        exact = abs(s0) / rate
        # interpolated between samples: exact for a ramp (to rounding)
        assert reaching_time(t, s) == pytest.approx(exact, rel=1e-9)
        assert reaching_time(t, s, layer=0.05) == pytest.approx((abs(s0) - 0.05) / rate, rel=1e-9)
        assert reaching_time(t, s) <= reaching_bound(s0, m11, k, d_bound) * (1 + 1e-12)
    # the bound is attained when the disturbance is at its bound against the motion
    assert reaching_bound(s0, m11, k, d_bound) == pytest.approx(abs(s0) * m11 / (k - d_bound), rel=1e-12)
    assert reaching_bound(s0, m11, k, k) == math.inf  # no reaching rate left
    assert math.isnan(reaching_time(np.arange(3.0), np.array([-1.0, -0.5, -0.2])))  # never reached


def _layer_loop(eps: float, lam: float, delta, t_end: float = 1.0, h: float = 1e-5) -> tuple[np.ndarray, ...]:
    """A joint as a double integrator under the saturated law, in its error coordinates:
    de/dt = s - lam e, ds/dt = -(K / M) sat(s / eps) + delta(t), by RK4 at the step h (the layer is a
    continuous-time law). From e = -0.02 rad at rest (s = -0.6 rad/s, outside the layer; the
    disturbances below push towards it, so it is reached within 30 ms)."""
    rate = KGAIN * G  # K / M [rad/s^2]

    def f(t, e, s):
        return s - lam * e, -rate * np.clip(s / eps, -1.0, 1.0) + delta(t)

    n = int(round(t_end / h))
    t, e, s = 0.0, -0.02, -lam * 0.02
    out = np.empty((n, 3))
    for k in range(n):
        a = f(t, e, s)
        b = f(t + h / 2, e + h / 2 * a[0], s + h / 2 * a[1])
        c = f(t + h / 2, e + h / 2 * b[0], s + h / 2 * b[1])
        d = f(t + h, e + h * c[0], s + h * c[1])
        e += h / 6 * (a[0] + 2 * b[0] + 2 * c[0] + d[0])
        s += h / 6 * (a[1] + 2 * b[1] + 2 * c[1] + d[1])
        t += h
        out[k] = (t, e, s)
    return out[:, 0], out[:, 1], out[:, 2]


def test_boundary_layer_keeps_the_error_within_eps_over_lam_and_no_less() -> None:
    """Slotine and Li: once |s| <= eps, |e| <= eps / lam after the transient. A constant disturbance
    at 99 % of the switching term's reach holds s at 0.99 eps inside the layer, so e settles at
    0.99 eps / lam: the bound is attained, and half of it (or any bound below 0.99 of it) fails. A
    sinusoidal one (90 % of the reach) keeps both inside. Tolerances: RK4 at 1e-5 s is exact to
    ~1e-12 here; the transient from e = -0.02 decays as exp(-lam t), below 1e-9 rad by 0.5 s."""
    eps, lam = 0.05, 30.0
    bound = layer_error_bound(eps, lam)
    assert bound == pytest.approx(eps / lam, rel=1e-15)
    np.testing.assert_allclose(layer_error_bound(eps, np.array([30.0, 60.0])), [eps / 30.0, eps / 60.0], rtol=1e-15)
    rate = KGAIN * G
    for delta, share in ((lambda t: 0.99 * rate, 0.99), (lambda t: 0.9 * rate * math.sin(40.0 * t), 0.9)):
        t, e, s = _layer_loop(eps, lam, delta)
        late = t >= 0.5
        assert np.abs(s[late]).max() <= share * eps * (1 + 1e-9)  # |s| <= eps, held at share * eps
        assert np.abs(e[late]).max() <= bound * (1 + 1e-9)
    # the constant case attains the bound: a bound of half of it would fail
    t, e, s = _layer_loop(eps, lam, lambda t: 0.99 * rate)
    worst = np.abs(e[t >= 0.5]).max()
    assert worst == pytest.approx(0.99 * bound, rel=1e-6)
    assert worst > 0.5 * bound


def _sta_loop(x1: float, x2: float, k1: float = 15.0, k2: float = 110.0, h: float = 2e-6, t_end: float = 0.6):
    """The unperturbed super-twisting algorithm in continuous time (explicit Euler at 2 us; the
    sampled chattering it leaves, ~k2 h, is far below the thresholds read)."""
    n = int(round(t_end / h))
    out = np.empty((n, 3))
    for k in range(n):
        d1 = -k1 * math.sqrt(abs(x1)) * math.copysign(1.0, x1) + x2 if x1 != 0.0 else x2
        d2 = -k2 * np.sign(x1)
        x1, x2 = x1 + h * d1, x2 + h * d2
        out[k] = ((k + 1) * h, x1, x2)
    return out[:, 0], out[:, 1], out[:, 2]


def test_super_twisting_converges_within_its_lyapunov_bound_which_its_decay_rate_makes_tight() -> None:
    """Moreno and Osorio's V decays at dV/dt <= -gamma V^(1/2): along simulated trajectories the
    inequality holds everywhere and is nearly attained (gamma is the exact minimum over directions, so
    a gamma 10 % larger fails), and the convergence time is within 2 V(x0)^(1/2) / gamma. The published
    gamma is below the exact one. 1e-6 rad/s on x1 and 1e-3 on x2: converged, above the Euler step's
    chattering (~k2 h = 2e-4 on x2, k2 h^2 on x1)."""
    k1, k2 = 15.0, 110.0
    gamma, paper = sta_decay_rate(k1, k2)
    assert 0.0 < paper < gamma
    p = 0.5 * np.array([[4 * k2 + k1**2, -k1], [-k1, 2.0]])
    q = 0.5 * k1 * np.array([[2 * k2 + k1**2, -k1], [-k1, 1.0]])
    a = np.array([[-k1 / 2, 0.5], [-k2, 0.0]])
    np.testing.assert_allclose(a.T @ p + p @ a, -q, atol=1e-12)  # the forms belong together
    ratios, shares = [], []
    for x1, x2 in ((-0.6, 0.0), (0.6, 0.0), (0.1, 5.0), (0.1, -5.0), (0.0, 10.0)):
        t, y1, y2 = _sta_loop(x1, x2)
        z = np.stack([np.sqrt(np.abs(y1)) * np.sign(y1), y2])
        v = np.einsum("in,ij,jn->n", z, p, z)
        vdot = -np.einsum("in,ij,jn->n", z, q, z) / np.maximum(np.abs(z[0]), 1e-300)
        moving = (np.abs(y1) > 1e-4) & (t < 0.05)  # before convergence, off the axis x1 = 0
        ratios.append(np.min(-vdot[moving] / (gamma * np.sqrt(v[moving]))))
        done = np.flatnonzero((np.abs(y1) > 1e-6) | (np.abs(y2) > 1e-3))
        converged = t[done[-1]] if done.size else 0.0
        bound = sta_reaching_bound(k1, k2, x1, x2)
        assert converged <= bound
        shares.append(converged / bound)
        assert sta_reaching_bound(k1, k2, x1, x2, published=True) > bound
    assert min(ratios) >= 1.0 - 1e-9  # dV/dt <= -gamma V^(1/2) on every trajectory
    assert min(ratios) < 1.1  # and nearly attained: a gamma 10 % larger would not hold
    # from s(0) = -0.6 at rest the bound is within 2.5x of the time (0.42 measured), not vacuous
    assert shares[0] > 0.4
    # homogeneity: (x1, x2) -> (4 x1, 2 x2) doubles the bound, as it doubles the time
    assert sta_reaching_bound(k1, k2, -2.4, 0.0) == pytest.approx(2 * sta_reaching_bound(k1, k2, -0.6, 0.0))


def test_settling_time_is_the_last_exit_from_the_band() -> None:
    t = np.linspace(0.0, 1.0, 11)
    s = np.array([1.0, -0.5, 0.3, -0.2, 0.05, 0.02, -0.01, 0.0, 0.0, 0.0, 0.0])
    # |s| leaves the band 0.1 last between t = 0.3 (0.2) and 0.4 (0.05): at 0.3 + 0.1 * 0.1 / 0.15
    assert settling_time(t, s, 0.1) == pytest.approx(0.3 + 0.1 * 0.1 / 0.15, rel=1e-12)
    assert settling_time(t, s, 2.0) == 0.0
    assert math.isnan(settling_time(t, np.ones(11), 0.5))


def _relay_lag(ts: float, mu: float, n: int = 40000) -> tuple[float, float]:
    """Amplitude and frequency of the sampled relay through a first-order lag into an integrator."""
    a = math.exp(-ts / mu)
    s, tm = 1e-3, 0.0
    out = np.empty(n)
    for k in range(n):
        tc = KGAIN * np.sign(s)  # held over the period; the lag solved exactly
        s -= G * (tc * ts + (tm - tc) * mu * (1.0 - a))
        tm = tc + (tm - tc) * a
        out[k] = s
    late = out[n // 2 :]
    flips = np.flatnonzero(np.diff(np.sign(late)) != 0)
    return float(np.abs(late).max()), math.pi / (ts * float(np.mean(np.diff(flips))))


@pytest.mark.parametrize("ts", [1e-4, 1e-3])
def test_harmonic_balance_of_the_sampled_relay_through_a_lag(ts: float) -> None:
    """The describing-function prediction against the exact sampled loop, mu = 10 to 160 T_s.

    The amplitude does not grow with mu (harmonic balance: 2 g K T_s / pi for mu >> T_s), so the
    O(mu) law does not hold for a first-order lag: the sampling sets the chattering. Tolerances: the
    sampled loop settles on one of several coexisting cycles, each a whole number of periods per
    half cycle (pi (mu / (2 T_s))^(1/2) = 7 to 28 of them here), which a single sinusoid cannot tell
    apart; on this grid they lie 0.70 to 1.32 times the predicted amplitude and 0.88 to 1.25 times
    its frequency, hence 35 % and 30 %.
    """
    mus = ts * np.array([10.0, 20.0, 40.0, 80.0, 160.0])
    amps = []
    for mu in mus:
        amp, omega = relay_lag_cycle(G, KGAIN, ts, mu)
        got_amp, got_omega = _relay_lag(ts, mu, 60000)
        assert got_amp == pytest.approx(amp, rel=0.35), mu
        assert got_omega == pytest.approx(omega, rel=0.30), mu
        assert amp == pytest.approx(2 * G * KGAIN * ts / math.pi, rel=0.05)  # mu >> T_s: no mu in it
        assert omega == pytest.approx(math.sqrt(2.0 / (mu * ts)), rel=0.15)
        amps.append(got_amp)
    # over a factor 16 in mu the measured amplitude moves by at most the cycles' spread: far from O(mu)
    assert abs(loglog_slope(mus, np.array(amps)).slope) < 0.2


def _sim(ctrl: str, ts: float) -> object:
    sub = max(1, int(round(ts / 1.25e-4)))  # the integration step fixed at 0.125 ms
    return simulate(compose([f"controller={ctrl}", f"sim.dt={ts}", f"sim.substeps={sub}", "sim.duration=0.6"]))


def test_sliding_accuracy_metric_is_the_largest_late_s_and_scales_as_the_theory_says() -> None:
    """sacc{ij} is max |s| over the second half; on the arm, doubling T_s doubles the sign law's
    (joint 1 is decoupled in M: a one-dimensional sampled relay) and quadruples super-twisting's."""
    runs = {(c, ts): _sim(c, ts) for c in ("smc", "sta") for ts in (1e-3, 2e-3)}
    r = runs[("smc", 1e-3)]
    d = np.asarray(r.data)
    t = d[:, K.C_T]
    late = t >= 0.5 * t[-1]
    for j, ij in enumerate(K.JOINTS):
        assert r.metrics[f"sacc{ij}"] == float(np.max(np.abs(d[late, K.C_S + j])))
    # Ratios over one doubling: the study's per-joint slopes are within 0.02 of 1 for joint 1 and of
    # 2 for every joint of super-twisting (2^0.1 = 7 % is the NEAR band); 10 % leaves room for 0.6 s.
    for ij in ("11", "21"):
        ratio = runs[("smc", 2e-3)].metrics[f"sacc{ij}"] / runs[("smc", 1e-3)].metrics[f"sacc{ij}"]
        assert ratio == pytest.approx(2.0, rel=0.10), ij
    for ij in K.JOINTS:
        ratio = runs[("sta", 2e-3)].metrics[f"sacc{ij}"] / runs[("sta", 1e-3)].metrics[f"sacc{ij}"]
        assert ratio == pytest.approx(4.0, rel=0.10), ij


_SHORT = "sim.duration=0.6 timeseries=false rerun=off"  # 0.6 s: the second half is past reaching
_D = ",".join("[" + ",".join([v] * 6) + "]" for v in ("0", "0.25", "0.5"))  # the torques on every joint
_STEP = "disturbance.joint_torque_start=0.1 sim.duration=0.8 rerun=off"
_PUSH = "disturbance.pulse_start=0.1 disturbance.pulse_duration=10 sim.duration=0.8 rerun=off"
_LAG = "actuator=motor actuator.time_constant=[2.0e-3,2.0e-3,2.0e-3] sim.dt=0.0001 sim.substeps=1"
STUDY = f"""\
description: a small smc_theory
sweeps:
  ts_1ms: controller=smc,smc_implicit,sta sim.dt=0.001 sim.substeps=8 {_SHORT}
  ts_2ms: controller=smc,smc_implicit,sta sim.dt=0.002 sim.substeps=16 {_SHORT}
  ts_4ms: controller=smc,smc_implicit,sta sim.dt=0.004 sim.substeps=32 {_SHORT}
  integrator: controller=sta sim.dt=0.001 sim.substeps=4 {_SHORT}
  layer: controller=smc_sat controller.eps=0.02,0.2 sensor=encoder sim.seed=0,1 {_SHORT}
  reach: controller=smc,sta sim.initial_offset=[0.02,-0.01,0.01] sim.duration=0.4 rerun=off
  matched: controller=smc_sat disturbance=joint_torque disturbance.joint_torque={_D} {_STEP}
  unmatched: controller=smc_implicit disturbance=force_pulse disturbance.pulse_force=[0,0,0],[0,0,-1],[0,0,-2] {_PUSH}
  relay_joint: controller=smc {_LAG} sim.duration=0.3 rerun=off
  sampling_floor: controller=smc_sat controller.eps=0.01 {_SHORT}
"""


def test_the_report_section_is_built_from_what_the_runs_wrote(tmp_path: Path) -> None:
    (tmp_path / "mini.yaml").write_text(STUDY)
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    cmd = [str(Path(sys.executable).parent / "dualarm-study"), str(tmp_path / "mini.yaml"), "--out", str(tmp_path)]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = tmp_path / "mini" / "report"
    text = (report / "report.md").read_text()
    assert "## Sliding-mode theory, checked" in text and "### The implicit sign SMC" in text
    assert "### Reaching" in text
    assert (report / "figures" / "theory_ts.png").is_file()
    table = pd.read_csv(report / "theory.csv")
    fits = table[table["check"] == "T_s, exact model"].set_index("controller")
    assert set(fits.index) == {"smc", "smc_implicit", "sta"}
    assert abs(fits.loc["sta", "slope"] - 2.0) < NEAR  # the law's order, from the runs' rows
    assert fits.loc["sta", "low"] <= fits.loc["sta", "slope"] <= fits.loc["sta", "high"]
    reach = table[table["check"] == "reaching"]
    assert len(reach) == 4 and set(reach["verdict"]) == {"holds"}  # arm 1 and 2's joint 1, sign and STA
    sign, sta = reach[reach["controller"] == "smc"], reach[reach["controller"] == "sta"]
    # the exact model: the bound is tight, within the hold's lam K T_s / 2 = 1.5 % of K
    assert ((sign["ratio"] > 0.97) & (sign["ratio"] <= 1.0)).all()
    # super-twisting: its convergence against Moreno and Osorio's bound from s(0) = -0.6, w(0) = 0
    assert np.allclose(sta["bound"], sta_reaching_bound(15.0, 110.0, -0.6), rtol=1e-9)
    assert (sta["ratio"] < 1.0).all() and (sta["ratio"] > 0.3).all()  # 0.42 on the double integrator
    # matched: the boundary layer's shift is -eps d / (K lam) to 1 % (tests/test_invariance.py)
    matched = table[table["check"] == "matched disturbance"].set_index("controller")
    assert matched.loc["smc_sat", "predicted"] == pytest.approx(-0.05 / 30.0, rel=1e-12)
    assert matched.loc["smc_sat", "agreement"] < 0.01 and matched.loc["smc_sat", "verdict"].startswith("holds")
    unmatched = table[table["check"] == "unmatched disturbance"].set_index("controller")
    assert unmatched.loc["smc_implicit", "slope"] == pytest.approx(1.0 / (2 * 5000.0), rel=0.01)  # 1 / (2 k_t)
    assert (
        "### Matched and unmatched disturbances" in text and (report / "figures" / "theory_disturbance.png").is_file()
    )
    relay = table[table["check"] == "harmonic balance"]
    assert len(relay) == 2 and "### Harmonic balance on the arm" in text
    # on one joint the sampled cycles lie 0.70 to 1.32 times the amplitude, 0.88 to 1.25 the frequency
    assert (relay["amplitude_agreement"].abs() < 0.35).all() and (relay["omega_agreement"].abs() < 0.30).all()
    floor = table[table["check"] == "boundary layer floor"]
    assert len(floor) == 1 and floor["s_worst"].iloc[0] > 1.0  # the sampled layer breaks its band at 0.01
    step = table[table["check"] == "integration step"]
    assert list(step["controller"]) == ["sta"] and step["change"].iloc[0] < 0.05
    # the layer's worst ratios, recomputed from the metrics rows the runs wrote
    metrics, _ = read_metrics(tmp_path / "mini")
    layer = table[table["check"] == "boundary layer"].set_index("eps")
    assert "### The boundary layer" in text and (report / "figures" / "theory_layer.png").is_file()
    for eps in (0.02, 0.2):
        runs = metrics[(metrics["scenario"] == "layer") & (metrics["controller.eps"].astype(float) == eps)]
        assert len(runs) == 2
        worst = float(runs[[f"sacc{ij}" for ij in K.JOINTS]].astype(float).to_numpy().max()) / eps
        assert layer.loc[eps, "s_worst"] == pytest.approx(worst, rel=1e-12)
        assert layer.loc[eps, "runs"] == 2
