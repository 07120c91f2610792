"""The machine compliance C (mm/kN) a crosshead's displacement is read with: d = platens' travel
+ C F. Given (`loading.machine_compliance_mm_per_kN`), or fitted at each verified step
(`calibration.compliance: fit`) so that the crosshead's mean reading at the peak is the target's,
while a compression test's modulus pins E_c."""

from __future__ import annotations

import math

import numpy as np

from . import joint
from .optimize import packings_dof, q95, welch_dof
from .study import Study, StudyError


def check_fit(study: Study, main: tuple[str | None, Study] | None) -> str:
    """calibration.compliance: fit needs a crosshead reading to fit and a modulus to pin E_c
    (exit 2 before any run); returns the modulus test's name. `main`: the splitting test
    (`joint.primary`)."""
    where = "calibration.compliance"
    if main is None or main[1].target.displacement != "platens":
        raise StudyError(study.path, where, "fit needs a splitting test whose "
                         "target.displacement is platens (the crosshead's reading)")
    if main[1].loading.machine_compliance_mm_per_kN:
        raise StudyError(study.path, where, "fit, and loading."
                         "machine_compliance_mm_per_kN is given too: set one or the other")
    comp = joint.modulus_test(study)
    if comp is None:
        raise StudyError(study.path, where, "fit needs a compression test with a "
                         "youngs_modulus_GPa target under tests: (with C free, only a "
                         "modulus pins E_c)")
    return comp


def readable(compliance_mm_per_kN: float) -> float:
    """A fitted compliance as a crosshead is read with it: at least 0 (a frame has no negative
    give; a negative fit means the model alone travels further than the crosshead read)."""
    return max(compliance_mm_per_kN, 0.0)


def fitted_compliance(test_result: dict, target_mm: float, target_se_mm: float,
                      target_dof: float = math.inf) -> dict:
    """The machine compliance C (mm/kN) at which the crosshead's mean reading at the peak,
    mean(d_i + C F_i) over the ok packings, is the target: C = (d_t - mean d) / mean F. Its
    standard error is a ratio estimator's, sd(d_i + C F_i) / (sqrt(n) mean F) (the packings'
    load and travel scatter together), with the target's own se / mean F in quadrature.
    `test_result` is the splitting test's ensemble result read with C = 0."""
    # the members its mean counts (a lab's mean: the valid tests)
    ok = [m for m in test_result["members"] if m["status"] == "ok" and m.get("counted", True)]
    load = np.array([m["peak_load_kN"] for m in ok])
    travel = np.array([m["peak_displacement_mm"] for m in ok])
    c = (target_mm - travel.mean()) / load.mean()
    scatter = float(np.std(travel + c * load, ddof=1) / math.sqrt(len(ok))) if len(ok) > 1 else 0
    return {"mm_per_kN": float(c),
            "se_mm_per_kN": math.hypot(scatter, target_se_mm) / float(load.mean()),
            "dof": welch_dof([(scatter, packings_dof(len(ok))),
                              (target_se_mm, target_dof)])}


def compliance_summary(fit: bool, main: tuple[str | None, Study] | None,
                       fitted: dict | None, notes: list[str]) -> dict:
    """The compliance the crosshead was read with, as the summary gives it: given (`fit`
    False: the splitting test's own), or `fitted` at the estimate with its 95 % interval (the
    verified ensemble's scatter and the target's). A negative fit adds a note to `notes`."""
    if not fit:
        c = main[1].loading.machine_compliance_mm_per_kN if main else 0.0
        return {"mode": "given", "mm_per_kN": c, "interval": None}
    c = fitted or {"mm_per_kN": None, "se_mm_per_kN": None}
    value, se = c["mm_per_kN"], c["se_mm_per_kN"]
    half = None if se is None else q95(c["dof"]) * se
    out = {"mode": "fit", "mm_per_kN": value, "se_mm_per_kN": se,
           "interval": None if se is None else [value - half, value + half]}
    if value is not None and value < 0:
        notes.append(f"the fitted compliance is negative ({value:.4g} mm/kN): the model's own "
                     "platen travel exceeds the crosshead's target; read with C = 0")
    return out
