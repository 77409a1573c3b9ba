"""The object-level controllers (docs/model.md §14): their law against its formulas in numpy,
the internal force's designed response, and the closed loop on the circle."""

import dataclasses

import numpy as np
import pytest

from dualarm import ArmConfig, Config, schema, simulate
from dualarm.controllers import object_impedance, object_law
from dualarm.controllers.law import evaluate
from dualarm.model import arm as armmod
from dualarm.sim import inputs

IMP = dict(kind="object_impedance", name="object_impedance")
OSMC = dict(kind="object_smc", name="object_smc")
DT = 1e-3  # [s] the control period the law integrates its state over
# Both sides sum the same O(10) N m terms in another order (and the law under fast-math);
# round-off is ~1e-14 N m, and J^-1 near the paths' poses (cond < 1e2) keeps it below 1e-12.
ATOL = 1e-9


def _cfg(controller: dict, **kw) -> Config:
    return Config().replace(controller=controller, **kw)


def _expected(cfg: Config, qm, qdm, qr, qdr, qddr, fhat):
    """tau of both arms and the new integral state from the unit's docstring, in numpy."""
    c = cfg.controller
    s = cfg.uncertainty.link_mass_scale
    mdl = ArmConfig(m2=cfg.arm.m2 * s, m3=cfg.arm.m3 * s)
    m_o, k_e, c_e, k_t, c_t, f_d = object_impedance.model(cfg)
    g = cfg.sim.gravity
    arms = [slice(0, 3), slice(3, 6)]
    p = [armmod.fk(qm[a], mdl) for a in arms]
    v = [armmod.jacobian(qm[a], mdl) @ qdm[a] for a in arms]
    jd = [armmod.jacobian_dot_qd(qm[a], qdm[a], mdl) for a in arms]
    pr = [armmod.fk(qr[a], mdl) for a in arms]
    vr = [armmod.jacobian(qr[a], mdl) @ qdr[a] for a in arms]
    ar = [armmod.jacobian(qr[a], mdl) @ qddr[a] + armmod.jacobian_dot_qd(qr[a], qdr[a], mdl) for a in arms]
    e = 0.5 * (pr[0] + pr[1]) - 0.5 * (p[0] + p[1])
    de = 0.5 * (vr[0] + vr[1]) - 0.5 * (v[0] + v[1])
    phi = lambda x, eps: np.clip(x / eps, -1.0, 1.0)  # noqa: E731  (sat, the object_smc default)
    if c.kind == "object_smc":
        lam, k = np.asarray(c.lam), np.asarray(c.k)
        a_abs = 0.5 * (ar[0] + ar[1]) + lam * de + k * phi(de + lam * e, c.eps)
    else:
        a_abs = 0.5 * (ar[0] + ar[1]) + (np.asarray(c.damping) * de + np.asarray(c.stiffness) * e) / c.mass
    f1, f2 = fhat[:3], fhat[3:]
    squeeze = f_d
    if c.squeeze == "adaptive":
        wx = f1[0] + f2[0]
        need = max(np.hypot(*f1[1:]) / c.mu - wx / 2, np.hypot(*f2[1:]) / c.mu + wx / 2) + c.squeeze_margin
        squeeze = min(max(need, f_d), c.squeeze_max)
    w = m_o * (a_abs + [0, 0, g])
    share = _share(cfg, mdl, qm, fhat, squeeze, w, qdm, a_abs) if c.distribution != "share" else c.share
    fi_d = np.array([squeeze, *((share - 0.5) * w)[1:]])
    ef = fi_d - 0.5 * (f1 - f2)
    if np.hypot(*f1[1:]) >= c.mu * abs(f1[0]) or np.hypot(*f2[1:]) >= c.mu * abs(f2[0]):
        ef[1:] = 0.0  # a contact on its friction cone: the tangential loop holds
    integral = ef * DT
    if c.kind == "object_smc":
        rate = c.lam_f * ef + c.k_f * phi(ef + c.lam_f * integral, c.eps_f)
    else:
        rate = 2 * c.force_omega * ef + c.force_omega**2 * integral
    kk, cc = np.array([k_e, k_t, k_t]), np.array([c_e, c_t, c_t])
    a_rel = (-2.0 * rate - kk * (v[1] - v[0])) / cc
    if c.tangential == "position":  # across the normal the relative position, by the object loop's law
        e_r = (pr[1] - pr[0]) - (p[1] - p[0])
        de_r = (vr[1] - vr[0]) - (v[1] - v[0])
        if c.kind == "object_smc":
            a_pos = ar[1] - ar[0] + lam * de_r + k * phi(de_r + lam * e_r, c.eps)
        else:
            a_pos = ar[1] - ar[0] + (np.asarray(c.damping) * de_r + np.asarray(c.stiffness) * e_r) / c.mass
        a_rel[1:] = a_pos[1:]
        integral[1:] = 0.0  # no force loop across the normal: its integrals stay where they were
    tau = np.zeros(6)
    for i, (a, half) in enumerate(zip(arms, (-0.5, 0.5), strict=True)):
        acc = np.linalg.solve(armmod.jacobian(qm[a], mdl), a_abs + half * a_rel - jd[i])
        M = armmod.mass_matrix(qm[a], mdl)
        C = armmod.coriolis_matrix(qm[a], qdm[a], mdl)
        tau[a] = (M @ acc + C @ qdm[a] + armmod.gravity(qm[a], mdl, g)
                  + armmod.jacobian(qm[a], mdl).T @ fhat[a])  # fmt: skip
    return tau, integral


def _share(cfg: Config, mdl: ArmConfig, qm, fhat, squeeze: float, w, qdm=None, a_abs=None) -> float:
    """Arm 1's share by capacity or for the least peak torque, from the unit's docstring."""
    c = cfg.controller
    J = [armmod.jacobian(qm[:3], mdl), armmod.jacobian(qm[3:], mdl)]
    wt = np.array([0.0, w[1], w[2]])
    wx = fhat[0] + fhat[3]
    cap = c.mu * (squeeze + 0.5 * wx - c.squeeze_margin), c.mu * (squeeze - 0.5 * wx - c.squeeze_margin)
    n = np.linalg.norm(wt)
    lo, hi = max(0.0, 1 - cap[1] / n), min(1.0, cap[0] / n)
    if lo > hi:  # more load than both cones hold: filled in proportion
        return float(np.clip(cap[0] / (cap[0] + cap[1]), 0.0, 1.0))
    if c.distribution == "capacity":
        t = [np.linalg.norm(Ji.T @ (wt / n)) for Ji in J]
        return float(np.clip(t[1] / (t[0] + t[1]), lo, hi))
    qdm = np.zeros(6) if qdm is None else qdm
    a_abs = np.zeros(3) if a_abs is None else a_abs
    g = []  # each arm's inverse dynamics at the object's commanded acceleration
    for i, a in enumerate((slice(0, 3), slice(3, 6))):
        acc = np.linalg.solve(J[i], a_abs - armmod.jacobian_dot_qd(qm[a], qdm[a], mdl))
        g.append(armmod.mass_matrix(qm[a], mdl) @ acc + armmod.coriolis_matrix(qm[a], qdm[a], mdl) @ qdm[a]
                 + armmod.gravity(qm[a], mdl, cfg.sim.gravity))  # fmt: skip
    fn = np.array([squeeze + 0.5 * wx, 0, 0]), np.array([-(squeeze - 0.5 * wx), 0, 0])
    a = np.concatenate([g[0] + J[0].T @ fn[0], g[1] + J[1].T @ (fn[1] + wt)])
    b = np.concatenate([J[0].T @ wt, -J[1].T @ wt])
    return object_law.peak_torque_share(tuple(a), tuple(b), lo, hi)


CASES = [
    (IMP, {}),
    (dict(IMP, share=0.8), {"uncertainty": "model_error"}),
    (dict(IMP, squeeze="adaptive"), {}),
    (OSMC, {}),
    (dict(OSMC, share=0.3, squeeze="adaptive"), {"uncertainty": "model_error"}),
    (dict(IMP, distribution="capacity"), {}),
    (dict(OSMC, distribution="peak_torque", squeeze="adaptive"), {"uncertainty": "model_error"}),
    (dict(IMP, tangential="position"), {"uncertainty": "model_error"}),
    (dict(OSMC, tangential="position", squeeze="adaptive"), {}),
]


@pytest.mark.parametrize(("controller", "extra"), CASES, ids=["imp", "imp_share_model", "imp_adaptive", "smc",
                                                              "smc_share_adaptive_model", "imp_capacity",
                                                              "smc_peak_adaptive_model", "imp_position_model",
                                                              "smc_position_adaptive"])  # fmt: skip
def test_object_law_matches_its_formula(controller: dict, extra: dict) -> None:
    rng = np.random.default_rng(11)
    cfg = _cfg(controller)
    if extra:
        cfg = cfg.replace(uncertainty=dict(name="model_error", link_mass_scale=0.8, payload_scale=0.8))
    packed = inputs._pack(cfg)
    ref = inputs.reference(cfg, np.array([0.0, 1.0]))
    qr, qdr, qddr = ref["q"][1], ref["qd"][1], ref["qdd"][1]
    sliding = 0
    for _ in range(8):
        qm = qr + rng.normal(scale=0.01, size=6)
        qdm = qdr + rng.normal(scale=0.1, size=6)
        # forces near a held object's: a 5 N squeeze and half the weight each, perturbed;
        # a large tangential load makes the adaptive squeeze rise above 5 N
        fhat = np.array([5.0, 0.0, 4.9, -5.0, 0.0, 4.9]) + rng.normal(scale=2.0, size=6)
        cone = max(np.hypot(*fhat[1:3]) / abs(fhat[0]), np.hypot(*fhat[4:]) / abs(fhat[3]))
        sliding += cone >= cfg.controller.mu
        state = np.zeros(3)
        tau, _ = evaluate(packed["law"], packed["Ph"], packed["G"], qm, qdm, qr, qdr, qddr, fhat, state, DT)
        want, integral = _expected(cfg, qm, qdm, qr, qdr, qddr, fhat)
        assert np.allclose(tau, want, rtol=0.0, atol=ATOL)
        assert np.allclose(state, integral, rtol=0.0, atol=1e-15)
    assert 0 < sliding < 8  # both branches of the friction cone were taken


def test_load_share_changes_the_torques_as_its_formula_says_and_not_the_squeeze_set_point() -> None:
    """Only the tangential internal force's set point moves, by (share - 1/2) m^ (a + g e_z)."""
    ref = inputs.reference(Config(), np.array([0.0]))
    args = (ref["q"][0], np.zeros(6), ref["q"][0], np.zeros(6), np.zeros(6), np.array([5.0, 0, 4.905, -5.0, 0, 4.905]))
    out = {}
    for share in (0.5, 0.8):
        cfg = _cfg(dict(IMP, share=share))
        p = inputs._pack(cfg)
        out[share] = evaluate(p["law"], p["Ph"], p["G"], *args, np.zeros(3), DT)[0]
    cfg = Config()
    m_o, k_e, c_e, k_t, c_t, _ = object_impedance.model(cfg)
    d_fz = (0.8 - 0.5) * m_o * cfg.sim.gravity  # the tangential set point's change [N]
    omega = object_impedance.ObjectImpedanceConfig().force_omega
    d_rate = (2 * omega + omega**2 * DT) * d_fz
    d_arel = np.array([0.0, 0.0, -2.0 * d_rate / c_t])  # no change along x: the squeeze is kept
    for i, half in enumerate((-0.5, 0.5)):
        q = args[0][3 * i : 3 * i + 3]
        d_tau = armmod.mass_matrix(q) @ np.linalg.solve(armmod.jacobian(q), half * d_arel)
        assert np.allclose(out[0.8][3 * i : 3 * i + 3] - out[0.5][3 * i : 3 * i + 3], d_tau, atol=ATOL)


def _col(out: np.ndarray, name: str) -> np.ndarray:
    return out[:, schema.COLUMNS.index(name)]


def test_internal_force_follows_its_designed_response_from_rest() -> None:
    """Object at rest, exact model: a 1 N squeeze deficit decays as e0 (1 - w t) exp(-w t)."""
    cfg = _cfg(IMP, path=dict(kind="circle", name="circle", lap_time=1e6), sim=dict(duration=0.3))
    prep = inputs.prepare(cfg)
    x = prep.x0.copy()
    # open the grip by 1 mm at each contact (both end-effectors outward): 0.5 N less per contact
    # at k_e = 500 N/m; symmetric, so the object stays where it is
    bx = cfg.arm.base_separation / 2
    for a, (base, side) in enumerate(((-bx, -1.0), (bx, 1.0))):
        p = armmod.fk(x[3 * a : 3 * a + 3], cfg.arm) + [base, 0, 0]
        x[3 * a : 3 * a + 3] = armmod.ik(p + [side * 1e-3, 0, 0] - [base, 0, 0], cfg.arm, elbow=cfg.arm.elbow)
    prep.x0 = inputs.anchored_state(cfg, x)
    xs, aux, cs = prep.state()
    out = np.zeros((prep.n, schema.N_COLS))
    status, rows, _ = prep.run(xs, aux, cs, 0, prep.n, out)
    assert status == 0 and rows == prep.n
    t = _col(out, "t")
    err = cfg.object.squeeze_force - 0.5 * (_col(out, "f1_n") + _col(out, "f2_n"))
    e0 = err[0]
    assert e0 == pytest.approx(cfg.object.k_e * 1e-3, rel=1e-3)  # the grip opened as intended
    w = cfg.controller.force_omega
    design = e0 * (1 - w * t) * np.exp(-w * t)
    # sampled at T_s with the force rate held over a period, the response lags by about one
    # period: |e(t) - e(t - T_s)| <= e0 w T_s (2 w T_s = 4 % of e0 leaves room for that)
    tol = 2 * w * DT * abs(e0)
    assert np.abs(err - design).max() < tol
    # the test can fail: the response of half the bandwidth is far outside that band
    slow = e0 * (1 - w / 2 * t) * np.exp(-w / 2 * t)
    assert np.abs(err - slow).max() > 5 * tol


# share 0.6: arm 1 carries 5.9 N of the weight, inside its friction cone mu F_n = 7.5 N (0.75
# would put 7.4 N on it and slide at the first acceleration: a limit of the grip)
@pytest.mark.parametrize("controller", [IMP, dict(IMP, share=0.6), OSMC], ids=["imp", "imp_share", "smc"])
def test_squeeze_settles_at_its_set_point_on_the_circle(controller: dict) -> None:
    cfg = _cfg(controller)
    res = simulate(cfg)
    assert res.status == "ok"
    f_int = 0.5 * (res["f1_n"] + res["f2_n"])
    hold = res["t"] >= 4.5  # the path is at rest from 4 s
    # integral action leaves no static error: after 0.5 s at rest the lap's error (below
    # 5e-3 N) is down by (1 + w t) exp(-w t) < 1e-3 at w = 20 rad/s
    assert np.abs(f_int[hold] - cfg.object.squeeze_force).max() < 1e-5
    # over the lap, the object's accelerations reach the loop only through sampling; half of
    # the 0.01 N target of the comparison is a bound computed torque's 0.0015 N would also meet
    assert res.metrics["squeeze_rms_N"] < 5e-3
    # the weight is shared as asked: arm 1 carries `share` of it (the tangential z forces)
    share = cfg.controller.share
    tz = res["f1_tz"][hold] / (res["f1_tz"][hold] + res["f2_tz"][hold])
    assert np.allclose(tz, share, atol=1e-4)  # static: the force loop's residual over the weight


def test_object_controllers_need_the_wrist_force_sensors() -> None:
    from dualarm.params import ConfigError

    with pytest.raises(ConfigError, match="force_feedforward"):
        _cfg(dict(IMP, force_feedforward="desired"))
    with pytest.raises(ConfigError, match="share"):
        _cfg(dict(IMP, share=1.5))
    with pytest.raises(ConfigError, match="controller.distribution"):  # position across: the grasp shares
        _cfg(dict(IMP, tangential="position", distribution="capacity"))
    with pytest.raises(ConfigError, match="controller.tangential"):
        _cfg(dict(IMP, tangential="stiff"))
    assert dataclasses.is_dataclass(Config().replace(controller=OSMC).controller)


@pytest.mark.parametrize("controller", [dict(IMP, share=0.6), dict(OSMC, share=0.4)], ids=["imp", "smc"])
def test_held_object_reaches_the_analytic_contact_forces(controller: dict) -> None:
    """At rest the forces are what statics says: F_n = F_d at both contacts (no x load) and the
    weight shared as asked, arm 1 carrying ``share`` m g, with no force along y."""
    cfg = _cfg(controller, path=dict(kind="circle", name="circle", lap_time=1e6), sim=dict(duration=2.0))
    res = simulate(cfg)
    assert res.status == "ok"
    mg = cfg.payload.mass * cfg.sim.gravity
    share = cfg.controller.share
    want = {"f1_n": 5.0, "f2_n": 5.0, "f1_tz": share * mg, "f2_tz": (1 - share) * mg, "f1_ty": 0.0, "f2_ty": 0.0}
    # the path's lap of 1e6 s moves the object by 1e-17 m in 2 s, and the loops' transients
    # have decayed by exp(-20 rad/s x 2 s) = 4e-18 from their O(1e-2) N start: 1e-9 N is what
    # the equilibrium leaves above round-off on forces of 5 N
    for name, value in want.items():
        assert res[name][-1] == pytest.approx(value, abs=1e-9), name


def test_peak_torque_share_is_the_minimax_of_the_lines() -> None:
    """Against a brute-force search: the returned share's peak is the least on a fine grid."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        a, b = rng.normal(scale=3.0, size=(2, 6))
        lo, hi = sorted(rng.uniform(0, 1, size=2))
        x = object_law.peak_torque_share(tuple(a), tuple(b), lo, hi)
        grid = np.linspace(lo, hi, 20001)
        peaks = np.abs(a[:, None] + b[:, None] * grid).max(axis=0)
        assert lo <= x <= hi
        # the grid's spacing times the steepest slope bounds how far its best lies above the minimum
        assert np.abs(a + b * x).max() <= peaks.min() + 1e-12
        assert np.abs(a + b * x).max() >= peaks.min() - np.abs(b).max() * (hi - lo) / 20000 - 1e-12


@pytest.mark.parametrize("distribution", ["capacity", "peak_torque"])
def test_a_load_distribution_moves_the_weight_and_never_the_squeeze(distribution: str) -> None:
    """Held at rest at x = 0.25 m, nearer arm 2: the weight is shared as the rule says, the
    squeeze stays at 5 N, and sharing for the peak torque lowers the peak below equal shares."""
    out = {}
    for dist in ("share", distribution):
        path = dict(kind="circle", name="circle", lap_time=1e6, center=(0.15, 0.5, 0.3))
        cfg = _cfg(dict(IMP, distribution=dist), path=path, sim=dict(duration=2.0))
        res = simulate(cfg)
        assert res.status == "ok"
        out[dist] = res
    res = out[distribution]
    mg = cfg.payload.mass * cfg.sim.gravity
    # as statics at rest: 1e-9 N (see test_held_object_reaches_the_analytic_contact_forces)
    assert res["f1_n"][-1] == pytest.approx(5.0, abs=1e-9) and res["f2_n"][-1] == pytest.approx(5.0, abs=1e-9)
    q = np.array([res[f"q{ij}"][-1] for ij in schema.JOINTS])
    fhat = np.array([res["f1_n"][-1], res["f1_ty"][-1], res["f1_tz"][-1],
                     -res["f2_n"][-1], res["f2_ty"][-1], res["f2_tz"][-1]])  # fmt: skip
    want = _share(cfg, cfg.arm, q, fhat, 5.0, np.array([0.0, 0.0, mg]))
    # the rule does move the load here (by 0.3 % for capacity, 3 % for the peak torque: the
    # squeeze's and the arms' own torques dominate), far above the 1e-9 resolved below
    assert 0.0 < want < 1.0 and abs(want - 0.5) > 1e-3
    # the share the loop settles at: the rule's, evaluated at the final pose (1e-9 N on 9.81 N)
    assert res["f1_tz"][-1] / mg == pytest.approx(want, abs=1e-9)
    assert (res["f1_tz"][-1] + res["f2_tz"][-1]) == pytest.approx(mg, abs=1e-9)
    tau = np.array([res[f"tau{ij}"][-1] for ij in schema.JOINTS])
    tau_eq = np.array([out["share"][f"tau{ij}"][-1] for ij in schema.JOINTS])
    if distribution == "peak_torque":
        assert np.abs(tau).max() < np.abs(tau_eq).max()


def test_holding_the_relative_position_across_the_normal_undoes_no_slip_and_keeps_the_squeeze() -> None:
    """On the square a contact slides at the corners. With the force held across the normal, the
    end-effectors' relative position moves by the slip and stays there (the loop restores the shares
    at the new position); held in position, it returns to the reference's. The squeeze is the same."""
    out = {}
    for mode in ("force", "position"):
        res = simulate(_cfg(dict(IMP, tangential=mode), path="square"))
        assert res.status == "ok"
        rel = np.stack([(res[f"ee2_{c}_ref"] - res[f"ee1_{c}_ref"]) - (res[f"ee2_{c}"] - res[f"ee1_{c}"])
                        for c in "yz"], axis=1)  # fmt: skip
        slip = max(res.metrics["slip1_mm"], res.metrics["slip2_mm"]) * 1e-3
        out[mode] = (np.abs(rel[-1]).max(), slip, res.metrics["squeeze_rms_N"])
    (rel_f, slip_f, sq_f), (rel_p, slip_p, sq_p) = out["force"], out["position"]
    assert slip_f > 1e-4 and slip_p > 1e-4  # both slide at the corners (0.1 mm: far above round-off)
    # force across: the final relative offset is the slip, to the tangential springs' share of it
    # (the loop's residual over k_t = 5000 N/m is below 1 % of it at rest)
    assert rel_f == pytest.approx(slip_f, rel=0.05)
    # position across: back at the reference at rest (the loop's 60 rad/s error has decayed for 1 s)
    assert rel_p < 1e-6
    # the squeeze is regulated the same way in both: its RMS error within 10 % (the position loop
    # changes the tangential forces, which the normal forces see only through m a_x)
    assert sq_p == pytest.approx(sq_f, rel=0.1)
