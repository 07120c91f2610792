"""Calibration: physics jump, one-at-a-time sweep, fit, estimate, verify, then iterate.

1. Jump (the paper lacks it): peak load grows about in proportion to the bond strengths and
   the displacement at peak about as strength / E_c. From the run at X0, scale sigma_c and tau_c
   by s and E_c by e, solving those laws for the target (a Newton step in log space); after each
   jump run the 2x2 log-Jacobian is corrected by Broyden's update, for up to three runs or until
   both errors are below 5 %. Fixed parameters take their fixed values; the steps of the rescaled
   parameters scale with them (relative steps kept).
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

import time
from dataclasses import dataclass, field

import numpy as np

from .ensemble import run_ensemble, valid_count
from .fit import RESPONSE_SE, RESPONSES, fit_table, stiffness_slopes
from .optimize import Z95, LinearModel, misfit, solve, uncertainty, with_stiffness
from .run import initial_slope_kN_per_mm
from .store import Store
from .study import PARAMETERS, Study, StudyError
from .sweep import check_design, design, member_rows, run_points, table_rows

JUMP_RUNS = 4             # at most: the run at X0 plus three rescaled runs
# an estimate is a calibration of valid tests when at least 3 of 4 packings there are valid
# (one packing's verdict can flip under a 0.02 % change: the fraction is the figure)
VALID_FRACTION_REQUIRED = 0.75
JUMP_GOOD_ENOUGH = 0.05   # stop jumping once both errors are below 5 %
TRUST_RADIUS = 1.0        # secant steps: at most one sweep step from the best point


@dataclass
class Step:
    kind: str             # initial, jump, estimate, secant, resweep
    x: dict
    result: dict
    errors: dict = field(default_factory=dict)

    @property
    def response(self) -> np.ndarray:
        return np.array([self.result[r] for r in RESPONSES])

    def error_percent(self) -> dict:
        """The errors against the target under the names of the JSON and the report."""
        return {"load": self.errors["peak_load_kN"],
                "displacement": self.errors["peak_displacement_mm"]}


def _errors(result: dict, target: dict) -> dict:
    if result.get("status") != "ok" or result.get("peak_load_kN") is None:
        return {r: float("inf") for r in RESPONSES}
    return {r: abs(result[r] - target[r]) / target[r] * 100 for r in RESPONSES}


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
    movable = [p for p in PARAMETERS if p not in study.fixed]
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


# d(log F, log d) / d(log s, log e) for strengths scaled by s and E_c by e: the physics laws
# F ~ strength, d ~ strength / E_c. Broyden-updated from each jump run.
JUMP_JACOBIAN = np.array([[1.0, 0.0], [1.0, -1.0]])


def jump(study: Study, x: dict, result: dict, target: dict, jacobian: np.ndarray) -> dict:
    """One quasi-Newton step in log space from `x` toward the target (strengths, E_c)."""
    miss = np.log([target["peak_load_kN"] / result["peak_load_kN"],
                   target["peak_displacement_mm"] / result["peak_displacement_mm"]])
    log_s, log_e = np.linalg.solve(jacobian, miss)
    new = dict(x)
    new["sigma_c"] *= float(np.exp(log_s))
    new["tau_c"] *= float(np.exp(log_s))
    new["E_c"] *= float(np.exp(log_e))
    new.update(study.fixed)
    return _project(new, study, keep=("sigma_c", "E_c"))


def _jump_update(jacobian: np.ndarray, before: Step, after: Step) -> np.ndarray:
    du = np.log([after.x["sigma_c"] / before.x["sigma_c"], after.x["E_c"] / before.x["E_c"]])
    dw = np.log(after.response / before.response)
    if du @ du <= 0:
        return jacobian
    updated = jacobian + np.outer(dw - jacobian @ du, du) / (du @ du)
    return updated if abs(np.linalg.det(updated)) > 1e-3 else jacobian


class Calibration:
    def __init__(self, study: Study, store: Store, workers=None, scheduler=None,
                 progress=True):
        if study.target is None:
            raise StudyError(study.path, "target", "missing: calibrate needs target."
                             "peak_load_kN and target.peak_displacement_mm")
        if not study.free():
            raise StudyError(study.path, "steps", "no free parameter has a step")
        self.study, self.store = study, store
        self.workers, self.scheduler, self.progress = workers, scheduler, progress
        self.target = study.target.values()
        self.target_se = study.target.errors()
        self.history: list[Step] = []
        self._best: Step | None = None     # set by run()
        self.fits = []
        self.runs = 0            # LAMMPS runs this calibration started
        self.used: set = set()   # every run it read (started now or found in the store)
        self.left_out = 0        # sweep points not quasi-static, left out of the fits
        self.notes: list[str] = []

    def _run(self, kind: str, x: dict, count: int | None = None, offset: int = 0) -> Step:
        """One state point on the ensemble (or on `count` packings from seed + offset)."""
        result = run_ensemble(self.study.with_microparameters(**x), self.store,
                              workers=self.workers, scheduler=self.scheduler, progress=False,
                              count=count, offset=offset)
        self._count_runs([result])
        step = Step(kind, dict(x), result, _errors(result, self.target))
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
        for r in RESPONSES:
            interval = Z95 * self._combined_se(step.result, r)
            out[r] = {"bound": max(tol * self.target[r], interval),
                      "by": "interval" if interval > tol * self.target[r] else "tolerance"}
        return out

    def _combined_se(self, result: dict, r: str) -> float:
        """The standard error of an ensemble mean combined with the target's own."""
        return ((result.get(RESPONSE_SE[r]) or 0.0) ** 2 + self.target_se[r] ** 2) ** 0.5

    def matches(self, step: Step) -> bool:
        if step.result.get("status") != "ok":
            return False
        return all(abs(step.result[r] - self.target[r]) <= b["bound"]
                   for r, b in self.bounds(step).items())

    def _sweep(self, centre: dict, steps: dict):
        free = self.study.free()
        points = design(centre, steps, free)
        check_design(self.study, points)
        results = run_points(self.study, points, self.store, workers=self.workers,
                             scheduler=self.scheduler, progress=self.progress,
                             label="calibration sweep")
        self._count_runs(results)
        rows = _usable(table_rows(points, results))
        self.left_out += sum(r["status"] == "ok" and r.get("quasi_static") is False
                             for r in results)
        fit = fit_table(rows, centre, free, self.study.calibration.r2_threshold,
                        source=str(self.study.path))
        self.fits.append((centre, steps, fit, table_rows(points, results),
                          member_rows(points, results)))
        return fit

    def _solve(self, model, centre, steps, anchor):
        return solve(model, centre, steps, self.study.free(), self.study.fixed,
                     self.study.constraints, self.target, self.study.calibration.objective,
                     source=str(self.study.path), anchor=anchor)

    def best(self) -> Step:
        """The verified run closest to the target, as `run` chose it."""
        return self._best

    def run(self, iterations: int | None = None) -> dict:
        start = time.perf_counter()
        study = self.study
        iterations = study.calibration.iterations if iterations is None else iterations
        x0 = study.initial.as_dict()
        steps = {p: abs(v) for p, v in study.steps.items()}

        # 1. physics jump, on the first packing (the scale is ten times off; the ensemble's
        # scatter is corrected by the sweep that follows)
        current = self._run("initial", x0, count=1)
        # a run with no peak before the displacement limit still bounds the peak from below:
        # the jump can start from it
        if current.result["status"] not in ("ok", "no_peak"):
            raise RuntimeError(f"the run at the initial values ended {current.result['status']}"
                               f": {current.result.get('reason', '')}")
        jacobian = JUMP_JACOBIAN.copy()
        for _ in range(JUMP_RUNS - 1):
            if _worst(current.errors) < JUMP_GOOD_ENOUGH * 100 and current.kind != "initial":
                break
            nxt = self._run("jump", jump(study, current.x, current.result, self.target,
                                         jacobian), count=1)
            if nxt.result["status"] not in ("ok", "no_peak"):
                break
            jacobian = _jump_update(jacobian, current, nxt)
            if _worst(nxt.errors) < _worst(current.errors) or current.kind == "initial":
                current = nxt
        centre = dict(current.x)
        centre_steps = dict(steps)
        for p in ("E_c", "sigma_c", "tau_c"):
            if p in centre_steps:
                centre_steps[p] = steps[p] * centre[p] / x0[p]

        # 2. sweep, fit, estimate, verify
        try:
            fit = self._sweep(centre, centre_steps)
        except StudyError as exc:
            raise RuntimeError(f"the sweep round the jump point cannot be fitted: {exc.message}"
                               f" ({self.left_out} of its points were not quasi-static)") from None
        model = LinearModel(fit.intercepts, fit.coefficients)
        est = self._solve(model, centre, centre_steps, centre)
        verified = self._run("estimate", est.x)
        if study.specimen.ensemble == 1:       # the jump runs are on the same one packing
            best = min((verified, current), key=lambda s: _worst(s.errors))
        else:
            best = verified
            current = verified

        # 3. iterate: secant corrections, or a finer sweep when they fail
        free = study.free()
        scale = np.array([centre_steps[p] for p in free])
        jac = model.jacobian(free)
        anchor = current if current.result["status"] == "ok" else verified
        done, radius = 0, TRUST_RADIUS
        model_used, fit_used = model, fit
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
            trial = self._run("secant", est.x)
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
            model_used, fit_used = model, fit
            jac = model.jacobian(free)
            est = self._solve(model, centre, centre_steps, centre)
            trial = self._run("resweep", est.x)
            anchor = best
            if _worst(trial.errors) < _worst(best.errors):
                best = trial
        self._best = best
        # 5. held out: fresh packings, never used above
        n = study.specimen.ensemble
        held = self._run("holdout", best.x, count=study.calibration.holdout or n, offset=n)
        response_se = {r: self._combined_se(best.result, r) for r in RESPONSES}
        spread = uncertainty(model_used, best.x, free, centre_steps, self.target, response_se,
                             fit_used.slope_se, fit_used.x0)
        if n == 1 and not any(self.target_se.values()):
            # one packing and an exact target measure no scatter: an interval would be a lie
            spread["interval"] = {p: None for p in spread["interval"]}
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
            "objective": misfit({r: best.result[r] for r in RESPONSES}, self.target,
                                study.calibration.objective),
            **spread,
            "holdout": self._holdout(held),
            "valid": best.result.get("valid"),
            "valid_fraction": best.result.get("valid_fraction"),
            "validity_warning": validity_warning(best.result.get("valid_fraction"),
                                                 len(best.result.get("seeds") or [1])),
            "left_out_not_quasi_static": self.left_out, "notes": self.notes,
            "invalid_runs": sum(s.result.get("valid") is False for s in self.history),
        }

    def _with_stiffness(self, model: LinearModel, best: Step) -> dict | None:
        """What the lab curve's initial stiffness, as a third target, would pin. Its value is
        the lab curve's (10-50 % of its maximum), or, with no curve, the verified ensemble's."""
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
        out = {"seeds": r.get("seeds"), "status": r["status"],
               **{k: r.get(k) for k in ("peak_load_kN", "peak_displacement_mm",
                                        "peak_load_se_kN", "peak_displacement_se_mm",
                                        "valid_fraction")},
               "error_percent": held.error_percent()}
        # consistent: the target within two combined standard errors (held-out mean's and the
        # target's own); a one-packing hold-out has no measured scatter, so it cannot be
        out["consistent"] = bool(r["status"] == "ok" and len(r.get("seeds") or []) > 1 and all(
            abs(r[k] - self.target[k]) <= 2 * self._combined_se(r, k) for k in RESPONSES))
        return out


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
         for i, r in enumerate(RESPONSES)},
        {r: {p: float(jac[i, k]) for k, p in enumerate(free)} for i, r in enumerate(RESPONSES)})
