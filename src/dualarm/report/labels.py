"""Names a reader of the report sees: controllers, conditions and swept values in words.

The report groups runs the same way in every section that compares controllers:

- the **entity** compared is the controller with the values a sweep varied in its group
  (``smc_sat`` at ``controller.eps = 0.01``);
- the **condition** is everything else the runs share: the other choices (path, disturbance,
  sensor, actuator, joint friction, payload, uncertainty, object) and the values a sweep varied outside the controller
  group. Runs of one condition and one entity differ only in their seed.

Labels are words (``circle, payload step, encoder noise``; ``SMC (sign)``), never
``group=option`` strings or the study's block names, so that they can go into a paper.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pandas as pd

from dualarm.report.load import CFG, CHOICES, Results

CONTROLLERS = {
    "smc": "SMC (sign)",
    "smc_sat": "SMC (sat)",
    "smc_tanh": "SMC (tanh)",
    "smc_implicit": "SMC (implicit)",
    "pd": "PD",
    "ctc": "CTC",
    "sta": "STA",
}
#: Words for the options of the scenario groups ("" for the group's plain option, left out).
OPTIONS = {
    "disturbance": {"none": "", "payload_step": "payload step", "force_pulse": "force pulse",
                    "joint_torque": "joint torque"},
    "sensor": {"ideal": "", "encoder": "encoder noise", "gaussian_paper": "the paper's noise",
               "gaussian_sigma01": "noise σ = 0.1 rad", "filtered": "filtered rate, no noise",
               "enc12": "12-bit encoder", "enc14": "14-bit encoder", "enc17": "17-bit encoder"},
    "actuator": {"ideal": "", "motor": "", "saturated": "torque limit", "servo": "servo",
                 "servo_delayed": "servo, one period late"},
    "joint_friction": {"none": "", "stribeck": "joint friction"},
    "payload": {"nominal": "", "light": "light payload", "heavy": "heavy payload"},
    "uncertainty": {"none": "", "model_error": "model error"},
    "object": {"default": "", "high_friction": "high-friction object", "low_friction": "low-friction object",
               "stiff": "stiff object"},
    "population": {"nominal": "", "manufacturing": "manufacturing tolerances",
                   "uncalibrated": "uncalibrated links"},
}  # fmt: skip
#: Short names of swept config keys (their last part otherwise).
KEY_NAMES = {"eps": "ε", "lam": "λ", "mu": "μ", "k_e": "k_e", "sigma": "σ"}
ENTITY = "entity"
CONDITION = "condition"


def controller_label(name: str) -> str:
    """``smc`` -> ``SMC (sign)``, ``pd_tuned`` -> ``PD, tuned``; an unknown controller keeps its name."""
    base, tuned = (name[: -len("_tuned")], True) if name.endswith("_tuned") else (name, False)
    label = CONTROLLERS.get(base, base)
    return f"{label}, tuned" if tuned else label


def value_text(value: Any) -> str:
    """A config value for a label: 3 significant digits for a number, a vector's values joined."""
    from dualarm.report.tables import sig

    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(value_text(v) for v in value) + ")"
    if isinstance(value, float):
        return sig(value)
    return str(value)


def key_label(column: str) -> str:
    """``cfg.controller.eps`` -> ``ε``; ``cfg.object.mu`` -> ``μ``; another key: its last part."""
    leaf = column.removeprefix(CFG).split(".")[-1]
    return KEY_NAMES.get(leaf, leaf)


def describe(choices: Mapping[str, Any]) -> str:
    """The condition of a run in words, from its choices: ``circle, payload step, encoder noise``.

    ``choices`` has the choice columns (``path``, ``disturbance`` ...); a plain run is
    ``circle, nominal``. An option without words of its own (a preset of the user's) is
    named ``group option``.
    """
    parts = [str(choices.get("path", ""))]
    for group, words in OPTIONS.items():
        option = choices.get(group)
        if option is None or (isinstance(option, float) and option != option) or str(option) == "":
            continue  # a table of an earlier version, without the group: its plain option
        text = words.get(str(option), f"{group} {option}")
        if text:
            parts.append(text)
    if len(parts) == 1:
        parts.append("nominal")
    return ", ".join(p for p in parts if p)


def group_runs(res: Results) -> pd.DataFrame:
    """The runs with :data:`ENTITY` and :data:`CONDITION` columns (labels, see the module docstring).

    Also ``entity_key`` (the controller with its swept values, e.g. ``smc_sat (eps=0.01)``),
    for CSV files and sorting. Computed once per :class:`Results` (a copy is returned).
    """
    cached = getattr(res, "_grouped", None)
    if cached is not None and len(cached) == len(res.runs):
        return cached.copy()
    runs = res.runs.copy()
    others = [c for c in CHOICES if c != "controller"]

    def labels(row: pd.Series) -> tuple[str, str, str]:  # the same for every seed of a kind of run
        swept = res.swept_in(row)
        mine = [c for c in swept if c.startswith(f"{CFG}controller.")]
        rest = [c for c in swept if c not in mine]
        values = ", ".join(f"{key_label(c)} = {value_text(row[c])}" for c in mine)
        entity = controller_label(str(row["controller"])) + (f", {values}" if values else "")
        key = str(row["controller"]) + (f" ({values})" if values else "")
        cond = describe({c: row[c] for c in others})
        extra = ", ".join(f"{key_label(c)} = {value_text(row[c])}" for c in rest)
        return entity, key, cond + (f", {extra}" if extra else "")

    if hasattr(res, "per_kind"):
        per_run = res.per_kind(labels, runs)
    else:  # a stand-in (a test's namespace)
        per_run = [labels(runs.iloc[i]) for i in range(len(runs))]
    entities, keys, conditions = zip(*per_run, strict=True) if per_run else ((), (), ())
    runs[ENTITY] = list(entities)
    runs["entity_key"] = list(keys)
    runs[CONDITION] = list(conditions)
    try:
        res._grouped = runs
    except AttributeError:  # a stand-in without the attribute (a test's namespace): nothing kept
        pass
    return runs.copy()


def entity_order(runs: pd.DataFrame) -> list[str]:
    """The entities in the report's order: SMC, PD, then the others by name; their swept values in order."""
    from dualarm.report.tables import controller_order

    first = runs.drop_duplicates(ENTITY)
    key = {e: (controller_order(str(c)), str(k))
           for e, c, k in zip(first[ENTITY], first["controller"], first["entity_key"], strict=True)}  # fmt: skip
    return sorted(key, key=lambda e: key[e])


def condition_order(runs: pd.DataFrame) -> list[str]:
    """The conditions in the report's order: the circle's first, then the square's, the nominal ones first."""

    def key(label: str) -> tuple:
        path = label.split(",")[0]
        return ({"circle": 0, "square": 1}.get(path, 2), "nominal" not in label, label)

    return sorted(dict.fromkeys(runs[CONDITION]), key=key)
