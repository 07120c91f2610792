"""A calibration's judge: the targets of every test, stacked, and verdict.py's one rule applied to
a measured step: whether it matches (`Judge.matches`: within the tolerance or the 95 % interval
of the mean with the target's uncertainty, whichever is wider), whether it clearly misses, the
estimate's intervals, and the held-out check, a prediction of the fitted tests on fresh
packings whose interval carries the estimate's covariance (`Judge.holdout_verdicts`). It runs
nothing: the lab (lab.py) runs, the summaries (summaries.py) write.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import joint, verdict
from .compliance import check_fit, readable
from .ensemble import valid_count
from .optimize import Z95, packings_dof, parameter_parts, uncertainty
from .scene import se_key
from .study import Study

# an estimate is a calibration of valid tests when at least 3 of 4 packings there are valid
# (one packing's verdict can flip under a 0.02 % change: the fraction is the figure)
VALID_FRACTION_REQUIRED = 0.75


@dataclass
class Step:
    kind: str             # initial, jump, estimate, secant, resweep
    x: dict
    result: dict
    errors: dict = field(default_factory=dict)     # response -> error against its target, %
    load_keys: tuple = joint.JUMP_KEYS      # the splitting test's load and displacement keys
    fitted: tuple = ()    # the responses the linear model fits (default: every one with an error)
    compliance: dict | None = None          # the machine compliance fitted at this step

    @property
    def responses(self) -> tuple:
        return self.fitted or tuple(self.errors)

    @property
    def compliance_read_mm_per_kN(self) -> float | None:
        """The compliance its crosshead was read with (None: not fitted)."""
        return None if self.compliance is None else readable(self.compliance["mm_per_kN"])

    @property
    def measured(self) -> bool:
        """Its runs are ok and every response has a value (a lab's mean of fewer valid tests
        than ensemble.LAB_FLOOR has none)."""
        return (self.result.get("status") == "ok"
                and all(self.result.get(r) is not None for r in self.responses))

    @property
    def response(self) -> np.ndarray:
        return np.array([self.result[r] for r in self.responses])

    def error_percent(self) -> dict:
        """The errors against the target under the names of the JSON and the report: the
        splitting test's load and displacement (None without one)."""
        load, disp = self.load_keys
        return {"load": self.errors.get(load), "displacement": self.errors.get(disp)}


def errors_percent(result: dict, target: dict) -> dict:
    """Each target quantity's error, % (infinite where the run gave no value)."""
    if result.get("status") != "ok":
        return {r: float("inf") for r in target}
    return {r: (float("inf") if result.get(r) is None else
                abs(result[r] - target[r]) / target[r] * 100) for r in target}


def half_width_percent(result: dict, key: str) -> float:
    """The 95 % half-width of an ensemble's mean `key` (its own standard error), % of the
    mean; infinite with no scatter measured (one packing) or no mean."""
    mean, se = result.get(key), result.get(se_key(key))
    if not mean or se is None or len(result.get("seeds") or []) < 2:
        return float("inf")
    return 100 * Z95 * se / abs(mean)


def measured_count(result: dict, key: str) -> int:
    """How many packings an ensemble mean `key` stands on: its counted members (a lab's mean
    holds the valid tests only), else every seed run."""
    count = (result.get("counts") or {}).get(key)
    if count is not None:
        return count
    members = result.get("members")
    return (sum(m.get("status") == "ok" for m in members) if members
            else len(result.get("seeds") or []))


def validity_warning(valid_fraction: float | None, packings: int) -> str | None:
    """The warning for an estimate whose packings are too seldom valid tests (None if not)."""
    if valid_fraction is None or valid_fraction >= VALID_FRACTION_REQUIRED:
        return None
    valid = valid_count(valid_fraction, packings)
    return (f"only {valid} of {packings} packing(s) at the estimate are valid tests (a "
            f"calibration of valid tests needs {VALID_FRACTION_REQUIRED:.0%}): the splitting "
            "load there is not the material's tensile strength; see the report")


class Judge:
    def __init__(self, study: Study):
        self.study = study
        # every test's target quantities, stacked (test.quantity in a study with tests:)
        self.target, self.target_se, self.target_dof = joint.targets(study)
        self.responses = tuple(self.target)
        # the physics jump aims the splitting test's load and displacement (none: no jump)
        self.main = joint.primary(study)
        self.jump_test = self.main[0] if self.main else None
        self.load_keys = tuple(joint.prefix(self.jump_test) + k for k in joint.JUMP_KEYS)
        # calibration.compliance: fit: C F takes up the crosshead's displacement, so the linear
        # model leaves that response out and the jump aims a gauge modulus for E_c instead
        self.fit_compliance = study.calibration.compliance == "fit"
        self.jump_tests, self.jump_keys = [self.jump_test], self.load_keys
        if self.fit_compliance:
            comp = check_fit(study, self.main)
            self.jump_tests = [self.jump_test, comp]
            self.jump_keys = (self.load_keys[0], joint.prefix(comp) + "youngs_modulus_GPa")
        self.compliance_se = None    # the estimate's fitted C's se, once it is chosen
        self.compliance_dof = math.inf   # ... and its degrees of freedom
        self.fitted = tuple(r for r in self.responses
                            if not (self.fit_compliance and r == self.load_keys[1]))
        self.fit_target = {r: self.target[r] for r in self.fitted}

    def read_with(self, best: Step) -> None:
        """From now on (the held-out check, the report) the crosshead is read with the
        estimate's fitted compliance, and its distance from the target carries that C's se."""
        if best.compliance is None:
            return
        self.compliance_se = best.compliance["se_mm_per_kN"]
        self.compliance_dof = best.compliance["dof"]
        self.main = (self.jump_test, dict(joint.with_compliance(
            self.study, self.jump_test, best.compliance_read_mm_per_kN).tests)[self.jump_test])

    def clearly_misses(self, step: Step) -> bool:
        """Some response's mean is further from its target than the tolerance and is not
        consistent with it (`verdict`: Student's t on the Welch degrees of freedom of its parts):
        the packings measured so far already place the target outside the estimate's interval.
        Student's t, not the 1.96 of `bounds`: on 8 packings the mean lies within 1.96 se only
        91 % of the time, and a false miss costs an iteration."""
        if step.result.get("status") != "ok":
            return False
        tol = self.study.calibration.tolerance_percent / 100
        return any(abs(step.result[r] - self.target[r]) > tol * abs(self.target[r])
                   and self.verdict(step.result, r).word == verdict.NOT_CONSISTENT
                   for r in self.responses if step.result.get(r) is not None)

    def bounds(self, step: Step) -> dict:
        """Per response, the distance from the target that counts as a match (same units): the
        tolerance or the 95 % interval of the mean with the target's uncertainty (verdict.py's
        one rule: Student's t on the Welch degrees of freedom of its parts), the wider."""
        tol = self.study.calibration.tolerance_percent / 100
        out = {}
        for r in self.responses:
            tolerance = tol * abs(self.target[r])
            bound = verdict.match_bound(self.se_parts(step.result, r), tolerance)
            out[r] = {"bound": bound, "by": "interval" if bound > tolerance else "tolerance"}
        return out

    def se_parts(self, result: dict, r: str) -> list[tuple[float, float]]:
        """The standard errors an ensemble mean's distance from its target carries, each with
        its degrees of freedom: the ensemble's own (n - 1), the target's, and for a crosshead
        displacement read with a fitted compliance, that C's (its se times the mean load: the
        held-out packings are read with the verified ensemble's C)."""
        parts = [(result.get(se_key(r)) or 0.0, packings_dof(measured_count(result, r))),
                 (self.target_se[r], self.target_dof[r])]
        if self.compliance_se is not None and r == self.load_keys[1]:
            parts.append((self.compliance_se * (result.get(self.load_keys[0]) or 0.0),
                          self.compliance_dof))
        return parts

    def combined_se(self, result: dict, r: str) -> float:
        return verdict.interval(self.se_parts(result, r))[0]

    def combined_dof(self, result: dict, r: str) -> float:
        """The Welch degrees of freedom of `combined_se`."""
        return verdict.interval(self.se_parts(result, r))[1]

    def verdict(self, result: dict, r: str) -> verdict.Verdict:
        """An ensemble mean against its target on `se_parts` alone (the stop rule's view)."""
        return verdict.judge(result[r] - self.target[r], self.se_parts(result, r))

    def matches(self, step: Step) -> bool:
        """The stop rule (verdict.match_bound): every response within its `bounds` (a step
        without a value for one is no match)."""
        if not step.measured:
            return False
        return all(abs(step.result[r] - self.target[r]) <= b["bound"]
                   for r, b in self.bounds(step).items())

    def intervals(self, best: Step, model, fit, steps: dict, notes: list[str]) -> dict:
        """The estimate's 95 % intervals and covariance (optimize.uncertainty) from the
        verified ensemble's combined se and `fit`'s slopes (`model`, on `steps`). One packing
        and an exact target measure no scatter: then none (an interval would be a lie), and
        a note in `notes` says why."""
        free = self.study.free()
        response_se = {r: self.combined_se(best.result, r) for r in self.fitted}
        response_dof = {r: self.combined_dof(best.result, r) for r in self.fitted}
        spread = uncertainty(model, best.x, free, steps, self.fit_target, response_se,
                             fit.slope_se, fit.x0, response_dof)
        if self.study.specimen.ensemble == 1 and not any(self.target_se.values()):
            spread["interval"] = {p: None for p in spread["interval"]}
            spread["covariance"] = None
            notes.append("no intervals: one packing and a target without uncertainty "
                         "measure no scatter (set specimen.ensemble, or the lab's sd)")
        return spread

    def holdout_verdicts(self, held: Step, spread: dict, model) -> dict:
        """The held-out check, a prediction of the fitted tests on fresh packings: per
        response, its verdict (verdict.judge) and the parts its interval carries:
        - the held-out packings' own se (n - 1 degrees of freedom);
        - the estimate's: its covariance carried through the fitted slopes (`model`) that gave
          its intervals (optimize.parameter_parts). The estimate was fitted to the target's
          value, so the target's se is inside it (with the verified ensemble's), not beside;
        - for a crosshead displacement read with a fitted compliance (not in the linear
          model), the target's se and that C's, as `se_parts` has them.
        A response the model does not fit, or a calibration that measured no covariance, takes
        `se_parts` (the ensemble's, the target's). Not known: the interval of the mean is
        wider than calibration.verdict_percent of the target."""
        widest = self.study.calibration.verdict_percent / 100
        parts_of = spread.get("covariance_parts") if spread.get("covariance") else None
        free = self.study.free()
        out = {}
        for r in self.responses:
            if (held.result.get("status") != "ok" or held.result.get(r) is None
                    or measured_count(held.result, r) < 2):
                out[r] = None          # no scatter measured: no verdict
                continue
            own = self.se_parts(held.result, r)
            if parts_of is not None and r in self.fitted:
                slopes = {p: model.coefficients[r].get(p, 0.0) for p in free}
                parts = {"held out": [own[0]], "estimate": parameter_parts(slopes, parts_of)}
            else:
                parts = {"held out": [own[0]], "target": [own[1]], "compliance": own[2:]}
            v = verdict.judge(held.result[r] - self.target[r], [q for ps in parts.values()
                                                                 for q in ps],
                              widest * abs(self.target[r]))
            out[r] = {"verdict": v.word, "interval": [held.result[r] - v.half_width,
                                                      held.result[r] + v.half_width],
                      "half_width": v.half_width, "dof": v.dof,
                      "parts_se": verdict.part_ses(parts)}
        return out
