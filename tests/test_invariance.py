"""Matched and unmatched disturbances (MODEL §13): the joint-torque kind, and the closed forms the
report's invariance check compares the runs with.

On the arm, inside the band, the laws' steady shifts are known exactly: the boundary layer settles
at ``s = eps d / K``, the implicit law at ``s = T_s g d``, super-twisting's integral takes the
disturbance up (no shift); a force on the object moves it by ``F / (2 k_t)`` on the grasp's springs.
Each test puts the disturbance on one joint (or the object) so that it fails if it entered anywhere else.
"""

import math

import numpy as np
import pytest

from dualarm import compose, simulate
from dualarm import disturbances as D
from dualarm.config import ConfigError
from dualarm.report.invariance import input_gains, late_means, linear_fit, predicted

START = 0.1  # [s] the disturbance's step; the means are over the second half of a 1.2 s run
RUN = ["sim.duration=1.2"]


def _torque(values: list[float]) -> list[str]:
    vec = ",".join(str(v) for v in values)
    return ["disturbance=joint_torque", f"disturbance.joint_torque=[{vec}]", f"disturbance.joint_torque_start={START}"]


def _late(ctrl: str, extra: list[str]) -> tuple[dict, object]:
    run = simulate(compose([f"controller={ctrl}", *RUN, *extra]))
    assert run.ok
    return late_means(run.to_pandas()), run


def test_the_kind_drives_the_torque_channel_over_its_periods_and_refuses_bad_input():
    ch = D.Channels(dt=0.001, gravity=9.81, mass=np.ones(100), force=np.zeros((100, 3)), torque=np.zeros((100, 6)))
    d = D.build({"kind": "joint_torque", "joint_torque": [0.0, 0.3, 0.0, 0.0, 0.0, -0.2], "joint_torque_start": 0.02,
                 "joint_torque_duration": 0.05})  # fmt: skip
    d.apply(ch)
    assert d.drives == ("torque",) and d.start_time == 0.02
    on = np.zeros(100, bool)
    on[20:70] = True  # periods 20 to 69: [0.02, 0.07) s
    np.testing.assert_array_equal(ch.torque[on], np.tile([0.0, 0.3, 0.0, 0.0, 0.0, -0.2], (50, 1)))
    assert not ch.torque[~on].any() and not ch.force.any() and (ch.mass == 1.0).all()
    assert D.build({"kind": "joint_torque", "joint_torque": [0.0] * 6}).start_time is None  # zeros: none
    with pytest.raises(ConfigError, match="disturbance.joint_torque"):
        D.build({"kind": "joint_torque", "joint_torque": [0.5] * 3})  # one per joint of both arms
    with pytest.raises(ConfigError, match="disturbance.joint_torque_duration"):
        D.build({"kind": "joint_torque", "joint_torque_duration": 0.0})
    full = D.build({"kind": "joint_torque"})  # the preset's: to the end
    assert math.isinf(full.joint_torque_duration) and full.joint_torque == (0.5,) * 6


@pytest.fixture(scope="module")
def bases() -> dict:
    return {c: _late(c, []) for c in ("smc_sat", "smc_implicit", "sta")}


@pytest.mark.parametrize("ctrl", ["smc_sat", "smc_implicit"])
def test_a_torque_on_one_joint_moves_that_joints_error_by_the_laws_band_share_only(bases, ctrl):
    """d = 0.5 N m (half K) on joint 12 alone. Boundary layer: e moves by -eps d / (K lam); implicit:
    by -T_s g d / lam (g the joint's (M^-1)_jj along the window). 1 %: the path moves g by a few
    per cent over the window, and the fit's residual is below 0.4 % on the study's runs; the other
    joints move by less than 1 % of it (the steady s of both laws is decoupled, MODEL §13), so a torque
    that entered on another joint, or not at all, fails."""
    d = 0.5
    base, brun = bases[ctrl]
    got, _ = _late(ctrl, _torque([0.0, d, 0.0, 0.0, 0.0, 0.0]))
    cfg = brun.config
    sens, band = predicted(_cfg_dict(cfg), input_gains(base["q"], cfg.arm))
    shift = got["e"] - base["e"]
    assert shift[1] == pytest.approx(sens[1] * d, rel=0.01)
    others = np.delete(np.abs(shift), 1)
    assert others.max() < 0.01 * abs(shift[1])
    assert abs(shift[1]) < band[1]  # inside the band: invariant to it up to the band's width


def test_super_twisting_takes_a_matched_torque_up_and_its_s_keeps_its_second_order_band(bases):
    """Its integral state settles at the disturbance, so e does not move: the late mean by less than
    1e-3 of the boundary layer's shift under the same torque (measured 2.7e-4: the O(T_s^2) cycle's
    mean). sup |s| stays O(T_s^2): the torque reshapes the sampled cycle (about twice the undisturbed
    sup |s|) but halving T_s still quarters it, to 10 % (measured 4.03 to 4.04; a first-order band
    left by the disturbance would halve it)."""
    d = 0.5
    base, _ = bases["sta"]
    got, _ = _late("sta", _torque([d] * 6))
    eps, k, lam = 0.05, 1.0, 30.0  # the smc_sat preset
    assert np.abs(got["e"] - base["e"]).max() < 1e-3 * eps * d / (k * lam)
    half, _ = _late("sta", [*_torque([d] * 6), "sim.dt=0.0005", "sim.substeps=4"])
    order = np.log2(got["s"] / half["s"])
    assert np.all(np.abs(order - 2.0) < 0.25), order


def test_a_force_on_the_object_moves_it_by_the_grasps_compliance_and_not_the_joints(bases):
    """F_z = -2 N on the object: its height moves by F_z / (2 k_t) = -0.2 mm (the two tangential springs
    in parallel); the implicit law's joints hold their error to 1e-6 rad (the measured force is fed
    forward through J^T). 0.5 %: the contacts stick (2 mu F_n = 15 N against 12 N) and the springs are
    linear; the end-effectors' own motion under the joints' band is below 1 um."""
    base, brun = bases["smc_implicit"]
    got, _ = _late("smc_implicit", ["disturbance=force_pulse", "disturbance.pulse_force=[0,0,-2]",
                                    f"disturbance.pulse_start={START}", "disturbance.pulse_duration=10"])  # fmt: skip
    assert got["z"] - base["z"] == pytest.approx(-2.0 / (2.0 * brun.config.object.k_t), rel=0.005)
    assert np.abs(got["e"] - base["e"]).max() < 1e-6
    # the same torque's worth at the joints (matched) moves the joints, not the object's grasp
    assert abs(got["z"] - base["z"]) > 100 * np.abs(got["e"] - base["e"]).max()


def test_linear_fit_recovers_a_line_and_its_interval():
    x = np.array([0.0, 0.25, 0.5, 0.75])
    b, lo, hi = linear_fit(x, 3.0 - 2.0 * x)
    assert b == pytest.approx(-2.0, abs=1e-12) and hi - lo < 1e-9
    rng = np.random.default_rng(1)
    xs = np.linspace(0.0, 1.0, 20)
    b, lo, hi = linear_fit(xs, 0.5 * xs + rng.normal(0.0, 0.01, 20))
    # 1 % scatter over 20 points: the slope's standard error is about 0.01 / (0.3 sqrt(20)) = 0.007
    assert lo < 0.5 < hi and hi - lo < 0.05
    assert all(math.isnan(v) for v in linear_fit(x[:2], x[:2]))


def _cfg_dict(cfg) -> dict:
    """The run's config as the report reads it (its JSON)."""
    import json

    return json.loads(json.dumps(cfg.to_dict()))
