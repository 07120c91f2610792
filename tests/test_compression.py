"""The compression scene: a bonded rectangle between flat platens, run with the real LAMMPS.

Every figure is checked against one derived apart from the code that reports it: the curve and
the packing recomputed by hand, the lattice's elastic constants, the scaling of a bonded model,
or a constructed input whose verdict is known.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import replace

import numpy as np
import pytest

from pycal import compression, mapping
from pycal.ensemble import run_ensemble
from pycal.run import run_study
from pycal.specimen import Packing, load_packing
from pycal.study import Microparameters, load_study

from .conftest import ROOT

SMALL_COMPRESSION = ROOT / "decks" / "small-compression" / "study.yaml"


@pytest.fixture(scope="module")
def study():
    return load_study(SMALL_COMPRESSION)


@pytest.fixture(scope="module")
def result(study, store):
    return run_study(study, store)


def _peak(curve: np.ndarray, from_mm: float) -> int:
    """The largest load before the lateral gauge first reads more than the axial one (from
    sample 10 and `from_mm` of travel on), from the curve alone."""
    opened = [k for k in range(10, len(curve)) if curve[k, 6] > curve[k, 5]
              and curve[k, 0] >= from_mm]
    end = opened[0] if opened else len(curve) - 1
    return int(np.argmax(curve[: end + 1, 1]))


def _rising_at(curve: np.ndarray, peak: int, fraction: float, column: int) -> float:
    """Column `column` where the load first reaches `fraction` of the load at sample `peak`
    (linear between the two samples around it), from the curve alone."""
    k = int(np.flatnonzero(curve[: peak + 1, 1] >= fraction * curve[peak, 1])[0])
    f = (fraction * curve[peak, 1] - curve[k - 1, 1]) / (curve[k, 1] - curve[k - 1, 1])
    return curve[k - 1, column] + f * (curve[k, column] - curve[k - 1, column])


def test_a_compression_run_reports_what_its_curve_and_packing_say(study, result, store):
    assert result["status"] == "ok", result["reason"]
    assert result["scene"] == "compression"
    curve = np.loadtxt(f"{result['run_dir']}/curve.csv", delimiter=",", skiprows=1)
    packing = load_packing(study.specimen, store.root)
    width_m = float(np.ptp(np.r_[packing.x_m[:, 0] + packing.r_m, packing.x_m[:, 0] - packing.r_m]))
    section_m2 = width_m * study.specimen.thickness_mm * 1e-3
    # a quarter of the expected travel: 1.9 sigma_c / E_c of the height (beta 1)
    m = study.initial
    peak = _peak(curve, 0.25 * 1.9 * m.sigma_c / (m.E_c * 1e3) * study.specimen.height_mm)
    # the UCS is the largest load (before the split) over the section W t; curve.csv keeps 8
    # significant digits,
    # hence the 1e-7 (and 1e-6 where two rounded samples are interpolated)
    assert result["peak_stress_MPa"] == pytest.approx(curve[peak, 1] * 1e3 / section_m2 / 1e6,
                                                      rel=1e-7)
    height_m = float(np.ptp(np.r_[packing.x_m[:, 1] + packing.r_m,
                                  packing.x_m[:, 1] - packing.r_m]))
    assert result["axial_strain_at_peak"] == pytest.approx(curve[peak, 0] * 1e-3 / height_m,
                                                           rel=1e-7)
    stress_half = 0.5 * curve[peak, 1] * 1e3 / section_m2
    axial, lateral = _rising_at(curve, peak, 0.5, 5), _rising_at(curve, peak, 0.5, 6)
    assert result["youngs_modulus_GPa"] == pytest.approx(stress_half / axial / 1e9, rel=1e-6)
    assert result["poisson_ratio"] == pytest.approx(lateral / axial, rel=1e-6)
    # a bonded disc packing is softer than its lattice: the modulus lies between the random
    # packing's share of the contact modulus and the lattice's sqrt(3) E_c (small disc: 0.87 E_c)
    assert 0.5 * study.initial.E_c < result["youngs_modulus_GPa"] < math.sqrt(3) * study.initial.E_c
    # the specimen's own gauge at half the peak reads less than the platens' travel over the
    # height there, which also holds the platen contacts' overlap
    assert axial < _rising_at(curve, peak, 0.5, 0) * 1e-3 / height_m
    cracks = np.loadtxt(f"{result['run_dir']}/cracks.csv", delimiter=",", skiprows=1, ndmin=2)
    assert result["broken_tensile"] + result["broken_shear"] == len(cracks)


@pytest.mark.slow
@pytest.mark.parametrize("kn_ks", [1.0, 2.5])
def test_the_scene_reads_a_lattice_rectangle_s_modulus_and_poisson_ratio(tmp_path, kn_ks):
    """The scene's own deck and reader on a triangular lattice between lubricated platens give
    the lattice's E = 2 sqrt(3) E_c (1 + 1/k) / (3 + 1/k) and nu = (1 - 1/k) / (3 + 1/k)."""
    micro = Microparameters(E_c=9.0, kn_ks=kn_ks, mu=0.5, sigma_c=30.0, tau_c=45.0)
    e_check, nu_check = mapping.compression_lattice(tmp_path, micro)
    # measured: E +0.23 % (kn_ks 1) and +0.80 % (2.5), the dynamic lag of a ramp at 40 000
    # steps; nu -0.0002 and +0.0016 (0.9 %)
    assert e_check.error < 0.012, e_check
    assert abs(nu_check.measured - nu_check.expected) < 0.003, nu_check


@pytest.mark.slow
def test_compressive_strength_scales_with_the_strengths_at_a_fixed_e_c_over_sigma_c(study, store):
    """Twice E_c, sigma_c and tau_c: a bonded model's stresses double and its strains stay
    (the loading rate follows the wave speed, so the dynamics scale too)."""
    base = run_ensemble(replace(study, specimen=replace(study.specimen, ensemble=2)), store,
                        progress=False)
    m = study.initial
    double = run_ensemble(replace(study.with_microparameters(
        E_c=2 * m.E_c, sigma_c=2 * m.sigma_c, tau_c=2 * m.tau_c),
        specimen=replace(study.specimen, ensemble=2)), store, progress=False)
    for a, b in zip(base["members"], double["members"], strict=True):
        # measured on seeds 1-4: 2.0000, 1.9996, 1.9985, 2.0000 (the timestep's rounding)
        assert b["peak_stress_MPa"] / a["peak_stress_MPa"] == pytest.approx(2.0, rel=0.002)
        assert b["poisson_ratio"] == pytest.approx(a["poisson_ratio"], rel=0.002)


@pytest.mark.slow
def test_lubricated_platens_give_a_lower_strength_than_frictional_ones(study, store):
    """Friction at the platens confines the ends (a lab lubricates them to remove that)."""
    four = replace(study.specimen, ensemble=4)
    rough = run_ensemble(replace(study, specimen=four), store, progress=False)
    smooth = run_ensemble(replace(study, specimen=four,
                                  loading=replace(study.loading, platen_friction=0.0)),
                          store, progress=False)
    ratios = [s["peak_stress_MPa"] / r["peak_stress_MPa"]
              for r, s in zip(rough["members"], smooth["members"], strict=True)]
    # measured on seeds 1-4: 0.76, 0.83, 0.61, 0.54 (platen friction mu = 1 against 0)
    assert all(r < 0.9 for r in ratios), ratios
    assert np.mean(ratios) < 0.75, ratios


def test_the_compression_deck_runs_with_plain_lammps_and_its_platen_friction_is_live(
        result, tmp_path):
    from pycal.lammps_env import lmp_executable

    folder = SMALL_COMPRESSION.parent
    for name in ("in.compression", "specimen.data", "bonds.lmp"):
        (tmp_path / name).write_bytes((folder / name).read_bytes())
    lmp = subprocess.run([lmp_executable(), "-in", "in.compression"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert lmp.returncode == 0, lmp.stdout[-2000:]
    plain = np.loadtxt(tmp_path / "curve.txt")
    ours = np.loadtxt(f"{result['run_dir']}/curve.csv", delimiter=",", skiprows=1)
    # the same deck, the same LAMMPS: the same curve to the digits curve.txt keeps
    np.testing.assert_allclose(plain[:, :2], ours[:, :2], rtol=1e-6, atol=1e-9)
    lmp = subprocess.run([lmp_executable(), "-in", "in.compression", "-var", "platen_mu", "0"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert lmp.returncode == 0, lmp.stdout[-2000:]
    assert np.loadtxt(tmp_path / "curve.txt")[:, 1].max() < 0.9 * ours[:, 1].max()


# ---- the validity rule on constructed input -------------------------------------------------

H_MM = 100.0


def _curve(peak_at=50, n=80):
    load = np.r_[np.linspace(0, 10, peak_at + 1)[1:], np.linspace(10, 5, n - peak_at)]
    curve = np.zeros((len(load), 7))
    curve[:, 0] = np.arange(len(load)) * 0.01
    curve[:, 1] = load
    return curve


def _cracks(ys):
    return np.array([[0.0, y, 0.1, 0] for y in ys], dtype=float)


def _verdict(ys, **kwargs):
    return compression.assess(_curve(**kwargs), _cracks(ys), H_MM, "ok", True)


def test_a_failure_through_the_middle_is_a_valid_test():
    out = _verdict([0, 10, -10, 20, -20])
    assert out["valid"] and out["failure_mode"] == "through" and out["end_share"] == 0.0


def test_more_than_half_the_damage_within_a_tenth_of_the_height_of_a_platen_is_an_end_crush():
    # end zones: |y| >= 0.4 H = 40 mm; 3 of 5 there is 60 % (> 50 %), 2 of 4 is 50 % (not above)
    crushed = _verdict([45, 41, -44, 0, 5])
    assert not crushed["valid"] and crushed["failure_mode"] == "end_crush"
    assert crushed["end_share"] == pytest.approx(0.6)
    half = _verdict([45, -41, 0, 5])
    assert half["valid"] and half["end_share"] == pytest.approx(0.5)
    # just inside and just outside the zone's edge at 0.4 H
    assert _verdict([39.9, 39.9, -39.9, 0])["valid"]
    assert not _verdict([40.0, 40.0, -40.0, 0])["valid"]


def test_a_maximum_in_the_first_ten_samples_is_no_compression_test():
    assert not _verdict([0, 5], peak_at=9)["valid"]
    assert _verdict([0, 5], peak_at=11)["valid"]


def test_a_drop_with_no_broken_bond_is_a_slip_and_no_test():
    out = compression.assess(_curve(), np.empty((0, 4)), H_MM, "ok", True)
    assert not out["valid"] and "no bond broken" in out["invalid_reason"]


def test_the_secant_modulus_and_poisson_ratio_are_read_at_half_the_peak():
    """A constructed curve: load 2.5 kN a sample up to a peak of 100 kN at sample 40, axial
    strain 1e-3 k + 2e-5 k^2 (softening: the secant modulus falls as the load rises), lateral
    strain 0.2 of the axial until sample 30, then 0.5 of what it adds."""
    n = 60
    k = np.arange(n, dtype=float)
    curve = np.zeros((n, 7))
    strain = 1e-3 * k + 2e-5 * k**2
    curve[:, 5] = strain
    curve[:, 1] = np.where(k <= 40, 2.5 * k, 100 - (k - 40))
    curve[:, 6] = np.where(k <= 30, 0.2 * strain, 0.2 * strain[30] + 0.5 * (strain - strain[30]))
    section = 1e-3
    out = compression.elastic_figures(curve, section)
    # half of the peak is 50 kN at sample 20: strain 0.020 + 0.008 = 0.028
    assert out["youngs_modulus_GPa"] == pytest.approx(50e3 / section / 0.028 / 1e9)
    assert out["poisson_ratio"] == pytest.approx(0.2)
    # at 0.8 of the peak (sample 32, past the lateral kink) the ratio is no longer 0.2
    later = compression.elastic_figures(curve, section, at=0.8)
    e32 = 0.032 + 2e-5 * 32**2
    assert later["poisson_ratio"] == pytest.approx((0.2 * strain[30] + 0.5 * (e32 - strain[30]))
                                                   / e32)


def _grid_rectangle() -> Packing:
    """10 x 50 discs of radius 1 mm on a 2 mm square grid (x -9..9, y -49..49 mm), each bonded
    to its neighbours: a 20 x 100 mm rectangle."""
    xs, ys = np.meshgrid(np.arange(-9.0, 10.0, 2.0), np.arange(-49.0, 50.0, 2.0))
    x = np.column_stack([xs.ravel(), ys.ravel()]) * 1e-3
    index = np.arange(x.shape[0]).reshape(ys.shape)        # [row, column]
    bonds = np.vstack([np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()]),
                       np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])])
    return Packing(x_m=x, r_m=np.full(x.shape[0], 1e-3), bonds=bonds, disc_radius_m=0.0,
                   thickness_m=0.02, porosity_target=0.2, removed_floaters=0,
                   width_m=0.02, height_m=0.1)


@pytest.mark.parametrize(("early_breaks", "void"), [(10, False), (11, True)])
def test_a_gauge_length_that_lost_over_2_percent_of_its_bonds_by_half_the_peak_reads_no_modulus(
        study, early_breaks, void):
    """The grid rectangle (H 100 mm): its gauge length reaches the outer edges of the bands at
    y = +- H / 4, +- 1.5 r_max: |y| <= 26.5 mm. The bonds whose midpoints lie there, counted on
    the grid: vertical ones at y = -26..26 (27 a column, 270) and horizontal ones at y = -25..25
    (26 rows of 9, 234): 504, so 2 % is 10.08. A linear curve reaches half its 100 kN peak at
    0.5 mm; breaks in the gauge length before then count, those after it or near a platen do
    not. 10 early breaks (1.98 %) keep E and nu; 11 (2.18 %) void them, the strength kept (one
    bond of 504 is 0.2 % of share: the threshold is pinned to within that)."""
    packing = _grid_rectangle()
    n = 101
    k = np.arange(n, dtype=float)
    curve = np.zeros((n, 7))
    curve[:, 0] = 0.01 * k                                   # platens' travel, mm
    curve[:, 1] = np.where(k <= 100, k, 0.0)                 # load, kN: the peak at sample 100
    curve[:, 2] = curve[:, 3] = curve[:, 1]                  # both platens carry it
    curve[:, 5] = 1e-5 * k                                   # axial strain
    curve[:, 6] = 0.2 * curve[:, 5]                          # lateral strain
    early = [(0.0, -26.0 + 5.0 * i, 0.45, 0) for i in range(early_breaks)]
    ignored = [(0.0, 0.0, 0.51, 0), (0.0, 27.5, 0.1, 0), (0.0, -40.0, 0.2, 1)]
    cracks = np.array(early + ignored)
    out = compression.read_result(curve, cracks, study, packing, "ok")
    assert out["gauge_damage_share"] == pytest.approx(early_breaks / 504, rel=1e-12)
    assert out["peak_stress_MPa"] == pytest.approx(100e3 / (0.02 * 0.02) / 1e6)
    if void:
        assert out["youngs_modulus_GPa"] is None and out["poisson_ratio"] is None
    else:
        # half the peak at sample 50: 50 kN over 20 x 20 mm at strain 5e-4
        assert out["youngs_modulus_GPa"] == pytest.approx(50e3 / 4e-4 / 5e-4 / 1e9)
        assert out["poisson_ratio"] == pytest.approx(0.2)


def test_a_drop_before_a_quarter_of_the_expected_travel_does_not_end_the_run(study, store):
    """Seed 103 at E_c 10, kn_ks 1.5, sigma_c 33, tau_c 66: the platens first bear on a few
    discs, whose breaks shed 30 % of a 0.2 kN load; with the drop counted from the first step
    the run stopped there and read a 0.598 MPa UCS. Counted past 0.25 of the expected travel,
    the specimen's own failure comes: measured 51.78 MPa (its packings give 27-56)."""
    twin = replace(study.with_microparameters(E_c=10.0, kn_ks=1.5, sigma_c=33.0, tau_c=66.0),
                   specimen=replace(study.specimen, seed=103))
    result = run_study(twin, store)
    assert result["status"] == "ok"
    assert result["peak_stress_MPa"] > 20.0, result["peak_stress_MPa"]


def test_a_compression_study_loads_at_160_transit_times_unless_it_says(tmp_path):
    """The scene's own loading rate (docs/model.md "Compression"), and a study's own value wins."""
    text = SMALL_COMPRESSION.read_text()
    assert load_study(SMALL_COMPRESSION).loading.transit_times == 160.0
    path = tmp_path / "study.yaml"
    path.write_text(text.replace("  drop_fraction: 0.3",
                                 "  drop_fraction: 0.3\n  transit_times: 80"))
    assert load_study(path).loading.transit_times == 80.0


@pytest.mark.parametrize(("beta", "ended_by"), [(1.0, "drop"), (0.25, "split")])
def test_a_compression_run_ends_where_the_specimen_splits_open_or_its_load_has_dropped(
        study, store, beta, ended_by):
    """The last sample of curve.csv is the first past a quarter of the expected travel where
    the lateral gauge reads more than the axial one, or the first where the load has fallen
    30 % below its maximum (recomputed from the CSV's columns); nothing runs past either, and a
    split is a failure (status ok). Measured on the small rectangle: at beta 1 its load drops
    with the gauge intact, at beta 0.25 (expected travel x 2.8) it splits open with the load
    still rising."""
    m = replace(study.initial, beta=beta)
    result = run_study(study.with_microparameters(beta=beta), store)
    assert result["status"] == "ok", result["reason"]
    curve = np.loadtxt(f"{result['run_dir']}/curve.csv", delimiter=",", skiprows=1)
    gain = max(1.0, min(beta ** -0.75, 0.8 * m.tau_c / m.sigma_c))
    quarter = 0.25 * 1.9 * m.sigma_c * gain / (m.E_c * 1e3) * study.specimen.height_mm
    counts = (np.arange(len(curve)) >= 10) & (curve[:, 0] >= quarter)
    split = np.flatnonzero(counts & (curve[:, 6] > curve[:, 5]))
    dropped = np.flatnonzero(counts & (curve[:, 1] < 0.7 * np.maximum.accumulate(curve[:, 1])))
    first = {"split": split[0] if len(split) else None,
             "drop": dropped[0] if len(dropped) else None}
    assert first[ended_by] == len(curve) - 1, (len(curve), first)
    other = first["drop" if ended_by == "split" else "split"]
    assert other is None or other == len(curve) - 1


def test_the_strength_is_the_peak_before_the_specimen_splits_open():
    """Constructed: the load rises to 40 kN at sample 40, falls to 35 at 45 and the columns
    re-load to 80 kN at 99. The lateral gauge reads 0.2 of the axial one, 0.9 at sample 20 (a
    blip), 1.1 from sample 42 and 50 from sample 70 on. With the bound 1 the peak is sample
    40's 40 kN; a bound of 0.8 would cut at the blip (20 kN), one of 1.2 at sample 70 (55.8
    kN), and no rule would read the columns' 80 kN. A ratio above 1 in the first 10 samples
    (strains of zero) cuts nothing, nor one before `from_mm` of travel."""
    k = np.arange(100, dtype=float)
    load = np.where(k <= 40, k, np.where(k <= 45, 40 - (k - 40), 35 + 45 * (k - 45) / 54))
    axial = 1e-3 * (k + 1) / 40
    ratio = np.full(100, 0.2)
    ratio[:5], ratio[20], ratio[42:], ratio[70:] = 3.0, 0.9, 1.1, 50.0
    curve = np.zeros((100, 7))
    curve[:, 0], curve[:, 1], curve[:, 5], curve[:, 6] = 0.01 * k, load, axial, ratio * axial
    assert compression.peak_index(curve) == 40
    assert compression.peak_index(curve, from_mm=0.25) == 40     # the blip at 0.2 mm is early
    curve[:, 6] = 0.2 * axial             # never split: the whole curve's maximum
    assert compression.peak_index(curve) == 99
