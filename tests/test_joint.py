"""Several tests of one material: `tests:` studies, stacked results, what pins what, and the
twin experiments (Brazilian alone against Brazilian plus compression), with the real LAMMPS."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from pycal import joint
from pycal.calibrate import Calibration, CalibrationStopped
from pycal.compliance import fitted_compliance
from pycal.judge import Step
from pycal.optimize import RESPONDS, LinearModel, pinning
from pycal.store import Store
from pycal.study import load_study
from pycal.twin import SMALL_TRUTH, small_twins

from .conftest import ROOT, curve_columns, pycal, write_study

SMALL = yaml.safe_load((ROOT / "decks" / "small" / "study.yaml").read_text())
RECT = yaml.safe_load((ROOT / "decks" / "small-compression" / "study.yaml").read_text())
JOINT = {
    "name": "pair", "numerics": SMALL["numerics"], "initial": SMALL["initial"],
    "steps": {"E_c": 1.0, "sigma_c": 3.0},
    "tests": {
        "split": {"scene": "brazilian", "specimen": SMALL["specimen"], "loading": SMALL["loading"],
                  "target": {"peak_load_kN": 7.0, "peak_displacement_mm": 0.15}},
        "press": {"scene": "compression", "specimen": RECT["specimen"],
                  "target": {"peak_stress_MPa": 30.0, "poisson_ratio": [0.05, 0.07]}}}}


def _write(tmp_path, raw, folder="joint"):
    return write_study(tmp_path, raw, folder)


def test_a_study_with_tests_gives_each_test_its_scene_specimen_loading_and_target(tmp_path):
    study = load_study(_write(tmp_path, JOINT))
    tests = dict(study.tests)
    assert {n: t.scene for n, t in tests.items()} == {"split": "brazilian",
                                                       "press": "compression"}
    # the study's own scene and target are its Brazilian test's, whatever the order
    assert study.scene == "brazilian" and study.target == tests["split"].target
    assert tests["press"].specimen.width_mm == 20 and tests["split"].specimen.width_mm is None
    # shared sections reach every test
    assert all(t.initial == study.initial and t.steps == study.steps for t in tests.values())
    values, errors, dofs = joint.targets(study)
    # a list of specimens' values is their mean with sd / sqrt(n): 0.06 +- 0.01414 / 1.414
    assert values == {"split.peak_load_kN": 7.0, "split.peak_displacement_mm": 0.15,
                      "press.peak_stress_MPa": 30.0, "press.poisson_ratio": pytest.approx(0.06)}
    assert errors["press.poisson_ratio"] == pytest.approx(0.01)
    assert errors["split.peak_load_kN"] == 0.0
    # two specimens' values measure their se with one degree of freedom; one value's se is known
    assert dofs["press.poisson_ratio"] == 1 and dofs["split.peak_load_kN"] == float("inf")


def _mutated(change):
    raw = copy.deepcopy(JOINT)
    change(raw)
    return raw


BAD = {
    "a test without a target": (lambda r: r["tests"]["press"].pop("target"),
                                "tests.press.target", "missing"),
    "a compression target of the splitting test": (
        lambda r: r["tests"]["split"]["target"].update(peak_stress_MPa=30.0),
        "tests.split.target.peak_stress_MPa", "unknown key for a brazilian test"),
    "a compression target naming nothing": (
        lambda r: r["tests"]["press"].update(target={}), "tests.press.target", "names no"),
    "a scatter without its value": (
        lambda r: r["tests"]["press"]["target"].update(youngs_modulus_sd_GPa=0.5),
        "tests.press.target.youngs_modulus_sd_GPa", "without its value"),
    "an unknown key in a test": (lambda r: r["tests"]["press"].update(steps={}),
                                 "tests.press.steps", "shared"),
    "a top-level specimen beside tests": (lambda r: r.update(specimen=SMALL["specimen"]),
                                          "specimen", "per test"),
    "a test's bad value": (lambda r: r["tests"]["press"]["specimen"].update(height_mm=-1),
                           "tests.press.specimen.height_mm", "positive"),
    "no test at all": (lambda r: r.update(tests={}), "tests", "names no test"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_a_bad_test_is_refused_with_its_key(tmp_path, store_root, case):
    change, key, fault = BAD[case]
    path = _write(tmp_path, _mutated(change))
    proc = pycal("run", path)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and str(path) in line and key in line and fault in line


def test_pycal_run_on_a_study_with_tests_runs_each_and_stacks_their_quantities(tmp_path,
                                                                               store_root):
    proc = pycal("run", _write(tmp_path, JOINT), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert set(out["tests"]) == {"split", "press"}
    for name, scene_key in (("split", "peak_load_kN"), ("press", "peak_stress_MPa")):
        assert out[f"{name}.{scene_key}"] == out["tests"][name][scene_key]
    # the first Brazilian test's own keys stay unprefixed (the report's curves are of it)
    assert out["peak_load_kN"] == out["tests"]["split"]["peak_load_kN"]
    text = pycal("run", _write(tmp_path, JOINT))
    assert "UCS" in text.stdout and "kN" in text.stdout, text.stdout


def test_stacking_takes_the_worst_status_and_the_lowest_valid_fraction():
    study = load_study(ROOT / "decks" / "c35-joint" / "study.yaml")
    (a, ta), (b, tb) = study.tests
    ra = {"status": "ok", "reason": "", "valid": True, "valid_fraction": 1.0,
          "quasi_static": True, "quasi_static_fraction": 1.0, "members": [{"seed": 1}],
          "runs": 1, "peak_load_kN": 27.0, "peak_load_se_kN": 1.0}
    rb = {"status": "no_peak", "reason": "no drop", "valid": False, "valid_fraction": 0.25,
          "quasi_static": False, "quasi_static_fraction": 0.5, "members": [{"seed": 1}],
          "runs": 2, "peak_stress_MPa": 20.0, "peak_stress_se_MPa": 2.0}
    out = joint.stack([(a, ta, ra), (b, tb, rb)])
    assert out["status"] == "no_peak" and out["valid"] is False
    assert out["valid_fraction"] == 0.25 and out["quasi_static"] is False
    assert out["splitting.peak_load_kN"] == 27.0 and out["splitting.peak_load_se_kN"] == 1.0
    assert out["compression.peak_stress_MPa"] == 20.0
    assert out["compression.peak_stress_se_MPa"] == 2.0
    assert out["runs"] == 3 and [m["test"] for m in out["members"]] == [a, b]


def test_pinning_names_the_quantity_behind_each_direction_and_what_a_parameter_lacks():
    """Constructed: q1 responds to E_c alone, q2 to sigma_c and tau_c in one fixed ratio, and
    kn_ks moves q2 by 4 % of the strongest scaled slope (below RESPONDS = 5 %)."""
    target = {"q1": 1.0, "q2": 1.0}
    steps = {"E_c": 1.0, "kn_ks": 1.0, "sigma_c": 1.0, "tau_c": 1.0}
    free = list(steps)

    def model(kn_ks_slope):
        return LinearModel({"q1": 0.0, "q2": 0.0},
                           {"q1": {"E_c": 1.0}, "q2": {"sigma_c": 0.5, "tau_c": 0.5,
                                                       "kn_ks": kn_ks_slope}})
    out = pinning(model(0.04), free, steps, target)
    by = {d["combination"]: d["pinned_by"] for d in out["directions"]}
    assert by["1.00 E_c"] == {"q1": 1.0}
    assert list(by[next(c for c in by if "sigma_c" in c)]) == ["q2"]
    assert "kn_ks: no measured quantity responds" in out["needs"]["kn_ks"]
    assert "moment factor beta below 1" in out["needs"]["tau_c"]
    assert "q2 respond" in out["needs"]["tau_c"]       # it responds, but only with sigma_c
    # a free moment factor that nothing pins is named too (it has its own advice)
    steps_b = {**steps, "beta": 0.1}
    out_b = pinning(LinearModel({"q1": 0.0, "q2": 0.0}, {"q1": {"E_c": 1.0},
                                                        "q2": {"sigma_c": 0.5, "tau_c": 0.5}}),
                    list(steps_b), steps_b, target)
    assert "beta: no measured quantity responds; a compression test" in out_b["needs"]["beta"]
    # just above the response threshold, kn_ks is one of q2's parameters
    assert RESPONDS == 0.05
    assert "q2 respond" in pinning(model(0.06), free, steps, target)["needs"]["kn_ks"]


@pytest.mark.parametrize("rule, se, r2", [("t", 0.2, 0.9), ("r2", None, 0.5)])
def test_pinning_says_a_slope_the_fit_cut_for_noise_is_not_known_to_be_zero(rule, se, r2):
    """Constructed fit: q2's kn_ks slope, 0.3 against sigma_c's 0.5, was cut by the rule (0.3
    +- 0.2 is |t| 1.5 < 2; or R^2 0.5 below 0.7): the message names it with its error, not as
    "no measured quantity responds". tau_c's cut slope of 0.02 is 4 % of the strongest scaled
    slope, below RESPONDS: that one does not respond."""
    from pycal.fit import Fit

    target = {"q1": 1.0, "q2": 1.0}
    steps = {"E_c": 1.0, "kn_ks": 1.0, "sigma_c": 1.0, "tau_c": 1.0}
    raw = {"q1": {"E_c": 0.5}, "q2": {"sigma_c": 0.5, "kn_ks": 0.3, "tau_c": 0.02}}
    kept = {"q1": {"E_c": 0.5}, "q2": {"sigma_c": 0.5, "kn_ks": 0.0, "tau_c": 0.0}}
    fit = Fit(x0={}, coefficients=kept, slopes=raw,
              r2={"q1": {"E_c": 1.0}, "q2": {"sigma_c": 1.0, "kn_ks": r2, "tau_c": 0.1}},
              intercepts={"q1": 0.0, "q2": 0.0}, at_x0={}, threshold=0.7,
              slope_se={"q2": {"kn_ks": se, "tau_c": 0.2}} if se else {}, rule=rule)
    out = pinning(LinearModel(fit.intercepts, kept), list(steps), steps, target, fit)
    why = {"t": "q2 0.3 +- 0.2 per unit of kn_ks, |t| 1.5",
           "r2": "q2 0.3 per unit of kn_ks, R^2 0.50"}
    assert (f"kn_ks: no slope stands clear of the packings' noise ({why[rule]}), so whether it "
            "responds is not known") in out["needs"]["kn_ks"]
    assert "tau_c: no measured quantity responds" in out["needs"]["tau_c"]
    # without the fit, the model alone cannot tell the two apart
    assert "kn_ks: no measured quantity responds" in pinning(
        LinearModel(fit.intercepts, kept), list(steps), steps, target)["needs"]["kn_ks"]


# ---- twin experiments ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def twins(tmp_path_factory, store):
    # the suite's twins: the cheap design and the rectangle at 40 transit times (pycal/twin.py);
    # benchmarks/twins.py runs the full ones (docs/limits.md has both)
    paths = small_twins(tmp_path_factory.mktemp("twins"), store, workers=2, suite=True)
    return {name: Calibration(load_study(p), store, workers=2, progress=False).run().summary
            for name, p in paths.items()}


@pytest.mark.slow
def test_the_brazilian_test_alone_cannot_pin_kn_ks_or_both_strengths(twins):
    """The splitting test's two responses (load, displacement) pin at most two directions of
    the four: kn_ks, which neither follows, stays unpinned, and of the two strengths at most
    one, since the load follows a combination of them. Measured on the suite's twin: E_c and
    tau_c are identified (9.012 [6.62, 12.26] and 61.51 [36.2, 104.4], truth 10 and 66); kn_ks
    and sigma_c are not (from the far X0 of benchmarks/twins.py, E_c alone was)."""
    s = twins["brazilian"]
    assert s["identified"]["kn_ks"] is False and s["interval"]["kn_ks"] is None
    assert "kn_ks" in s["pinning"]["needs"]
    assert not (s["identified"]["sigma_c"] and s["identified"]["tau_c"]), s["identified"]
    assert sum(s["identified"].values()) <= 2, s["identified"]


@pytest.mark.slow
def test_adding_a_compression_test_pins_kn_ks_and_e_c(twins):
    s = twins["joint"]
    assert s["identified"]["E_c"] and s["identified"]["kn_ks"], s["pinning"]
    lo, hi = s["interval"]["E_c"]
    assert lo <= SMALL_TRUTH["E_c"] <= hi, (s["interval"]["E_c"], s["estimate"]["E_c"])
    # measured on 8 compression packings: kn_ks 1.344 [1.084, 1.666] holds the truth 1.5 (the
    # full twin, linear intervals then: 1.338 [1.072, 1.604]); on 4 the full twin's was 1.308
    # [1.172, 1.445], since packings 1-4 read a higher Poisson's ratio at a given kn_ks than
    # the truth's 8 and spread less than the population (docs/limits.md)
    lo, hi = s["interval"]["kn_ks"]
    assert lo <= SMALL_TRUTH["kn_ks"] <= hi, (s["interval"]["kn_ks"], s["estimate"]["kn_ks"])
    # Poisson's ratio is what pins kn_ks
    kn = max(s["pinning"]["directions"], key=lambda d: abs(_weight(d["combination"], "kn_ks")))
    assert max(kn["pinned_by"], key=kn["pinned_by"].get) == "compression.poisson_ratio"
    # no held-out quantity of either test misses its target (on the small disc's 4 splitting
    # packings some intervals are wider than 10 %: not known, not a miss)
    for test in s["tests"].values():
        for q, row in test["quantities"].items():
            assert row["verdict"] != "not consistent", (q, row)


@pytest.mark.slow
def test_at_beta_1_the_two_strengths_are_the_least_separable_pair(twins):
    """Splitting and compressive strength respond to sigma_c and tau_c in nearly one ratio at
    beta 1 (LAMMPS BPM breaks a bond on the sum of its tension, shear and bending shares): the
    weakest direction of the joint fit is their contrast, and tau_c's interval is the widest.
    Measured on the suite's twin: the weakest direction -0.21 E_c + 0.87 sigma_c - 0.44 tau_c,
    its singular value 18.2 % of the strongest (0.0577 of 0.3175); intervals (log half-widths)
    E_c +-19 %, kn_ks +-22 %, sigma_c +-30 %, tau_c +-52 %, all holding the truth. The full
    twin (paper design, 160 transit times) reads 7.2 % (0.0267 of 0.369); it read 10.3 % at
    04603d6, to the last bit on every machine and store order tried (docs/limits.md). When the
    UCS was read off the columns of a split specimen it was 1.7 %, and neither strength was
    identified."""
    s = twins["joint"]
    weakest = min(s["pinning"]["directions"], key=lambda d: d["singular_value"])
    w = {p: _weight(weakest["combination"], p) for p in ("E_c", "kn_ks", "sigma_c", "tau_c")}
    assert w["sigma_c"] * w["tau_c"] < 0, weakest              # a contrast of the two
    assert min(abs(w["sigma_c"]), abs(w["tau_c"])) > max(abs(w["E_c"]), abs(w["kn_ks"])), w
    # below 20 %: measured 18.2 %. The rectangle's rate moves it by the packings' noise: 16.2 %
    # at 80 transit times, 19.96 % at 60, 19.4 % at 80 with a fast phase x4 to 0.7 (17.9 % at
    # f99c8e1, before the two-speed decks); a deck change that lifts it past 20 % needs the
    # twin re-measured, not the bound moved
    assert s["singular_values"][-1] < 0.20 * s["singular_values"][0]
    for p in ("sigma_c", "tau_c"):
        lo, hi = s["interval"][p]
        assert lo <= SMALL_TRUTH[p] <= hi, (p, s["interval"][p])
    # the intervals are x exp(+- h / x): h / x is half the log of their ratio
    relative = {p: math.log(s["interval"][p][1] / s["interval"][p][0]) / 2
                for p in ("E_c", "kn_ks", "sigma_c", "tau_c")}
    assert max(relative, key=relative.get) == "tau_c", relative     # 0.52 against <= 0.30


def _weight(combination: str, p: str) -> float:
    """A parameter's weight in a pinned combination's text ('0.16 E_c + -0.98 kn_ks ...')."""
    for term in combination.split(" + "):
        value, name = term.split(" ")
        if name == p:
            return float(value)
    return 0.0


@pytest.mark.parametrize("command", ["sweep", "fit", "optimize", "bench"])
def test_the_one_test_commands_refuse_a_study_with_tests(tmp_path, store_root, command):
    path = _write(tmp_path, JOINT)
    proc = pycal(command, path)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and "tests" in line and "pycal calibrate" in line, line


# ---- the machine's compliance, calibrated (calibration.compliance: fit) -------------------

def test_the_fitted_compliance_meets_the_crosshead_mean_and_has_a_ratio_estimator_se():
    """Constructed packings: F = 20, 30 kN at 0.3, 0.5 mm of platen travel; the crosshead read
    0.9 mm. C = (0.9 - 0.4) / 25 = 0.02 mm/kN; the readings d + C F are 0.7 and 1.1 mm (their
    mean is the target), sd 0.2828, se 0.2 mm, so se(C) = 0.2 / 25 = 0.008; with the target's
    own se 0.15 mm in quadrature, hypot(0.2, 0.15) / 25 = 0.01. A failed packing is left out."""
    members = [{"status": "ok", "peak_load_kN": 20.0, "peak_displacement_mm": 0.3},
               {"status": "ok", "peak_load_kN": 30.0, "peak_displacement_mm": 0.5},
               {"status": "failed", "peak_load_kN": None, "peak_displacement_mm": None}]
    c = fitted_compliance({"members": members}, 0.9, 0.0)
    assert c["mm_per_kN"] == pytest.approx(0.02, rel=1e-12)
    assert c["se_mm_per_kN"] == pytest.approx(0.008, rel=1e-12)
    assert fitted_compliance({"members": members}, 0.9, 0.15)["se_mm_per_kN"] == pytest.approx(
        0.01, rel=1e-12)


def test_a_held_out_crosshead_reading_carries_the_fitted_compliance_s_error(tmp_path, store):
    """The held-out packings are read with the verified ensemble's C, so their displacement's
    combined se adds se(C) x their mean load: 0.03 mm and 0.001 mm/kN x 40 kN = 0.04 mm make
    0.05 mm; the load's se is left alone, and before a C is chosen nothing is added."""
    cal = Calibration(load_study(_write(tmp_path, COMPLIANT)), store, progress=False)
    held = {"split.peak_load_kN": 40.0, "split.peak_load_se_kN": 2.0,
            "split.peak_displacement_mm": 0.6, "split.peak_displacement_se_mm": 0.03}
    assert cal.lab.judge.combined_se(held, "split.peak_displacement_mm") == pytest.approx(0.03)
    cal.lab.judge.compliance_se = 0.001
    assert cal.lab.judge.combined_se(held, "split.peak_displacement_mm") == pytest.approx(0.05)
    assert cal.lab.judge.combined_se(held, "split.peak_load_kN") == pytest.approx(2.0)


def test_the_lab_judges_a_mean_and_stops_on_student_s_t_of_its_combined_se(tmp_path, store):
    """A mean 0.22 kN off an exact target, its se 0.1 kN: on 8 packings (7 dof, t 2.3646 from
    the t table) 0.236 kN covers it, and the stop rule takes it as a match although it is
    further off than the tolerance (2 % of 7 kN, 0.14 kN); on 100 (t 1.9842) 0.198 kN does not.
    The 1.96 se of the stop rule before (0.196 kN) would call both misses."""
    cal = Calibration(load_study(_write(tmp_path, COMPLIANT)), store, progress=False)
    lab = cal.lab
    judge = lab.judge
    assert judge.target["split.peak_load_kN"] == 7.0 and judge.target_se["split.peak_load_kN"] == 0
    for packings, consistent in ((8, True), (100, False)):
        held = {"seeds": list(range(1, packings + 1)), "split.peak_load_kN": 7.22,
                "split.peak_load_se_kN": 0.1}
        assert lab.judge.verdict(held, "split.peak_load_kN").consistent is consistent, packings
        bound = lab.judge.bounds(Step("estimate", {}, {**held, **{
            r: lab.judge.target[r] for r in lab.judge.responses if r != "split.peak_load_kN"}}))
        assert (bound["split.peak_load_kN"]["bound"] >= 0.22) is consistent, packings


COMPLIANT = _mutated(lambda r: (
    r.update(steps={"E_c": 1.0, "sigma_c": 3.0},
             calibration={"compliance": "fit", "design": "cheap", "iterations": 1}),
    r["tests"]["split"]["specimen"].update(ensemble=2),
    r["tests"]["split"]["target"].update(peak_displacement_mm=0.5, displacement="platens"),
    # the rectangle at 40 transit times, as the suite's twins: what is tested is C's arithmetic
    # on the curves, which a press that rings (at 160 one of two packings did, near E_c 11)
    # does not change; at 320 this test took 117 s in the suite, at 80 28.7 s alone, at 40
    # 26.9 s (its 16 rectangle runs all quasi-static; at 80 15 of 16)
    r["tests"]["press"].update(specimen={**RECT["specimen"], "ensemble": 2},
                               loading={"transit_times": 40},
                               target={"youngs_modulus_GPa": 10.0})))

BAD_FIT = {
    "a specimen displacement": (
        lambda r: r["tests"]["split"]["target"].update(displacement="specimen"), "platens"),
    "a given compliance too": (
        lambda r: r["tests"]["split"]["loading"].update(machine_compliance_mm_per_kN=0.01),
        "one or the other"),
    "no modulus target": (
        lambda r: r["tests"]["press"].update(target={"peak_stress_MPa": 30.0}),
        "youngs_modulus_GPa"),
}


@pytest.mark.parametrize("case", list(BAD_FIT), ids=list(BAD_FIT))
def test_a_compliance_fit_without_what_it_needs_is_refused_before_any_run(tmp_path, store_root,
                                                                         case):
    raw = copy.deepcopy(COMPLIANT)
    BAD_FIT[case][0](raw)
    path = _write(tmp_path, raw)
    before = sorted(store_root.glob("*/result.json"))     # the session's store: other tests'
    proc = pycal("calibrate", path)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and str(path) in line, line
    assert "calibration.compliance" in line and BAD_FIT[case][1] in line, line
    assert sorted(store_root.glob("*/result.json")) == before      # nothing was run


def _peak_travel(run_dir: str) -> tuple[float, float]:
    """(load kN, platen travel mm) at the peak of a run's curve.csv, read by column name."""
    cols = curve_columns(run_dir)
    peak = int(np.argmax(cols["load_kN"]))
    return cols["load_kN"][peak], cols["displacement_mm"][peak]


@pytest.mark.slow
def test_a_calibrated_compliance_is_the_crosshead_reading_recomputed_from_the_curves(
        tmp_path, store_root):
    """The small pair with its crosshead reading 0.5 mm at the peak and a modulus target: the
    C it reports is (0.5 - mean travel) / mean F of its verified packings' curve.csv, and the
    held-out packings' displacement is their own travel plus that C F (8 digits in the CSV:
    1e-6 relative)."""
    proc = pycal("calibrate", _write(tmp_path, COMPLIANT), "--json", "--workers", "2")
    assert proc.returncode in (0, 1), proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    verified = [m for m in out["verified"]["members"] if m["test"] == "split"]
    load, travel = np.array([_peak_travel(m["run_dir"]) for m in verified]).T
    c = (0.5 - travel.mean()) / load.mean()
    assert out["compliance"]["mode"] == "fit" and c > 0
    assert out["compliance"]["mm_per_kN"] == pytest.approx(c, rel=1e-6)
    lo, hi = out["compliance"]["interval"]
    assert lo < c < hi
    held = [m for m in out["holdout"]["members"] if m["test"] == "split"]
    hload, htravel = np.array([_peak_travel(m["run_dir"]) for m in held]).T
    row = out["tests"]["split"]["quantities"]["peak_displacement_mm"]
    assert row["holdout"] == pytest.approx(float(np.mean(htravel + c * hload)), rel=1e-6)
    assert row["verified"] == pytest.approx(0.5, rel=1e-6)     # met by C, by construction
    assert "machine compliance, fitted" in pycal(
        "calibrate", _write(tmp_path, COMPLIANT)).stdout


@pytest.mark.slow
def test_the_jump_runs_on_the_first_packing_whose_gauge_reads_a_modulus(tmp_path):
    """The small pair with a fitted compliance and the bonds' strengths scattered at 0.6: at
    X0 the first rectangle's gauge length loses its bonds before half the peak and reads no
    modulus (its result file says so), the second's reads one. The jump, which aims the
    modulus, takes packing 2 for every run it makes, and a note says why. Before, the
    calibration stopped at X0 (exit 1)."""
    raw = copy.deepcopy(COMPLIANT)
    raw["initial"] = {**raw["initial"], "strength_scatter": 0.6}
    raw["calibration"] = {**raw["calibration"], "iterations": 0}
    store = tmp_path / "runs"
    cal = Calibration(load_study(_write(tmp_path, raw)), Store(store), workers=2,
                      progress=False)
    try:
        cal.run()
    except CalibrationStopped:   # where the target leads after the jump is not claimed here
        pass
    first, *rest = cal.lab.history
    press = [json.loads((Path(m["run_dir"]) / "result.json").read_text())
             for m in first.result["tests"]["press"]["members"]]
    assert [m["seed"] for m in first.result["tests"]["press"]["members"]] == [1]
    assert press[0]["youngs_modulus_GPa"] is None
    jumped = [s for s in rest if s.kind in ("initial", "jump")]
    assert jumped and all(s.result["tests"]["press"]["seeds"] == [2] for s in jumped)
    assert jumped[0].result["tests"]["press"]["youngs_modulus_GPa"] is not None
    assert any("packing 1 read no press.youngs_modulus_GPa" in n for n in cal.notes)
