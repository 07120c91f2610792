"""Calibration: physics jump, one-at-a-time sweep, fit, estimate, verify, then iterate.

1. Jump (the paper lacks it; its rules are jump.py's): peak load grows about in proportion to
   the bond strengths and the displacement at peak about as strength / E_c. From the run at X0,
   sigma_c and tau_c are scaled by s and E_c by e in limited log steps on those laws, a strength
   bracket is bisected where the load stops following them, for up to jump.MAX_RUNS runs or
   until both errors are below 5 %. Only free parameters move (a parameter without a step, or
   fixed, keeps its value); the steps of the rescaled parameters scale with them (relative
   steps kept).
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
5. Held out: once every decision above is taken, the estimate is run on `calibration.holdout`
   fresh packings (seeds after every seed the verification may reach), first run then and read
   by nothing above: a prediction of the fitted tests on packings the calibration never saw,
   its interval carrying their scatter and the estimate's covariance (Judge.holdout_verdicts),
   judged by verdict.py's one rule. It decides nothing: it is the figure to trust.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import joint, jump_runs, summaries
from .compliance import compliance_summary
from .ensemble import LAB_FLOOR
from .fit import fit_table, stiffness_target
from .judge import Judge, Step
from .lab import CalibrationStopped, Lab
from .optimize import LinearModel, misfit, pinning, solve
from .scene import se_key
from .store import Store
from .study import PARAMETERS, Study, StudyError
from .sweep import DESIGN_OFFSETS, check_design, design, member_rows, table_rows, usable_rows

TRUST_RADIUS = 1.0        # secant steps: at most one sweep step from the best point


@dataclass(frozen=True)
class Outcome:
    """What a calibration leaves for its report: the study, its judge (the targets, the
    splitting test), every step it measured, the sweeps' fits, the best step and the summary
    (both None when it stopped before its estimate), and the folder its runs are kept in."""
    study: Study
    judge: Judge
    history: list
    fits: list
    best: Step | None
    summary: dict | None
    store_root: Path


def _worst(errors: dict) -> float:
    return max(errors.values())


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


class Calibration:
    """The phases of a calibration (module docstring) over a `Lab`, which runs the state points,
    keeps their history and judges them against the targets."""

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
        self.study, self.store, self.progress = study, store, progress
        self.lab = Lab(study, store, workers, scheduler)
        self._best: Step | None = None     # set by run()
        self.fits = []
        self.left_out = 0        # sweep points not quasi-static, left out of the fits
        self.notes: list[str] = []
        self.phase = "the run at X0"   # where a stop happened, for its message

    def _sweep(self, centre: dict, steps: dict):
        free = self.study.free()
        cal = self.study.calibration
        points = design(centre, steps, free, DESIGN_OFFSETS[cal.design])
        check_design(self.study, points)
        joint.check_tests(self.study)
        results = joint.run_points(self.study, points, self.store, workers=self.lab.workers,
                                   scheduler=self.lab.scheduler, progress=self.progress,
                                   label="calibration sweep")
        self.lab.count_runs(results)
        stacked = (*self.lab.judge.fitted, *map(se_key, self.lab.judge.fitted))
        every = table_rows(points, results, stacked)
        rows = usable_rows(every, self.lab.judge.fitted)
        unmeasured = len(usable_rows(every)) - len(rows)
        if unmeasured:
            self.notes.append(f"{unmeasured} sweep point(s) had no mean of a fitted quantity "
                              "(every packing's gauge cracked) and were left out of the fit")
        self.left_out += sum(r["status"] == "ok" and r.get("quasi_static") is False
                             for r in results)
        fit = fit_table(rows, centre, free, cal.r2_threshold, source=str(self.study.path),
                        responses=self.lab.judge.fitted,
                        rule="t" if cal.design == "cheap" else "r2")
        self.fits.append((centre, steps, fit, every, member_rows(points, results)))
        return fit

    def _solve(self, model, centre, steps, anchor):
        study = self.study
        return solve(model, centre, steps, study.free(), study.fixed, study.constraints,
                     self.lab.judge.fit_target, study.calibration.objective, source=str(study.path),
                     anchor=anchor)

    def best(self) -> Step:
        """The verified run closest to the target, as `run` chose it."""
        return self._best

    def run(self, iterations: int | None = None) -> Outcome:
        """The whole calibration: its phases in turn, then its outcome (the summary:
        calibrate --json)."""
        start = time.perf_counter()
        iterations = self.study.calibration.iterations if iterations is None else iterations
        return self.outcome(self._run(iterations, start))

    def outcome(self, summary: dict | None = None) -> Outcome:
        """The record the report reads (`summary` None: a calibration that stopped)."""
        return Outcome(self.study, self.lab.judge, self.lab.history, self.fits, self._best,
                       summary, self.store.root)

    def _run(self, iterations: int, start: float) -> dict:
        """One pass of the phases on `self.lab`."""
        try:
            current, centre, centre_steps = self._jump_phase()
            self.phase = "the sweep round the jump point"
            fit, best, current = self._estimate_phase(current, centre, centre_steps)
            self.phase = "the iterations"
            best, done, fit_used, centre_steps = self._iterate(best, current, fit,
                                                               centre_steps, iterations)
            self._best = best
            self.lab.judge.read_with(best)     # the held-out check and the report read with its C
            self.phase = "the held-out check"
            return self._summary(best, done, fit_used, centre_steps, start)
        except StudyError as exc:
            # the study was checked before the first run: what stops a calibration now is
            # where its target leads (a constraint that cannot hold there, a target out of the
            # fitted model's reach), not the file
            raise CalibrationStopped(f"{self.study.name}: the calibration stopped in "
                                     f"{self.phase} after {self.lab.runs} LAMMPS runs: "
                                     f"{exc.key}: {exc.message}") from None
        finally:
            self.lab.close()

    def _jump_phase(self) -> tuple[Step, dict, dict]:
        """1. The physics jump (jump_runs.py), on the first packing of the splitting test; a
        study with no splitting test sweeps round X0 itself. Returns the jump's best step, the
        sweep's centre and its steps."""
        current = Step("initial", self.study.initial.as_dict(), {}, {})
        if self.lab.judge.main is not None:
            current = jump_runs.first_run(self.study, self.lab, self.notes)
            # the jump runs one packing at a time: the other core builds the sweep's packings
            # and the first verification's and held-out check's
            self.lab.build_ahead("sweep", ("verify", 0), ("holdout", 0))
            self.phase = "the physics jump"
            current = jump_runs.jump(self.study, self.lab, current, self.notes)
        return (current, *jump_runs.sweep_centre(self.study, current))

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
        verified = self.lab.measure("estimate", est.x)
        if self.study.specimen.ensemble == 1 and not self.study.tests and current.result:
            # the jump runs are on the same one packing
            best = min((verified, current), key=lambda s: _worst(s.errors))
        else:
            best = verified
            current = verified
        anchor = current if current.measured else verified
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
        while not self.lab.judge.matches(best) and done < iterations:
            if not best.measured:
                # no lab mean to correct from (fewer valid tests than ensemble.LAB_FLOOR)
                self.notes.append("no mean of valid tests at the best point (fewer than "
                                  f"{LAB_FLOOR} valid tests): stopped there")
                break
            done += 1
            latest = self.lab.history[-1]
            if latest.measured and anchor.measured and anchor is not latest:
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
            trial = self.lab.measure("secant", est.x)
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
            trial = self.lab.measure("resweep", est.x)
            anchor = best
            if _worst(trial.errors) < _worst(best.errors):
                best = trial
        return best, done, fit_used, centre_steps

    def _summary(self, best: Step, done: int, fit_used, centre_steps: dict, start: float
                 ) -> dict:
        """4-5. The held-out check on fresh packings, the intervals, what pins what, and the
        summary (`pycal calibrate --json`)."""
        study, free, lab = self.study, self.study.free(), self.lab
        x0 = study.initial.as_dict()
        if study.calibration.local_slopes:
            # the slopes the intervals stand on, measured round the estimate itself
            last_steps = centre_steps
            centre_steps = {p: v * study.calibration.local_slopes_step
                            for p, v in last_steps.items()}
            try:
                fit_used = self._sweep(best.x, centre_steps)
            except StudyError as exc:
                hint = (" (calibration.local_slopes_step sets that sweep's steps)"
                        if exc.key.startswith("steps.") else "")
                self.notes.append(f"the sweep round the estimate could not be fitted "
                                  f"({exc.message}{hint}); the intervals use the last fit's "
                                  "slopes")
                centre_steps = last_steps
        model_used = LinearModel(fit_used.intercepts, fit_used.coefficients)
        spread = lab.judge.intervals(best, model_used, fit_used, centre_steps, self.notes)
        pinned = pinning(model_used, free, centre_steps, lab.judge.fit_target, fit_used)
        pinned["needs"].update(spread.pop("unbounded"))     # too scattered to bound
        # 5. held out, after every decision: fresh packings, a prediction of the fitted tests
        held = lab.measure("holdout", best.x, "holdout",
                           compliance=best.compliance_read_mm_per_kN)
        checks = lab.judge.holdout_verdicts(held, spread, model_used)
        return {
            "with_stiffness": stiffness_target(study, self.fits[-1], best.result, model_used,
                                               lab.judge.target),
            "estimate": best.x,
            "verified": _public(best.result),
            "error_percent": best.error_percent(),
            "iterations": done, "runs": lab.runs, "runs_used": len(lab.used),
            "wall_s": round(time.perf_counter() - start, 2),
            "converged": lab.judge.matches(best),
            "stopped_by": {r: b["by"] for r, b in lab.judge.bounds(best).items()},
            "jump": {"from": x0, "to": self.fits[0][0]},
            "best_run_dir": best.result["run_dir"],
            "objective": misfit({r: best.result[r] for r in lab.judge.responses}, lab.judge.target,
                                study.calibration.objective),
            **spread,
            "pinning": pinned,
            "slope_steps": {p: centre_steps[p] for p in free},   # what the intervals stand on
            "compliance": compliance_summary(lab.judge.fit_compliance, lab.judge.main,
                                             best.compliance, self.notes),
            "responses": list(lab.judge.responses),
            "holdout": summaries.holdout_summary(lab.judge, held, checks),
            "tests": summaries.tests_table(lab.judge, best, held, checks),
            **summaries.ensembles_summary(lab.judge, best, held),
            "left_out_not_quasi_static": self.left_out, "notes": self.notes,
            "invalid_runs": sum(s.result.get("valid") is False for s in lab.history),
        }


def runs_text(summary: dict) -> str:
    """'163 LAMMPS runs', or '163 LAMMPS runs (160 from the store)' when some were stored."""
    used, started = max(summary["runs_used"], summary["runs"]), summary["runs"]
    return f"{used} LAMMPS runs" + (f" ({used - started} from the store)" if used > started
                                    else "")


PUBLIC_KEYS = ("status", "peak_load_kN", "peak_displacement_mm", "peak_load_se_kN",
               "peak_displacement_se_mm", "peak_load_cov", "valid", "valid_fraction",
               "invalid_reason", "members", "seeds", "wall_s", "run_dir",
               "splitting_strength_MPa", "platen_displacement_mm", "specimen_displacement_mm",
               "lateral_expansion_mm", "counts")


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


def calibration_key(study) -> str:
    """The calibration folder's key: everything a calibration reads (not its predictions)."""
    from .run import run_state
    from .store import state_hash

    return state_hash({"run": run_state(study), "ensemble": study.specimen.ensemble,
                       "steps": study.steps, "fixed": study.fixed,
                       "constraints": [c.text for c in study.constraints],
                       "target": str(study.target), "calibration": str(study.calibration),
                       **({"tests": [(n, run_state(t), str(t.target)) for n, t in study.tests]}
                          if study.tests else {})})
