"""The constrained estimate (the paper's Table 4) from a linear response model.

Minimise the misfit of the linear responses to the target over the free parameters, within
X0 +- 2 dX, with fixed values held and the study's linear inequality constraints. Objectives:
`relative` (default: each residual divided by its target, so the answer does not depend on the
units) and `paper` (eq. 7 as printed: kN and mm mixed). Two targets and up to four free
parameters leave a family of minimisers: the rule is to take the one nearest X0 measured in
step units, sum(((X_i - X0_i) / dX_i)^2), which is unique. Pure functions: no LAMMPS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .study import PARAMETER_DEFAULTS, PARAMETERS, Constraint, StudyError, shown_parameters

PHYSICAL_LOWER = {"E_c": 1e-3, "kn_ks": 1e-3, "mu": 0.0, "sigma_c": 1e-3, "tau_c": 1e-3,
                  "beta": 1e-3, "strength_scatter": 0.0}
REACH_TOLERANCE = 1e-3      # relative residual above which the target counts as out of reach


@dataclass(frozen=True)
class LinearModel:
    """response = intercept + sum(coefficient_p * X_p), for each response (peak load and peak
    displacement, or a joint study's test.quantity), in the order of `intercepts`."""

    intercepts: dict
    coefficients: dict

    @property
    def responses(self) -> tuple:
        return tuple(self.intercepts)

    def predict(self, x: dict) -> dict:
        return {r: self.intercepts[r] + sum(c * x[p] for p, c in self.coefficients[r].items())
                for r in self.responses}

    def jacobian(self, free: list[str], responses=None) -> np.ndarray:
        """The coefficients over the free parameters: one row per response (in the order of
        `responses`, by default the model's own; a fit read from JSON has its keys sorted)."""
        return np.array([[self.coefficients[r].get(p, 0.0) for p in free]
                         for r in (responses or self.responses)])


@dataclass(frozen=True)
class Estimate:
    x: dict
    predicted: dict
    objective: float
    unique: bool
    reachable: bool
    message: str
    bounds: dict

    def as_json(self) -> dict:
        return {"estimate": self.x, "predicted": self.predicted, "objective": self.objective,
                "unique": self.unique, "reachable": self.reachable, "message": self.message,
                "bounds": self.bounds}


def misfit(predicted: dict, target: dict, objective: str) -> float:
    """Eq. 7: sqrt(1/n sum(residual^2)) over the n targets (n = 2: the paper's 1/2),
    residuals relative to the target by default; infinite when a mean is missing (a lab's
    mean of too few valid tests)."""
    if any(predicted[r] is None for r in target):
        return math.inf
    res = [predicted[r] - target[r] for r in target]
    if objective == "relative":
        res = [e / target[r] for e, r in zip(res, target, strict=True)]
    return math.sqrt(sum(e * e for e in res) / len(res))


def solve(model: LinearModel, x0: dict, steps: dict, free: list[str], fixed: dict,
          constraints: tuple[Constraint, ...], target: dict, objective: str = "relative",
          source: str = "study", anchor: dict | None = None) -> Estimate:
    """The estimate nearest `anchor` (default X0; in step units) among the minimisers of the
    misfit within X0 +- 2 dX."""
    from scipy.optimize import linprog, minimize

    base = {p: fixed.get(p, x0.get(p, PARAMETER_DEFAULTS.get(p))) for p in PARAMETERS}
    k = len(free)
    if k == 0:
        raise StudyError(source, "steps", "no free parameter: give steps to at least one "
                                          "parameter that is not fixed")
    scale = np.array([abs(steps[p]) for p in free])
    centre = np.array([x0[p] for p in free])
    lo = np.array([max(x0[p] - 2 * abs(steps[p]), PHYSICAL_LOWER[p]) for p in free])
    hi = np.array([x0[p] + 2 * abs(steps[p]) for p in free])
    if np.any(hi < lo):
        bad = free[int(np.argmax(hi < lo))]
        raise StudyError(source, f"steps.{bad}", "the range X0 +- 2 dX lies outside the "
                                                 "physical range")
    # in scaled variables z = (x - x0) / dx: z in [zlo, zhi]
    zlo, zhi = (lo - centre) / scale, (hi - centre) / scale
    responses = list(target)          # the model's responses, in the target's order
    weights = np.array([1 / target[r] if objective == "relative" else 1.0 for r in responses])
    a = model.jacobian(free, responses)
    # the free parameters sit at the centre in `base`, so the prediction there is the offset:
    # residual(z) = W (prediction(base) + A dx z - target) = M z + v
    offset = np.array([model.predict(base)[r] for r in responses])
    m = weights[:, None] * a * scale[None, :]
    v = weights * (offset - np.array([target[r] for r in responses]))
    # constraints: sum c_p x_p >= rhs  ->  g z >= h
    g, h = [], []
    for c in constraints:
        coef = dict(c.coefficients)
        row = np.array([coef.get(p, 0.0) * s for p, s in zip(free, scale, strict=True)])
        rhs = c.rhs - sum(coef.get(p, 0.0) * (base[p] if p not in free else x0[p])
                          for p in PARAMETERS)
        if not row.any():
            if rhs > 1e-12 * max(1.0, abs(c.rhs)):
                raise StudyError(source, "constraints", f"{c.text!r} cannot hold with the fixed "
                                                       "values")
            continue
        g.append(row)
        h.append(rhs)
    g, h = np.array(g).reshape(-1, k), np.array(h)
    bounds = list(zip(zlo, zhi, strict=True))
    feasible = linprog(np.zeros(k), A_ub=-g if len(h) else None, b_ub=-h if len(h) else None,
                       bounds=bounds, method="highs")
    if feasible.status != 0:
        raise StudyError(source, "constraints", "infeasible: no point within X0 +- 2 dX "
                         f"satisfies {', '.join(c.text for c in constraints)}")
    cons = [{"type": "ineq", "fun": lambda z: g @ z - h, "jac": lambda z: g}] if len(h) else []

    def sq(z):
        r = m @ z + v
        return float(r @ r), 2 * m.T @ r

    z_start = np.asarray(feasible.x)
    first = minimize(sq, z_start, jac=True, bounds=bounds, constraints=cons, method="SLSQP",
                     options={"maxiter": 500, "ftol": 1e-16})
    best = float(first.fun)
    # among (near-)minimisers, the nearest the anchor in step units
    za = np.array([((anchor or x0)[p] - x0[p]) / s for p, s in zip(free, scale, strict=True)])
    slack = max(1e-14, 1e-9 * best)
    second = minimize(lambda z: (float((z - za) @ (z - za)), 2 * (z - za)), first.x, jac=True,
                      bounds=bounds,
                      constraints=[*cons, {"type": "ineq",
                                           "fun": lambda z: best + slack - sq(z)[0],
                                           "jac": lambda z: -sq(z)[1]}],
                      method="SLSQP", options={"maxiter": 500, "ftol": 1e-16})
    z = second.x if second.success and sq(second.x)[0] <= best + 10 * slack else first.x
    z = np.clip(z, zlo, zhi)
    # a free parameter that no response and no constraint sees stays exactly at the anchor (the
    # optimiser's round-off left the demo's kn_ks at 0.99999989)
    idle = ~m.any(axis=0) & ~(g.any(axis=0) if len(h) else np.zeros(k, bool))
    z[idle] = np.clip(za[idle], zlo[idle], zhi[idle])
    x = dict(base)
    for p, value in zip(free, centre + scale * z, strict=True):
        x[p] = float(value)
    predicted = model.predict(x)
    rank = int(np.linalg.matrix_rank(m)) if m.any() else 0
    unique = rank == k
    rel = max(abs(predicted[r] - target[r]) / abs(target[r]) for r in responses)
    reachable = rel <= REACH_TOLERANCE
    message = ("unique minimiser" if unique else
               f"not unique: {k} free parameters, {rank} independent responses; took the "
               "minimiser nearest X0 in step units")
    return Estimate(x=x, predicted=predicted, objective=misfit(predicted, target, objective),
                    unique=unique, reachable=reachable, message=message,
                    bounds={p: [float(lo[i]), float(hi[i])] for i, p in enumerate(free)})


def estimate_markdown(est: Estimate, x0: dict, free: list[str]) -> str:
    lines = ["| parameter | X0 | bounds | estimate |", "|---|---:|---:|---:|"]
    for p in shown_parameters(est.x, free):
        b = est.bounds.get(p)
        bounds = f"[{b[0]:.4g}, {b[1]:.4g}]" if b else "fixed" if p not in free else ""
        start = x0.get(p, PARAMETER_DEFAULTS.get(p))
        lines.append(f"| {p} | {start:.6g} | {bounds} | {est.x[p]:.6g} |")
    lines += ["", f"Predicted: peak load {est.predicted['peak_load_kN']:.4g} kN, displacement "
                  f"{est.predicted['peak_displacement_mm']:.4g} mm; objective "
                  f"{est.objective:.3g}; {est.message}."]
    return "\n".join(lines) + "\n"


IDENTIFIED_SINGULAR_RATIO = 0.05   # directions weaker than this (of the strongest) are not pinned
IDENTIFIED_PROJECTION = 0.9        # a parameter is pinned when 90 % of it lies in pinned directions
Z95 = 1.959964


def q95(dof: float) -> float:
    """The two-sided 95 % quantile of Student's t with `dof` degrees of freedom, the normal's
    Z95 when the se is known (dof infinite). An se measured on n packings has n - 1: with 4,
    the mean lies within 1.96 se only 86 % of the time, within 3.18 se 95 %."""
    # scipy imported where it is used (here, and in solve for scipy.optimize): scipy.stats
    # took 0.7 s of every `pycal` start, and 0.6 s of every calibration after scipy.special;
    # its t.ppf is special.stdtrit, so this is the same number to the bit
    from scipy.special import stdtrit

    return Z95 if math.isinf(dof) else float(stdtrit(max(dof, 1.0), 0.975))


def packings_dof(n: int) -> float:
    """The degrees of freedom of an se measured on n packings: n - 1 (one measures none)."""
    return n - 1 if n > 1 else math.inf


def welch_dof(parts) -> float:
    """Welch-Satterthwaite: the degrees of freedom of se^2 = sum se_i^2 for independent
    parts (se_i, dof_i); a known part (dof_i infinite) adds to se but not to the doubt."""
    var = sum(se**2 for se, _ in parts)
    doubt = sum(se**4 / dof for se, dof in parts if se > 0 and not math.isinf(dof))
    return var**2 / doubt if doubt > 0 else math.inf


def uncertainty(model: LinearModel, x: dict, free: list[str], steps: dict, target: dict,
                response_se: dict, slope_se: dict | None = None, x0: dict | None = None,
                response_dof: dict | None = None) -> dict:
    """95 % intervals of the estimate `x` and which parameters the data pins.

    The scaled response matrix M = W J S (W = 1 / target, S = steps, J the fitted slopes over
    the free parameters) has at most two non-zero singular values for two targets: the
    directions with a singular value above IDENTIFIED_SINGULAR_RATIO of the largest are pinned
    by the data. A parameter is `identified` when its unit vector lies (to IDENTIFIED_PROJECTION)
    in the pinned directions; others get no interval (the data cannot tell). The response
    uncertainty (`response_se`: the target's and the ensemble's standard errors, combined by the
    caller, plus the fitted slopes' errors times the distance from the fit centre) maps back
    through the pseudo-inverse: Cov(x) = S V_r Sigma_r^-1 U_r^T W C_y W U_r Sigma_r^-1 V_r^T S.
    Each interval's half-width h is q95 of its variance's Welch degrees of freedom (each
    response's share with `response_dof`, infinite when not given) times its se.

    A positive parameter's interval is propagated in log space, where the responses are
    multiplicative (the load about proportional to the strengths, the displacement to
    strength / E_c): se(log x) = se(x) / x, so the interval is x exp(+- h / x), which never
    crosses zero and is the linear one to first order. A parameter whose linear interval would
    reach zero (h >= x) is not bounded by the data: it is not identified, and `unbounded`
    says why; `pinned` keeps the directions' verdict (its covariance is still the estimate's,
    which predictions carry). mu, whose physical range starts at 0, keeps the linear interval,
    cut at 0."""
    w = np.array([1.0 / abs(target[r]) for r in target])
    s = np.array([abs(steps[p]) for p in free])
    jac = model.jacobian(free, list(target))
    u, sv, vt, pinned, identified, combinations = _pinned(jac, w, s, free)
    var_y = np.array([response_se[r] ** 2 for r in target], dtype=float)
    if slope_se and x0:
        var_y += np.array([sum((slope_se[r].get(p, 0.0) * (x[p] - x0[p])) ** 2 for p in free)
                           for r in target])
    ur, vr, svr = u[:, pinned], vt[pinned].T, sv[pinned]
    # x - x_hat = S V_r Sigma_r^-1 U_r^T W (y - y_hat): each response's share of var(x_k)
    gain = s[:, None] * (vr @ np.diag(1 / svr) @ ur.T) * w[None, :]
    share = gain**2 * var_y[None, :]
    dof = [(response_dof or {}).get(r, math.inf) for r in target]
    pinned_by_data = dict(identified)      # the directions' verdict, before the zero rule
    interval, unbounded = {}, {}
    for k, p in enumerate(free):
        se = math.sqrt(share[k].sum())
        half = q95(welch_dof(list(zip(np.sqrt(share[k]), dof, strict=True)))) * se
        interval[p] = None
        if not identified[p]:
            continue
        if PHYSICAL_LOWER[p] <= 0:
            interval[p] = [max(x[p] - half, 0.0), x[p] + half]
        elif half < x[p]:
            interval[p] = [x[p] * math.exp(-half / x[p]), x[p] * math.exp(half / x[p])]
        else:
            identified[p] = False
            unbounded[p] = (f"{p}: its 95 % interval would reach zero ({x[p]:.4g} +- "
                            f"{half:.4g}): the means it stands on scatter too much to bound it; "
                            "more packings (specimen.ensemble) would narrow it")
    # the estimate's covariance in the pinned directions (predict.py carries it through a
    # prediction's slopes; a direction the data does not pin has none)
    covariance = gain @ np.diag(var_y) @ gain.T
    return {"interval": interval, "identified": identified, "pinned": pinned_by_data,
            "unbounded": unbounded,
            "singular_values": [float(v) for v in sv], "pinned_combinations": combinations,
            "covariance": {p: {q: float(covariance[i, j]) for j, q in enumerate(free)}
                           for i, p in enumerate(free)},
            # ... as a sum over the responses whose errors it carries (x_k's share of response
            # r: gain[k, r] (y_r - y_hat_r)), so that a quantity carried through it knows its
            # degrees of freedom (verdict.py): `parameter_parts`
            "covariance_parts": [{"response": r, "gain": {p: float(gain[k, i])
                                                          for k, p in enumerate(free)},
                                  "se": math.sqrt(float(var_y[i])), "dof": dof[i]}
                                 for i, r in enumerate(target)]}


def parameter_parts(slopes: dict, covariance_parts: list[dict]) -> list[tuple[float, float]]:
    """The estimate's uncertainty carried through a quantity's `slopes` (over the free
    parameters): one part (se, dof) per response the estimate was fitted to, whose squares sum
    to g^T Cov(x) g."""
    return [(abs(sum(g * part["gain"].get(p, 0.0) for p, g in slopes.items())) * part["se"],
             part["dof"]) for part in covariance_parts]


def _pinned(jac: np.ndarray, w: np.ndarray, s: np.ndarray, free: list[str]):
    """SVD of the scaled response matrix W J S: singular values, the pinned directions and
    which parameters lie in them (see `uncertainty`)."""
    u, sv, vt = np.linalg.svd(w[:, None] * jac * s[None, :], full_matrices=False)
    pinned = sv > IDENTIFIED_SINGULAR_RATIO * sv.max() if sv.max() > 0 else sv > 0
    vr = vt[pinned].T
    projection = np.sqrt(np.sum(vr**2, axis=1)) if pinned.any() else np.zeros(len(free))
    identified = {p: bool(projection[k] >= IDENTIFIED_PROJECTION) for k, p in enumerate(free)}
    combinations = [" + ".join(f"{v:.2f} {p}" for v, p in zip(vt[i], free, strict=True)
                               if abs(v) >= 0.05) for i in range(len(sv)) if pinned[i]]
    return u, sv, vt, pinned, identified, combinations


# what would pin a parameter that no measured quantity pins (docs/tutorial.md "Joint
# calibration": the compression scene's measured responses)
NEEDS = {
    "E_c": "a modulus (a compression test's youngs_modulus_GPa) or a displacement target would",
    "kn_ks": "Poisson's ratio of a compression test (poisson_ratio) would: kn_ks sets it",
    "mu": "a compression test whose bonds break in shear would: mu acts once they have broken",
    "sigma_c": "a strength target (the splitting load, or the compressive strength) would",
    "tau_c": "a compression test at a moment factor beta below 1 would: its strength follows "
             "tau_c there (docs/model.md, the map)",
    "beta": "a compression test would: its strength follows beta far more than the splitting "
            "load does",
    "strength_scatter": "a direct tension test would: the bonds' scatter lowers its strength "
                        "about three times as much as the splitting strength, and raises the "
                        "UCS a little (docs/model.md, the weakest link)"}
RESPONDS = 0.05      # a scaled slope below this (of the strongest) is no response


def pinning(model: LinearModel, free: list[str], steps: dict, target: dict,
            fit=None) -> dict:
    """Which measured quantity pins which combination, and what each unpinned parameter
    would need. The scaled response matrix M = W J S: a pinned direction (its right singular
    vector) is pinned by the quantities in its left singular vector, each with its share
    (the squares sum to 1); a parameter responds to a quantity when its scaled slope exceeds
    RESPONDS of the largest. With the `fit` the model came from, a slope its rule cut (|t| < 2
    or R^2 below the threshold) that would have responded is named with its error: the
    packings' noise hid it, which is not the same as a parameter that does not matter."""
    w = np.array([1.0 / abs(target[r]) for r in target])
    s = np.array([abs(steps[p]) for p in free])
    jac = model.jacobian(free, list(target))
    u, sv, vt, pinned, identified, combinations = _pinned(jac, w, s, free)
    scaled = np.abs(w[:, None] * jac * s[None, :])
    top = scaled.max() if scaled.size and scaled.max() > 0 else 1.0
    responses = list(target)
    directions = []
    for i, c in zip(np.flatnonzero(pinned), combinations, strict=True):
        share = u[:, i] ** 2
        directions.append({"combination": c, "singular_value": float(sv[i]),
                           "pinned_by": {responses[k]: round(float(share[k]), 3)
                                         for k in np.argsort(-share) if share[k] >= 0.05}})
    needs = {}
    for k, p in enumerate(free):
        if identified[p]:
            continue
        moved = [responses[r] for r in np.argsort(-scaled[:, k]) if scaled[r, k] >= RESPONDS * top]
        hidden = (_hidden_slopes(fit, p, target, s[k], top) if fit is not None and not moved
                  else [])
        if hidden:
            what = (f"no slope stands clear of the packings' noise ({'; '.join(hidden)}), so "
                    "whether it responds is not known: more packings a point "
                    "(specimen.ensemble) or a larger step would tell")
        else:
            what = ("no measured quantity responds" if not moved else
                    f"{', '.join(moved)} respond(s), but only in a combination with other "
                    "parameters that the data cannot separate")
        needs[p] = f"{p}: {what}; {NEEDS[p]}"
    return {"directions": directions, "needs": needs}


def _hidden_slopes(fit, p: str, target: dict, step: float, top: float) -> list[str]:
    """The slopes of `p` that the fit's rule set to 0 but that would count as a response
    (scaled by the target and the step, at least RESPONDS of the strongest), each as
    "response slope +- se, |t|" or with its R^2."""
    out = []
    for resp in target:
        raw = fit.slopes.get(resp, {}).get(p)
        if (not raw or fit.coefficients.get(resp, {}).get(p, 0.0) != 0.0
                or abs(raw * step / target[resp]) < RESPONDS * top):
            continue
        se = fit.slope_se.get(resp, {}).get(p)
        if fit.rule == "t" and se:
            out.append(f"{resp} {raw:.3g} +- {se:.2g} per unit of {p}, |t| {abs(raw) / se:.1f}")
        else:
            out.append(f"{resp} {raw:.3g} per unit of {p}, R^2 {fit.r2[resp][p]:.2f}")
    return out


def with_stiffness(model: LinearModel, stiffness_slopes: dict, free: list[str], steps: dict,
                   target: dict, stiffness_target: float) -> dict:
    """What a third target, the initial stiffness of the lab curve, would pin: the singular
    values and identified parameters of the scaled response matrix with its row added (the
    stiffness slopes per parameter, fitted like the others)."""
    w = np.array([1.0 / abs(target[r]) for r in target] + [1.0 / abs(stiffness_target)])
    s = np.array([abs(steps[p]) for p in free])
    jac = np.vstack([model.jacobian(free, list(target)),
                     [stiffness_slopes.get(p, 0.0) for p in free]])
    _, sv, _, _, identified, combinations = _pinned(jac, w, s, free)
    return {"singular_values": [float(v) for v in sv], "identified": identified,
            "pinned_combinations": combinations}
