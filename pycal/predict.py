"""Predictions: tests a calibration never saw, run at its estimate (`predict:` in a study).

A calibrated set is a material only if it predicts what it was not fitted to. Each prediction
(scene, specimen, loading, a target with its source) runs after the held-out check, at the
estimate, on its own packings (seeds from PREDICTION_SEED_OFFSET on, far from any the
calibration used), and is never fitted: the calibration does not read `predict:`, so a
prediction's target cannot move the estimate or any run before it.

Each predicted quantity gets
- the ensemble mean at the estimate and its se (the packings' scatter, n - 1 degrees of
  freedom);
- the parameter uncertainty: the estimate's covariance C (optimize.uncertainty) carried through
  the prediction's own slopes g at the estimate, one +- step per free parameter (the steps the
  calibration's intervals stand on), on the prediction's first SLOPE_PACKINGS packings:
  g^T C g, as one part per response the estimate was fitted to, each with that response's
  degrees of freedom (optimize.parameter_parts);
- a parameter the calibration does not pin has no covariance: the prediction's change over one
  of its steps is carried as a part of its own, and the parameter named;
- the slopes' own noise (their packings' own slopes scatter): se(g_p)^2 C_pp;
- with a precision (`prediction_precision`: the prediction's own precision_percent, else
  calibration.prediction_precision_percent, else precision_percent), the ensemble at the
  estimate grows by BATCH_PACKINGS packings until each target quantity's 95 % half-width is
  within it (`_imprecise`), as the held-out check does; without one, the prediction's own
  specimen.ensemble;
- a 95 % interval of the mean, mean +- t q95 sqrt(sum of the parts) (Student's t on their Welch
  degrees of freedom), and the verdict (verdict.py) on the distance from the target with the
  target's own se added: not known when the interval is wider than
  calibration.verdict_percent of the target.
"""

from __future__ import annotations

import math

import numpy as np

from . import verdict
from .ensemble import mean_label, run_ensembles
from .judge import half_width_percent, measured_count
from .lab import BATCH_PACKINGS
from .optimize import PHYSICAL_LOWER, packings_dof, parameter_parts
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


def _slope_se(plus: dict, minus: dict, q: str, step: float) -> tuple[float, float]:
    """The se of a +- step slope and its degrees of freedom, from the packings' own slopes (the
    same seeds above and below): (a_k - b_k) / (2 step) per seed; none measured: (0, inf)."""
    above = {m.get("seed"): m.get(q) for m in plus.get("members") or []}
    below = {m.get("seed"): m.get(q) for m in minus.get("members") or []}
    own = [(above[k] - below[k]) / (2 * step) for k in above
           if above[k] is not None and below.get(k) is not None]
    if len(own) < 2:
        return 0.0, math.inf
    return float(np.std(own, ddof=1) / math.sqrt(len(own))), packings_dof(len(own))


def quantity_row(centre: dict, plus: list[dict], minus: list[dict], q: str, steps: dict,
                 summary: dict, target: float, target_se: float, target_dof: float,
                 widest_percent: float) -> dict:
    """One predicted quantity: the mean and se at the estimate, its slopes, the parameter part,
    the 95 % interval of the mean and its verdict (verdict.judge; not known when the interval
    is wider than `widest_percent` of the target)."""
    mean, se = centre.get(q), centre.get(se_key(q)) or 0.0
    row = {"target": target, "target_se": target_se, "mean": mean, "se": se,
           "slopes": None, "parameter_se": None, "interval": None, "error_percent": None,
           "verdict": verdict.NOT_KNOWN, "unpinned": [], "parts_se": {}}
    if mean is None or any(r.get(q) is None for r in (*plus, *minus)):
        row["note"] = "a run at the estimate or a step gave no value"
        return row
    row["error_percent"] = 100 * (mean - target) / target
    free = list(steps)
    slopes = {p: (a[q] - b[q]) / (2 * steps[p]) for p, a, b in zip(free, plus, minus,
                                                                  strict=True)}
    row["slopes"] = slopes
    parts_of = summary.get("covariance_parts") if summary.get("covariance") else None
    if parts_of is None:
        row["note"] = "no interval: the calibration measured no covariance"
        return row
    # the estimate's covariance through the pinned parameters' slopes (a parameter too
    # scattered to bound still has its covariance, so its share is carried, large as it is);
    # a parameter the data does not pin has none: the prediction's dependence on it over one
    # of the calibration's steps is carried as a part of its own (as if it were known to +-
    # one step), and named
    pinned = summary["pinned"]
    row["unpinned"] = [p for p in free if not pinned.get(p)]
    own = [(se, packings_dof(measured_count(centre, q)))]
    parameters = parameter_parts({p: g for p, g in slopes.items() if pinned.get(p)}, parts_of)
    unpinned = [(abs(slopes[p] * steps[p]), math.inf) for p in row["unpinned"]]
    # the slopes' own noise: var(g^T C g) from g's error, sum_p se(g_p)^2 C_pp
    noise = []
    for p, a, b in zip(free, plus, minus, strict=True):
        g_se, g_dof = _slope_se(a, b, q, steps[p])
        noise.append((g_se * math.sqrt(max(summary["covariance"][p][p], 0.0))
                      if pinned.get(p) else g_se * steps[p], g_dof))
    parts = {"packings": own, "estimate": parameters, "unpinned": unpinned,
             "slopes' noise": noise}
    mean_only = [x for ps in parts.values() for x in ps]
    se_mean, dof, half = verdict.interval(mean_only)
    v = verdict.judge(mean - target, [*mean_only, (target_se, target_dof)],
                      widest_percent / 100 * abs(target))
    row.update(parameter_se=verdict.interval(parameters)[0], interval=[mean - half, mean + half],
               verdict=v.word, dof=dof, half_width=half,
               parts_se=verdict.part_ses(parts))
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
    # the prediction's mean is a lab's (its valid tests); the slopes' runs keep every member,
    # the same packings above and below (common random numbers)
    results = run_ensembles(studies, store, workers=workers, scheduler=scheduler,
                            progress=progress, label="predictions",
                            offset=PREDICTION_SEED_OFFSET, count=counts,
                            lab_mean=[k == 0 for _ in study.predictions
                                      for k in range(len(points))])
    _measure_to_precision(study, store, studies, results, len(points), workers=workers,
                          scheduler=scheduler, progress=progress)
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
            "members": [{k: m.get(k) for k in ("seed", "status", "valid", "counted", "run_dir")}
                        for m in centre.get("members") or []],
            "quantities": {q: quantity_row(centre, plus, minus, q, steps, summary, v,
                                           errors.get(q, 0.0), dofs.get(q, math.inf),
                                           study.calibration.verdict_percent)
                           for q, v in values.items()}}
    return out


def prediction_precision(test: Study) -> float:
    """The precision a prediction (`test`, a prediction's study) is measured to, %: its own
    precision_percent (carried as its calibration's prediction_precision_percent), else the
    calibration's precision_percent; 0: none, its own ensemble."""
    cal = test.calibration
    return cal.prediction_precision_percent or cal.precision_percent


def _imprecise(test: Study, centre: dict) -> bool:
    """With a `prediction_precision`, whether a prediction's ensemble at the estimate needs
    another batch: some target quantity's 95 % half-width (1.96 se / mean, the precision
    rule's count, judge.half_width_percent) is wider than the precision, and fewer than
    calibration.max_packings packings are in (a run that failed stops it)."""
    precision = prediction_precision(test)
    if not precision or centre.get("status") != "ok" or len(
            centre.get("seeds") or []) >= test.calibration.max_packings:
        return False
    return any(half_width_percent(centre, q) > precision for q in test.target.values())


def _measure_to_precision(study: Study, store, studies: list, results: list, points: int,
                          **kwargs) -> None:
    """Each prediction's ensemble at the estimate, in batches of BATCH_PACKINGS more packings
    until `_imprecise` says no more, as the held-out check; its result replaces the first in
    `results`. The slopes keep their SLOPE_PACKINGS packings."""
    while True:
        grow = [i for i, (_, test, _) in enumerate(study.predictions)
                if _imprecise(test, results[i * points])]
        if not grow:
            return
        more = run_ensembles(
            [studies[i * points] for i in grow], store, label="predictions",
            offset=PREDICTION_SEED_OFFSET,
            count=[min(len(results[i * points]["seeds"]) + BATCH_PACKINGS,
                       study.calibration.max_packings) for i in grow],
            lab_mean=True, **kwargs)
        for i, r in zip(grow, more, strict=True):
            r["runs"] += results[i * points]["runs"]
            results[i * points] = r


def prediction_lines(predictions: dict) -> list[str]:
    """One line per predicted quantity, as `pycal calibrate` prints them."""
    lines = []
    for name, p in predictions.items():
        for q, r in p["quantities"].items():
            if r["mean"] is None:
                lines.append(f"predicted {name}.{q}: no value ({r.get('note', p['status'])})")
                continue
            n = len(p["seeds"] or [])
            counted = sum(m.get("counted", True) for m in p["members"])
            parts = ", ".join(f"{k} +- {v:.3g}" for k, v in r["parts_se"].items())
            part = (f"; 95 % interval of the mean [{r['interval'][0]:.4g}, "
                    f"{r['interval'][1]:.4g}] ({parts})" if r["interval"] else f"; {r['note']}")
            word = {"consistent": ", consistent", "not consistent": ", NOT consistent",
                    "not known": ", not known"}[r["verdict"]]
            lines.append(
                f"predicted {name}.{q} ({p['scene']}, {mean_label(n, counted)}, valid "
                f"{p['valid_fraction']:.2f}): {r['mean']:.4g} +- {r['se']:.3g}{part}; target "
                f"{r['target']:.4g} ({p['source']}): error {r['error_percent']:+.1f} %{word}")
    return lines


def predictions_markdown(predictions: dict, plotted: tuple = ()) -> str:
    """report.md's Predictions section: a row per predicted quantity, then the ensemble curves
    of the predictions in `plotted` (prediction-NAME.png beside it)."""
    lines = ["## Predictions", "",
             "Tests the calibration never saw, run at the estimate on their own packings "
             "(never fitted). The 95 % interval of the mean holds the packings' scatter, the "
             "estimate's covariance carried through each prediction's own slopes, an unpinned "
             "parameter's effect over one step and the slopes' own noise; a verdict is not "
             "known when that interval is wider than calibration.verdict_percent of the "
             "target.", "",
             "| prediction | scene | packings (valid) | mean +- se | parameters (se) | 95 % "
             "interval of the mean | target (source) | error | verdict |",
             "|---|---|---:|---:|---:|---:|---|---:|---|"]
    for name, p in predictions.items():
        for q, r in p["quantities"].items():
            iv = (f"[{r['interval'][0]:.4g}, {r['interval'][1]:.4g}]" if r["interval"]
                  else r.get("note", "-"))
            mean = "-" if r["mean"] is None else f"{r['mean']:.4g} +- {r['se']:.3g}"
            par = "-" if r["parameter_se"] is None else f"{r['parameter_se']:.3g}"
            err = "-" if r["error_percent"] is None else f"{r['error_percent']:+.1f} %"
            ok = r["verdict"] if r["verdict"] != "not consistent" else "**not consistent**"
            lines.append(f"| {name}.{q} | {p['scene']} | {len(p['seeds'] or [])} "
                         f"({p['valid_fraction']:.2f}) | {mean} | {par} | {iv} | "
                         f"{r['target']:.4g} ({p['source']}) | {err} | {ok} |")
    lines.append("")
    for name in plotted:
        lines += [f"![{name}: every packing's curve at the estimate](prediction-{name}.png)", ""]
    return "\n".join(lines)
