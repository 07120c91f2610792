"""Calibration on the small disc with the real LAMMPS: twin experiments (the truth is known),
the CLI's exit codes, local slopes, predictions, reproducibility and Dask. The ensemble twin with
its held-out check is decks/quick's README calibration (tests/test_readme.py)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from pycal.calibrate import Calibration
from pycal.judge import validity_warning
from pycal.run import run_study
from pycal.store import Store
from pycal.study import load_study
from pycal.sweep import design, run_points, table_rows

from .conftest import C35, SMALL, pycal, write_study

TRUTH = {"E_c": 6.0, "kn_ks": 1.2, "mu": 1.0, "sigma_c": 22.0, "tau_c": 40.0}
RESPONSES = ("peak_load_kN", "peak_displacement_mm")


# decks/small at 40 transit times at one speed (TWIN_LOADING), not 160 at two: the twins below
# claim how a calibration goes, with truth and twin in one model (a third of the steps)
TWIN_LOADING = {"transit_times": 40.0, "fast_factor": 1.0}


def _twin_study(tmp_path, target, steps, name="twin", **extra):
    raw = yaml.safe_load(SMALL.read_text())
    raw["loading"].update(extra.pop("loading", TWIN_LOADING))
    raw.update(name=name, steps=steps, target=target,
               calibration={"iterations": 4, "tolerance_percent": 2.0,
                            **extra.pop("calibration", {})})
    raw["specimen"].update(extra.pop("specimen", {}))
    # Table-2-like start: PFC-scale strengths, ten times what this disc needs
    raw["initial"] = {"E_c": 9.0, "kn_ks": 1.0, "mu": 1.0, "sigma_c": 200.0, "tau_c": 300.0}
    raw["initial"].update(extra.pop("initial", {}))
    path = tmp_path / name / "study.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(raw))
    return path


def _single_truth(store):
    study = load_study(SMALL).with_microparameters(**TRUTH)
    truth = run_study(replace(study, loading=replace(study.loading, **TWIN_LOADING)), store)
    assert truth["status"] == "ok"
    return {r: truth[r] for r in RESPONSES}


def _error_percent(result, target):
    return {r: abs(result[r] - target[r]) / target[r] * 100 for r in RESPONSES}


@pytest.mark.slow
def test_twin_experiment_recovers_the_target(tmp_path, store):
    # E_c and sigma_c free, the study the CLI tests below calibrate too: their runs are shared
    # (the joint twins in tests/test_joint.py and the C35 battery sweep all four)
    target = _single_truth(store)
    path = _twin_study(tmp_path, target, {"E_c": 2.0, "sigma_c": 20.0})
    summary = Calibration(load_study(path), store, workers=2, progress=False).run().summary
    # the verified run, read from its own folder, against the truth's peak: within the
    # study's 2 %
    verified = json.loads((Path(summary["best_run_dir"]) / "result.json").read_text())
    errors = _error_percent(verified, target)
    assert max(errors.values()) <= 2.0, errors
    # the run is the one at the estimate, and the sweep (not the jump alone) produced it
    assert verified["microparameters"] == summary["estimate"]
    history = json.loads(json.dumps(summary["jump"]))
    assert summary["estimate"] != history["to"]
    assert summary["runs"] <= 30


@pytest.mark.slow
def test_an_iteration_improves_on_the_first_estimate(tmp_path, store):
    """At a tolerance of 0.2 % the first estimate is not good enough (0.82 % off on this one
    packing, the target's own, at TWIN_LOADING; 0.41 % at the deck's loading, and 0.5 % held
    before the jump kept the stepless tau_c at its 300; the best, a secant step, 0.05 %):
    the secant iterations must then find a better point, and the history must show it (errors
    recomputed)."""
    target = _single_truth(store)
    path = _twin_study(tmp_path, target, {"E_c": 2.0, "sigma_c": 20.0}, name="iterate",
                       calibration={"tolerance_percent": 0.2, "iterations": 4})
    cal = Calibration(load_study(path), store, workers=2, progress=False)
    summary = cal.run().summary
    estimate = next(s for s in cal.lab.history if s.kind == "estimate")
    first = max(_error_percent(estimate.result, target).values())
    later = [s for s in cal.lab.history if s.kind in ("secant", "resweep")]
    assert first > 0.2 and later, "the first estimate was already within 0.2 %"
    best = max(_error_percent(cal.best().result, target).values())
    assert best < first and cal.best().kind in ("secant", "resweep")
    assert summary["iterations"] >= 1
    # the trust region: no secant step moves a free parameter by more than one sweep step
    # from the best point found before it (a 2-step move once took this twin from 1.9 % to 9 %)
    steps = cal.fits[0][1]
    for i, s in enumerate(cal.lab.history):
        if s.kind != "secant":
            continue
        before = [h for h in cal.lab.history[1:i] if h.result["status"] == "ok"]
        best_before = min(before, key=lambda h: max(_error_percent(h.result, target).values()))
        for p in ("E_c", "sigma_c"):
            assert abs(s.x[p] - best_before.x[p]) <= steps[p] * (1 + 1e-9), (p, s.x, best_before.x)


@pytest.mark.slow
def test_cli_calibrate_exits_0_when_it_converges_and_writes_the_report(tmp_path, store_root):
    target = _single_truth(Store(store_root))
    path = _twin_study(tmp_path, target, {"E_c": 2.0, "sigma_c": 20.0})
    proc = pycal("calibrate", path, "--json", "--workers", "2")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("estimate", "verified", "error_percent", "iterations", "runs", "wall_s",
                "report", "interval", "identified", "holdout", "valid_fraction"):
        assert key in out
    # one packing: its valid fraction is its own verdict, recomputed from its result.json
    verified = json.loads((Path(out["verified"]["run_dir"]) / "result.json").read_text())
    assert out["valid_fraction"] == float(verified["valid"])
    assert out["holdout"]["valid_fraction"] is not None
    report = Path(out["report"])
    assert json.loads((report.parent / "fit.json").read_text())["coefficients"]
    text = report.read_text()
    assert "Table 4 analogue" in text and "Table 3 analogue" in text
    for png in ("curves.png", "fit.png", "history.png", "cracks.png"):
        assert (report.parent / png).stat().st_size > 1000


@pytest.mark.slow
def test_cli_calibrate_exits_1_when_it_does_not_converge(tmp_path, store_root):
    # 0.01 % with no iteration: the first estimate of a rough, noisy response cannot be
    # that close (measured 0.3-1.5 %), so the calibration must say it failed
    target = _single_truth(Store(store_root))
    path = _twin_study(tmp_path, target, {"E_c": 2.0, "sigma_c": 20.0}, name="strict",
                       calibration={"tolerance_percent": 0.01, "iterations": 0})
    proc = pycal("calibrate", path, "--json", "--workers", "2")
    assert proc.returncode == 1, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert max(_error_percent(out["verified"], target).values()) > 0.01


def test_a_calibration_that_cannot_go_on_exits_1_with_one_line_and_keeps_its_runs(
        tmp_path, store_root):
    """A valid study whose specimen comes apart at its initial values (tau_c 0.01 MPa: the
    jaws knock loose discs at the first touch: run.py's collapsed status): not a wrong file, so exit
    1, not 2, with one line naming where it stopped, and a report of the run it made, which
    stays in the store."""
    target = _single_truth(Store(store_root))
    # the deck's own loading: at TWIN_LOADING's one slow speed the discs stay on, the runs are
    # only too fast for quasi-static, and the sweep cannot be fitted
    path = _twin_study(tmp_path, target, {"E_c": 2.0, "sigma_c": 20.0}, name="apart",
                       initial={"tau_c": 0.01}, loading={})
    proc = pycal("calibrate", path)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "the run at the initial values ended collapsed" in lines[0]
    report = Path(lines[0].rsplit("report: ", 1)[1].rstrip(")"))
    history = json.loads((report.parent / "history.json").read_text())["history"]
    assert [h["status"] for h in history] == ["collapsed"]
    assert Path(history[0]["run_dir"], "result.json").exists()


def test_constraints_no_positive_values_can_hold_are_the_files_fault(tmp_path, store_root):
    """tau_c fixed at 300 and tau_c - sigma_c >= 400 need sigma_c <= -100: exit 2 before any
    run, naming the key."""
    raw = yaml.safe_load(_twin_study(tmp_path, {"peak_load_kN": 5.0,
                                                "peak_displacement_mm": 0.1},
                                     {"sigma_c": 20.0}).read_text())
    raw.update(fixed={"tau_c": 300.0}, constraints=["tau_c - sigma_c >= 400"])
    path = tmp_path / "twin" / "study.yaml"
    path.write_text(yaml.safe_dump(raw))
    before = sorted(p.name for p in store_root.iterdir())
    proc = pycal("calibrate", path)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"pycal: {path}: constraints: tau_c - sigma_c >= 400 cannot hold together with the "
        "fixed values at any positive microparameters"]
    assert sorted(p.name for p in store_root.iterdir()) == before


@pytest.mark.slow
def test_dask_cluster_gives_the_same_table_as_the_local_pool(tmp_path):
    from dask import distributed

    study = load_study(SMALL)
    points = design(study.initial.as_dict(), {"sigma_c": 5.0}, ["sigma_c"])
    local = table_rows(points, run_points(study, points, Store(tmp_path / "local"), workers=2,
                                          progress=False))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = table_rows(points, run_points(study, points, Store(tmp_path / "dask"),
                                               scheduler=cluster.scheduler_address,
                                               progress=False))
    assert [r["status"] for r in remote] == ["ok"] * len(points)
    for a, b in zip(local, remote, strict=True):
        # separate stores, so both computed every run: deterministic runs agree exactly
        assert a["peak_load_kN"] == b["peak_load_kN"]
        assert a["peak_displacement_mm"] == b["peak_displacement_mm"]


def test_jump_scales_the_strengths_then_raises_tau_c_onto_the_constraint():
    """A jump point (strengths x 0.25, E_c x 0.5), then the projection onto C35's
    `tau_c - sigma_c >= 100`: the nearest point in relative change with sigma_c weighted 100,
    worked out by hand with a Lagrange multiplier."""
    from pycal.jump_runs import jump_point

    study = load_study(C35)
    x = {"E_c": 10.0, "kn_ks": 1.0, "mu": 1.24, "sigma_c": 60.0, "tau_c": 180.0, "beta": 1.0}
    new = jump_point(study, x, math.log(0.25), math.log(0.5))
    sigma, tau = 15.0, 45.0
    deficit = 100.0 - (tau - sigma)
    # minimise (dtau / tau)^2 + 100 (dsigma / sigma)^2 with dtau - dsigma = deficit
    half_lambda = deficit / (tau ** 2 + sigma ** 2 / 100)
    expected = {"E_c": 5.0, "kn_ks": 1.0, "mu": study.fixed.get("mu", 1.24),
                "sigma_c": sigma - sigma ** 2 / 100 * half_lambda,
                "tau_c": tau + tau ** 2 * half_lambda, "beta": 1.0}
    # SLSQP lands within 1e-8 of it (measured 7e-9); 1e-6 relative leaves room for that and is
    # far below a wrong weighting (sigma_c weighted 1, like tau_c, would end at 8.0 MPa)
    for name, value in expected.items():
        assert abs(new[name] - value) <= 1e-6 * abs(value), (name, new[name], value)
    assert new["tau_c"] - new["sigma_c"] >= 100.0 - 1e-6
    # what the constraint does not name stays to the bit: E_c as the jump scaled it, kn_ks and
    # beta as they were (the projection once moved beta to 1.0000000255)
    assert (new["E_c"], new["kn_ks"], new["beta"]) == (5.0, 1.0, 1.0)


def test_the_jump_moves_only_parameters_with_a_step(tmp_path):
    """decks/quick steps E_c and sigma_c only: a jump point (strengths x 2, E_c x 0.5) doubles
    sigma_c and halves E_c, and tau_c, which has no step, keeps its value to the bit; given a
    step, tau_c doubles with sigma_c."""
    from pycal.jump_runs import jump_point

    raw = yaml.safe_load((SMALL.parent.parent / "quick" / "study.yaml").read_text())
    x = {"E_c": 9.0, "kn_ks": 1.0, "mu": 1.0, "sigma_c": 30.0, "tau_c": 45.0, "beta": 1.0}
    new = jump_point(load_study(write_study(tmp_path, raw, "two")), x, math.log(2.0),
                     math.log(0.5))
    assert new == {**x, "E_c": 4.5, "sigma_c": 60.0}
    raw["steps"] = {**raw["steps"], "tau_c": 5.0}
    new = jump_point(load_study(write_study(tmp_path, raw, "three")), x, math.log(2.0),
                     math.log(0.5))
    assert new == pytest.approx({**x, "E_c": 4.5, "sigma_c": 60.0, "tau_c": 90.0}, rel=1e-15)


@pytest.mark.parametrize(("fraction", "packings", "warned"),
                         [(0.75, 4, False), (6 / 8, 8, False), (5 / 8, 8, True),
                          (0.74, 100, True), (1.0, 1, False), (0.0, 1, True)])
def test_an_estimate_valid_on_fewer_than_three_of_four_packings_is_warned_of(fraction, packings,
                                                                            warned):
    # 3 of 4 is the rule's edge: 6/8 passes, 5/8 and 74 of 100 do not
    text = validity_warning(fraction, packings)
    assert (text is not None) is warned
    if warned:
        assert f"only {round(fraction * packings)} of {packings} packing(s)" in text


@pytest.mark.slow
def test_cli_calibrate_with_require_valid_exits_1_on_an_invalid_estimate(tmp_path, store_root):
    """The converged twin above, with calibration.require_valid: its runs are stored, so this
    reads them again. It exits 1 exactly when the verified packing is not a valid test."""
    target = _single_truth(Store(store_root))
    path = _twin_study(tmp_path, target, {"E_c": 2.0, "sigma_c": 20.0}, name="strictly-valid",
                       calibration={"require_valid": True})
    proc = pycal("calibrate", path, "--json", "--workers", "2")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    verified = json.loads((Path(out["verified"]["run_dir"]) / "result.json").read_text())
    assert out["converged"]
    assert proc.returncode == (0 if verified["valid"] else 1), proc.stderr
    if not verified["valid"]:
        assert "require_valid" in proc.stderr


@pytest.mark.slow
def test_local_slopes_measure_the_intervals_round_the_estimate(tmp_path, store):
    """calibration.local_slopes: after the estimate, one more sweep round the estimate itself
    (local_slopes_step times the steps, 0.75 here), and the intervals stand on it: the last fit
    is centred on the verified point, its steps are 0.75 of the sweep's, and the intervals are
    centred on the estimate. Unset, the step is half (a study without the key)."""
    # 2 packings, not the quick study's 4: the claim is where the last sweep is centred and how
    # wide its steps are, which the packings do not change (at 4 it took 76 s in the suite)
    raw = _quick_on_two()
    raw["calibration"] = {**raw.get("calibration", {}), "local_slopes": True, "iterations": 0}
    assert load_study(write_study(tmp_path, raw, "half")).calibration.local_slopes_step == 0.5
    raw["calibration"]["local_slopes_step"] = 0.75
    path = write_study(tmp_path, raw, "local")
    cal = Calibration(load_study(path), store, workers=2, progress=False)
    summary = cal.run().summary
    first_centre, first_steps = cal.fits[0][0], cal.fits[0][1]
    last_centre, last_steps = cal.fits[-1][0], cal.fits[-1][1]
    assert len(cal.fits) == 2
    assert last_centre == summary["estimate"]
    for p in ("E_c", "sigma_c"):
        # the jump rescales E_c and sigma_c steps with their centre: 0.75 of those
        assert last_steps[p] == pytest.approx(first_steps[p] * 0.75, rel=1e-12)
        interval = summary["interval"][p]
        if interval is not None:      # log-space: centred in ratio (its geometric mean)
            assert math.sqrt(interval[0] * interval[1]) == pytest.approx(
                summary["estimate"][p], rel=1e-9)
    assert first_centre != last_centre


def _quick_on_two() -> dict:
    """decks/quick on 2 packings and bare jaws, loaded at 40 transit times at one speed, not
    160 at two: the tests below claim what neither the packings nor the bearings change (how
    a calibration goes on, what it computes from its runs), and a run takes about a third of
    the time. One speed, because at 40 transit times the deck's four-times-faster approach
    left 3 of the 5 sweep points not quasi-static, and the sweep could not be fitted."""
    raw = yaml.safe_load((SMALL.parent.parent / "quick" / "study.yaml").read_text())
    raw["specimen"]["ensemble"] = 2
    loading = {k: v for k, v in raw["loading"].items() if k != "strip"}
    raw["loading"] = {**loading, "platens": "jaws", "transit_times": 40.0, "fast_factor": 1.0}
    return raw


def _predicting_quick(tmp_path, target_MPa: float, folder: str, packings: int = 3):
    """decks/quick on 2 packings with a direct tension prediction of the small rectangle (3
    packings) at 40 transit times, not the deck's 160: what is claimed is the prediction's
    arithmetic, and its 11 runs took 18.9 s of run wall at 160 (about 15,300 steps a run)."""
    raw = _quick_on_two()
    tension = yaml.safe_load((SMALL.parent.parent / "small-tension" / "study.yaml").read_text())
    raw["predict"] = {"tension": {
        "scene": "tension", "specimen": {**tension["specimen"], "ensemble": packings},
        "loading": {**tension["loading"], "transit_times": 40.0},
        "target": {"tensile_strength_MPa": target_MPa, "source": "a made-up value"}}}
    return write_study(tmp_path, raw, folder)


# the tension prediction's packings in the covariance test: 1 of its first 3 breaks near a grip
# (an invalid test), and a lab's mean needs 3 valid ones
PREDICTED_PACKINGS = 4


def _lab_strengths(members: list[dict]) -> list[float]:
    """The direct tension strengths a lab's mean takes, read from the members' result files:
    the valid tests', none when fewer than 3 of them are valid (EN 12390-6's 3 specimens)."""
    results = [json.loads((Path(m["run_dir"]) / "result.json").read_text()) for m in members]
    values = [r["tensile_strength_MPa"] for r in results if r["valid"]]
    return values if len(values) >= 3 else []


@pytest.mark.slow
def test_a_prediction_never_moves_the_estimate_and_carries_its_covariance(tmp_path, store_root):
    """decks/quick with a direct tension prediction: the estimate is the one of the study
    without predict:, a second calibration with another prediction target starts no LAMMPS run
    and ends at the same estimate, and the prediction's figures are recomputed here from its
    runs' result files, the steps and the summary's covariance (t from scipy)."""
    from scipy import stats

    from pycal.ensemble import run_ensembles

    # the study without predict: first (its report folder is the one the others write to)
    alone = json.loads(pycal("calibrate", write_study(tmp_path, _quick_on_two(), "alone"),
                             "--json", "--workers", "2", check=False
                             ).stdout.strip().splitlines()[-1])
    first = json.loads(pycal("calibrate", _predicting_quick(tmp_path, 12.0, "a",
                                                            PREDICTED_PACKINGS), "--json",
                             "--workers", "2", check=False).stdout.strip().splitlines()[-1])
    second = json.loads(pycal("calibrate", _predicting_quick(tmp_path, 99.0, "b",
                                                             PREDICTED_PACKINGS),
                              "--json", "--workers", "2").stdout.strip().splitlines()[-1])
    assert first["estimate"] == alone["estimate"]
    assert second["estimate"] == first["estimate"] and second["runs"] == 0
    assert second["verified"]["members"] == first["verified"]["members"]
    pred = first["predictions"]["tension"]
    row = pred["quantities"]["tensile_strength_MPa"]
    assert pred["seeds"] == list(range(1001, 1001 + PREDICTED_PACKINGS))
    # a lab's mean: the valid tests' (the crack within the middle half between the grips)
    strengths = _lab_strengths(pred["members"])
    assert len(strengths) >= 3
    assert row["mean"] == np.mean(strengths)
    se = np.std(strengths, ddof=1) / math.sqrt(len(strengths))
    assert row["se"] == pytest.approx(se, rel=1e-12)
    # the slopes: the prediction at the estimate +- a step of each free parameter, on its
    # first two packings (seeds 1001 and 1002, the same above and below)
    study = load_study(_predicting_quick(tmp_path, 12.0, "c", PREDICTED_PACKINGS))
    test = study.predictions[0][1]
    free = list(first["slope_steps"])
    g, noise = {}, {}
    for p in free:
        step = min(first["slope_steps"][p], 0.5 * (first["estimate"][p] - 1e-3))
        up, down = run_ensembles(
            [test.with_microparameters(**{**first["estimate"], p: first["estimate"][p] + s})
             for s in (step, -step)], Store(store_root), progress=False, offset=1000, count=2)
        values = [[json.loads((Path(m["run_dir"]) / "result.json").read_text())[
            "tensile_strength_MPa"] for m in r["members"]] for r in (up, down)]
        own = [(a - b) / (2 * step) for a, b in zip(*values, strict=True)]
        g[p] = (np.mean(values[0]) - np.mean(values[1])) / (2 * step)
        noise[p] = (np.std(own, ddof=1) / math.sqrt(2), step)     # the slope's se, 1 dof
    pinned = [p for p in free if first["pinned"][p]]
    cov = np.array([[first["covariance"][p][q] for q in pinned] for p in pinned])
    gp = np.array([g[p] for p in pinned])
    var = float(gp @ cov @ gp)
    assert row["parameter_se"] == pytest.approx(math.sqrt(var), rel=1e-9)
    # the parts, each (variance, dof): the packings' (2 dof), the estimate's per fitted
    # response, an unpinned parameter's change over a step (known), the slopes' noise (1 dof)
    parts = [(se**2, len(strengths) - 1)]
    parts += [((sum(gp[i] * c["gain"][p] for i, p in enumerate(pinned)) * c["se"]) ** 2,
               c["dof"]) for c in first["covariance_parts"]]
    parts += [((g[p] * first["slope_steps"][p]) ** 2, math.inf) for p in free
              if p not in pinned]
    parts += [((n_se * (math.sqrt(first["covariance"][p][p]) if p in pinned else step)) ** 2,
               1) for p, (n_se, step) in noise.items()]
    total = sum(v for v, _ in parts)
    dof = total**2 / sum(v**2 / d for v, d in parts if v > 0 and not math.isinf(d))
    half = stats.t.ppf(0.975, dof) * math.sqrt(total)
    assert row["interval"] == pytest.approx([row["mean"] - half, row["mean"] + half], rel=1e-9)
    assert (row["verdict"] == "not consistent") is bool(abs(row["mean"] - 12.0) > half)
    # report.md's Predictions section shows the prediction's ensemble curves beside it
    report = Path(first["report"])
    assert "## Predictions" in report.read_text()
    assert "](prediction-tension.png)" in report.read_text()
    assert (report.parent / "prediction-tension.png").read_bytes()[:4] == b"\x89PNG"
    assert (second["predictions"]["tension"]["quantities"]["tensile_strength_MPa"][
        "verdict"] == "not consistent") is bool(abs(row["mean"] - 99.0) > half)


@pytest.mark.slow
def test_a_prediction_runs_packings_until_its_mean_is_known_to_the_precision(tmp_path):
    """With calibration.precision_percent, a prediction's ensemble at the estimate grows by 4
    packings at a time (3, 7, 11, 15; max_packings 16) until its quantity's 95 % half-width,
    1.96 se / mean of its valid tests (a lab's mean), recomputed here from the members' result
    files, is within the precision: the small rectangle's direct tension at 12 % (measured: 2
    valid of 3 packings, no mean; 19.9 % on the 4 valid of 7, 15.2 on 6 of 11, 13.0 on 7 of
    15, 11.5 on 8 of 16, so it runs to the cap; every mean of all members, as before the lab's
    mean, stopped at 11)."""
    from pycal.predict import run_predictions

    path = _predicting_quick(tmp_path, 12.0, "precise")
    study = load_study(path, ["calibration.precision_percent=12",
                              "calibration.max_packings=16"])
    summary = {"estimate": study.initial.as_dict(), "slope_steps": {}, "pinned": {},
               "covariance": None}
    pred = run_predictions(study, Store(tmp_path / "runs"), summary, workers=2)["tension"]
    members = pred["members"]

    def half(k: int) -> float:
        """The lab mean's 95 % half-width on the first k packings (none: infinite)."""
        values = _lab_strengths(members[:k])
        return (100 * 1.959964 * np.std(values, ddof=1) / math.sqrt(len(values))
                / np.mean(values) if len(values) >= 2 else math.inf)

    n = len(members)
    assert n in (3, 7, 11, 15, 16) and pred["seeds"] == list(range(1001, 1001 + n))
    assert half(n) <= 12 or n == 16
    assert all(half(k) > 12 for k in (3, 7, 11, 15) if k < n)
    assert pred["quantities"]["tensile_strength_MPa"]["mean"] == pytest.approx(
        np.mean(_lab_strengths(members)), rel=1e-12)


@pytest.mark.slow
def test_calibrate_takes_set_as_the_study_file_would(tmp_path):
    """`pycal calibrate STUDY --set calibration.holdout=4` is the study with that key: the
    same estimate and verified figures as without it (every run read back), a hold-out of 4
    fresh packings where the study's own is its ensemble's 2 (seeds right after the
    verification's), and its own calibration folder."""
    store = tmp_path / "runs"
    path = _tiny_quick(tmp_path, "setter")
    plain = json.loads(pycal("calibrate", path, "--json", "--workers", "2", store=store,
                             check=True).stdout.strip().splitlines()[-1])
    four = json.loads(pycal("calibrate", path, "--set", "calibration.holdout=4", "--json",
                           "--workers", "2", store=store, check=True
                           ).stdout.strip().splitlines()[-1])
    assert four["estimate"] == plain["estimate"] and four["verified"]["members"] == plain[
        "verified"]["members"]
    assert plain["holdout"]["seeds"] == [3, 4] and four["holdout"]["seeds"] == [3, 4, 5, 6]
    assert Path(four["report"]).parent != Path(plain["report"]).parent


@pytest.mark.slow
def test_the_hold_out_decides_nothing(tmp_path):
    """_tiny_quick on an empty store: the held-out packings are first run once the estimate is
    fixed (their runs are the last the calibration made, and no step before the hold-out ran
    on their seeds). Then one held-out run's peak load is halved in the store and the study
    calibrated again from it: no run starts, everything before the hold-out is the same to the
    bit, and the held-out mean is the changed members' mean, recomputed here."""
    store = Store(tmp_path / "runs")
    path = _tiny_quick(tmp_path, "held")
    cal = Calibration(load_study(path), store, workers=2, progress=False)
    first = cal.run().summary
    held = first["holdout"]
    assert cal.lab.history[-1].kind == "holdout"
    for step in cal.lab.history[:-1]:
        assert not set(step.result.get("seeds") or []) & set(held["seeds"]), step.kind
    made = sorted(store.root.glob("*/result.json"), key=lambda f: f.stat().st_mtime)
    held_files = [Path(m["run_dir"]) / "result.json" for m in held["members"]]
    assert set(made[-len(held_files):]) == set(held_files)
    changed = json.loads(held_files[0].read_text())
    changed["peak_load_kN"] *= 0.5
    held_files[0].write_text(json.dumps(changed))
    again = Calibration(load_study(path), store, workers=2, progress=False).run().summary
    assert again["runs"] == 0
    for key in ("estimate", "interval", "covariance", "error_percent", "iterations", "jump",
                "converged", "pinning"):
        assert again[key] == first[key], key
    assert ({k: v for k, v in again["verified"].items() if k != "wall_s"}
            == {k: v for k, v in first["verified"].items() if k != "wall_s"})
    loads = [json.loads(f.read_text())["peak_load_kN"] for f in held_files]
    assert again["holdout"]["peak_load_kN"] == pytest.approx(np.mean(loads), rel=1e-12)
    assert again["holdout"]["peak_load_kN"] < first["holdout"]["peak_load_kN"]


def _tiny_quick(tmp_path, folder: str):
    """_quick_on_two with sigma_c alone free, the cheap design and no iteration: a whole
    calibration (jump, sweep, estimate, verification, hold-out) in about 15 small-disc runs."""
    raw = _quick_on_two()
    raw["steps"] = {"sigma_c": raw["steps"]["sigma_c"]}
    raw["calibration"] = {**raw.get("calibration", {}), "design": "cheap", "iterations": 0}
    return write_study(tmp_path, raw, folder)


def _what_it_found(out: dict) -> str:
    """A calibration's figures, byte for byte: the estimate, its intervals, every member's
    peak (verified and held out), the jump and the history; not where the runs live, how long
    they took or how many this store already held."""
    members = [{k: m.get(k) for k in ("seed", "status", "peak_load_kN", "peak_displacement_mm",
                                      "valid")}
               for part in (out["verified"], out["holdout"]) for m in part["members"]]
    history = json.loads((Path(out["report"]).parent / "history.json").read_text())
    history = history["history"] if isinstance(history, dict) else history
    steps = [{"kind": h["kind"], "x": h["x"], "errors": h["errors"],
              **{k: h["result"].get(k) for k in ("status", "peak_load_kN",
                                                 "peak_displacement_mm")}} for h in history]
    return json.dumps({"estimate": out["estimate"], "interval": out["interval"],
                       "jump": out["jump"], "members": members, "history": steps},
                      sort_keys=True)


@pytest.mark.slow
def test_a_study_gives_the_same_numbers_with_one_worker_two_workers_and_the_session_store(
        tmp_path, store_root):
    """The same study, three ways: a fresh store with one worker, a fresh store with two, and
    this session's store after the other tests of this file (some of its runs stored by them,
    the rest run now beside theirs). Its figures must be the same to the last bit."""
    path = _tiny_quick(tmp_path, "tiny")
    found = []
    for store, workers in ((tmp_path / "one", "1"), (tmp_path / "two", "2"), (store_root, "2")):
        proc = pycal("calibrate", path, "--json", "--workers", workers, store=store)
        assert proc.returncode in (0, 1), proc.stderr
        found.append(_what_it_found(json.loads(proc.stdout.strip().splitlines()[-1])))
    assert found[0] == found[1] == found[2]
