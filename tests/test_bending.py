"""The bending scene: an EN 12390-5 beam of bonded discs on two rigid rollers, loaded at
mid-span by a third (centre-point) or at the span's thirds by two (two-point), run with the
real LAMMPS.

Every figure is checked against one derived apart from the code that reports it: the curve,
the crack map and the packing recomputed by hand, beam theory with shear for a lattice beam,
or a constructed input whose verdict is known.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pycal import bending, mapping
from pycal.lammps_env import lmp_executable
from pycal.run import run_study
from pycal.specimen import load_packing
from pycal.study import Microparameters, load_study

from .conftest import ROOT, SMALL_RECTANGLE, pycal, refusal

SMALL_BENDING = ROOT / "decks" / "small-bending" / "study.yaml"
MICRO = Microparameters(E_c=9.0, kn_ks=1.0, mu=0.5, sigma_c=30.0, tau_c=45.0)


@pytest.fixture(scope="module")
def study():
    return load_study(SMALL_BENDING)


@pytest.fixture(scope="module")
def result(study, store):
    return run_study(study, store)


def _columns(run_dir: str, name: str) -> np.ndarray:
    return np.loadtxt(f"{run_dir}/{name}", delimiter=",", skiprows=1, ndmin=2)


def test_a_beam_is_en_12390_5_s_4_d_by_d(study):
    # depth 20 mm: a beam 80 mm long, 20 deep (its span, 3 d, is the deck's)
    assert (study.specimen.width_mm, study.specimen.height_mm) == (80.0, 20.0)
    assert study.loading.transit_times == 80.0


def test_a_bending_run_reports_what_its_curve_cracks_and_packing_say(study, result, store):
    assert result["status"] == "ok", result["reason"]
    assert result["scene"] == "bending"
    curve = _columns(result["run_dir"], "curve.csv")
    packing = load_packing(study.specimen, store.root)
    edges = np.r_[packing.x_m + packing.r_m[:, None], packing.x_m - packing.r_m[:, None]]
    depth_m = np.ptp(edges[:, 1])
    span_m = 3 * depth_m
    t_m = study.specimen.thickness_mm * 1e-3
    peak = int(np.argmax(curve[:, 1]))
    # f_cf = 3 F l / (2 t d^2) at the largest load (curve.csv keeps 8 digits: 1e-7)
    assert result["flexural_strength_MPa"] == pytest.approx(
        3 * curve[peak, 1] * 1e3 * span_m / (2 * t_m * depth_m**2) / 1e6, rel=1e-7)
    assert result["deflection_at_peak_mm"] == pytest.approx(curve[peak, 5], rel=1e-7)
    # the beam's own deflection is less than the roller's travel, which adds the indentation
    # of the roller and the supports
    assert 0 < result["deflection_at_peak_mm"] < result["peak_displacement_mm"]
    # the mid-span stiffness: a line through the rising curve between 10 and 50 % of the peak
    # (a fit through curve.csv's 8-digit samples: measured 9e-9 off the reader's, hence 1e-7)
    rising = curve[: peak + 1]
    sel = (rising[:, 1] >= 0.1 * curve[peak, 1]) & (rising[:, 1] <= 0.5 * curve[peak, 1])
    assert result["midspan_stiffness_kN_per_mm"] == pytest.approx(
        np.polyfit(rising[sel, 5], rising[sel, 1], 1)[0], rel=1e-7)
    # the crack start: the median of the first five bonds to break
    cracks = _columns(result["run_dir"], "cracks.csv")
    first = cracks[np.argsort(cracks[:, 2], kind="stable")[:5]]
    assert result["crack_start_x_mm"] == pytest.approx(float(np.median(first[:, 0])))
    assert result["crack_start_y_mm"] == pytest.approx(float(np.median(first[:, 1])))
    assert result["broken_tensile"] + result["broken_shear"] == len(cracks)
    # the roller's load and the supports' sum agree before the peak (quasi-static)
    assert abs(curve[peak, 2] - curve[peak, 3]) < 0.05 * curve[peak, 1]


def test_the_roller_moves_at_the_speed_of_the_scene_s_own_expected_deflection(study, result):
    """The roller reaches the expected travel, 0.22 sigma_c / E_c l^2 / d (l = 3 d), in 80 wave
    transit times over the span l / sqrt(E_c / rho): the speed is 0.22 sigma_c / E_c 3
    sqrt(E_c / rho) / 80, whatever the beam's size."""
    m = study.initial
    wave_m_s = math.sqrt(m.E_c * 1e9 / study.specimen.density_kg_m3)
    assert result["platen_speed_m_s"] == pytest.approx(
        0.22 * m.sigma_c / (m.E_c * 1e3) * 3 * wave_m_s / 80, rel=1e-9)


@pytest.mark.slow
def test_the_checked_in_bending_deck_runs_with_plain_lammps_to_the_same_curve(result, tmp_path):
    folder = tmp_path / "deck"
    folder.mkdir()
    for name in ("in.bending", "specimen.data", "bonds.lmp"):
        (folder / name).write_bytes((SMALL_BENDING.parent / name).read_bytes())
    proc = subprocess.run([lmp_executable(), "-in", "in.bending", "-screen", "none"],
                          cwd=folder, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    plain = np.loadtxt(folder / "curve.txt", comments="#", ndmin=2)
    ours = _columns(result["run_dir"], "curve.csv")
    assert plain.shape == ours.shape
    assert np.allclose(plain, ours, rtol=1e-7, atol=1e-12)


def test_beam_theory_with_shear_is_the_textbook_s():
    # E 1 GPa, nu 0, d 0.1, l 0.3, t 0.05: I = 4.1667e-6, A = 5e-3, G = 0.5 GPa, kappa 5/6;
    # l^3 / (48 E I) = 0.027 / 2e5 = 1.35e-7, l / (4 kappa G A) = 0.3 / 8.333e6 = 3.6e-8 m/N
    k = mapping.beam_midspan_stiffness(1e9, 0.0, 0.1, 0.3, 0.05)
    assert k == pytest.approx(1 / 1.71e-7, rel=1e-12)


def test_two_point_beam_theory_with_shear_is_the_textbook_s():
    # the same beam under F / 2 at l / 3 from each support: 23 l^3 / (1296 E I) = 0.621 / 5.4e6
    # = 1.15e-7, l / (6 kappa G A) = 0.3 / 1.25e7 = 2.4e-8 m/N
    k = mapping.beam_midspan_stiffness(1e9, 0.0, 0.1, 0.3, 0.05, load_points=2)
    assert k == pytest.approx(1 / 1.39e-7, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("load_points, coarse_gap, finer_gap", [(1, -0.205, -0.098),
                                                                (2, -0.240, -0.099)])
def test_a_lattice_beam_s_mid_span_stiffness_approaches_beam_theory_as_it_is_refined(
        tmp_path, load_points, coarse_gap, finer_gap):
    """A 4 d x d triangular lattice at kn_ks 1 (E = sqrt(3) E_c, nu = 0) on the scene's free
    rollers: load over the bottom face's deflection against Timoshenko's beam. Measured at
    centre-point loading: 7 rows of discs (d = 12.4 r) -20.5 %, 11 rows (19.3 r) -9.8 %,
    15 rows (27.8 r) -4.1 %: the gap falls about as (r / d)^2 (3150-3650 (r / d)^2 %), the
    coarse lattice's point loads and discrete rows making it softer, so the scene reads the
    continuum's stiffness in the limit. Two-point loading: -24.0 % and -9.9 %."""
    coarse = mapping.bending_lattice(tmp_path / "coarse", MICRO, columns=25, rows=7,
                                     load_points=load_points)[0]
    finer = mapping.bending_lattice(tmp_path / "finer", MICRO, columns=39, rows=11,
                                    load_points=load_points)[0]
    assert coarse.measured < finer.measured < coarse.expected, (coarse, finer)
    # within a point of each measured gap: the runs are deterministic, the point is room for
    # another machine's round-off, and a gap that did not shrink with refinement fails
    assert abs(coarse.measured / coarse.expected - 1 - coarse_gap) < 0.01, coarse
    assert abs(finer.measured / finer.expected - 1 - finer_gap) < 0.01, finer


def test_two_point_loading_reads_f_l_over_t_d_squared_off_both_rollers(study, store):
    """EN 12390-5's two-point loading: two rollers at the span's thirds, f_cf = F l / (t d^2)
    with F their sum (the supports carry the same before the peak)."""
    two = replace(study, loading=replace(study.loading, load_points=2))
    result = run_study(two, store)
    assert result["status"] == "ok", result["reason"]
    deck = (Path(result["run_dir"]) / "in.bending").read_text()
    span_m = 3 * result["depth_mm"] * 1e-3
    # the moving cylinders' centres, as the deck gives them (12 digits)
    rollers_x = [float(line.split()[4]) for line in deck.splitlines()
                 if line.startswith("region") and " cylinder z " in line and " move " in line]
    assert rollers_x == pytest.approx([-span_m / 6, span_m / 6], rel=1e-11)
    curve = _columns(result["run_dir"], "curve.csv")
    peak = int(np.argmax(curve[:, 1]))
    t_m, d_m = study.specimen.thickness_mm * 1e-3, result["depth_mm"] * 1e-3
    assert result["flexural_strength_MPa"] == pytest.approx(
        curve[peak, 1] * 1e3 * span_m / (t_m * d_m**2) / 1e6, rel=1e-7)
    # both rollers push: their sum and the supports' agree just before the peak (measured
    # 2.1 % of the peak there; the rise rings by up to 6.5 %, the peak sample itself by 5.6 %
    # as the first bonds break; one roller's force alone would read half the supports')
    assert abs(curve[peak - 1, 2] - curve[peak - 1, 3]) < 0.03 * curve[peak, 1]


@pytest.mark.slow
def test_a_beam_rung_by_its_two_rollers_first_touch_is_still_a_test(store):
    """The C35 beam's third packing at c35-joint's estimate: its two rollers' first touch rang
    it (the rollers' load was 0 at samples 5-7) and its load fell 30 % below that touch's
    0.26 kN peak by sample 15, at 8 % of the expected travel, which stopped the run and read
    as a blow-up. With the drop counted from a quarter of the expected travel on, the run
    loads on to its peak at the expected travel (measured: 3.08 kN, 12 times the touch's
    0.26 kN, at 1.00 of the expected travel; a valid test of 3.69 MPa)."""
    joint = load_study(ROOT / "decks" / "c35-joint" / "study.yaml")
    beam = {name: test for name, test, _ in joint.predictions}["flexure"]
    third = replace(beam, specimen=replace(beam.specimen, seed=3),
                    loading=replace(beam.loading, load_points=2)).with_microparameters(
        E_c=40.41, kn_ks=2.125, mu=1.24, sigma_c=8.122, tau_c=56.7, beta=0.1)
    result = run_study(third, store)
    assert result["status"] == "ok", result["reason"]
    curve = _columns(result["run_dir"], "curve.csv")
    expected_mm = bending.expected_peak_mm(third)
    touch = curve[curve[:, 0] < 0.1 * expected_mm]
    peak = int(np.argmax(curve[:, 1]))
    # the touch rings (its rollers lose contact), and the peak comes past the rule's quarter
    assert touch[:, 2].min() == 0.0
    assert curve[peak, 0] > 0.25 * expected_mm and curve[peak, 1] > 4 * touch[:, 1].max()


def test_load_points_belong_to_the_bending_scene(tmp_path):
    path, line = refusal(tmp_path, {**SMALL_RECTANGLE, "loading": {"load_points": 2}})
    assert line == f"pycal: {path}: loading.load_points: only the bending scene has rollers"
    path, line = refusal(tmp_path, {**SMALL_RECTANGLE, "scene": "bending",
                                    "specimen": {"depth_mm": 20}, "loading": {"load_points": 3}},
                         "three")
    assert line == f"pycal: {path}: loading.load_points: must be at most 2, got 3"


# ---- the validity rule, on constructed input ------------------------------------------------

def _curve(peak_index: int = 50, samples: int = 80) -> np.ndarray:
    d = np.linspace(0, 0.2, samples)
    load = np.where(np.arange(samples) <= peak_index, np.arange(samples) / peak_index,
                    0.2) * 2.0
    return np.c_[d, load, load, load, np.zeros(samples), d * 0.5]


@pytest.mark.parametrize("start, valid", [((0.0, -3.0), True), ((9.9, -0.1), True),
                                          ((10.1, -3.0), False), ((-10.1, -3.0), False),
                                          ((0.0, 0.1), False), ((0.0, 6.0), False)])
def test_a_crack_starts_below_the_neutral_axis_in_the_middle_third_of_the_span(start, valid):
    # a beam 20 mm deep on a 60 mm span: the middle third reaches 10 mm either side
    out = bending.assess(_curve(), start, 20.0, 60.0, "ok", True)
    assert out["valid"] is valid, out


def test_a_beam_with_no_crack_an_early_maximum_or_inertia_is_no_test():
    assert "no bond broken" in bending.assess(_curve(), None, 20.0, 60.0, "ok",
                                              True)["invalid_reason"]
    assert "first samples" in bending.assess(_curve(peak_index=5), (0.0, -3.0), 20.0, 60.0,
                                             "ok", True)["invalid_reason"]
    assert "not quasi-static" in bending.assess(_curve(), (0.0, -3.0), 20.0, 60.0, "ok",
                                                False)["invalid_reason"]


def test_the_crack_start_is_the_median_of_the_first_five_bonds_to_break():
    # rows: x_mm, y_mm, displacement_mm, mode; the first row broke last (at 0.09 mm), so it
    # is not one of the first five
    cracks = np.array([[9.0, 9.0, 0.09, 0], [1.0, -8.0, 0.01, 0], [2.0, -7.0, 0.02, 0],
                       [-1.0, -6.0, 0.03, 0], [0.5, -5.0, 0.04, 1], [0.0, -4.0, 0.05, 0]])
    assert bending.crack_start_mm(cracks) == (0.5, -6.0)
    assert bending.crack_start_mm(np.empty((0, 4))) is None


def test_cli_run_of_a_bending_study_prints_its_strength(store_root):
    proc = pycal("run", SMALL_BENDING)
    assert proc.returncode == 0, proc.stderr
    assert "flexural strength" in proc.stdout, proc.stdout


@pytest.mark.parametrize("deck, change, key", [
    ("small-bending", "specimen.width_mm=80", "specimen.width_mm"),
    ("small-compression", "specimen.depth_mm=20", "specimen.depth_mm"),
    ("small-bending", "loading.platen_friction=0.2", "loading.platen_friction")])
def test_a_beam_takes_its_depth_only(store_root, deck, change, key):
    proc = pycal("run", ROOT / "decks" / deck / "study.yaml", "--set", change)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and key in proc.stderr, proc.stderr
