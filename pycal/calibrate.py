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
   the current estimate, in a box of +- 2 steps round it, and run it (one run per iteration); if
   that fails to reduce the error,
   sweep again around the best estimate with half the steps (stored runs are reused).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .fit import RESPONSES, fit_table
from .optimize import LinearModel, misfit, solve
from .run import run_study
from .store import Store
from .study import PARAMETERS, Study, StudyError
from .sweep import check_design, design, run_points, table_rows

JUMP_RUNS = 4             # at most: the run at X0 plus three rescaled runs
JUMP_GOOD_ENOUGH = 0.05   # stop jumping once both errors are below 5 %


@dataclass
class Step:
    kind: str             # initial, jump, estimate, secant, resweep
    x: dict
    result: dict
    errors: dict = field(default_factory=dict)

    @property
    def response(self) -> np.ndarray:
        return np.array([self.result[r] for r in RESPONSES])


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
        self.target = {"peak_load_kN": study.target.peak_load_kN,
                       "peak_displacement_mm": study.target.peak_displacement_mm}
        self.history: list[Step] = []
        self._best: Step | None = None     # set by run()
        self.fits = []
        self.runs = 0

    def _run(self, kind: str, x: dict) -> Step:
        result = run_study(self.study.with_microparameters(**x), self.store)
        self.runs += 0 if result.get("cached") else 1
        step = Step(kind, dict(x), result, _errors(result, self.target))
        self.history.append(step)
        return step

    def _sweep(self, centre: dict, steps: dict):
        free = self.study.free()
        points = design(centre, steps, free)
        check_design(self.study, points)
        results = run_points(self.study, points, self.store, workers=self.workers,
                             scheduler=self.scheduler, progress=self.progress,
                             label="calibration sweep")
        self.runs += sum(0 if r.get("cached") else 1 for r in results)
        rows = [row for row in table_rows(points, results) if row["status"] == "ok"]
        fit = fit_table(rows, centre, free, self.study.calibration.r2_threshold,
                        source=str(self.study.path))
        self.fits.append((centre, steps, fit, table_rows(points, results)))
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
        tol = study.calibration.tolerance_percent
        x0 = study.initial.as_dict()
        steps = {p: abs(v) for p, v in study.steps.items()}

        # 1. physics jump
        current = self._run("initial", x0)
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
                                         jacobian))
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
        fit = self._sweep(centre, centre_steps)
        model = LinearModel(fit.intercepts, fit.coefficients)
        est = self._solve(model, centre, centre_steps, centre)
        verified = self._run("estimate", est.x)
        best = min((verified, current), key=lambda s: _worst(s.errors))

        # 3. iterate: secant corrections, or a finer sweep when they fail
        free = study.free()
        scale = np.array([centre_steps[p] for p in free])
        jac = _jacobian(model, free)
        anchor = current if current.result["status"] == "ok" else verified
        done = 0
        while _worst(best.errors) > tol and done < iterations:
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
            est = self._solve(model, best.x, centre_steps, best.x)   # a box round the best
            trial = self._run("secant", est.x)
            anchor = best
            if _worst(trial.errors) < _worst(best.errors):
                best = trial
                continue
            # the secant step did not help: a finer sweep around the best estimate
            centre = dict(best.x)
            centre_steps = {p: v / 2 for p, v in centre_steps.items()}
            scale = np.array([centre_steps[p] for p in free])
            fit = self._sweep(centre, centre_steps)
            model = LinearModel(fit.intercepts, fit.coefficients)
            jac = _jacobian(model, free)
            est = self._solve(model, centre, centre_steps, centre)
            trial = self._run("resweep", est.x)
            anchor = best
            if _worst(trial.errors) < _worst(best.errors):
                best = trial
        self._best = best
        return {
            "estimate": best.x,
            "verified": {r: best.result[r] for r in RESPONSES},
            "error_percent": {"load": best.errors["peak_load_kN"],
                              "displacement": best.errors["peak_displacement_mm"]},
            "iterations": done, "runs": self.runs,
            "wall_s": round(time.perf_counter() - start, 2),
            "converged": _worst(best.errors) <= tol,
            "jump": {"from": x0, "to": self.fits[0][0]},
            "best_run_dir": best.result["run_dir"],
            "objective": misfit({r: best.result[r] for r in RESPONSES}, self.target,
                                study.calibration.objective),
        }


def _jacobian(model: LinearModel, free: list[str]) -> np.ndarray:
    """The model's coefficients over the free parameters: rows load, displacement."""
    return np.array([[model.coefficients[r].get(p, 0.0) for p in free] for r in RESPONSES])


def _secant_model(jac: np.ndarray, through: Step, free: list[str]) -> LinearModel:
    """Linear responses with slopes `jac` over the free parameters, passing through the
    verified response of `through` (the other parameters are constant in a calibration)."""
    return LinearModel(
        {r: float(through.response[i] - sum(jac[i, k] * through.x[p]
                                            for k, p in enumerate(free)))
         for i, r in enumerate(RESPONSES)},
        {r: {p: float(jac[i, k]) for k, p in enumerate(free)} for i, r in enumerate(RESPONSES)})
