"""Predictions: tests a calibration never saw, run at its estimate (`predict:` in a study).

A calibrated set is a material only if it predicts what it was not fitted to. Each prediction
(scene, specimen, loading, a target with its source) runs after the held-out check, at the
estimate, on its own packings (seeds from PREDICTION_SEED_OFFSET on, far from any the
calibration used), and is never fitted: the calibration does not read `predict:`, so a
prediction's target cannot move the estimate or any run before it.

Each predicted quantity gets
- the ensemble mean at the estimate and its se (the packings' scatter);
- the parameter uncertainty: the estimate's covariance C (optimize.uncertainty) carried through
  the prediction's own slopes g at the estimate, one +- step per free parameter (the steps the
  calibration's intervals stand on), on the prediction's first SLOPE_PACKINGS packings:
  var = g^T C g. A parameter the calibration does not pin
  has no covariance; a prediction that responds to one (by more than its ensemble se over a
  step) gets no interval, and says which;
- a 95 % prediction interval, mean +- t q95 sqrt(se^2 + var) (Student's t on the Welch degrees
  of freedom of the two parts: n - 1 and infinite);
- the target, the error, and whether the target lies within that interval widened by the
  target's own se.
"""

from __future__ import annotations

import math

import numpy as np

from .ensemble import run_ensembles
from .optimize import PHYSICAL_LOWER, packings_dof, q95, welch_dof
from .scene import se_key
from .study import Study

PREDICTION_SEED_OFFSET = 1000    # a prediction's packings: seeds 1001, 1002, ... of its specimen
# the slopes' +- step runs use the first two of those packings: the same seeds above and below
# (common random numbers), so the difference cancels most of the packing scatter; on c35-joint
# they cost 16 runs a prediction instead of 8 N (a beam run is about 20 s: 10 minutes -> 3)
SLOPE_PACKINGS = 2


def slope_points(estimate: dict, steps: dict) -> list[dict]:
    """The estimate, then each free parameter one step above and below it (`steps`:
    `prediction_steps`)."""
    points = [dict(estimate)]
    for p, step in steps.items():
        for sign in (1, -1):
            points.append({**estimate, p: estimate[p] + sign * step})
    return points


def prediction_steps(summary: dict) -> dict:
    """The free parameters' slope steps: the calibration's own, kept above the physical range."""
    est = summary["estimate"]
    return {p: min(abs(s), 0.5 * (est[p] - PHYSICAL_LOWER[p])) for p, s in
            summary["slope_steps"].items()}


def quantity_row(centre: dict, plus: list[dict], minus: list[dict], q: str, steps: dict,
                 summary: dict, target: float, target_se: float, target_dof: float) -> dict:
    """One predicted quantity: the mean and se at the estimate, its slopes, the parameter part,
    the 95 % interval and the target's place in it."""
    mean, se = centre.get(q), centre.get(se_key(q)) or 0.0
    row = {"target": target, "target_se": target_se, "mean": mean, "se": se,
           "slopes": None, "parameter_se": None, "interval": None, "error_percent": None,
           "consistent": None, "unpinned": []}
    if mean is None or any(r.get(q) is None for r in (*plus, *minus)):
        row["note"] = "a run at the estimate or a step gave no value"
        return row
    row["error_percent"] = 100 * (mean - target) / target
    free = list(steps)
    slopes = {p: (a[q] - b[q]) / (2 * steps[p]) for p, a, b in zip(free, plus, minus,
                                                                  strict=True)}
    row["slopes"] = slopes
    # pinned: in the data's directions (a parameter too scattered to bound still has its
    # covariance, so its share of the interval is carried, large as it is)
    pinned, cov = summary["pinned"], summary.get("covariance")
    row["unpinned"] = [p for p in free if not pinned.get(p)
                       and abs(slopes[p] * steps[p]) > se]
    if cov is None or row["unpinned"]:
        row["note"] = ("no interval: it responds to " + ", ".join(row["unpinned"])
                       + ", which the calibration does not pin" if row["unpinned"] else
                       "no interval: the calibration measured no covariance")
        return row
    g = np.array([slopes[p] for p in free])
    c = np.array([[cov[p][r] for r in free] for p in free])
    par_se = math.sqrt(max(float(g @ c @ g), 0.0))
    n = len([m for m in centre.get("members") or [] if m.get("status") == "ok"]) or 1
    own = [(se, packings_dof(n)), (par_se, math.inf)]
    half = q95(welch_dof(own)) * math.hypot(se, par_se)
    wide = q95(welch_dof([*own, (target_se, target_dof)])) * math.sqrt(
        se**2 + par_se**2 + target_se**2)
    row.update(parameter_se=par_se, interval=[mean - half, mean + half],
               consistent=bool(abs(mean - target) <= wide))
    return row


def run_predictions(study: Study, store, summary: dict, *, workers=None, scheduler=None,
                    progress=False) -> dict:
    """Every prediction of `study` at `summary`'s estimate (a calibration's summary: its
    estimate, covariance, pinned parameters and slope steps): name -> its scene, source,
    seeds, valid fraction and a row per target quantity (`quantity_row`)."""
    steps = prediction_steps(summary)
    points = slope_points(summary["estimate"], steps)
    studies = [test.with_microparameters(**x) for _, test, _ in study.predictions
               for x in points]
    counts = [None if k == 0 else min(SLOPE_PACKINGS, test.specimen.ensemble)
              for _, test, _ in study.predictions for k in range(len(points))]
    results = run_ensembles(studies, store, workers=workers, scheduler=scheduler,
                            progress=progress, label="predictions",
                            offset=PREDICTION_SEED_OFFSET, count=counts)
    out = {}
    for i, (name, test, source) in enumerate(study.predictions):
        mine = results[i * len(points): (i + 1) * len(points)]
        centre, plus, minus = mine[0], mine[1::2], mine[2::2]
        values, errors, dofs = (test.target.values(), test.target.errors(),
                                test.target.degrees_of_freedom())
        out[name] = {
            "scene": test.scene, "source": source, "seeds": centre.get("seeds"),
            "status": centre["status"], "valid_fraction": centre.get("valid_fraction"),
            "runs": sum(r["runs"] for r in mine),
            "members": [{k: m.get(k) for k in ("seed", "status", "valid", "run_dir")}
                        for m in centre.get("members") or []],
            "quantities": {q: quantity_row(centre, plus, minus, q, steps, summary, v,
                                           errors.get(q, 0.0), dofs.get(q, math.inf))
                           for q, v in values.items()}}
    return out


def prediction_lines(predictions: dict) -> list[str]:
    """One line per predicted quantity, as `pycal calibrate` prints them."""
    lines = []
    for name, p in predictions.items():
        for q, r in p["quantities"].items():
            if r["mean"] is None:
                lines.append(f"predicted {name}.{q}: no value ({r.get('note', p['status'])})")
                continue
            n = len(p["seeds"] or [])
            part = (f"; parameters +- {r['parameter_se']:.3g}; 95 % interval "
                    f"[{r['interval'][0]:.4g}, {r['interval'][1]:.4g}]" if r["interval"]
                    else f"; {r['note']}")
            verdict = ("" if r["consistent"] is None else
                       ", consistent" if r["consistent"] else ", NOT consistent")
            lines.append(
                f"predicted {name}.{q} ({p['scene']}, {n} packings, valid "
                f"{p['valid_fraction']:.2f}): {r['mean']:.4g} +- {r['se']:.3g}{part}; target "
                f"{r['target']:.4g} ({p['source']}): error {r['error_percent']:+.1f} %{verdict}")
    return lines


def predictions_markdown(predictions: dict, plotted: tuple = ()) -> str:
    """report.md's Predictions section: a row per predicted quantity, then the ensemble curves
    of the predictions in `plotted` (prediction-NAME.png beside it)."""
    lines = ["## Predictions", "",
             "Tests the calibration never saw, run at the estimate on their own packings "
             "(never fitted). The interval holds the packings' scatter and the estimate's "
             "covariance carried through each prediction's own slopes.", "",
             "| prediction | scene | packings (valid) | mean +- se | parameters (se) | 95 % "
             "interval | target (source) | error | consistent |",
             "|---|---|---:|---:|---:|---:|---|---:|---|"]
    for name, p in predictions.items():
        for q, r in p["quantities"].items():
            iv = (f"[{r['interval'][0]:.4g}, {r['interval'][1]:.4g}]" if r["interval"]
                  else r.get("note", "-"))
            mean = "-" if r["mean"] is None else f"{r['mean']:.4g} +- {r['se']:.3g}"
            par = "-" if r["parameter_se"] is None else f"{r['parameter_se']:.3g}"
            err = "-" if r["error_percent"] is None else f"{r['error_percent']:+.1f} %"
            ok = {True: "yes", False: "**no**", None: "-"}[r["consistent"]]
            lines.append(f"| {name}.{q} | {p['scene']} | {len(p['seeds'] or [])} "
                         f"({p['valid_fraction']:.2f}) | {mean} | {par} | {iv} | "
                         f"{r['target']:.4g} ({p['source']}) | {err} | {ok} |")
    lines.append("")
    for name in plotted:
        lines += [f"![{name}: every packing's curve at the estimate](prediction-{name}.png)", ""]
    return "\n".join(lines)
