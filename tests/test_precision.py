"""Precision per minute: separate packing counts for the sweep, the verification and the
hold-out, sequential batches to a stated precision, and the cheap sweep design with its t rule.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import replace

import numpy as np
import pytest

from pycal.calibrate import Calibration
from pycal.fit import T_MIN, fit_table
from pycal.judge import Step, errors_percent, half_width_percent
from pycal.lab import BATCH_PACKINGS
from pycal.optimize import Z95
from pycal.specimen import packing_path
from pycal.study import load_study
from pycal.sweep import DESIGN_OFFSETS, design

from .conftest import ROOT, SMALL

QUICK = ROOT / "decks" / "quick" / "study.yaml"


def _calibration(store, load_kN=7, deck=SMALL, **cal):
    study = load_study(deck, [f"calibration.{k}={v}" for k, v in cal.items()]
                       + [f"target.peak_load_kN={load_kN}", "target.peak_displacement_mm=0.15",
                          "steps.sigma_c=3", "specimen.ensemble=4"])
    return Calibration(study, store, workers=2, progress=False)


def test_the_half_width_is_1_96_standard_errors_over_the_mean():
    result = {"peak_load_kN": 20.0, "peak_load_se_kN": 0.5, "seeds": [1, 2, 3, 4]}
    assert half_width_percent(result, "peak_load_kN") == pytest.approx(100 * 1.959964 * 0.5 / 20)
    # one packing measures no scatter: never precise enough
    assert half_width_percent({**result, "seeds": [1]}, "peak_load_kN") == math.inf


def test_the_verification_and_the_hold_out_take_their_own_packings(store):
    cal = _calibration(store, verify_packings=8, holdout=16)
    test = cal.study
    assert cal.lab.plan("first")(test) == (0, 1)
    assert cal.lab.plan("verify")(test) == (0, 8)             # seeds 1-8
    assert cal.lab.plan("holdout")(test) == (8, 16)           # seeds 9-24: after the verification's
    # sequential: batches of four, the hold-out after every seed the verification may reach
    seq = _calibration(store, verify_packings=8, holdout=16, precision_percent=5,
                       max_packings=20)
    assert BATCH_PACKINGS == 4
    assert [seq.lab.plan("verify", b)(test)[1] for b in range(5)] == [8, 12, 16, 20, 20]
    assert seq.lab.plan("holdout", 0)(test) == (20, 16)       # seeds 21-36
    assert seq.lab.plan("holdout", 3)(test) == (20, 20)       # capped at max_packings


def test_sequential_verification_stops_at_the_first_batch_within_the_precision(store):
    """The small disc scatters by about 40 %: 4 packings give a 95 % half-width near 40 %, 8
    near 28 %. Asked for 30 %, the verification stops at the first multiple of four packings
    whose own mean is that precise, recomputed here from the members' peaks."""
    cal = _calibration(store, precision_percent=30, max_packings=16)
    step = cal.lab.measure("estimate", cal.study.initial.as_dict())
    _assert_stopped_at_the_first_precise_batch(step.result["members"], 30, 16)
    assert half_width_percent(step.result, "peak_load_kN") == pytest.approx(
        _half(_lab_values(step.result["members"])))


def _batch(load_kN: float, disp_mm: float, half_percent: float, packings: int = 12) -> Step:
    """A constructed batch's means against the small study's target (7 kN, 0.15 mm): both
    responses scatter alike, so each mean's 95 % half-width (1.96 se / mean) is
    `half_percent`."""
    result = {"status": "ok", "seeds": list(range(1, packings + 1)), "peak_load_kN": load_kN,
              "peak_load_se_kN": half_percent / 100 * load_kN / Z95, "peak_displacement_mm":
              disp_mm, "peak_displacement_se_mm": half_percent / 100 * disp_mm / Z95}
    return Step("estimate", {}, result,
                errors_percent(result, {"peak_load_kN": 7.0, "peak_displacement_mm": 0.15}))


@pytest.mark.parametrize("load, disp, half, early, plain, held", [
    (7.28, 0.156, 6.5, True, False, False),    # 4 % and 4 % off, known to 6.5 %: the early stop
    (7.28, 0.159, 6.5, False, False, False),   # the displacement 6 % off: on to 5 %
    (7.07, 0.1515, 7.5, False, False, False),  # 1 % off, but known only to 7.5 %: on
    (7.7, 0.15, 6.5, True, True, False),       # 10 % off: past Student's t of 11 dof, a miss
    (7.28, 0.159, 4.9, True, True, True),      # known to 4.9 %: every stage stops
])
def test_the_verification_stops_early_at_its_coarser_precision_only_near_the_target(
        store, load, disp, half, early, plain, held):
    """Lab.stops on constructed batches of 12 packings, at precision_percent 5 and
    verify_precision_percent 7: the verification stops at 7 % only when every mean is within
    5 % of its target (else it goes on to 5 %, or stops on a clear miss); the held-out check
    and a verification without the early stop wait for 5 %."""
    lab = _calibration(store, precision_percent=5, verify_precision_percent=7).lab
    without = _calibration(store, precision_percent=5).lab
    step = _batch(load, disp, half)
    assert half_width_percent(step.result, "peak_load_kN") == pytest.approx(half)
    assert lab.stops(step, "verify") is early
    assert without.stops(step, "verify") is plain
    assert lab.stops(step, "holdout") is held


def test_a_sequential_verification_has_its_next_batch_and_the_hold_out_s_first_built_ahead(
        store, tmp_path, monkeypatch):
    """While a batch runs, the builder (prefetch.py) builds what may come next: the
    verification's next batch of four and the held-out check's first batch (4 packings, seeds
    17-20 after the 16 the verification may reach), and nothing further. The measure of the
    test above (its runs are in the store), again in a packing folder that holds only the
    packings it ran."""
    first = _calibration(store, precision_percent=30, max_packings=16)
    ran = len(first.lab.measure("estimate", first.study.initial.as_dict()).result["members"])
    first.lab.close()

    def path(seed):
        return packing_path(replace(first.study.specimen, seed=seed, ensemble=1), store.root)

    ran_paths = [path(s) for s in range(1, ran + 1)]
    monkeypatch.setenv("PYCAL_PACKINGS", str(tmp_path))
    for p in ran_paths:
        shutil.copy(p, path(1).parent)
    cal = _calibration(store, precision_percent=30, max_packings=16)
    cal.lab.measure("estimate", cal.study.initial.as_dict())
    cal.lab.close(drain=True)            # everything it was sent, built
    expected = {*range(1, min(ran + BATCH_PACKINGS, 16) + 1), *range(17, 21)}
    assert {s for s in range(1, 41) if path(s).exists()} == expected


def test_sequential_verification_stops_at_the_first_batch_that_clearly_misses(store):
    """Asked for 5 %, decks/quick's initial point against a target twice its load: it stops at
    the first batch whose lab mean (its valid tests) places 14 kN past Student's t of its
    degrees of freedom, recomputed here from the members' peaks, instead of running on to
    max_packings (12 here: the hold-out then takes seeds 13-24). (The small disc's initial
    point, which this test took before the lab's mean, has 4 valid tests of 12: no mean.)"""
    from scipy import stats

    cal = _calibration(store, load_kN=14, deck=QUICK, precision_percent=5, max_packings=12)
    step = cal.lab.measure("estimate", cal.study.initial.as_dict())
    members = step.result["members"]

    def misses(k: int) -> bool:
        peaks = _lab_values(members[:k])
        if len(peaks) < 2:
            return False
        se = np.std(peaks, ddof=1) / math.sqrt(len(peaks))
        return abs(np.mean(peaks) - 14) > stats.t.ppf(0.975, len(peaks) - 1) * se

    assert misses(len(members)) and len(members) < 12
    assert not any(misses(k) for k in range(BATCH_PACKINGS, len(members), BATCH_PACKINGS))
    # the held-out check never stops on a miss: it is measured to its precision
    held = cal.lab.measure("holdout", cal.study.initial.as_dict(), stage="holdout")
    assert len(held.result["members"]) > BATCH_PACKINGS


def _verified(load_kN: float, se_kN: float, packings: int) -> Step:
    """A constructed verified mean at the small study's target displacement (0.15 mm), its load
    `load_kN` +- `se_kN` on `packings` packings."""
    result = {"status": "ok", "seeds": list(range(1, packings + 1)), "peak_load_kN": load_kN,
              "peak_load_se_kN": se_kN, "peak_displacement_mm": 0.15,
              "peak_displacement_se_mm": 0.001}
    return Step("estimate", {}, result)


@pytest.mark.parametrize("distance_se, se_kN, packings, misses", [
    (2.5, 0.2, 8, True),       # 2.5 se (7 % of 7 kN): past Student's t of 7 dof, 2.365
    (2.2, 0.2, 8, False),      # past 1.96 but inside t(7): not yet clear on 8 packings
    (2.2, 0.2, 32, True),      # the same distance on 32 packings: t(31) is 2.040
    (10.0, 0.01, 32, False),   # 0.1 kN, 1.4 %: inside the 2 % tolerance however precise
])
def test_an_estimate_clearly_misses_past_the_tolerance_and_student_s_t(
        store, distance_se, se_kN, packings, misses):
    """The stop of a sequential verification on a miss (Lab.clearly_misses), on constructed
    means whose distance from the target (7 kN) is given in standard errors: the bound is the
    larger of the 2 % tolerance and q95 of Student's t on n - 1 degrees of freedom (the target
    itself carries no se here)."""
    lab = _calibration(store, precision_percent=5).lab
    assert lab.study.calibration.tolerance_percent == 2.0
    for sign in (1, -1):
        step = _verified(7.0 + sign * distance_se * se_kN, se_kN, packings)
        assert lab.judge.clearly_misses(step) is misses


def _lab_values(members: list[dict], key: str = "peak_load_kN") -> list[float]:
    """A lab's values: those of the valid tests (ensemble.aggregate's lab mean), none when
    fewer than 3 are valid (all of an ensemble of fewer than 3: EN 12390-6's three specimens)."""
    values = [m[key] for m in members if m["status"] == "ok" and m.get("valid") is not False]
    return values if len(values) >= min(len(members), 3) else []


def _half(values) -> float:
    """The 95 % half-width of the mean, % of it, recomputed from the members (none measured:
    infinite)."""
    if len(values) < 2:
        return math.inf
    return 100 * Z95 * np.std(values, ddof=1) / math.sqrt(len(values)) / np.mean(values)


def _assert_stopped_at_the_first_precise_batch(members, precision: float, cap: int,
                                               key: str = "peak_load_kN") -> None:
    """The stage stopped at the first batch whose lab mean (its valid tests') is within the
    precision, or at the cap."""
    n = len(members)
    assert n % BATCH_PACKINGS == 0 and n <= cap
    assert _half(_lab_values(members, key)) <= precision or n == cap
    assert all(_half(_lab_values(members[:k], key)) > precision
               for k in range(BATCH_PACKINGS, n, BATCH_PACKINGS))


def test_the_cheap_design_takes_x0_and_one_step_each_side():
    points = design({"E_c": 9.0, "sigma_c": 30.0}, {"E_c": 1.0, "sigma_c": 3.0},
                    ["E_c", "sigma_c"], DESIGN_OFFSETS["cheap"])
    assert points == [{"E_c": 9.0, "sigma_c": 30.0}, {"E_c": 8.0, "sigma_c": 30.0},
                      {"E_c": 10.0, "sigma_c": 30.0}, {"E_c": 9.0, "sigma_c": 27.0},
                      {"E_c": 9.0, "sigma_c": 33.0}]


def _rows(slope_in_se: float) -> list[dict]:
    """Three rows of one parameter with se 1 at each: a line of slope `slope_in_se` standard
    errors of the slope (the slope's se over x = -1, 0, 1 with se 1 is 1 / sqrt(2))."""
    x0 = {"E_c": 9.0, "kn_ks": 1.0, "mu": 1.0, "sigma_c": 30.0, "tau_c": 45.0}
    slope = slope_in_se / math.sqrt(2)
    return [{**x0, "sigma_c": 30.0 + dx, "peak_load_kN": 10.0 + slope * dx,
             "peak_load_se_kN": 1.0, "peak_displacement_mm": 0.1 + 0.01 * dx,
             "peak_displacement_se_mm": 0.001} for dx in (-1.0, 0.0, 1.0)], x0


@pytest.mark.parametrize("t, kept", [(2.05, True), (1.95, False)])
def test_the_cheap_design_keeps_a_slope_of_at_least_two_standard_errors(t, kept):
    rows, x0 = _rows(t)
    fit = fit_table(rows, x0, ["sigma_c"], rule="t")
    assert T_MIN == 2.0
    assert fit.slope_se["peak_load_kN"]["sigma_c"] == pytest.approx(1 / math.sqrt(2))
    assert (fit.coefficients["peak_load_kN"]["sigma_c"] != 0) is kept
    # the same rows under the paper's R^2 rule: a perfect line keeps its slope either way
    assert fit_table(rows, x0, ["sigma_c"]).coefficients["peak_load_kN"]["sigma_c"] != 0


def test_the_slope_error_comes_from_the_packings_own_slopes():
    """Common seeds: four packings sit 3 kN apart at every point (the means' se is about
    1.3 kN), but their slopes differ by only 0.1 kN/MPa. The slope's se is the sd of the four
    packings' own slopes over sqrt(4), so a slope of 1 kN/MPa is 24 se and kept; judged by the
    means' se as if the points were independent (a table of means only) it is about 1.1 se and
    would be dropped."""
    x0 = {"E_c": 9.0, "kn_ks": 1.0, "mu": 1.0, "sigma_c": 30.0, "tau_c": 45.0}
    offsets, slopes = [-3.0, -1.0, 1.0, 3.0], [0.9, 1.0, 1.1, 1.0]
    rows = []
    for dx in (-1.0, 0.0, 1.0):
        members = [{"seed": k + 1, "status": "ok", "peak_load_kN": 10.0 + o + b * dx,
                    "peak_displacement_mm": 0.1 + 0.01 * dx}
                   for k, (o, b) in enumerate(zip(offsets, slopes, strict=True))]
        loads = [m["peak_load_kN"] for m in members]
        rows.append({**x0, "sigma_c": 30.0 + dx, "peak_load_kN": float(np.mean(loads)),
                     "peak_load_se_kN": float(np.std(loads, ddof=1) / 2),
                     "peak_displacement_mm": 0.1 + 0.01 * dx,
                     "peak_displacement_se_mm": 0.001, "members": members})
    fit = fit_table(rows, x0, ["sigma_c"], rule="t")
    assert fit.slope_se["peak_load_kN"]["sigma_c"] == pytest.approx(
        np.std(slopes, ddof=1) / 2, rel=1e-9)
    assert fit.coefficients["peak_load_kN"]["sigma_c"] == pytest.approx(1.0)
    means_only = fit_table([{k: v for k, v in r.items() if k != "members"} for r in rows], x0,
                           ["sigma_c"], rule="t")
    assert means_only.slope_se["peak_load_kN"]["sigma_c"] > 0.5
    assert means_only.coefficients["peak_load_kN"]["sigma_c"] == 0.0
    # a packing missing at one point of the line is left out of the paired slopes
    rows[0]["members"] = rows[0]["members"][1:]
    partial = fit_table(rows, x0, ["sigma_c"], rule="t")
    assert partial.slope_se["peak_load_kN"]["sigma_c"] == pytest.approx(
        np.std(slopes[1:], ddof=1) / math.sqrt(3), rel=1e-9)


def test_bad_precision_settings_are_refused(tmp_path):
    from pycal.study import StudyError
    for item, key in (("calibration.design=fast", "calibration.design"),
                      ("calibration.precision_percent=-1", "calibration.precision_percent"),
                      ("calibration.verify_precision_percent=101",
                       "calibration.verify_precision_percent"),
                      # an early stop needs a sequential verification to stop early from
                      ("calibration.verify_precision_percent=7",
                       "calibration.verify_precision_percent"),
                      ("calibration.max_packings=1", "calibration.max_packings"),
                      ("calibration.verify_packings=2.5", "calibration.verify_packings")):
        with pytest.raises(StudyError) as err:
            load_study(SMALL, [item])
        assert err.value.key == key, (item, err.value)
    # ... and is coarser than the precision it stops before
    with pytest.raises(StudyError) as err:
        load_study(SMALL, ["calibration.precision_percent=5",
                           "calibration.verify_precision_percent=5"])
    assert err.value.key == "calibration.verify_precision_percent"
    assert load_study(SMALL, ["calibration.precision_percent=5",
                              "calibration.verify_precision_percent=7"]
                      ).calibration.verify_precision_percent == 7
    assert load_study(SMALL, ["calibration.design=cheap"]).calibration.design == "cheap"
    assert replace(load_study(SMALL).calibration).design == "paper"


@pytest.mark.slow
def test_without_a_splitting_test_the_precision_is_the_compression_tests_own(tmp_path, store):
    """A `tests:` study of one compression test has no splitting load: the sequential rule
    makes the compression test's own mean load (its UCS times the section) precise, and stops
    at the first batch of four whose half-width, recomputed from the members, is within it."""
    import yaml

    from .conftest import ROOT

    rect = yaml.safe_load((ROOT / "decks" / "small-compression" / "study.yaml").read_text())
    raw = {"name": "press-only", "numerics": rect["numerics"], "initial": rect["initial"],
           "steps": {"sigma_c": 3.0},
           "calibration": {"verify_packings": 4, "precision_percent": PRESS_PRECISION,
                           "max_packings": 12},
           "tests": {"press": {"scene": "compression", "specimen": rect["specimen"],
                               "target": {"peak_stress_MPa": 30.0}}}}
    path = tmp_path / "press" / "study.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(raw))
    cal = Calibration(load_study(path), store, workers=2, progress=False)
    step = cal.lab.measure("estimate", cal.study.initial.as_dict())
    loads = _lab_values(step.result["members"])
    _assert_stopped_at_the_first_precise_batch(step.result["members"], PRESS_PRECISION, 12)
    assert half_width_percent(step.result, "press.peak_load_kN") == pytest.approx(_half(loads))


PRESS_PRECISION = 11    # the first four packings give 10.5 %, eight 15.3 %, twelve 10.9 %


@pytest.mark.parametrize(("half_percent", "word"), [(9.5, "consistent"), (10.5, "not known")])
def test_a_held_out_check_wider_than_the_default_verdict_percent_is_not_known(
        store, half_percent, word):
    """calibration.verdict_percent, 10 by default: a held-out mean exactly at the small study's
    7 kN on 8 packings, its se set so that the 95 % half-width (t 2.3646 at 7 dof, the t table)
    is 9.5 % or 10.5 % of the target; no covariance, so the interval is the held-out packings'
    own (and the exact target's)."""
    lab = _calibration(store).lab
    se = half_percent / 100 * 7.0 / 2.3646
    held = Step("holdout", {}, {"status": "ok", "seeds": list(range(101, 109)),
                                "peak_load_kN": 7.0, "peak_load_se_kN": se,
                                "peak_displacement_mm": 0.15, "peak_displacement_se_mm": 1e-4})
    checks = lab.judge.holdout_verdicts(held, {"covariance": None}, None)
    assert checks["peak_load_kN"]["half_width"] == pytest.approx(half_percent / 100 * 7.0,
                                                                 rel=1e-4)
    assert checks["peak_load_kN"]["verdict"] == word
