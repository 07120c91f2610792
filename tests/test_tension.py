"""The direct tension scene: the bonded rectangle, its ends glued to rigid grips moving apart,
run with the real LAMMPS.

Every figure is checked against one derived apart from the code that reports it: the curve, the
crack map and the packing recomputed by hand, two bonded chains' analytic stiffness and
strength, the lattice's modulus (and the compression scene's reading of it), or a constructed
input whose verdict is known.
"""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from pycal import mapping, tension
from pycal.lammps_env import lmp_executable
from pycal.run import run_study
from pycal.specimen import load_packing
from pycal.study import Microparameters, load_study

from .conftest import ROOT, pycal

SMALL_TENSION = ROOT / "decks" / "small-tension" / "study.yaml"
MICRO = Microparameters(E_c=9.0, kn_ks=1.0, mu=0.5, sigma_c=30.0, tau_c=45.0)


@pytest.fixture(scope="module")
def study():
    return load_study(SMALL_TENSION)


@pytest.fixture(scope="module")
def result(study, store):
    return run_study(study, store)


def _columns(run_dir: str, name: str) -> np.ndarray:
    return np.loadtxt(f"{run_dir}/{name}", delimiter=",", skiprows=1, ndmin=2)


def test_a_tension_run_reports_what_its_curve_cracks_and_packing_say(study, result, store):
    assert result["status"] == "ok", result["reason"]
    assert result["scene"] == "tension"
    curve = _columns(result["run_dir"], "curve.csv")
    packing = load_packing(study.specimen, store.root)
    edges = np.r_[packing.x_m + packing.r_m[:, None], packing.x_m - packing.r_m[:, None]]
    width_m, height_m = np.ptp(edges[:, 0]), np.ptp(edges[:, 1])
    section_m2 = width_m * study.specimen.thickness_mm * 1e-3
    peak = int(np.argmax(curve[:, 1]))
    # the strength is the largest load over the section W t (curve.csv keeps 8 digits: 1e-7)
    assert result["tensile_strength_MPa"] == pytest.approx(
        curve[peak, 1] * 1e3 / section_m2 / 1e6, rel=1e-7)
    assert result["peak_displacement_mm"] == pytest.approx(curve[peak, 0], rel=1e-7)
    # the secant modulus: stress at half the peak over the gauge's strain there, linear
    # between the two samples around it (two rounded samples: 1e-6)
    k = int(np.flatnonzero(curve[: peak + 1, 1] >= 0.5 * curve[peak, 1])[0])
    w = (0.5 * curve[peak, 1] - curve[k - 1, 1]) / (curve[k, 1] - curve[k - 1, 1])
    axial = curve[k - 1, 5] + w * (curve[k, 5] - curve[k - 1, 5])
    assert result["youngs_modulus_GPa"] == pytest.approx(
        0.5 * curve[peak, 1] * 1e3 / section_m2 / axial / 1e9, rel=1e-6)
    # a bonded packing is softer than its lattice (sqrt(3) E_c at kn_ks 1) and stiffer than
    # half its contacts' E_c (the compression scene's bounds)
    assert 0.5 * study.initial.E_c < result["youngs_modulus_GPa"] < math.sqrt(3) * study.initial.E_c
    # the gauge between the bands reads less than the grips' separation over the height: the
    # free length between the grips stretches more than the grips themselves
    assert axial < curve[k - 1, 0] * 1e-3 / height_m * 1.5
    # where the crack crossed: the median height of the bonds broken after the peak
    cracks = _columns(result["run_dir"], "cracks.csv")
    after = cracks[cracks[:, 2] > curve[peak, 0]]
    assert len(after) and result["crack_y_mm"] == pytest.approx(float(np.median(after[:, 1])))
    assert result["broken_tensile"] + result["broken_shear"] == len(cracks)
    # the free length between the grips: the height less a tenth of it at each end
    assert result["free_length_mm"] == pytest.approx(height_m * 1e3 - 2 * 4.0, rel=1e-9)


def test_the_grips_open_at_the_speed_of_the_scene_s_own_expected_strain(study, result):
    """The grips reach the expected extension, 0.7 sigma_c / E_c of the height, in 160 wave
    transit times H / sqrt(E_c / rho): the height cancels, so the speed is
    0.7 sigma_c / E_c sqrt(E_c / rho) / 160 (measured: the peak came at 0.40-0.55 of it)."""
    m = study.initial
    wave_m_s = math.sqrt(m.E_c * 1e9 / study.specimen.density_kg_m3)
    assert result["platen_speed_m_s"] == pytest.approx(
        0.7 * m.sigma_c / (m.E_c * 1e3) * wave_m_s / 160, rel=1e-9)


def test_the_checked_in_tension_deck_runs_with_plain_lammps_to_the_same_curve(result,
                                                                              tmp_path):
    """decks/small-tension, run by plain `lmp -in in.tension` from a copy of its folder, writes
    the curve the pycal run wrote (both are the same deck; curve.csv keeps 8 digits)."""
    folder = tmp_path / "deck"
    folder.mkdir()
    for name in ("in.tension", "specimen.data", "bonds.lmp"):
        (folder / name).write_bytes((SMALL_TENSION.parent / name).read_bytes())
    proc = subprocess.run([lmp_executable(), "-in", "in.tension", "-screen", "none"],
                          cwd=folder, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    plain = np.loadtxt(folder / "curve.txt", comments="#", ndmin=2)
    ours = _columns(result["run_dir"], "curve.csv")
    assert plain.shape == ours.shape
    assert np.allclose(plain, ours, rtol=1e-7, atol=1e-12)


def test_two_bonded_chains_pulled_by_the_grips_carry_their_stiffness_and_break_at_sigma_c_a(
        tmp_path):
    stiffness, peak = mapping.tension_chains(tmp_path, MICRO)
    # measured: the stiffness to 3e-15 (linear springs in series; 1e-6 leaves the fit of
    # 8-digit samples its round-off), the peak +1.7e-5 (the sample after the break's step)
    assert stiffness.error < 1e-6, stiffness
    assert peak.error < 5e-5, peak


@pytest.mark.slow
def test_the_tension_scene_reads_the_lattice_modulus_the_compression_scene_reads(tmp_path):
    """At kn_ks 1 the lattice's Poisson's ratio is 0, so the grips' sideways clamp constrains
    nothing, and the two scenes must read one modulus: sqrt(3) E_c."""
    e_t, nu_t = mapping.tension_lattice(tmp_path / "tension", MICRO)
    e_c, _ = mapping.compression_lattice(tmp_path / "compression", MICRO)
    # measured: tension +0.07 %, compression +0.23 % against sqrt(3) E_c (the ramps' lag),
    # 0.16 % apart; nu -2e-5
    assert e_t.error < 0.002, e_t
    assert abs(e_t.measured - e_c.measured) < 0.003 * e_c.measured, (e_t, e_c)
    assert abs(nu_t.measured) < 1e-4, nu_t


# ---- the validity rule, on constructed input ------------------------------------------------

def _curve(peak_index: int = 50, samples: int = 80) -> np.ndarray:
    """A rising then falling load with steady grips and no kinetic energy."""
    d = np.linspace(0, 0.1, samples)
    load = np.where(np.arange(samples) <= peak_index, np.arange(samples) / peak_index,
                    0.2) * 5.0
    return np.c_[d, load, load, load, np.zeros(samples), d * 0.01, d * 0.001]


@pytest.mark.parametrize("crack_mm, valid", [(7.9, True), (-7.9, True), (8.1, False),
                                             (-8.1, False)])
def test_a_crack_must_cross_the_middle_half_of_the_free_length(crack_mm, valid):
    # 32 mm free between the grips: the middle half reaches 8 mm either side of the centre
    out = tension.assess(_curve(), crack_mm, 32.0, "ok", True)
    assert out["valid"] is valid, out
    assert valid or "outside the middle half" in out["invalid_reason"]


def test_a_run_with_no_crack_an_early_maximum_or_inertia_is_no_test():
    assert "no bond broken" in tension.assess(_curve(), None, 32.0, "ok", True)["invalid_reason"]
    assert "first samples" in tension.assess(_curve(peak_index=5), 0.0, 32.0, "ok",
                                             True)["invalid_reason"]
    assert "not quasi-static" in tension.assess(_curve(), 0.0, 32.0, "ok",
                                                False)["invalid_reason"]
    assert tension.assess(_curve(), 0.0, 32.0, "no_peak", True)["valid"] is False


def test_the_crack_is_the_median_height_of_the_bonds_broken_after_the_peak():
    # rows: x_mm, y_mm, displacement_mm, mode; the peak at 0.05 mm
    cracks = np.array([[0, 9.0, 0.01, 0], [0, -3.0, 0.06, 0], [0, -1.0, 0.07, 0],
                       [0, 2.0, 0.08, 1]])
    assert tension.crack_y_mm(cracks, 0.05) == -1.0       # 9 mm broke before the peak
    assert tension.crack_y_mm(cracks, 0.09) == 0.5        # none after: all four (-1 and 2)
    assert tension.crack_y_mm(np.empty((0, 4)), 0.05) is None


def test_cli_run_of_a_tension_study_prints_its_strength(store_root):
    proc = pycal("run", SMALL_TENSION)
    assert proc.returncode == 0, proc.stderr
    assert "tensile strength" in proc.stdout and "crack at y" in proc.stdout, proc.stdout


@pytest.mark.parametrize("change, key", [
    (["--set", "loading.grip_length_mm=10"], "loading.grip_length_mm"),
    (["--set", "loading.platen_friction=0.2"], "loading.platen_friction")])
def test_grips_too_long_or_platen_friction_are_refused(store_root, change, key):
    proc = pycal("run", SMALL_TENSION, *change)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and key in proc.stderr, proc.stderr


def test_only_the_tension_scene_has_grips(store_root):
    proc = pycal("run", ROOT / "decks" / "small-compression" / "study.yaml",
                 "--set", "loading.grip_length_mm=4")
    assert proc.returncode == 2 and "only the tension scene" in proc.stderr, proc.stderr
