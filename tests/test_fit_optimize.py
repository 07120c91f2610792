"""The paper's own numbers through fit and optimize (pure functions: no LAMMPS)."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pycal.fit import fit_table
from pycal.optimize import LinearModel, q95, solve, uncertainty, welch_dof
from pycal.study import PARAMETERS, StudyError, parse_constraint
from pycal.sweep import design

from .conftest import pycal

# The paper's printed numbers, kept inside the project (tests/data/paper.yaml cites the paper).
PAPER = yaml.safe_load((Path(__file__).resolve().parent / "data" / "paper.yaml").read_text())
# Table 2 (PFC2D 3.1: no moment factor, beta 1; no strength scatter)
X0 = {**PAPER["initial"], "beta": 1.0, "strength_scatter": 0.0}
A = PAPER["regression"]["F_max"]["coef"]                  # Table 3 / eq. 8
B = PAPER["regression"]["d_max"]["coef"]                  # Table 3 / eq. 9
A0 = PAPER["regression"]["F_max"]["intercept"]            # 3.41
B0 = PAPER["regression"]["d_max"]["intercept"]            # 0.657
TARGET = {"peak_load_kN": PAPER["derived_targets"]["F_max"],
          "peak_displacement_mm": PAPER["derived_targets"]["d_max"]}
# The paper prints no steps; dtau_c = 50 is suggested by its text. With tau_c - sigma_c >= 100
# active, eq. 9 needs kn_ks near 1.7 to reach 0.634 mm (the paper's own estimate breaks the
# constraint), so kn_ks gets a step of 0.5 here.
STEPS = {"E_c": 2.0, "kn_ks": 0.5, "mu": 0.1, "sigma_c": 20.0, "tau_c": 50.0}
PAPER_FREE = list(STEPS)                    # the paper's five microparameters


def paper_rows():
    rows = []
    for x in design(X0, STEPS, PAPER_FREE):
        rows.append({**x, "peak_load_kN": A0 + sum(A[p] * x[p] for p in A),
                     "peak_displacement_mm": B0 + sum(B[p] * x[p] for p in B)})
    return rows


def test_paper_equations_give_the_derived_targets():
    # eqs. 8-9 evaluated by hand at Table 4 (mu = 1.24, the text's value) give the stand-in
    # targets 27.29 kN and 0.634 mm, and at Table 2 28.60 kN and 0.472 mm (paper-digest):
    # printed to 2-3 decimals, so compared to half a unit of the last printed digit
    est = PAPER["estimate"]
    load = A0 + sum(A[p] * est[p] for p in A)
    disp = B0 + sum(B[p] * est[p] for p in B)
    assert load == pytest.approx(27.29, abs=0.005) and disp == pytest.approx(0.634, abs=0.0005)
    assert A0 + sum(A[p] * X0[p] for p in A) == pytest.approx(28.60, abs=0.005)
    assert B0 + sum(B[p] * X0[p] for p in B) == pytest.approx(0.472, abs=0.0005)
    assert TARGET == {"peak_load_kN": 27.29, "peak_displacement_mm": 0.634}


def test_intercept_follows_the_papers_rule_when_a_slope_is_cut():
    """a0 = F(X0) - sum a_i X0_i: with tau_c's slope cut by the R^2 rule, its effect stays in
    the constant, a0 = 3.41 + 0.0164 * 300 = 8.33 (by hand), not the regression's 3.41."""
    rows = paper_rows()
    # symmetric noise on the tau_c line only: its R^2 falls below 0.7, the centre is unchanged
    noise = {-2: 4.0, -1: -4.0, 1: -4.0, 2: 4.0}
    for r in rows:
        if all(r[q] == X0[q] for q in PARAMETERS if q != "tau_c") and r["tau_c"] != X0["tau_c"]:
            r["peak_load_kN"] += noise[round((r["tau_c"] - X0["tau_c"]) / STEPS["tau_c"])]
    fit = fit_table(rows, X0, PAPER_FREE, 0.7)
    assert fit.coefficients["peak_load_kN"]["tau_c"] == 0.0
    assert fit.intercepts["peak_load_kN"] == pytest.approx(A0 + A["tau_c"] * X0["tau_c"],
                                                           abs=1e-9)


def test_fit_recovers_table_3_and_the_constants():
    fit = fit_table(paper_rows(), X0, PAPER_FREE, 0.7)
    for p in PAPER_FREE:
        # exact data: the least-squares slope is exact to round-off
        assert fit.coefficients["peak_load_kN"][p] == pytest.approx(A[p], abs=1e-9)
        assert fit.coefficients["peak_displacement_mm"][p] == pytest.approx(B[p], abs=1e-9)
    assert fit.intercepts["peak_load_kN"] == pytest.approx(A0, abs=1e-9)
    assert fit.intercepts["peak_displacement_mm"] == pytest.approx(B0, abs=1e-9)
    # a flat response (kn_ks on the load) has R^2 = 0, not a crash
    assert fit.r2["peak_load_kN"]["kn_ks"] == 0.0


def test_r2_rule_zeroes_a_noisy_slope():
    rows = paper_rows()
    noise = [0.0, 3.0, -3.0, 3.0, -3.0]           # large alternating noise on one parameter
    sel = [r for r in rows if all(r[q] == X0[q] for q in PARAMETERS if q != "tau_c")]
    for r, n in zip(sorted(sel, key=lambda r: r["tau_c"]), noise, strict=True):
        r["peak_load_kN"] += n
    fit = fit_table(rows, X0, PAPER_FREE, 0.7)
    assert fit.r2["peak_load_kN"]["tau_c"] < 0.7
    assert fit.coefficients["peak_load_kN"]["tau_c"] == 0.0


def test_optimize_reproduces_the_targets_within_bounds_and_constraint():
    model = LinearModel({"peak_load_kN": A0, "peak_displacement_mm": B0},
                        {"peak_load_kN": A, "peak_displacement_mm": B})
    constraint = parse_constraint("tau_c - sigma_c >= 100")
    for objective in ("relative", "paper"):
        est = solve(model, X0, STEPS, ["E_c", "kn_ks", "sigma_c", "tau_c"], {"mu": 1.24},
                    (constraint,), TARGET, objective)
        assert est.x["mu"] == 1.24
        assert est.x["tau_c"] - est.x["sigma_c"] >= 100 - 1e-6
        for p in ("E_c", "kn_ks", "sigma_c", "tau_c"):
            assert X0[p] - 2 * STEPS[p] - 1e-9 <= est.x[p] <= X0[p] + 2 * STEPS[p] + 1e-9
        # SLSQP on a linear model: the targets are met to 1e-6 relative
        for r in TARGET:
            assert est.predicted[r] == pytest.approx(TARGET[r], rel=1e-6)
        assert not est.unique and est.reachable


def test_nearest_rule_picks_the_minimum_norm_solution():
    """With no active bound or constraint, the minimiser nearest X0 in step units is the
    minimum-norm solution of the scaled linear system: the pseudo-inverse's."""
    import numpy as np

    free = ["E_c", "kn_ks", "sigma_c", "tau_c"]
    wide = {p: 4 * v for p, v in STEPS.items()}          # keep the bounds inactive
    model = LinearModel({"peak_load_kN": A0, "peak_displacement_mm": B0},
                        {"peak_load_kN": A, "peak_displacement_mm": B})
    est = solve(model, X0, wide, free, {"mu": 1.24}, (), TARGET)
    base = {**X0, "mu": 1.24}
    w = np.array([1 / TARGET[r] for r in TARGET])
    m = w[:, None] * np.array([[A[p] * wide[p] for p in free], [B[p] * wide[p] for p in free]])
    pred = model.predict(base)
    v = w * np.array([pred[r] - TARGET[r] for r in TARGET])
    z = -np.linalg.pinv(m) @ v
    assert np.all(np.abs(z) < 2)                           # inside the bounds indeed
    for p, zp in zip(free, z, strict=True):
        # SLSQP's tolerance on the second stage: 1e-6 of a step
        assert est.x[p] == pytest.approx(X0[p] + wide[p] * zp, abs=1e-6 * wide[p])


def test_a_free_parameter_no_response_sees_stays_exactly_at_the_anchor():
    """kn_ks free, but its slopes cut to 0 (the R^2 rule) and no constraint names it: every
    minimiser has it anywhere in its bounds, and the nearest the anchor is the anchor, to the
    bit (the optimiser's round-off once left the demo's kn_ks at 0.99999989)."""
    no_kn = {r: {**c, "kn_ks": 0.0} for r, c in (("peak_load_kN", A),
                                                  ("peak_displacement_mm", B))}
    model = LinearModel({"peak_load_kN": A0, "peak_displacement_mm": B0}, no_kn)
    anchor = {**X0, "kn_ks": X0["kn_ks"] + 0.3 * STEPS["kn_ks"]}
    est = solve(model, X0, STEPS, ["E_c", "kn_ks", "sigma_c", "tau_c"], {"mu": 1.24},
                (parse_constraint("tau_c - sigma_c >= 100"),), TARGET, anchor=anchor)
    assert est.x["kn_ks"] == anchor["kn_ks"]
    assert est.x["mu"] == 1.24 and est.x["beta"] == X0.get("beta", 1.0)


def test_infeasible_constraints_are_an_error():
    model = LinearModel({"peak_load_kN": A0, "peak_displacement_mm": B0},
                        {"peak_load_kN": A, "peak_displacement_mm": B})
    with pytest.raises(StudyError, match="infeasible"):
        solve(model, X0, STEPS, ["E_c", "kn_ks", "sigma_c", "tau_c"], {"mu": 1.24},
              (parse_constraint("tau_c - sigma_c >= 500"),), TARGET)


def _write_paper_study(tmp_path, constraint="tau_c - sigma_c >= 100", load=27.29):
    results = tmp_path / "paper.csv"
    with open(results, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[*PARAMETERS, "peak_load_kN", "peak_displacement_mm"])
        w.writeheader()
        w.writerows(paper_rows())
    study = tmp_path / "study.yaml"
    study.write_text(yaml.safe_dump({
        "name": "paper", "initial": X0, "steps": STEPS, "fixed": {"mu": 1.24},
        "constraints": [constraint],
        "target": {"peak_load_kN": load, "peak_displacement_mm": 0.634}}))
    return study, results


def test_cli_fit_and_optimize_without_lammps(tmp_path, store_root):
    study, results = _write_paper_study(tmp_path)
    proc = pycal("fit", study, "--results", results, "--json")
    assert proc.returncode == 0, proc.stderr
    fit = json.loads(proc.stdout.strip().splitlines()[-1])
    assert fit["coefficients"]["peak_load_kN"]["E_c"] == pytest.approx(-0.778, abs=1e-9)
    assert fit["intercepts"]["peak_displacement_mm"] == pytest.approx(0.657, abs=1e-9)
    # the JSON line `pycal fit --json` prints is a fit `pycal optimize --fit` takes
    (tmp_path / "printed.json").write_text(proc.stdout.strip().splitlines()[-1])
    printed = pycal("optimize", study, "--fit", tmp_path / "printed.json", "--json")
    assert printed.returncode == 0, printed.stderr
    proc = pycal("optimize", study, "--fit", tmp_path / "fit" / "fit.json", "--json")
    assert proc.returncode == 0, proc.stderr
    assert printed.stdout.splitlines()[-1].split('"outputs"')[0] == \
        proc.stdout.splitlines()[-1].split('"outputs"')[0]
    est = json.loads(proc.stdout.strip().splitlines()[-1])
    assert est["unique"] is False
    assert est["predicted"]["peak_load_kN"] == pytest.approx(27.29, rel=1e-6)
    assert set(est["estimate"]) == set(PARAMETERS)
    # the printed line itself, and `-` with the line on stdin, give the same estimate; their
    # outputs go to the store, not beside a file that is not there
    fit_line = (tmp_path / "printed.json").read_text()
    proc_line = proc.stdout.splitlines()[-1].split('"outputs"')[0]
    as_text = pycal("optimize", study, "--fit", fit_line, "--json")
    assert as_text.returncode == 0, as_text.stderr
    from_stdin = subprocess.run([sys.executable, "-m", "pycal.cli", "optimize", str(study),
                                 "--fit", "-", "--json"], input=fit_line, capture_output=True,
                                text=True, env=os.environ.copy(), timeout=120)
    assert from_stdin.returncode == 0, from_stdin.stderr
    for out in (as_text, from_stdin):
        line = out.stdout.splitlines()[-1]
        assert line.split('"outputs"')[0] == proc_line
        assert "/estimates/" in json.loads(line)["outputs"]


@pytest.mark.parametrize(("design", "kept"), [("cheap", False), ("paper", True)])
def test_cli_fit_cuts_slopes_by_the_rule_of_the_study_s_design(tmp_path, design, kept):
    """A cheap sweep (X0 +- one step) of ensemble means: the load rises with E_c on a perfect
    line (R^2 1) by 0.05 kN/GPa, against means known to +-0.5 kN. Its slope's se from those
    errors is sqrt(1 / sum w (x - xm)^2) = sqrt(0.25 / 8) = 0.177, t = 0.28: the cheap design's
    rule (|t| >= 2, as calibrate applies it) cuts it, the paper's R^2 rule keeps it."""
    base = {p: 1.0 for p in PARAMETERS} | {"E_c": 9.0, "sigma_c": 30.0, "tau_c": 45.0,
                                           "strength_scatter": 0.0}
    rows = [{**base, "E_c": e, "peak_load_kN": 10.0 + 0.05 * (e - 9.0),
             "peak_displacement_mm": 0.2 - 0.01 * (e - 9.0)} for e in (7.0, 9.0, 11.0)]
    rows += [{**base, "sigma_c": s, "peak_load_kN": 10.0 + 0.4 * (s - 30.0),
              "peak_displacement_mm": 0.2 + 0.004 * (s - 30.0)} for s in (25.0, 35.0)]
    results = tmp_path / "sweep.csv"
    with open(results, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[*PARAMETERS, "peak_load_kN", "peak_load_se_kN",
                                           "peak_displacement_mm", "peak_displacement_se_mm"])
        w.writeheader()
        w.writerows({**r, "peak_load_se_kN": 0.5, "peak_displacement_se_mm": 0.001}
                    for r in rows)
    study = tmp_path / "study.yaml"
    study.write_text(yaml.safe_dump({
        "name": "rule", "initial": {k: base[k] for k in ("E_c", "kn_ks", "mu", "sigma_c",
                                                         "tau_c")},
        "steps": {"E_c": 2.0, "sigma_c": 5.0}, "calibration": {"design": design},
        "target": {"peak_load_kN": 10.0, "peak_displacement_mm": 0.2}}))
    proc = pycal("fit", study, "--results", results, "--json")
    assert proc.returncode == 0, proc.stderr
    fit = json.loads(proc.stdout.strip().splitlines()[-1])["coefficients"]
    assert fit["peak_load_kN"]["E_c"] == (pytest.approx(0.05, rel=1e-9) if kept else 0.0)
    # the others are past both rules (|t| 5.7 for the load on sigma_c, 28 for the
    # displacements) and stay
    assert fit["peak_load_kN"]["sigma_c"] == pytest.approx(0.4, rel=1e-9)
    assert fit["peak_displacement_mm"]["E_c"] == pytest.approx(-0.01, rel=1e-9)


@pytest.mark.parametrize("constraint, load, fault", [
    ("tau_c - sigma_c >= 500", 27.29, "infeasible"),
    ("tau_c - sigma_c >= 100", 90.0, "out of reach"),
    ("tau_c * sigma_c >= 100", 27.29, "not linear"),
    ("tau_c - sigam_c >= 100", 27.29, "unknown parameter"),
])
def test_cli_optimize_bad_input_exits_2(tmp_path, constraint, load, fault):
    study, results = _write_paper_study(tmp_path, constraint, load)
    proc = pycal("fit", study, "--results", results) if "sigam" not in constraint else None
    if proc is not None and proc.returncode != 0:
        assert proc.returncode == 2 and fault in proc.stderr
        return
    if proc is not None:
        proc = pycal("optimize", study, "--fit", tmp_path / "fit" / "fit.json")
    else:
        proc = pycal("optimize", study, "--fit", tmp_path / "missing.json")
    assert proc.returncode == 2
    assert fault in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_results_with_a_seed_column_fit_the_ensemble_means(tmp_path):
    """Four packings' rows per state point: the fit takes their mean and its standard error
    (computed here by hand) and weights the lines by it."""
    import numpy as np

    from pycal.fit import read_results_csv

    rng = np.random.default_rng(3)
    rows = []
    for x in paper_rows():
        for seed in range(1, 5):
            rows.append({**x, "seed": seed,
                         "peak_load_kN": x["peak_load_kN"] + rng.normal(0, 1.0),
                         "peak_displacement_mm": x["peak_displacement_mm"] + rng.normal(0, 0.01)})
    path = tmp_path / "members.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    means = read_results_csv(path)
    assert len(means) == len(paper_rows())
    centre = next(m for m in means if all(m[p] == X0[p] for p in PARAMETERS))
    loads = [r["peak_load_kN"] for r in rows if all(r[p] == X0[p] for p in PARAMETERS)]
    assert centre["peak_load_kN"] == pytest.approx(np.mean(loads), rel=1e-12)
    assert centre["peak_load_se_kN"] == pytest.approx(np.std(loads, ddof=1) / 2, rel=1e-12)
    fit = fit_table(means, X0, PAPER_FREE, 0.7)
    # the sigma_c slope is 0.105 kN/MPa with unit noise on 4 packings over +- 40 MPa: its
    # standard error is about 0.5 / sqrt(sum (x - xm)^2) = 0.5 / 63 = 0.008
    assert fit.slopes["peak_load_kN"]["sigma_c"] == pytest.approx(0.105, abs=3 * 0.008)
    assert 0.004 < fit.slope_se["peak_load_kN"]["sigma_c"] < 0.016


def test_curve_match_gives_the_table_5_figures():
    """A simulated curve 10 % above a linear lab curve: the load error is 10 % at every
    displacement, and R^2 = 1 - sum (0.1 y)^2 / sum (y - mean)^2, by hand for y = 10 d."""
    import numpy as np

    from pycal.report import curve_comparison

    d = np.linspace(0.0, 0.6, 61)
    lab = tuple(zip(d, 10 * d, strict=True))
    sim = np.c_[d, 11 * d, 11 * d, 11 * d, 0 * d]
    out = curve_comparison(sim, lab, (0.1, 0.3, 0.6))
    y = 10 * d
    r2 = 1 - np.sum((0.1 * y) ** 2) / np.sum((y - y.mean()) ** 2)
    assert out["curve_r2"] == pytest.approx(r2, rel=1e-12)
    assert out["relative_error_percent"] == pytest.approx(
        {"0.1": 10.0, "0.3": 10.0, "0.6": 10.0}, rel=1e-9)


# ---- small-sample intervals: Student's t and Welch's degrees of freedom ------------------

def test_the_95_percent_quantile_is_student_s_t_for_a_measured_se():
    # printed t-table values (two-sided 95 %): 3 and 7 degrees of freedom, and the normal's
    assert q95(3) == pytest.approx(3.182446, abs=1e-6)
    assert q95(7) == pytest.approx(2.364624, abs=1e-6)
    assert q95(math.inf) == pytest.approx(1.959964, abs=1e-6)


def test_welch_counts_the_doubt_of_each_measured_part():
    # (1 + 1)^2 / (1 / 3 + 1 / 7) = 8.4; a known part adds its variance but no doubt:
    # (1 + 1)^2 / (1 / 3) = 12; nothing measured: infinite
    assert welch_dof([(1.0, 3), (1.0, 7)]) == pytest.approx(8.4, rel=1e-12)
    assert welch_dof([(1.0, 3), (1.0, math.inf)]) == pytest.approx(12.0, rel=1e-12)
    assert welch_dof([(1.0, math.inf), (0.0, 3)]) == math.inf


def test_an_interval_is_t_wide_on_the_welch_degrees_of_freedom_of_its_responses():
    """One parameter pinned by two responses of slope 1 (targets 1, steps 1): the least-squares
    estimate is their mean, var 0.25 + 0.25 and se 0.7071. One response's se was measured on 4
    packings (3 dof), the other's is known: Welch gives 0.5^2 / (0.25^2 / 3) = 12 dof, t 2.178813
    (t table), half-width 1.540658; without degrees of freedom it is 1.959964 x 0.7071."""
    model = LinearModel({"a": 0.0, "b": 0.0}, {"a": {"sigma_c": 1.0}, "b": {"sigma_c": 1.0}})
    args = (model, {"sigma_c": 5.0}, ["sigma_c"], {"sigma_c": 1.0}, {"a": 1.0, "b": 1.0},
            {"a": 1.0, "b": 1.0})
    # in log space (see the next test): 5 exp(+- h / 5)
    lo, hi = uncertainty(*args, response_dof={"a": 3, "b": math.inf})["interval"]["sigma_c"]
    assert math.log(hi / lo) / 2 * 5.0 == pytest.approx(2.178813 * math.sqrt(0.5), abs=1e-6)
    lo, hi = uncertainty(*args)["interval"]["sigma_c"]
    assert math.log(hi / lo) / 2 * 5.0 == pytest.approx(1.959964 * math.sqrt(0.5), abs=1e-6)


@pytest.mark.parametrize(("se", "identified"), [(1.27, True), (1.29, False)])
def test_a_positive_parameter_s_interval_is_log_wide_and_one_reaching_zero_is_not_identified(
        se, identified):
    """One response of slope 1 pins sigma_c at 2.5 (target 1, step 1) with a known se: the
    linear half-width is h = 1.959964 se, so se 1.27 gives h = 2.4892, just short of 2.5, and
    the interval is 2.5 exp(+- h / 2.5) = [0.9236, 6.767] (worked out by hand); se 1.29 gives
    h = 2.5284, past 2.5: the linear interval would reach zero, so sigma_c is not identified
    and the reason names the figures. mu (physical from 0) keeps the linear interval, cut
    at 0."""
    model = LinearModel({"a": 0.0}, {"a": {"sigma_c": 1.0}})
    out = uncertainty(model, {"sigma_c": 2.5}, ["sigma_c"], {"sigma_c": 1.0}, {"a": 1.0},
                      {"a": se})
    assert out["identified"]["sigma_c"] is identified
    if identified:
        h = 1.959964 * se
        assert out["interval"]["sigma_c"] == pytest.approx(
            [2.5 * math.exp(-h / 2.5), 2.5 * math.exp(h / 2.5)], rel=1e-6)
        assert out["interval"]["sigma_c"] == pytest.approx([0.9236, 6.767], abs=1e-3)
        assert out["unbounded"] == {}
    else:
        assert out["interval"]["sigma_c"] is None
        assert "sigma_c: its 95 % interval would reach zero (2.5 +- 2.528)" in out[
            "unbounded"]["sigma_c"]
    friction = uncertainty(LinearModel({"a": 0.0}, {"a": {"mu": 1.0}}), {"mu": 0.5}, ["mu"],
                           {"mu": 1.0}, {"a": 1.0}, {"a": 0.5})
    assert friction["interval"]["mu"] == pytest.approx([0.0, 0.5 + 1.959964 * 0.5], abs=1e-6)


def test_a_sweep_row_without_a_mean_of_a_fitted_quantity_is_left_out_of_the_fit():
    """Constructed rows: ok and quasi-static, one without a modulus mean (every gauge cracked),
    one not quasi-static, one failed: only the first is usable for a fit of the modulus; for
    the load alone, the row without a modulus is usable too."""
    from pycal.sweep import usable_rows

    rows = [{"status": "ok", "quasi_static": True, "load": 1.0, "modulus": 30.0},
            {"status": "ok", "quasi_static": True, "load": 1.1, "modulus": None},
            {"status": "ok", "quasi_static": False, "load": 1.2, "modulus": 31.0},
            {"status": "failed", "load": None, "modulus": None}]
    assert usable_rows(rows, ("load", "modulus")) == rows[:1]
    assert usable_rows(rows, ("load",)) == rows[:2]
    assert usable_rows(rows) == rows[:2]
