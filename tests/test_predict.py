"""`predict:` and `pycal predict`: what a prediction section may hold, refused before any run
with one line naming the file and the key (exit 2). The predictions themselves run in
tests/test_calibrate.py (beside the calibrations whose runs they share)."""

from __future__ import annotations

import copy
import json

import pytest
import yaml

from pycal.predict import quantity_row
from pycal.study import load_study

from .conftest import ROOT, pycal, write_study

QUICK = yaml.safe_load((ROOT / "decks" / "quick" / "study.yaml").read_text())
TENSION = yaml.safe_load((ROOT / "decks" / "small-tension" / "study.yaml").read_text())
PREDICTION = {"scene": "tension", "specimen": TENSION["specimen"],
              "target": {"tensile_strength_MPa": 12.0, "source": "EN 1992-1-1 3.1.2(8)"}}
JOINT = yaml.safe_load((ROOT / "decks" / "c35-joint" / "study.yaml").read_text())


def _write(tmp_path, raw, folder="study"):
    return write_study(tmp_path, raw, folder)


def test_a_prediction_is_a_test_of_its_own_with_its_target_s_source(tmp_path):
    study = load_study(_write(tmp_path, {**QUICK, "predict": {"tension": PREDICTION}}))
    (name, test, source), = study.predictions
    assert (name, test.scene, source) == ("tension", "tension", "EN 1992-1-1 3.1.2(8)")
    assert test.target.values() == {"tensile_strength_MPa": 12.0}
    assert test.initial == study.initial and test.specimen.width_mm == 20
    assert study.tests == () and study.scene == "brazilian"      # nothing of it is fitted


BAD = {
    "an unknown scene": (lambda p: p.update(scene="shear-box"), "predict.tension.scene"),
    "a target the scene does not read": (
        lambda p: p["target"].update(peak_stress_MPa=30.0),
        "predict.tension.target.peak_stress_MPa"),
    "a target without its source": (lambda p: p["target"].pop("source"),
                                    "predict.tension.target.source"),
    "an unknown key": (lambda p: p.update(steps={"E_c": 1.0}), "predict.tension.steps"),
    "a negative precision": (lambda p: p.update(precision_percent=-5),
                             "predict.tension.precision_percent"),
    "a precision over 100 %": (lambda p: p.update(precision_percent=150),
                               "predict.tension.precision_percent"),
}


def test_a_prediction_s_own_precision_is_its_calibration_s_prediction_precision(tmp_path):
    """predict.NAME.precision_percent sets that prediction's alone; the other keeps the
    calibration's."""
    raw = {**QUICK, "calibration": {**QUICK.get("calibration", {}),
                                    "prediction_precision_percent": 8.0},
           "predict": {"tension": {**PREDICTION, "precision_percent": 12},
                       "other": PREDICTION}}
    study = load_study(_write(tmp_path, raw))
    precision = {n: t.calibration.prediction_precision_percent for n, t, _ in study.predictions}
    assert precision == {"tension": 12.0, "other": 8.0}
    assert study.calibration.prediction_precision_percent == 8.0


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_a_bad_prediction_is_refused_before_any_run(tmp_path, store_root, case):
    prediction = copy.deepcopy(PREDICTION)
    BAD[case][0](prediction)
    path = _write(tmp_path, {**QUICK, "predict": {"tension": prediction}})
    before = sorted(store_root.glob("*/result.json"))
    proc = pycal("calibrate", path)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and str(path) in line and BAD[case][1] in line, line
    assert sorted(store_root.glob("*/result.json")) == before


def test_a_prediction_may_not_share_a_fitted_test_s_name(tmp_path, store_root):
    raw = {**JOINT, "predict": {"splitting": PREDICTION}}
    proc = pycal("calibrate", _write(tmp_path, raw))
    assert proc.returncode == 2
    assert "predict.splitting: shares its name with a fitted test" in proc.stderr, proc.stderr


def test_pycal_predict_refuses_a_folder_that_is_no_calibration_or_not_this_study_s(tmp_path,
                                                                                  store_root):
    path = _write(tmp_path, {**QUICK, "predict": {"tension": PREDICTION}})
    proc = pycal("predict", tmp_path, path)
    assert proc.returncode == 2 and "summary.json" in proc.stderr, proc.stderr
    folder = tmp_path / "calibrations" / "other"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"calibration_key": "0" * 20}))
    proc = pycal("predict", folder, path)
    assert proc.returncode == 2 and "calibration_key" in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1


def _row(slope_kn: float, identified_kn: bool):
    """A prediction of mean 4.0 +- 0.1 on 5 packings, slopes 0.5 per E_c (pinned, variance
    0.04: one fitted response of se 0.2 and gain 1, infinite dof) and `slope_kn` per kn_ks
    (step 0.5 each); the slopes' runs carry no members, so no slope noise is measured."""
    members = [{"status": "ok"}] * 5
    centre = {"q_MPa": 4.0, "q_se_MPa": 0.1, "members": members}
    plus = [{"q_MPa": 4.0 + 0.5 * 0.5}, {"q_MPa": 4.0 + slope_kn * 0.5}]
    minus = [{"q_MPa": 4.0 - 0.5 * 0.5}, {"q_MPa": 4.0 - slope_kn * 0.5}]
    summary = {"pinned": {"E_c": True, "kn_ks": identified_kn},
               "covariance": {"E_c": {"E_c": 0.04, "kn_ks": 0.0},
                              "kn_ks": {"E_c": 0.0, "kn_ks": 0.0}},
               "covariance_parts": [{"response": "y", "gain": {"E_c": 1.0, "kn_ks": 0.0},
                                     "se": 0.2, "dof": float("inf")}]}
    return quantity_row(centre, plus, minus, "q_MPa", {"E_c": 0.5, "kn_ks": 0.5}, summary,
                        3.0, 0.0, float("inf"), 100.0)


def test_a_prediction_carries_an_unpinned_parameter_s_change_over_a_step():
    """The parameter part: slope 0.5 per E_c, variance 0.04: se 0.1; with the packings' 0.1,
    sqrt(0.02), on Welch's dof (0.02^2 / (1e-4^2 / 4) = 16): t 2.1199 (the t table). An
    unpinned kn_ks that moves it by 0.38 x 0.5 = 0.19 over a step adds a known part of 0.19:
    sqrt(0.0561) on 0.0561^2 / (1e-4^2 / 4) = 126 dof, t 1.9790 (between the table's 1.9799
    at 120 and 1.9600 at infinity)."""
    bounded = _row(0.38, identified_kn=True)
    assert bounded["unpinned"] == []
    half = bounded["interval"][1] - 4.0
    assert bounded["parameter_se"] == pytest.approx(0.1, rel=1e-12)
    assert half == pytest.approx(2.1199 * 0.02 ** 0.5, rel=1e-4)
    assert bounded["verdict"] == "not consistent"
    assert bounded["error_percent"] == pytest.approx(100 / 3)
    unpinned = _row(0.38, identified_kn=False)
    assert unpinned["unpinned"] == ["kn_ks"] and unpinned["parts_se"]["unpinned"] == (
        pytest.approx(0.19, rel=1e-12))
    assert unpinned["interval"][1] - 4.0 == pytest.approx(1.9790 * 0.0561 ** 0.5, rel=1e-4)


def test_a_prediction_wider_than_its_precision_is_not_known():
    """The same prediction (half-width 2.1199 sqrt(0.02) = 0.2998), its target 3.0 moved to
    3.9 (0.1 away, inside it): consistent when 0.2998 is within the widest (10 % of 3.9 is
    0.39), not known when it is not (5 %: 0.195)."""
    for widest, word in ((10.0, "consistent"), (5.0, "not known")):
        members = [{"status": "ok"}] * 5
        row = quantity_row({"q_MPa": 4.0, "q_se_MPa": 0.1, "members": members},
                           [{"q_MPa": 4.25}, {"q_MPa": 4.19}], [{"q_MPa": 3.75}, {"q_MPa": 3.81}],
                           "q_MPa", {"E_c": 0.5, "kn_ks": 0.5},
                           {"pinned": {"E_c": True, "kn_ks": True},
                            "covariance": {"E_c": {"E_c": 0.04, "kn_ks": 0.0},
                                           "kn_ks": {"E_c": 0.0, "kn_ks": 0.0}},
                            "covariance_parts": [{"response": "y",
                                                  "gain": {"E_c": 1.0, "kn_ks": 0.0},
                                                  "se": 0.2, "dof": float("inf")}]},
                           3.9, 0.0, float("inf"), widest)
        assert row["verdict"] == word, widest


def _fake_run(folder, header, rows, result):
    """A run folder as a finished run leaves it: curve.csv and result.json (constructed)."""
    folder.mkdir(parents=True)
    (folder / "curve.csv").write_text(",".join(header) + "\n" + "\n".join(
        ",".join(map(str, r)) for r in rows) + "\n")
    (folder / "result.json").write_text(json.dumps(result))
    return str(folder)


def test_a_prediction_s_curves_are_in_its_strength_s_units_against_its_scene_s_reading(tmp_path):
    from pycal.report import plot_prediction, prediction_members

    # a beam of span 150 mm, depth 50, thickness 50: f = 3 F l / (2 t d^2) = 0.0018 F (F in N),
    # so 2.5 kN is 4.5 MPa; its reading is the mid-span deflection, not the roller's travel
    header = ["displacement_mm", "load_kN", "top_kN", "bottom_kN", "kinetic_J", "deflection_mm"]
    rows = [[0, 0, 0, 0, 0, 0], [0.02, 2.5, 0, 0, 0, 0.01], [0.03, 1.0, 0, 0, 0, 0.012]]
    strength_MPa = 3 * 2500 * 150 / (2 * 50 * 50**2)
    run = _fake_run(tmp_path / "r1", header, rows,
                    {"peak_load_kN": 2.5, "flexural_strength_MPa": strength_MPa})
    prediction = {"scene": "bending", "members": [
        {"status": "ok", "run_dir": run}, {"status": "failed", "run_dir": None}],
        "quantities": {"flexural_strength_MPa": {"target": 4.84, "interval": [4.0, 5.0]}}}
    (curve, value), = prediction_members(prediction, "flexural_strength_MPa")
    assert value == pytest.approx(4.5, rel=1e-12)
    assert curve[:, 0].tolist() == [0, 0.01, 0.012]               # the deflection column
    assert curve[:, 1] == pytest.approx([0, 4.5, 1.8], rel=1e-12)  # 0.0018 per newton
    assert plot_prediction("flexure", prediction, tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # no curve, no picture (and no file)
    prediction["members"] = prediction["members"][1:]
    assert not plot_prediction("flexure", prediction, tmp_path / "q.png")
    assert not (tmp_path / "q.png").exists()


def test_a_prediction_grows_to_its_own_precision_or_the_calibration_s():
    """The stop rule on a constructed ensemble: 5 packings of mean 4.0 and se 0.1, a 95 %
    half-width of 1.959964 x 0.1 / 4 = 4.90 %. It needs another batch at a precision of 4.8 %
    and none at 5.0 %, set as calibration.prediction_precision_percent or, that unset, as
    precision_percent; neither set, or max_packings already in, it runs no more."""
    from dataclasses import replace

    from pycal.declarations import Target
    from pycal.predict import _imprecise
    from pycal.study import load_study

    from .conftest import ROOT

    study = replace(load_study(ROOT / "decks" / "small-tension" / "study.yaml"),
                    target=Target(quantities=(("tensile_strength_MPa", 3.12, 0.0),)))
    centre = {"status": "ok", "seeds": [1, 2, 3, 4, 5], "tensile_strength_MPa": 4.0,
              "tensile_strength_se_MPa": 0.1}

    def grows(**cal) -> bool:
        s = replace(study, calibration=replace(study.calibration, **cal))
        return _imprecise(s, centre)

    assert grows(prediction_precision_percent=4.8)
    assert not grows(prediction_precision_percent=5.0)
    assert grows(precision_percent=4.8) and not grows(precision_percent=5.0)
    # its own precision wins over the calibration's
    assert not grows(precision_percent=4.8, prediction_precision_percent=5.0)
    assert not grows()
    assert not grows(prediction_precision_percent=4.8, max_packings=5)
