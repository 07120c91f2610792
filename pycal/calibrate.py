"""Calibration: physics jump, one-at-a-time sweep, fit, estimate, verify, then iterate.

1. Jump (the paper lacks it; its rules are jump.py's): peak load grows about in proportion to
   the bond strengths and the displacement at peak about as strength / E_c. From the run at X0,
   sigma_c and tau_c are scaled by s and E_c by e in limited log steps on those laws, a strength
   bracket is bisected where the load stops following them, for up to jump.MAX_RUNS runs or
   until both errors are below 5 %. Fixed parameters take their fixed values; the steps of the
   rescaled parameters scale with them (relative steps kept).
2. Sweep the free parameters one at a time around the jump point; fit; solve for the estimate
   nearest the jump point in step units; run it (verification).
3. While the verified errors exceed the tolerance and iterations remain: correct the fitted
   coefficients with the secant (Broyden) update from the last verification run, re-solve near
   the current estimate inside a trust region (+- 1 step round it, halved after a step that did
   not help), and run it (one run per iteration); if that fails to reduce the error,
   sweep again around the best estimate with half the steps (stored runs are reused).
4. Ensembles (`specimen.ensemble: N`): the jump finds the scale on the first packing alone (one
   run each; the jump's start is ten times off, far beyond the 20-40 % packing scatter), then
   the sweep, the estimate and the iterations use ensemble means on all N packings. A point
   has converged when each response is within the tolerance or within the 95 % interval of
   the ensemble mean (combined with the target's own uncertainty), whichever is wider:
   chasing 0.3 % against a 7 % standard error buys nothing. The report says which bound held.
5. Held out: the estimate is run on `calibration.holdout` fresh packings (seeds after the
   ensemble's), never used above; their mean against the target is the figure to trust.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import joint
from . import jump as jump_rules
from .brazilian import initial_slope_kN_per_mm
from .ensemble import valid_count
from .fit import fit_table, stiffness_slopes
from .optimize import (
    Z95,
    LinearModel,
    misfit,
    packings_dof,
    pinning,
    q95,
    solve,
    uncertainty,
    welch_dof,
    with_stiffness,
)
from .scene import se_key
from .store import Store
from .study import PARAMETERS, Study, StudyError
from .sweep import DESIGN_OFFSETS, check_design, design, member_rows, table_rows

BATCH_PACKINGS = 4        # sequential verification and hold-out add packings four at a time
# an estimate is a calibration of valid tests when at least 3 of 4 packings there are valid
# (one packing's verdict can flip under a 0.02 % change: the fraction is the figure)
VALID_FRACTION_REQUIRED = 0.75
TRUST_RADIUS = 1.0        # secant steps: at most one sweep step from the best point


class CalibrationStopped(RuntimeError):
    """A valid study whose calibration cannot reach its target (exit 1, not 2): where it
    stopped and why. The runs so far stay in the store; `Calibration.history` holds them."""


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
    def response(self) -> np.ndarray:
        return np.array([self.result[r] for r in self.responses])

    def error_percent(self) -> dict:
        """The errors against the target under the names of the JSON and the report: the
        splitting test's load and displacement (None without one)."""
        load, disp = self.load_keys
        return {"load": self.errors.get(load), "displacement": self.errors.get(disp)}


def _errors(result: dict, target: dict) -> dict:
    """Each target quantity's error, % (infinite where the run gave no value)."""
    if result.get("status") != "ok":
        return {r: float("inf") for r in target}
    return {r: (float("inf") if result.get(r) is None else
                abs(result[r] - target[r]) / target[r] * 100) for r in target}


def _worst(errors: dict) -> float:
    return max(errors.values())


def _project(x: dict, study: Study, keep: tuple[str, ...]) -> dict:
    """The nearest point (relative change, positive values) that satisfies the constraints;
    fixed values are held, and the parameters in `keep` move only as a last resort (weight
    100), so a constraint such as tau_c - sigma_c >= 100 raises tau_c rather than undoing the
    strength scaling that aims at the target load."""
    from scipy.optimize import minimize

    from .optimize import PHYSICAL_LOWER

    if all(c.value(x) >= 0 for c in study.constraints):
        return x
    # only what a constraint names can help meet it: the rest stay exactly where they are (an
    # optimiser over all of them left beta at 1.0000000255 on the demo)
    named = {p for c in study.constraints for p, v in c.coefficients if v}
    movable = [p for p in PARAMETERS if p not in study.fixed and p in named]
    ref = np.array([abs(x[p]) or 1.0 for p in movable])
    weight = np.array([100.0 if p in keep else 1.0 for p in movable])
    x_m = np.array([x[p] for p in movable])

    def full(z):
        y = dict(x)
        y.update(zip(movable, (x_m + ref * z).tolist(), strict=True))
        return y

    cons = [{"type": "ineq", "fun": (lambda z, c=c: c.value(full(z)))} for c in study.constraints]
    bounds = [((PHYSICAL_LOWER[p] - x[p]) / r, None) for p, r in zip(movable, ref, strict=True)]
    out = minimize(lambda z: float(np.sum(weight * z * z)), np.zeros(len(movable)),
                   constraints=cons, bounds=bounds, method="SLSQP")
    if not out.success or any(c.value(full(out.x)) < -1e-6 for c in study.constraints):
        raise StudyError(study.path, "constraints", "no point near the rescaled values "
                         f"satisfies {', '.join(c.text for c in study.constraints)}")
    return full(out.x)


def check_constraints(study: Study) -> None:
    """Refuse constraints that no physical values hold together with the fixed ones: that is
    the file's fault (exit 2). Any other set can always be met by a projection, so the
    constraints never stop a calibration later."""
    from scipy.optimize import linprog

    from .optimize import PHYSICAL_LOWER

    if not study.constraints:
        return
    movable = [p for p in PARAMETERS if p not in study.fixed]
    rows, rhs = [], []
    for c in study.constraints:       # sum c_p x_p >= rhs, as -sum c_p x_p <= -rhs
        coef = dict(c.coefficients)
        rows.append([-coef.get(p, 0.0) for p in movable])
        rhs.append(-(c.rhs - sum(coef.get(p, 0.0) * v for p, v in study.fixed.items())))
    out = linprog(np.zeros(len(movable)), A_ub=np.array(rows).reshape(-1, len(movable)),
                  b_ub=rhs, bounds=[(PHYSICAL_LOWER[p], None) for p in movable],
                  method="highs")
    if out.status == 2:
        texts = ", ".join(c.text for c in study.constraints)
        raise StudyError(study.path, "constraints", f"{texts} cannot hold together with the "
                         "fixed values at any positive microparameters")


def jump_point(study: Study, x0: dict, log_s: float, log_e: float) -> dict:
    """X0 with the strengths scaled by s and E_c by e (fixed values held), projected onto the
    constraints."""
    new = dict(x0)
    new["sigma_c"] *= math.exp(log_s)
    new["tau_c"] *= math.exp(log_s)
    new["E_c"] *= math.exp(log_e)
    new.update(study.fixed)
    return _project(new, study, keep=("sigma_c", "E_c"))


class Calibration:
    def __init__(self, study: Study, store: Store, workers=None, scheduler=None,
                 progress=True):
        if study.target is None:
            raise StudyError(study.path, "target", "missing: calibrate needs target."
                             "peak_load_kN and target.peak_displacement_mm")
        if not study.free():
            raise StudyError(study.path, "steps", "no free parameter has a step")
        # what the study file itself decides is refused now, before any run (exit 2): a sweep
        # whose X0 - 2 dX leaves the physical range stays outside it at every centre (the
        # steps scale with the centre), and a test that cannot run
        x0 = study.initial.as_dict()
        check_design(study, design(x0, {p: abs(v) for p, v in study.steps.items()},
                                   study.free(), DESIGN_OFFSETS[study.calibration.design]))
        joint.check_tests(study)
        check_constraints(study)
        self.study, self.store = study, store
        self.workers, self.scheduler, self.progress = workers, scheduler, progress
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
            comp = self._check_compliance_fit()
            self.jump_tests = [self.jump_test, comp]
            self.jump_keys = (self.load_keys[0], joint.prefix(comp) + "youngs_modulus_GPa")
        self.compliance_se = None    # the estimate's fitted C's se, once it is chosen
        self.compliance_dof = math.inf   # ... and its degrees of freedom
        self.fitted = tuple(r for r in self.responses
                            if not (self.fit_compliance and r == self.load_keys[1]))
        self.fit_target = {r: self.target[r] for r in self.fitted}
        self.history: list[Step] = []
        self._best: Step | None = None     # set by run()
        self.fits = []
        self.runs = 0            # LAMMPS runs this calibration started
        self.used: set = set()   # every run it read (started now or found in the store)
        self.left_out = 0        # sweep points not quasi-static, left out of the fits
        self.notes: list[str] = []
        self.phase = "the run at X0"   # where a stop happened, for its message

    def _check_compliance_fit(self) -> str:
        """calibration.compliance: fit needs a crosshead reading to fit and a modulus to pin E_c
        (exit 2 before any run); returns the modulus test's name."""
        where = "calibration.compliance"
        if self.main is None or self.main[1].target.displacement != "platens":
            raise StudyError(self.study.path, where, "fit needs a splitting test whose "
                             "target.displacement is platens (the crosshead's reading)")
        if self.main[1].loading.machine_compliance_mm_per_kN:
            raise StudyError(self.study.path, where, "fit, and loading."
                             "machine_compliance_mm_per_kN is given too: set one or the other")
        comp = joint.modulus_test(self.study)
        if comp is None:
            raise StudyError(self.study.path, where, "fit needs a compression test with a "
                             "youngs_modulus_GPa target under tests: (with C free, only a "
                             "modulus pins E_c)")
        return comp

    def _run(self, kind: str, x: dict, plan=None, jump_only: bool = False,
             record: bool = True, compliance: float | None = None) -> Step:
        """One state point on every test (`plan(test)`: its seed offset and packings; default
        its ensemble; `jump_only`: the tests the jump aims, judged by its two quantities).
        With calibration.compliance: fit the crosshead's reading takes `compliance` (mm/kN),
        or, when None, the compliance fitted to this very result."""
        only = self.jump_tests if jump_only else None
        fitted_c = None
        study = self.study if compliance is None else self._with_compliance(compliance)
        result = joint.run_points(study, [x], self.store, only=only, plan=plan,
                                  workers=self.workers, scheduler=self.scheduler,
                                  progress=False)[0]
        self._count_runs([result])
        if (self.fit_compliance and compliance is None and not jump_only
                and result["status"] == "ok"):
            fitted_c = fitted_compliance(result["tests"][self.jump_test], *(
                f[self.load_keys[1]] for f in (self.target, self.target_se, self.target_dof)))
            # the same stored runs, read with C F added
            result = joint.run_points(self._with_compliance(readable(fitted_c["mm_per_kN"])),
                                      [x], self.store, plan=plan, workers=self.workers,
                                      scheduler=self.scheduler, progress=False)[0]
        elif compliance is not None:
            fitted_c = {"mm_per_kN": compliance, "se_mm_per_kN": None, "dof": math.inf}
        aims = ({k: self.target[k] for k in self.jump_keys} if jump_only else self.target)
        step = Step(kind, dict(x), result, _errors(result, aims), self.load_keys,
                    () if jump_only else self.fitted, fitted_c)
        if record:
            self.history.append(step)
        return step

    def _with_compliance(self, compliance_mm_per_kN: float) -> Study:
        return joint.with_compliance(self.study, self.jump_test, compliance_mm_per_kN)

    def _plan(self, stage: str, batch: int = 0):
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

    def _measure(self, kind: str, x: dict, stage: str = "verify",
                 compliance: float | None = None) -> Step:
        """The estimate (or the held-out check) on its packings; with
        calibration.precision_percent, in batches of BATCH_PACKINGS until the 95 % half-width
        of its own mean load is within it (or max_packings are in, or a run failed).
        `compliance`: a fitted compliance to read it with (the held-out check takes the
        verified one's; None: fitted to this step when calibration.compliance is fit)."""
        cal, batch = self.study.calibration, 0
        while True:
            step = self._run(kind, x, plan=self._plan(stage, batch), record=False,
                             compliance=compliance)
            packings = len(step.result.get("seeds") or [])
            if (not cal.precision_percent or step.result.get("status") != "ok"
                    or packings >= cal.max_packings
                    or half_width_percent(step.result, self.load_keys[0])
                    <= cal.precision_percent):
                break
            batch += 1
        self.history.append(step)
        return step

    def _count_runs(self, results: list[dict]) -> None:
        """Ensemble results' runs: those started now, and every member run read."""
        self.runs += sum(r["runs"] for r in results)
        self.used.update(m["run_dir"] for r in results for m in r["members"] if m.get("run_dir"))

    def bounds(self, step: Step) -> dict:
        """Per response, the distance from the target that counts as a match (same units): the
        tolerance or the 95 % interval of the mean with the target's uncertainty, the wider."""
        tol = self.study.calibration.tolerance_percent / 100
        out = {}
        for r in self.responses:
            interval = Z95 * self._combined_se(step.result, r)
            out[r] = {"bound": max(tol * self.target[r], interval),
                      "by": "interval" if interval > tol * self.target[r] else "tolerance"}
        return out

    def _se_parts(self, result: dict, r: str) -> list[tuple[float, float]]:
        """The standard errors an ensemble mean's distance from its target carries, each with
        its degrees of freedom: the ensemble's own (n - 1), the target's, and for a crosshead
        displacement read with a fitted compliance, that C's (its se times the mean load: the
        held-out packings are read with the verified ensemble's C)."""
        parts = [(result.get(se_key(r)) or 0.0, packings_dof(len(result.get("seeds") or []))),
                 (self.target_se[r], self.target_dof[r])]
        if self.compliance_se is not None and r == self.load_keys[1]:
            parts.append((self.compliance_se * (result.get(self.load_keys[0]) or 0.0),
                          self.compliance_dof))
        return parts

    def _combined_se(self, result: dict, r: str) -> float:
        return math.sqrt(sum(se**2 for se, _ in self._se_parts(result, r)))

    def _combined_dof(self, result: dict, r: str) -> float:
        """The Welch degrees of freedom of `_combined_se`."""
        return welch_dof(self._se_parts(result, r))

    def _consistent(self, result: dict, r: str) -> bool:
        """The held-out mean agrees with the target: within the 95 % quantile of Student's t
        (its Welch degrees of freedom) of their combined standard error."""
        return bool(abs(result[r] - self.target[r])
                    <= q95(self._combined_dof(result, r)) * self._combined_se(result, r))

    def matches(self, step: Step) -> bool:
        if step.result.get("status") != "ok":
            return False
        return all(abs(step.result[r] - self.target[r]) <= b["bound"]
                   for r, b in self.bounds(step).items())

    def _sweep(self, centre: dict, steps: dict):
        free = self.study.free()
        cal = self.study.calibration
        points = design(centre, steps, free, DESIGN_OFFSETS[cal.design])
        check_design(self.study, points)
        joint.check_tests(self.study)
        results = joint.run_points(self.study, points, self.store, workers=self.workers,
                                   scheduler=self.scheduler, progress=self.progress,
                                   label="calibration sweep")
        self._count_runs(results)
        stacked = (*self.fitted, *map(se_key, self.fitted))
        rows = _usable(table_rows(points, results, stacked))
        self.left_out += sum(r["status"] == "ok" and r.get("quasi_static") is False
                             for r in results)
        fit = fit_table(rows, centre, free, cal.r2_threshold, source=str(self.study.path),
                        responses=self.fitted, rule="t" if cal.design == "cheap" else "r2")
        self.fits.append((centre, steps, fit, table_rows(points, results, stacked),
                          member_rows(points, results)))
        return fit

    def _solve(self, model, centre, steps, anchor):
        return solve(model, centre, steps, self.study.free(), self.study.fixed,
                     self.study.constraints, self.fit_target, self.study.calibration.objective,
                     source=str(self.study.path), anchor=anchor)

    def _jump(self, current: Step) -> Step:
        """Rescaling runs from X0 (`current`) by the rules of jump.py; the best of them."""
        x0 = current.x
        load, second = self.jump_keys
        aim = (math.log(self.target[load]), math.log(self.target[second]))
        steps = [current]

        def evaluate(log_s: float, log_e: float) -> jump_rules.Probe | None:
            nxt = self._run("jump", jump_point(self.study, x0, log_s, log_e),
                            plan=self._plan("first"), jump_only=bool(self.study.tests))
            if nxt.result["status"] not in ("ok", "no_peak"):
                self.notes.append(f"a jump run ended {nxt.result['status']} "
                                  f"({nxt.result.get('reason', '')})")
                return None
            if any(nxt.result.get(k) is None for k in self.jump_keys):
                self.notes.append(f"a jump run read no {' or '.join(self.jump_keys)}")
                return None
            steps.append(nxt)
            return self._probe(nxt, log_s, log_e)

        law = jump_rules.MODULUS_LAW if self.fit_compliance else jump_rules.PHYSICS
        probes = jump_rules.search(evaluate, self._probe(current, 0.0, 0.0), aim, law)
        return steps[jump_rules.best(probes, aim)]

    def _probe(self, step: Step, log_s: float, log_e: float) -> jump_rules.Probe:
        """A jump run on the jump's log scales (its load and displacement, or gauge modulus,
        against X0's)."""
        r, (load, second) = step.result, self.jump_keys
        return jump_rules.Probe(
            log_s, log_e, math.log(r[load]), math.log(r[second]),
            teaches=(r["status"] == "ok" and r.get("valid") is True
                     and r.get("quasi_static") is not False),
            censored=r["status"] == "no_peak")

    def best(self) -> Step:
        """The verified run closest to the target, as `run` chose it."""
        return self._best

    def run(self, iterations: int | None = None) -> dict:
        """The whole calibration: its phases in turn, then the summary (calibrate --json)."""
        start = time.perf_counter()
        iterations = self.study.calibration.iterations if iterations is None else iterations
        try:
            current, centre, centre_steps = self._jump_phase()
            self.phase = "the sweep round the jump point"
            fit, best, current = self._estimate_phase(current, centre, centre_steps)
            self.phase = "the iterations"
            best, done, fit_used, centre_steps = self._iterate(best, current, fit,
                                                               centre_steps, iterations)
            self._best = best
            if best.compliance is not None:     # the report reads the crosshead with it
                self.compliance_se = best.compliance["se_mm_per_kN"]
                self.compliance_dof = best.compliance["dof"]
                self.main = (self.jump_test, dict(self._with_compliance(
                    best.compliance_read_mm_per_kN).tests)[self.jump_test])
            self.phase = "the held-out check"
            return self._summary(best, done, fit_used, centre_steps, start)
        except StudyError as exc:
            # the study was checked before the first run: what stops a calibration now is
            # where its target leads (a constraint that cannot hold there, a target out of the
            # fitted model's reach), not the file
            raise CalibrationStopped(f"{self.study.name}: the calibration stopped in "
                                     f"{self.phase} after {self.runs} LAMMPS runs: "
                                     f"{exc.key}: {exc.message}") from None

    def _jump_phase(self) -> tuple[Step, dict, dict]:
        """1. The physics jump, on the first packing of the splitting test (the scale is ten
        times off; the ensemble's scatter is corrected by the sweep that follows); a study
        with no splitting test sweeps round X0 itself. Returns the jump's best step, the
        sweep's centre and its steps (the rescaled parameters' steps scaled with them)."""
        study = self.study
        x0 = study.initial.as_dict()
        steps = {p: abs(v) for p, v in study.steps.items()}
        current = Step("initial", dict(x0), {}, {})
        if self.main is not None:
            current = self._run("initial", x0, plan=self._plan("first"),
                                jump_only=bool(study.tests))
            # a run with no peak before the displacement limit still bounds the peak from
            # below: the jump can start from it
            if current.result["status"] not in ("ok", "no_peak") or any(
                    current.result.get(k) is None for k in self.jump_keys):
                raise CalibrationStopped(f"{study.name}: the run at the initial values ended "
                                         f"{current.result['status']} "
                                         f"({', '.join(self.jump_keys)}: "
                                         + ", ".join(str(current.result.get(k))
                                                     for k in self.jump_keys) + "): "
                                         f"{current.result.get('reason', '')}")
            self.phase = "the physics jump"
            current = self._jump(current)
        centre = dict(current.x)
        centre_steps = dict(steps)
        for p in ("E_c", "sigma_c", "tau_c"):
            if p in centre_steps:
                centre_steps[p] = steps[p] * centre[p] / x0[p]
        return current, centre, centre_steps

    def _estimate_phase(self, current: Step, centre: dict, centre_steps: dict):
        """2. Sweep, fit, estimate, verify: returns the fit, the best step and the anchor of
        the secant updates."""
        try:
            fit = self._sweep(centre, centre_steps)
        except StudyError as exc:
            raise CalibrationStopped(
                f"{self.study.name}: the sweep round the jump point cannot be fitted: "
                f"{exc.message} ({self.left_out} of its points were not quasi-static)") from None
        model = LinearModel(fit.intercepts, fit.coefficients)
        est = self._solve(model, centre, centre_steps, centre)
        verified = self._measure("estimate", est.x)
        if self.study.specimen.ensemble == 1 and not self.study.tests and current.result:
            # the jump runs are on the same one packing
            best = min((verified, current), key=lambda s: _worst(s.errors))
        else:
            best = verified
            current = verified
        anchor = current if current.result.get("status") == "ok" else verified
        return fit, best, anchor

    def _iterate(self, best: Step, anchor: Step, fit, centre_steps: dict, iterations: int):
        """3. While the best point does not match: secant corrections inside a trust region,
        or a finer sweep when they fail. Returns the best step, the iterations done, the fit
        the model last came from and its steps."""
        free = self.study.free()
        scale = np.array([centre_steps[p] for p in free])
        model = LinearModel(fit.intercepts, fit.coefficients)
        jac = model.jacobian(free)
        done, radius = 0, TRUST_RADIUS
        fit_used = fit
        while not self.matches(best) and done < iterations:
            done += 1
            latest = self.history[-1]
            if latest.result["status"] == "ok" and anchor is not latest:
                dz = np.array([latest.x[p] - anchor.x[p] for p in free]) / scale
                dy = latest.response - anchor.response
                if dz @ dz > 0:
                    jz = jac * scale
                    jz += np.outer(dy - jz @ dz, dz) / (dz @ dz)
                    jac = jz / scale
            model = _secant_model(jac, best, free)
            # trust region: a box of +- `radius` steps round the best point (the solver's box is
            # +- 2 of the steps it is given); halved after a step that did not help, since a
            # rough response punishes long secant steps (a twin went from 1.9 % to 9 % at 2)
            box = {p: v * radius / 2 for p, v in centre_steps.items()}
            est = self._solve(model, best.x, box, best.x)
            trial = self._measure("secant", est.x)
            anchor = best
            if _worst(trial.errors) < _worst(best.errors):
                best = trial
                radius = min(TRUST_RADIUS, 2 * radius)
                continue
            radius /= 2
            # the secant step did not help: a finer sweep around the best estimate
            centre = dict(best.x)
            centre_steps = {p: v / 2 for p, v in centre_steps.items()}
            scale = np.array([centre_steps[p] for p in free])
            try:
                fit = self._sweep(centre, centre_steps)
            except StudyError as exc:     # too few usable points to fit: stop, keep the best
                self.notes.append(f"the finer sweep round the best point could not be fitted "
                                  f"({exc.message}); stopped there")
                break
            model = LinearModel(fit.intercepts, fit.coefficients)
            fit_used = fit
            jac = model.jacobian(free)
            est = self._solve(model, centre, centre_steps, centre)
            trial = self._measure("resweep", est.x)
            anchor = best
            if _worst(trial.errors) < _worst(best.errors):
                best = trial
        return best, done, fit_used, centre_steps

    def _summary(self, best: Step, done: int, fit_used, centre_steps: dict, start: float
                 ) -> dict:
        """4-5. The held-out check on fresh packings, the intervals, what pins what, and the
        summary (`pycal calibrate --json`)."""
        study, free = self.study, self.study.free()
        x0 = study.initial.as_dict()
        if study.calibration.local_slopes:
            # the slopes the intervals stand on, measured round the estimate itself
            centre_steps = {p: v / 2 for p, v in centre_steps.items()}
            try:
                fit_used = self._sweep(best.x, centre_steps)
            except StudyError as exc:
                self.notes.append(f"the sweep round the estimate could not be fitted "
                                  f"({exc.message}); the intervals use the last fit's slopes")
                centre_steps = {p: v * 2 for p, v in centre_steps.items()}
        model_used = LinearModel(fit_used.intercepts, fit_used.coefficients)
        # 5. held out: fresh packings, never used above
        n = study.specimen.ensemble
        held = self._measure("holdout", best.x, "holdout",
                             compliance=best.compliance_read_mm_per_kN)
        response_se = {r: self._combined_se(best.result, r) for r in self.fitted}
        response_dof = {r: self._combined_dof(best.result, r) for r in self.fitted}
        spread = uncertainty(model_used, best.x, free, centre_steps, self.fit_target,
                             response_se, fit_used.slope_se, fit_used.x0, response_dof)
        if n == 1 and not any(self.target_se.values()):
            # one packing and an exact target measure no scatter: an interval would be a lie
            spread["interval"] = {p: None for p in spread["interval"]}
            spread["covariance"] = None
            self.notes.append("no intervals: one packing and a target without uncertainty "
                              "measure no scatter (set specimen.ensemble, or the lab's sd)")
        return {
            "with_stiffness": self._with_stiffness(model_used, best),
            "estimate": best.x,
            "verified": _public(best.result),
            "error_percent": best.error_percent(),
            "iterations": done, "runs": self.runs, "runs_used": len(self.used),
            "wall_s": round(time.perf_counter() - start, 2),
            "converged": self.matches(best),
            "stopped_by": {r: b["by"] for r, b in self.bounds(best).items()},
            "jump": {"from": x0, "to": self.fits[0][0]},
            "best_run_dir": best.result["run_dir"],
            "objective": misfit({r: best.result[r] for r in self.responses}, self.target,
                                study.calibration.objective),
            **spread,
            "pinning": pinning(model_used, free, centre_steps, self.fit_target),
            "slope_steps": {p: centre_steps[p] for p in free},   # what the intervals stand on
            "compliance": self._compliance(best),
            "responses": list(self.responses),
            "holdout": self._holdout(held),
            "tests": self._tests(best, held),
            "packings": {"sweep": n, "verified": len(best.result.get("seeds") or []),
                         "holdout": len(held.result.get("seeds") or [])},
            "half_width_percent": {
                "verified": half_width_percent(best.result, self.load_keys[0]),
                "holdout": half_width_percent(held.result, self.load_keys[0])},
            "valid": best.result.get("valid"),
            "valid_fraction": best.result.get("valid_fraction"),
            "validity_warning": validity_warning(best.result.get("valid_fraction"),
                                                 len(best.result.get("seeds") or [1])),
            "left_out_not_quasi_static": self.left_out, "notes": self.notes,
            "invalid_runs": sum(s.result.get("valid") is False for s in self.history),
        }

    def _compliance(self, best: Step) -> dict:
        """The machine compliance the crosshead was read with: given, or fitted at the
        estimate with its 95 % interval (the verified ensemble's scatter and the target's)."""
        if not self.fit_compliance:
            c = self.main[1].loading.machine_compliance_mm_per_kN if self.main else 0.0
            return {"mode": "given", "mm_per_kN": c, "interval": None}
        c = best.compliance or {"mm_per_kN": None, "se_mm_per_kN": None}
        value, se = c["mm_per_kN"], c["se_mm_per_kN"]
        half = None if se is None else q95(c["dof"]) * se
        out = {"mode": "fit", "mm_per_kN": value, "se_mm_per_kN": se,
               "interval": None if se is None else [value - half, value + half]}
        if value is not None and value < 0:
            self.notes.append(f"the fitted compliance is negative ({value:.4g} mm/kN): the "
                              "model's own platen travel exceeds the crosshead's target; read "
                              "with C = 0")
        return out

    def _tests(self, best: Step, held: Step) -> dict:
        """Per test and quantity: the target, the verified and held-out means with their se,
        their errors (%) and whether the held-out mean is consistent with the target."""
        out = {}
        for name, test in self.study.named_tests():
            rows = {}
            for q in test.target.values():
                key = joint.prefix(name) + q
                v, h = best.result.get(key), held.result.get(key)
                ok = held.result.get("status") == "ok" and h is not None and len(
                    held.result.get("seeds") or []) > 1
                rows[q] = {
                    "target": self.target[key], "target_se": self.target_se[key],
                    "verified": v, "verified_se": best.result.get(se_key(key)),
                    "verified_error_percent": best.errors.get(key),
                    "holdout": h, "holdout_se": held.result.get(se_key(key)),
                    "holdout_error_percent": held.errors.get(key),
                    "consistent": bool(ok and self._consistent(held.result, key))}
            out[name or self.study.name] = {"scene": test.scene, "quantities": rows}
        return out

    def _with_stiffness(self, model: LinearModel, best: Step) -> dict | None:
        """What the lab curve's initial stiffness, as a third target, would pin. Its value is
        the lab curve's (10-50 % of its maximum), or, with no curve, the verified ensemble's.
        (The splitting test's alone: a joint study has its other tests' quantities instead.)"""
        if self.study.tests or self.study.scene != "brazilian":
            return None
        centre, steps, _, rows, _ = self.fits[-1]
        slopes = stiffness_slopes(_usable(rows), centre, self.study.free(),
                                  self.study.calibration.r2_threshold)
        curve = self.study.target.curve
        stiffness = (initial_slope_kN_per_mm(np.array(curve)) if curve
                     else best.result.get("initial_slope_kN_per_mm"))
        if not stiffness:
            return None
        return {"target_kN_per_mm": stiffness,
                "source": "the lab curve" if curve else "the verified ensemble (no lab curve)",
                "slopes": slopes, **with_stiffness(model, slopes, self.study.free(), steps,
                                                   self.target, stiffness)}

    def _holdout(self, held: Step) -> dict:
        r = held.result
        out = {"seeds": r.get("seeds"), "status": r["status"], "members": r.get("members"),
               **{k: r.get(k) for k in ("peak_load_kN", "peak_displacement_mm",
                                        "peak_load_se_kN", "peak_displacement_se_mm",
                                        "valid_fraction")},
               "error_percent": held.error_percent()}
        # consistent: every quantity (see `_consistent`); a one-packing hold-out has no
        # measured scatter, so it cannot be
        out["consistent"] = bool(r["status"] == "ok" and len(r.get("seeds") or []) > 1 and all(
            self._consistent(r, k) for k in self.responses))
        return out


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
    ok = [m for m in test_result["members"] if m["status"] == "ok"]
    load = np.array([m["peak_load_kN"] for m in ok])
    travel = np.array([m["peak_displacement_mm"] for m in ok])
    c = (target_mm - travel.mean()) / load.mean()
    scatter = float(np.std(travel + c * load, ddof=1) / math.sqrt(len(ok))) if len(ok) > 1 else 0
    return {"mm_per_kN": float(c),
            "se_mm_per_kN": math.hypot(scatter, target_se_mm) / float(load.mean()),
            "dof": welch_dof([(scatter, packings_dof(len(ok))),
                              (target_se_mm, target_dof)])}


def half_width_percent(result: dict, key: str) -> float:
    """The 95 % half-width of an ensemble's mean `key` (its own standard error), % of the
    mean; infinite with no scatter measured (one packing) or no mean."""
    mean, se = result.get(key), result.get(se_key(key))
    if not mean or se is None or len(result.get("seeds") or []) < 2:
        return float("inf")
    return 100 * Z95 * se / abs(mean)


def runs_text(summary: dict) -> str:
    """'163 LAMMPS runs', or '163 LAMMPS runs (160 from the store)' when some were stored."""
    used, started = max(summary["runs_used"], summary["runs"]), summary["runs"]
    return f"{used} LAMMPS runs" + (f" ({used - started} from the store)" if used > started
                                    else "")


def validity_warning(valid_fraction: float | None, packings: int) -> str | None:
    """The warning for an estimate whose packings are too seldom valid tests (None if not)."""
    if valid_fraction is None or valid_fraction >= VALID_FRACTION_REQUIRED:
        return None
    valid = valid_count(valid_fraction, packings)
    return (f"only {valid} of {packings} packing(s) at the estimate are valid tests (a "
            f"calibration of valid tests needs {VALID_FRACTION_REQUIRED:.0%}): the splitting "
            "load there is not the material's tensile strength; see the report")


def _usable(rows: list[dict]) -> list[dict]:
    """Sweep rows a fit may use: ok, and quasi-static (a run that is not is no test)."""
    return [row for row in rows if row["status"] == "ok" and row.get("quasi_static") is not False]


PUBLIC_KEYS = ("status", "peak_load_kN", "peak_displacement_mm", "peak_load_se_kN",
               "peak_displacement_se_mm", "peak_load_cov", "valid", "valid_fraction",
               "invalid_reason", "members", "seeds", "wall_s", "run_dir",
               "splitting_strength_MPa", "platen_displacement_mm", "specimen_displacement_mm",
               "lateral_expansion_mm")


def _public(result: dict) -> dict:
    """The keys of `pycal run --json` on an ensemble."""
    return {k: result.get(k) for k in PUBLIC_KEYS}


def _secant_model(jac: np.ndarray, through: Step, free: list[str]) -> LinearModel:
    """Linear responses with slopes `jac` over the free parameters, passing through the
    verified response of `through` (the other parameters are constant in a calibration)."""
    return LinearModel(
        {r: float(through.response[i] - sum(jac[i, k] * through.x[p]
                                            for k, p in enumerate(free)))
         for i, r in enumerate(through.responses)},
        {r: {p: float(jac[i, k]) for k, p in enumerate(free)}
         for i, r in enumerate(through.responses)})
