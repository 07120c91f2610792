"""The biaxial scene: the compression rectangle with its two sides held at a lateral stress,
run with the real LAMMPS.

Each figure is checked against one derived apart from the code that reports it: the
compression scene's own run of the same packing, plane-stress elasticity with the E and nu the
compression scene reads, the curve recomputed by hand, or a constructed input whose answer is
known.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pycal import biaxial, mapping
from pycal.ensemble import run_ensemble
from pycal.run import run_study
from pycal.specimen import Packing, load_packing
from pycal.study import Microparameters, load_study

from .conftest import ROOT, SMALL_RECTANGLE, refusal

SMALL_BIAXIAL = ROOT / "decks" / "small-biaxial" / "study.yaml"
SMALL_COMPRESSION = ROOT / "decks" / "small-compression" / "study.yaml"


@pytest.fixture(scope="module")
def study():
    return load_study(SMALL_BIAXIAL)


def test_at_no_lateral_stress_it_is_the_compression_test_packing_for_packing(study, store):
    """At lateral_stress_MPa 0 every packing's peak is the compression scene's, to the bit:
    the scene adds nothing to the compression deck but its reading."""
    unconfined = replace(study, loading=replace(study.loading, lateral_stress_MPa=0.0),
                         specimen=replace(study.specimen, ensemble=3))
    uniaxial = load_study(SMALL_COMPRESSION)
    uniaxial = replace(uniaxial, specimen=replace(uniaxial.specimen, ensemble=3))
    mine = run_ensemble(unconfined, store, progress=False)["members"]
    theirs = run_ensemble(uniaxial, store, progress=False)["members"]
    assert [m["peak_stress_MPa"] for m in mine] == [m["peak_stress_MPa"] for m in theirs]
    assert len({m["peak_stress_MPa"] for m in mine}) == 3      # three packings, not one


@pytest.mark.slow
def test_an_elastic_lattice_under_a_lateral_stress_follows_plane_stress(tmp_path):
    """A triangular lattice at kn_ks 2.5 (nu about 0.18), unbreakable bonds, lubricated
    platens, 5 MPa on its sides: its axial stress and lateral strain at the platens' start are
    plane stress's with the E and nu the compression scene reads off the same lattice."""
    micro = Microparameters(E_c=9.0, kn_ks=2.5, mu=1.0, sigma_c=30.0, tau_c=45.0)
    axial, lateral, held = mapping.biaxial_lattice(tmp_path, micro, lateral_MPa=5.0)
    # measured: the axial stress 0.49 % of p below plane stress's (the compression scene's nu
    # is read 1.8 % above the lattice's own), the lateral strain 0.20 % off, the sides' hold
    # 3e-6 of p (a static state: the specimen pushes back what the fixes apply)
    assert abs(axial.measured - axial.expected) < 0.006 * 5.0e6, axial
    assert lateral.error < 0.003, lateral
    assert held.error < 5e-6, held
    assert axial.measured > 0.1 * 5.0e6      # the ends do carry nu p: the check has a subject


def _peak(curve: np.ndarray, from_mm: float) -> int:
    """The largest load before the lateral gauge first reads more than the axial one (from
    sample 10 and `from_mm` of travel on), from the curve alone (columns as curve.csv's)."""
    opened = [k for k in range(10, len(curve)) if curve[k, 6] > curve[k, 5]
              and curve[k, 0] >= from_mm]
    end = opened[0] if opened else len(curve) - 1
    return int(np.argmax(curve[: end + 1, 1]))


def test_the_sides_hold_the_set_stress_and_raise_the_peak(study, store):
    """At 8 MPa on its sides the small rectangle holds 8 MPa at its peak, read off the curve by
    hand, and its peak stands above the same packing's UCS."""
    result = run_study(study, store)
    assert result["status"] == "ok", result["reason"]
    curve = np.loadtxt(f"{result['run_dir']}/curve.csv", delimiter=",", skiprows=1)
    packing = load_packing(study.specimen, store.root)
    width_m = float(np.max(packing.x_m[:, 0] + packing.r_m) - np.min(packing.x_m[:, 0]
                                                                      - packing.r_m))
    thickness_m = study.specimen.thickness_mm * 1e-3
    # a quarter of the expected peak's travel, as the compression scene's split rule
    m = study.initial
    from_mm = 0.25 * 1.9 * m.sigma_c / (m.E_c * 1e3) * study.specimen.height_mm
    k = _peak(curve, from_mm)
    # curve.csv keeps 8 significant digits, hence the 1e-7
    assert result["peak_stress_MPa"] == pytest.approx(curve[k, 1] * 1e3 / (width_m * thickness_m)
                                                      / 1e6, rel=1e-7)
    held = 0.5 * (curve[k, 7] + curve[k, 8])
    assert result["lateral_stress_MPa"] == pytest.approx(held, rel=1e-7)
    # measured 7.9997 MPa at the peak: the sides' reaction follows the applied force to 0.01 %
    # once the ramp has settled; 0.2 % allows the ringing of a breaking specimen
    assert held == pytest.approx(8.0, rel=0.002)
    uniaxial = run_study(load_study(SMALL_COMPRESSION), store)
    assert result["peak_stress_MPa"] > 1.2 * uniaxial["peak_stress_MPa"]   # 47.4 against 33.8


def _grid(extra=None) -> Packing:
    """Nine discs of radius 1 mm on a 2 mm grid (x, y in -2, 0, 2 mm), and `extra` (x, y, r)."""
    pts = [(x, y, 1.0) for y in (-2.0, 0.0, 2.0) for x in (-2.0, 0.0, 2.0)]
    if extra:
        pts.append(extra)
    a = np.array(pts) * 1e-3
    return Packing(x_m=a[:, :2], r_m=a[:, 2], bonds=np.zeros((0, 2), int), disc_radius_m=0.1,
                   thickness_m=0.01, porosity_target=0.0, removed_floaters=0,
                   width_m=0.006, height_m=0.006)


def test_the_sides_are_the_outermost_disc_at_each_height():
    """A 3 x 3 grid's sides are its outer columns; a disc that pokes out past the left column
    takes the heights it spans from the column's disc behind it."""
    faces = biaxial.side_faces(_grid())
    assert faces["left"].tolist() == [0, 3, 6] and faces["right"].tolist() == [2, 5, 8]
    # bins of r_min = 1 mm centred at -2.5 .. 2.5 mm. A disc of radius 1.2 at (-2.5, 0) reaches
    # x = -3.7 and spans every bin the middle disc spans (-0.5, 0.5): it takes its place
    faces = biaxial.side_faces(_grid((-2.5, 0.0, 1.2)))
    assert faces["left"].tolist() == [0, 6, 9]
    # one of radius 1 at (-2.5, 0.6) spans the bins at 0.5 and 1.5, not -0.5: the middle disc
    # keeps the bin at -0.5, the new one takes 0.5 and 1.5 (the top row's disc keeps 2.5)
    faces = biaxial.side_faces(_grid((-2.5, 0.6, 1.0)))
    assert faces["left"].tolist() == [0, 3, 6, 9]
    assert faces["right"].tolist() == [2, 5, 8]


def test_a_test_that_did_not_hold_its_lateral_stress_is_not_valid():
    """The hold rule on constructed values: 5 % of the set stress either side."""
    assert biaxial.hold_reason(7.61, 8.0) == ""            # 4.9 % low
    assert biaxial.hold_reason(8.39, 8.0) == ""
    assert "held 7.59 MPa" in biaxial.hold_reason(7.59, 8.0)   # 5.1 % low
    assert biaxial.hold_reason(8.41, 8.0) != ""
    assert biaxial.hold_reason(3.0, 0.0) == ""              # no stress set: nothing to hold


def test_a_lateral_stress_belongs_to_the_biaxial_scene(tmp_path):
    path, line = refusal(tmp_path, {**SMALL_RECTANGLE, "loading": {"lateral_stress_MPa": 5}})
    assert line == (f"pycal: {path}: loading.lateral_stress_MPa: only the biaxial scene presses "
                    "its sides")
