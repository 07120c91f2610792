"""A calibration's lab: it runs a state point's tests on their packings, reads the crosshead with
the machine compliance, keeps every step it measured, and judges a step against the targets.

- The measurement plans: which packings each stage runs (`Lab.plan`): the jump its first, the
  estimate calibration.verify_packings (in batches of BATCH_PACKINGS up to max_packings with
  calibration.precision_percent, `Lab.stops`), the held-out check fresh seeds after every
  seed the verification may reach.
- The judging, by verdict.py's one rule: a response matches when it is within the tolerance or
  the 95 % interval of the mean with the target's uncertainty, whichever is wider
  (`Lab.matches`); the held-out check is a prediction of the fitted tests on fresh packings,
  its interval carrying the estimate's covariance (`Lab.holdout_verdicts`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from . import joint, verdict
from .compliance import check_fit, fitted_compliance, readable
from .ensemble import member, seeds, valid_count
from .optimize import Z95, packings_dof, parameter_parts, uncertainty
from .prefetch import Prefetch
from .scene import se_key
from .store import Store
from .study import Study

BATCH_PACKINGS = 4        # sequential verification and hold-out add packings four at a time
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


class Lab:
    def __init__(self, study: Study, store: Store, workers=None, scheduler=None):
        self.study, self.store = study, store
        self.workers, self.scheduler = workers, scheduler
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
        self.history: list[Step] = []
        self.runs = 0            # LAMMPS runs this calibration started
        self.used: set = set()   # every run it read (started now or found in the store)
        # packings built ahead on a core the runs leave idle (prefetch.py): on this machine's
        # pool of two or more workers only (a Dask worker builds its own; one worker is one core)
        local_cores = workers or os.cpu_count() or 1
        self.prefetch = Prefetch() if scheduler is None and local_cores > 1 else None

    def run(self, kind: str, x: dict, plan=None, jump_only: bool = False,
            record: bool = True, compliance: float | None = None,
            lab_mean: bool = False) -> Step:
        """One state point on every test (`plan(test)`: its seed offset and packings; default
        its ensemble; `jump_only`: the tests the jump aims, judged by its two quantities).
        With calibration.compliance: fit the crosshead's reading takes `compliance` (mm/kN),
        or, when None, the compliance fitted to this very result. `lab_mean`: the means of the
        valid tests alone (ensemble.aggregate), as at the estimate."""
        only = self.jump_tests if jump_only else None
        fitted_c = None
        study = self.study if compliance is None else self.with_compliance(compliance)
        result = joint.run_points(study, [x], self.store, only=only, plan=plan,
                                  workers=self.workers, scheduler=self.scheduler,
                                  progress=False, lab_mean=lab_mean)[0]
        self.count_runs([result])
        if (self.fit_compliance and compliance is None and not jump_only
                and result["status"] == "ok"
                and result["tests"][self.jump_test].get("peak_load_kN") is not None):
            fitted_c = fitted_compliance(result["tests"][self.jump_test], *(
                f[self.load_keys[1]] for f in (self.target, self.target_se, self.target_dof)))
            # the same stored runs, read with C F added
            result = joint.run_points(self.with_compliance(readable(fitted_c["mm_per_kN"])),
                                      [x], self.store, plan=plan, workers=self.workers,
                                      scheduler=self.scheduler, progress=False,
                                      lab_mean=lab_mean)[0]
        elif compliance is not None:
            fitted_c = {"mm_per_kN": compliance, "se_mm_per_kN": None, "dof": math.inf}
        aims = ({k: self.target[k] for k in self.jump_keys} if jump_only else self.target)
        step = Step(kind, dict(x), result, errors_percent(result, aims), self.load_keys,
                    () if jump_only else self.fitted, fitted_c)
        if record:
            self.history.append(step)
        return step

    def with_compliance(self, compliance_mm_per_kN: float) -> Study:
        return joint.with_compliance(self.study, self.jump_test, compliance_mm_per_kN)

    def read_with(self, best: Step) -> None:
        """From now on (the held-out check, the report) the crosshead is read with the
        estimate's fitted compliance, and its distance from the target carries that C's se."""
        if best.compliance is None:
            return
        self.compliance_se = best.compliance["se_mm_per_kN"]
        self.compliance_dof = best.compliance["dof"]
        self.main = (self.jump_test, dict(self.with_compliance(
            best.compliance_read_mm_per_kN).tests)[self.jump_test])

    def plan(self, stage: str, batch: int = 0):
        """Each test's (seed offset, packings) at a stage: `first` (the jump: its first
        packing), `verify` (the estimate: calibration.verify_packings, default the ensemble's
        N, plus `batch` batches), `holdout` (calibration.holdout, default N, plus `batch`
        batches, on seeds after every seed the verification may reach)."""
        cal = self.study.calibration

        def plan(test: Study) -> tuple[int, int]:
            n = test.specimen.ensemble
            verify = cal.verify_packings or n
            if stage == "first":
                return 0, 1
            if stage == "verify":
                return 0, min(verify + batch * BATCH_PACKINGS, max(verify, cal.max_packings))
            reach = max(verify, cal.max_packings) if cal.precision_percent else verify
            held = cal.holdout or n
            return max(n, reach), min(held + batch * BATCH_PACKINGS,
                                      max(held, cal.max_packings))
        return plan

    def stops(self, step: Step, stage: str) -> bool:
        """Whether a sequential stage (calibration.precision_percent) has measured enough after
        `step`'s batch: a run failed, max_packings are in, or the 95 % half-width of its mean
        load is within precision_percent. The verification also stops when the estimate
        `clearly_misses` the target (more packings would only measure the miss better; the
        demo's first estimate ran on to 48 packings and read +9 %, where its first 16 showed
        the miss), and at the coarser calibration.verify_precision_percent when every mean is
        already within precision_percent of its target: the verification only decides whether
        the estimate matches, the held-out check measures it to precision_percent. A mean
        further off goes on to precision_percent before it is judged: stopped at 7 % whatever
        its distance, a draw of decks/c35 (seed 301) took a mean 8.7 % off as a match, and the
        held-out check read that estimate 13 % off."""
        cal = self.study.calibration
        if (step.result.get("status") != "ok"
                or len(step.result.get("seeds") or []) >= cal.max_packings):
            return True
        half = half_width_percent(step.result, self.load_keys[0])
        if half <= cal.precision_percent:
            return True
        if stage != "verify":
            return False
        if self.clearly_misses(step):
            return True
        early = cal.verify_precision_percent
        return bool(early) and half <= early and all(
            e <= cal.precision_percent for e in step.errors.values())

    def measure(self, kind: str, x: dict, stage: str = "verify",
                compliance: float | None = None) -> Step:
        """The estimate (or the held-out check) on its packings; with
        calibration.precision_percent, in batches of BATCH_PACKINGS until the stage `stops`.
        The held-out check always goes on to its precision: it is the figure a user trusts.
        `compliance`: a fitted compliance to read it with (the held-out check takes the
        verified one's; None: fitted to this step when calibration.compliance is fit)."""
        cal, batch = self.study.calibration, 0
        while True:
            # what may come next: this stage's next batch, and after the verification the
            # held-out check's first
            self.build_ahead(*([(stage, batch + 1)] if cal.precision_percent else []),
                             *([("holdout", 0)] if stage == "verify" else []))
            step = self.run(kind, x, plan=self.plan(stage, batch), record=False,
                            compliance=compliance, lab_mean=True)
            if not cal.precision_percent or self.stops(step, stage):
                break
            batch += 1
        self.history.append(step)
        return step

    def specimens(self, plan=None) -> list:
        """The packings a plan runs, every test's in turn (None: each test's ensemble)."""
        out = []
        for _, test in self.study.named_tests():
            offset, count = plan(test) if plan else (0, None)
            out += [member(test, s).specimen for s in seeds(test, offset, count)]
        return out

    def build_ahead(self, *stages) -> None:
        """Queue the packings of `stages` ((stage, batch) pairs for `plan`, or "sweep": each
        test's ensemble), in the order given, for the builder (none without one)."""
        if self.prefetch is None:
            return
        for stage in stages:
            plan = None if stage == "sweep" else self.plan(*stage)
            self.prefetch.hint(self.specimens(plan), self.store.root)

    def close(self, drain: bool = False) -> None:
        """Stop building ahead (a calibration's end, or its stop); `drain`: once all that was
        queued is built."""
        if self.prefetch is not None:
            self.prefetch.close(drain)

    def clearly_misses(self, step: Step) -> bool:
        """Some response's mean is further from its target than the tolerance and is not
        consistent with it (`judge`: Student's t on the Welch degrees of freedom of its parts):
        the packings measured so far already place the target outside the estimate's interval.
        Student's t, not the 1.96 of `bounds`: on 8 packings the mean lies within 1.96 se only
        91 % of the time, and a false miss costs an iteration."""
        if step.result.get("status") != "ok":
            return False
        tol = self.study.calibration.tolerance_percent / 100
        return any(abs(step.result[r] - self.target[r]) > tol * abs(self.target[r])
                   and self.judge(step.result, r).word == verdict.NOT_CONSISTENT
                   for r in self.responses if step.result.get(r) is not None)

    def count_runs(self, results: list[dict]) -> None:
        """Ensemble results' runs: those started now, and every member run read."""
        self.runs += sum(r["runs"] for r in results)
        self.used.update(m["run_dir"] for r in results for m in r["members"] if m.get("run_dir"))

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

    def judge(self, result: dict, r: str) -> verdict.Verdict:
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

    def tests_table(self, best: Step, held: Step, verdicts: dict) -> dict:
        """Per test and quantity: the target, the verified and held-out means with their se,
        their errors (%) and the held-out check's verdict (`holdout_verdicts`)."""
        out = {}
        for name, test in self.study.named_tests():
            rows = {}
            for q in test.target.values():
                key = joint.prefix(name) + q
                v, h = best.result.get(key), held.result.get(key)
                rows[q] = {
                    "target": self.target[key], "target_se": self.target_se[key],
                    "verified": v, "verified_se": best.result.get(se_key(key)),
                    "verified_error_percent": best.errors.get(key),
                    "holdout": h, "holdout_se": held.result.get(se_key(key)),
                    "holdout_error_percent": held.errors.get(key),
                    "holdout_check": verdicts.get(key),
                    "verdict": (verdicts.get(key) or {}).get("verdict", verdict.NOT_KNOWN)}
            out[name or self.study.name] = {"scene": test.scene, "quantities": rows}
        return out

    def holdout_summary(self, held: Step, verdicts: dict) -> dict:
        r = held.result
        out = {"seeds": r.get("seeds"), "status": r["status"], "members": r.get("members"),
               **{k: r.get(k) for k in ("peak_load_kN", "peak_displacement_mm",
                                        "peak_load_se_kN", "peak_displacement_se_mm",
                                        "valid_fraction")},
               "error_percent": held.error_percent(), "checks": verdicts}
        # every quantity's verdict as one; a one-packing hold-out has no measured scatter, so
        # its verdict is not known
        out["verdict"] = verdict.overall((verdicts.get(k) or {}).get("verdict", verdict.NOT_KNOWN)
                                         for k in self.responses)
        out["consistent"] = out["verdict"] == verdict.CONSISTENT
        return out

    def ensembles_summary(self, best: Step, held: Step) -> dict:
        """The verified and held-out ensembles' sizes, their mean loads' 95 % half-widths, and
        the estimate's validity (with the warning when too few of its packings are valid)."""
        verified, held_seeds = best.result.get("seeds") or [], held.result.get("seeds") or []
        fraction = best.result.get("valid_fraction")
        return {"packings": {"sweep": self.study.specimen.ensemble, "verified": len(verified),
                             "holdout": len(held_seeds),
                             # the valid tests the splitting test's mean load stands on
                             "verified_counted": measured_count(best.result, self.load_keys[0]),
                             "holdout_counted": measured_count(held.result, self.load_keys[0])},
                "half_width_percent": {
                    "verified": half_width_percent(best.result, self.load_keys[0]),
                    "holdout": half_width_percent(held.result, self.load_keys[0])},
                "valid": best.result.get("valid"), "valid_fraction": fraction,
                "validity_warning": validity_warning(fraction, len(verified) or 1)}
