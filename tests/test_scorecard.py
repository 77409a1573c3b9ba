"""The scorecard of the paper's claims (:mod:`dualarm.report.scorecard`) on synthetic runs whose
answer is known: each verdict follows the evidence, and flips when a claim is made false."""

from __future__ import annotations

import numpy as np
import pandas as pd

from dualarm.report.scorecard import claims
from dualarm.report.tables import ISE_COLS

CHOICE = {"sensor": "encoder", "object": "default", "payload": "nominal", "uncertainty": "none"}


def _runs(smc_factor: float = 0.01, ee_mm: float = 0.4, step_rise_smc: float = 0.0, n: int = 30, paper_lost: int = 5):
    rng = np.random.default_rng(1)
    rows = []
    for seed in range(n):
        noise = 1 + 0.05 * rng.standard_normal()
        for path, dist in (("circle", "none"), ("square", "none"), ("circle", "payload_step")):
            for ctrl in ("smc", "pd"):
                ise = 1e-5 * noise * (smc_factor if ctrl == "smc" else 1.0)
                if dist == "payload_step":
                    ise += (step_rise_smc if ctrl == "smc" else 2e-6) * (1 + 0.05 * rng.standard_normal())
                ee = ee_mm * (1.5 if path == "square" else 1.0) * (1 + 0.02 * rng.standard_normal())
                rows.append({**CHOICE, "controller": ctrl, "path": path, "disturbance": dist, "seed": seed,
                             "status": "ok", "ee_max_mm": ee, "squeeze_rms_N": 0.2 * noise,
                             **{c: ise / 6 * (1 + 0.01 * rng.standard_normal()) for c in ISE_COLS}})  # fmt: skip
    for seed in range(5):
        rows.append({**CHOICE, "sensor": "gaussian_paper", "controller": "smc", "path": "circle", "disturbance": "none",
                     "seed": seed, "status": "failed" if seed < paper_lost else "ok"})  # fmt: skip
    return pd.DataFrame(rows)


def _verdicts(card):
    return {(c.claim.split(":")[0], c.scenario): c.verdict for c in card}


def test_claims_that_hold_hold():
    v = _verdicts(claims(_runs()))
    assert v[("SMC's ISE is below PD's on every joint", "circle")] == "holds"
    assert v[("SMC tracks the path to under 1 mm (worst end-effector error)", "square")] == "holds"
    assert v[("SMC holds the squeeze at 5 N (RMS error under 0.5 N)", "circle")] == "holds"
    assert v[("The square's corners give larger errors than the circle (SMC, worst end-effector error)",
              "square against circle")] == "holds"  # fmt: skip
    assert v[("SMC is robust to the payload step", "circle, 1 N step at 2.3 s")] == "holds"
    # the paper's noise: 5 of 5 lost, Wilson's lower end far above 5 %
    assert v[("SMC is robust to the paper's noise (σ² = 0.005 rad²)", "circle, paper's noise")] == "fails"


def test_verdicts_flip_when_the_claims_are_made_false():
    v = _verdicts(claims(_runs(smc_factor=3.0, ee_mm=2.0, step_rise_smc=1e-5, paper_lost=0)))
    assert v[("SMC's ISE is below PD's on every joint", "circle")] == "fails"
    assert v[("SMC tracks the path to under 1 mm (worst end-effector error)", "circle")] == "fails"
    assert v[("SMC is robust to the payload step", "circle, 1 N step at 2.3 s")] == "fails"
    # 0 of 5 lost: the upper Wilson end (43 %) is not below 5 %: five runs cannot show robustness
    assert v[("SMC is robust to the paper's noise (σ² = 0.005 rad²)", "circle, paper's noise")] == "inconclusive"


def test_too_few_seeds_give_no_verdict():
    card = claims(_runs(n=3))
    assert all(c.verdict.startswith("inconclusive") for c in card if c.scenario != "circle, paper's noise")
    holm = [c.p_holm for c in card]
    assert all(np.isnan(p) or 0 <= p <= 1 for p in holm)


def _settings_runs(servo_factor: float) -> pd.DataFrame:
    """The ideal setting (SMC's ISE 1 % of PD's) and a servo setting where it is ``servo_factor`` times PD's."""
    parts = []
    for name, factor in (("ideal", 0.01), ("servo", servo_factor)):
        runs = _runs(smc_factor=factor)
        runs = runs[runs["sensor"] == "encoder"].copy()
        runs["actuator"] = "ideal" if name == "ideal" else "servo"
        runs["joint_friction"] = "none"
        runs["scenario"] = np.where(runs["disturbance"] == "payload_step", f"{name}_step", name)
        runs["run_dir"] = [f"{name}#{i}" for i in range(len(runs))]  # metrics only: no folder
        parts.append(runs)
    return pd.concat(parts, ignore_index=True)


def test_a_study_of_settings_judges_each_and_names_the_flips(tmp_path):
    """The realistic-actuators section: each setting's claims on its own runs, and a flip named where one is."""
    from dualarm.report.hardware import section, settings
    from dualarm.report.render import Bullets, TableBlock

    class Res:  # what the section reads of the report's Results
        def __init__(self, runs):
            self.runs = runs

        def has_timeseries(self, run_dir):
            return False

    runs = _settings_runs(servo_factor=3.0)
    assert list(settings(runs)) == ["ideal", "servo"]
    blocks, table = section(Res(runs), tmp_path)
    flipped = table[table["flips"]]
    # under the servo SMC's ISE is above PD's: that claim fails there, in every scenario, and nothing else flips
    assert set(flipped["setting"]) == {"servo"} and set(flipped["verdict"]) == {"fails"}
    assert set(flipped["claim"]) == {"SMC's ISE is below PD's on every joint"}
    assert set(flipped["scenario"]) == {"circle", "square", "circle + payload step"}
    bullets = next(b for b in blocks if isinstance(b, Bullets))
    assert len(bullets.items) == 3 and all("servo (fails)" in item for item in bullets.items)
    verdicts = next(b for b in blocks if isinstance(b, TableBlock)).table
    assert verdicts.header[2:] == ["ideal", "servo"]
    # the same claims, the same evidence: no flip
    _, same = section(Res(_settings_runs(servo_factor=0.01)), tmp_path)
    assert not same["flips"].any() and (same["verdict"] == same["ideal"]).all()
    # not a study of settings (no ideal one): no section
    alone = runs[runs["scenario"].str.startswith("servo")]
    assert settings(alone) == {} and section(Res(alone), tmp_path)[0] == []


def _object_runs(ee_square_mm: float = 0.15, squeeze_n: float = 0.006, n: int = 30) -> pd.DataFrame:
    """The paper's runs (SMC's squeeze error 0.2 N) and, on the same seeds, object_impedance (fixed squeeze), its
    adaptive squeeze, CTC and tuned CTC on the circle and the square: known squeeze and end-effector errors."""
    rng = np.random.default_rng(2)
    rows = []
    values = {  # controller: (squeeze RMS error [N], worst end-effector error [mm], squeeze option)
        "object_impedance": (squeeze_n, 0.15, "fixed"),
        "object_impedance_adaptive": (0.2, 0.15, "adaptive"),  # its squeeze leaves 5 N on purpose
        "ctc": (0.02, 0.75, None),
        "ctc_tuned": (0.11, 0.2, None),
    }
    for seed in range(n):
        for path in ("circle", "square"):
            for ctrl, (sq, ee, squeeze) in values.items():
                if ctrl.startswith("object_") and path == "square":
                    ee = ee_square_mm
                rows.append({**CHOICE, "controller": ctrl, "path": path, "disturbance": "none", "seed": seed,
                             "status": "ok", "squeeze_rms_N": sq * (1 + 0.05 * rng.standard_normal()),
                             "ee_max_mm": ee * (1 + 0.05 * rng.standard_normal()),
                             "cfg.controller.squeeze": squeeze})  # fmt: skip
    return pd.concat([_runs(n=n), pd.DataFrame(rows)], ignore_index=True)


def test_the_object_level_targets_are_judged_on_paired_seeds_and_flip_with_the_evidence():
    from dualarm.report.scorecard import object_claims

    v = _verdicts(object_claims(_object_runs()))
    for path in ("circle", "square"):
        assert v[("object_impedance holds the internal force to 0.01 N RMS", path)] == "holds"
        assert v[("object_impedance's squeeze RMS error is below CTC's", path)] == "holds"
        assert v[("object_impedance's squeeze RMS error is below SMC's", path)] == "holds"
        assert v[("object_impedance tracks at least as well as tuned CTC (worst end-effector error)", path)] == "holds"
        # the adaptive squeeze: judged on its tracking only (its squeeze error is against the fixed set point)
        assert ("object_impedance_adaptive holds the internal force to 0.01 N RMS", path) not in v
        assert v[("object_impedance_adaptive tracks at least as well as tuned CTC (worst end-effector error)",
                  path)] == "holds"  # fmt: skip
    # the square's worst error three times tuned CTC's, and a squeeze error twice the bound: both fail
    v = _verdicts(object_claims(_object_runs(ee_square_mm=0.6, squeeze_n=0.02)))
    assert v[("object_impedance tracks at least as well as tuned CTC (worst end-effector error)", "square")] == "fails"
    assert v[("object_impedance tracks at least as well as tuned CTC (worst end-effector error)", "circle")] == "holds"
    assert v[("object_impedance holds the internal force to 0.01 N RMS", "circle")] == "fails"
    # too few seeds: no verdict
    assert all(c.verdict.startswith("inconclusive") for c in object_claims(_object_runs(n=3)))


def test_the_object_level_card_leaves_the_papers_card_as_it_was():
    from dualarm.report.scorecard import object_claims

    alone, mixed = claims(_runs()), claims(_object_runs())
    assert [(c.claim, c.scenario, c.p_holm, c.verdict) for c in alone] == [
        (c.claim, c.scenario, c.p_holm, c.verdict) for c in mixed
    ]
    assert object_claims(_runs()) == []  # no object-level law: no card


def test_the_section_shows_the_object_level_card_after_the_papers_and_its_rows_in_the_csv():
    from types import SimpleNamespace

    from dualarm.report.render import Heading, TableBlock
    from dualarm.report.scorecard import section

    blocks, csv = section(SimpleNamespace(runs=_object_runs()))
    headings = [b.text for b in blocks if isinstance(b, Heading)]
    assert headings == ["The paper's claims, judged", "Object-level control against joint-space control, judged"]
    assert sum(isinstance(b, TableBlock) for b in blocks) == 2
    objects = csv[csv["claim"].str.startswith("object_")]
    assert len(objects) == 10 and len(csv) == len(claims(_object_runs())) + 10  # 4 + 4 fixed, 1 + 1 adaptive
    # without the paper's runs the object-level card stands alone, at the section's level
    alone, _ = section(SimpleNamespace(runs=_object_runs()[lambda r: ~r["controller"].isin(["smc", "pd"])]))
    assert [b.level for b in alone if isinstance(b, Heading)] == [2]
