"""Packing ensembles: every state point on N packings, reported as a mean with its error.

A packing is a random sample of a heterogeneous material: one packing's peak scatters by
20-40 % from seed to seed, so a single run calibrates that packing, not the material. As a lab
tests several specimens, pycal runs each state point on the packings with seeds `seed` ..
`seed + N - 1` (`specimen.ensemble: N`):

1. The same seeds at every state point (common random numbers), so the one-at-a-time
   differences of a sweep compare like with like.
2. Each member is an ordinary run in the store (keyed by its own seed), so raising N computes
   only the new members, and a killed ensemble re-runs only what is missing.
3. The ensemble result is the members' mean and its standard error (sd / sqrt(n)); its status
   is `ok` only when every member is ok, else the worst member's status with the seeds that
   failed. A failed member is listed, never averaged in silently.
4. A lab's mean (`lab_mean`: the estimate's verification, its hold-out and its predictions):
   as a lab discards a test whose crack started in the wrong place, the means, se and n are
   those of the valid tests; below LAB_FLOOR of them a quantity is no measurement (None),
   not a mean of invalid tests (`lab_members`). The valid fraction stays a figure of its own.
   The jump and the sweep keep every member: they run where validity can be low (the jump's
   start is ten times off), and a sweep's slopes need the same packings at every point.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from .execution import run_studies
from .scene import BRAZILIAN, scene_of, se_key
from .study import Study

QUASI_STATIC_MAJORITY = 0.5     # an ensemble is quasi-static when more than half its members are
# worst first: the status an ensemble takes from its members
SEVERITY = ("failed", "timeout", "unstable", "collapsed", "no_peak", "ok")
MEMBER_KEYS = ("seed", "status", "peak_load_kN", "peak_displacement_mm", "valid",
               "invalid_reason", "run_dir")
# a lab's mean needs 3 valid tests (an se on 2 degrees of freedom; EN 12390-6 reports a
# splitting strength from 3 specimens). An ensemble of fewer than 3 packings is no lab's mean
# at all (the paper's one-packing calibration): it keeps every member, and its validity is
# each member's verdict and judge.validity_warning's
LAB_FLOOR = 3


def lab_members(results: list[dict]) -> list[dict]:
    """The ok members a lab's mean of `results` stands on: its valid tests, none when fewer
    than LAB_FLOOR are valid; every ok member of an ensemble smaller than LAB_FLOOR."""
    ok = [r for r in results if r["status"] == "ok"]
    if len(results) < LAB_FLOOR:
        return ok
    valid = [r for r in ok if r.get("valid") is not False]
    return valid if len(valid) >= LAB_FLOOR else []


def mean_label(packings: int, counted: int) -> str:
    """What an ensemble's mean stands on, in words: every packing, its valid tests, or none."""
    if counted == packings:
        return f"{packings}-packing mean"
    if counted == 0:
        return f"no mean: fewer than {LAB_FLOOR} valid tests of {packings} packings"
    return f"mean of the {counted} valid tests of {packings} packings"


def seeds(study: Study, offset: int = 0, count: int | None = None) -> list[int]:
    n = study.specimen.ensemble if count is None else count
    return [study.specimen.seed + offset + k for k in range(n)]


def member(study: Study, seed: int) -> Study:
    """The single-packing study of one member."""
    return replace(study, specimen=replace(study.specimen, seed=seed, ensemble=1))


def mean_se(values) -> tuple[float | None, float | None]:
    """Mean and standard error of the mean (0 for one value: no scatter measured)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if not len(v):
        return None, None
    se = float(np.std(v, ddof=1) / math.sqrt(len(v))) if len(v) > 1 else 0.0
    return float(np.mean(v)), se


def valid_count(fraction: float | None, packings: int) -> int | None:
    """How many of `packings` were valid tests, from their valid fraction."""
    return None if fraction is None else round(fraction * packings)


def aggregate(results: list[dict], member_seeds: list[int], wall_s: float,
              quantities: tuple = BRAZILIAN.quantities, lab_mean: bool = False) -> dict:
    """The ensemble result from its members' results (in seed order): each of the scene's
    `quantities` as the ok members' mean, with its standard error under `se_key` and its count
    under `counts`; with `lab_mean`, those of `lab_members` (None below LAB_FLOOR valid
    tests)."""
    statuses = [r["status"] for r in results]
    worst = min(statuses, key=SEVERITY.index)
    ok = lab_members(results) if lab_mean else [r for r in results if r["status"] == "ok"]
    out: dict = {"status": worst, "ensemble": len(results), "seeds": member_seeds,
                 "wall_s": round(wall_s, 3)}
    if worst != "ok":
        bad = [s for s, r in zip(member_seeds, results, strict=True) if r["status"] != "ok"]
        reasons = {r.get("reason", "").split("\n")[0] for r in results if r["status"] != "ok"}
        ended = sorted({r["status"] for r in results if r["status"] != "ok"})
        out["reason"] = (f"seeds {', '.join(map(str, bad))} ended {', '.join(ended)}: "
                         f"{'; '.join(sorted(reasons))}")
    else:
        out["reason"] = ""
    out["counts"] = {}
    for key in quantities:
        out[key], out[se_key(key)] = mean_se(r.get(key) for r in ok)
        out["counts"][key] = sum(r.get(key) is not None for r in ok)
    sd = out["peak_load_se_kN"] * math.sqrt(len(ok)) if len(ok) > 1 else None
    out["peak_load_cov"] = sd / out["peak_load_kN"] if sd is not None else None
    out["valid"] = all(r.get("valid") is True for r in results)
    out["valid_fraction"] = sum(r.get("valid") is True for r in results) / len(results)
    out["invalid_reason"] = "; ".join(
        f"seed {s}: {r.get('invalid_reason')}" for s, r in zip(member_seeds, results, strict=True)
        if r.get("valid") is not True)
    # the loading rate is the state point's: it is quasi-static when more than half of its
    # packings are (one packing's pre-peak crush can ring past the kinetic limit on its own;
    # such a member is still no valid test, see valid_fraction)
    steady = [r.get("quasi_static") is not False for r in ok]
    out["quasi_static_fraction"] = sum(steady) / len(steady) if steady else None
    out["quasi_static"] = bool(steady) and sum(steady) > QUASI_STATIC_MAJORITY * len(steady)
    out["members"] = [{**{k: r.get(k) for k in (*MEMBER_KEYS, *quantities) if k != "seed"},
                       "seed": s, "counted": any(r is c for c in ok)}
                      for s, r in zip(member_seeds, results, strict=True)]
    out["runs"] = sum(0 if r.get("cached") else 1 for r in results)
    out["cached"] = out["runs"] == 0
    out["run_dir"] = results[0].get("run_dir")          # the first member's, for plots
    return out


def run_ensembles(studies: list[Study], store, *, workers=None, scheduler=None,
                  progress=True, label="runs", offset: int | list = 0,
                  count: int | None | list = None, lab_mean: bool | list = False) -> list[dict]:
    """Every study on its ensemble, all members in one pool; one result per study. With an
    ensemble of one the result is that run's own, with the ensemble keys added. `offset` and
    `count` are one for all studies, or a list with one per study, and so is `lab_mean`
    (`aggregate`'s)."""
    offsets = offset if isinstance(offset, list) else [offset] * len(studies)
    counts = count if isinstance(count, list) else [count] * len(studies)
    lab_means = lab_mean if isinstance(lab_mean, list) else [lab_mean] * len(studies)
    plan = [(i, s) for i, study in enumerate(studies)
            for s in seeds(study, offsets[i], counts[i])]
    start = time.perf_counter()
    results = run_studies([member(studies[i], s) for i, s in plan], store, workers=workers,
                          scheduler=scheduler, progress=progress, label=label)
    wall_s = time.perf_counter() - start
    out = []
    for i in range(len(studies)):
        mine = [(s, r) for (j, s), r in zip(plan, results, strict=True) if j == i]
        agg = aggregate([r for _, r in mine], [s for s, _ in mine], wall_s,
                        scene_of(studies[i]).quantities, lab_means[i])
        if len(mine) == 1 and (not lab_means[i] or agg["members"][0]["counted"]):
            agg = {**agg, **mine[0][1]}       # the run's own keys, the ensemble's added
        out.append(agg)
    return out


def run_ensemble(study: Study, store, **kwargs) -> dict:
    return run_ensembles([study], store, **kwargs)[0]
