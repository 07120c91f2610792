"""The validity rule on constructed curves and crack lists whose right verdict is known by
construction: a crack start at the centre, at each jaw, just inside and just outside the centre
band, the first-event count, a split that does or does not run the loaded diameter, an early
maximum. Each number of the rule (centre band, first-event count, diameter band, slices,
coverage, early samples) sits next to a case on each side of it, so changing any of them fails
a test here (checked by changing each)."""

from __future__ import annotations

import numpy as np
import pytest

from pycal.brazilian import splitting_curve, validity_rules
from pycal.study import load_study
from pycal.validity import (
    RULES,
    assess,
    centre_band_ratio,
    fraction_interval,
    split_through_mm,
    splitting_window,
)

from .conftest import C35

R_MM = 50.0                      # the disc's radius
SPACING_MM = 0.01                # curve samples every 0.01 mm
PEAK_INDEX = 50                  # the maximum is sample 50 unless a test moves it


def _curve(peak_index: int = PEAK_INDEX) -> np.ndarray:
    """A rise to 20 kN at `peak_index`, then a fall to 60 % in two samples (the split)."""
    n = peak_index + 3
    d = np.arange(n) * SPACING_MM
    load = np.r_[np.linspace(0.0, 20.0, peak_index + 1), 15.0, 12.0]
    return np.c_[d, load]


def _split(x_mm: float = 0.0, slices=range(10)) -> list:
    """One broken bond at the middle of each of the given tenths of the loaded diameter's
    height, after the peak (the through split)."""
    after = (PEAK_INDEX + 1.5) * SPACING_MM
    return [(x_mm, -R_MM + (k + 0.5) * 2 * R_MM / 10, after, 0) for k in slices]


def _event(ys_mm, peak_index: int = PEAK_INDEX) -> list:
    """Bonds that break in the sample of the maximum, in the order given (the crack start)."""
    at = (peak_index - 0.5) * SPACING_MM
    return [(0.0, y, at + 1e-6 * k, 0) for k, y in enumerate(ys_mm)]


def _assess(rows, curve=None, status="ok", quasi_static=True, rules=RULES) -> dict:
    return assess(_curve() if curve is None else curve, np.array(rows, dtype=float), R_MM,
                  status, quasi_static, rules)


def test_a_split_started_at_the_centre_is_valid():
    out = _assess(_event([1.0] * 5) + _split())
    assert out["valid"] is True and out["invalid_reason"] == ""
    assert out["initiation_y_mm"] == 1.0
    assert out["split_coverage"] == 1.0


@pytest.mark.parametrize(("y_mm", "where"), [(40.0, "top jaw"), (-40.0, "bottom jaw")])
def test_a_split_started_at_a_jaw_is_not_valid(y_mm, where):
    out = _assess(_event([y_mm] * 5) + _split())
    assert out["valid"] is False
    assert f"near the {where}" in out["invalid_reason"]
    assert out["initiation_offset_ratio"] == pytest.approx(0.8)


@pytest.mark.parametrize(("ratio", "valid"), [(0.49, True), (0.51, False),
                                              (-0.49, True), (-0.51, False)])
def test_without_strips_the_centre_band_is_half_the_radius(ratio, valid):
    # 0.49 R and 0.51 R straddle the band's edge R / 2: a band of 0.4 or 0.6 R flips one
    out = _assess(_event([ratio * R_MM] * 5) + _split())
    assert out["valid"] is valid, out["invalid_reason"]


def test_the_first_five_bonds_of_the_splitting_failure_locate_its_start():
    # in breaking order: 2 bonds at the top jaw (48 mm), 3 near the centre (10 mm), then 10
    # more at the jaw. The median of the first 5 is 10 mm (valid); of the first 3, 4 or 6 it
    # is 48 or 29 mm, of the first 10 or 20 it is 48 mm (not valid): any other count fails
    jaw, centre = 48.0, 10.0
    out = _assess(_event([jaw] * 2 + [centre] * 3 + [jaw] * 10) + _split())
    assert out["valid"] is True, out["invalid_reason"]
    assert out["initiation_y_mm"] == centre


def test_damage_before_the_maximum_does_not_decide_where_the_split_started():
    # a crush at the bottom jaw half-way up the rise (bonds broken at 0.25 mm), then the split
    # from the centre at the maximum: the crush is the first break, the start is the centre's
    crush = [(0.0, -45.0, 0.25 + 1e-6 * k, 0) for k in range(8)]
    out = _assess(crush + _event([2.0] * 5) + _split())
    assert out["valid"] is True, out["invalid_reason"]
    assert out["first_break_displacement_mm"] == 0.25
    assert out["initiation_y_mm"] == 2.0


@pytest.mark.parametrize(("slices", "valid"), [(range(8), True), (range(7), False)])
def test_a_through_split_fills_eight_of_ten_slices_of_the_diameter(slices, valid):
    # the start bonds sit at y = 1 mm (slice 5); the split's bonds fill the given slices
    # (8 of 10 with slice 5 among them, or 7): coverage 0.7 or 0.9 flips one case, and 20
    # slices halve the coverage of both
    out = _assess(_event([1.0] * 5) + _split(slices=slices))
    assert out["split_coverage"] == pytest.approx(len(slices) / 10)
    assert out["valid"] is valid, out["invalid_reason"]
    if not valid:
        assert "no split along the loaded diameter" in out["invalid_reason"]


def test_the_through_split_is_where_the_band_first_fills_eight_of_ten_slices():
    # slice k of the loaded diameter breaks at 0.1 (k + 1) mm, so the 8th slice fills at
    # 0.8 mm (coverage 0.7 or 0.9 reads 0.7 or 0.9 mm); bonds at |x| = 0.3 R in every slice at
    # 0.05 mm lie outside the band |x| < R / 4 (a band of 0.35 R reads 0.05 mm)
    rows = [(0.0, -R_MM + (k + 0.5) * 2 * R_MM / 10, 0.1 * (k + 1), 0) for k in range(10)]
    rows += [(0.3 * R_MM, -R_MM + (k + 0.5) * 2 * R_MM / 10, 0.05, 0) for k in range(10)]
    assert split_through_mm(np.array(rows), R_MM) == pytest.approx(0.8)
    assert split_through_mm(np.array(rows[:7]), R_MM) is None


def _split_then_halves(ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """A rise to 20 kN at 0.50 mm, the split through (every slice broken at 0.505 mm), a fall
    to 18 kN (10 %, less than a 30 % drop: the run goes on), the halves loaded again to
    20 x `ratio` kN at 1.50 mm, then the fall to 60 %."""
    d = np.arange(153) * SPACING_MM
    load = np.r_[np.linspace(0.0, 20.0, 51), np.linspace(18.0, 20.0 * ratio, 100), 15.0, 12.0]
    cracks = np.array(_event([1.0] * 5) + [(0.0, -R_MM + (k + 0.5) * 2 * R_MM / 10, 0.505, 0)
                                           for k in range(10)])
    return np.c_[d, load], cracks


@pytest.mark.parametrize(("ratio", "read_kN"), [(1.45, 29.0), (1.55, 20.0)])
def test_halves_that_carry_1_5_times_the_split_load_are_read_at_the_split(ratio, read_kN):
    """The halves at 1.45 times the load the disc split at (29 kN): the whole curve is the
    test and its maximum the splitting load (a ratio of 1.4 reads 20 kN); at 1.55 (31 kN) the
    test ends at the first 5 % drop after the split, sample 51, and reads 20 kN (1.6 reads
    31)."""
    curve, cracks = _split_then_halves(ratio)
    read = splitting_curve(curve, cracks, R_MM)
    assert read[:, 1].max() == pytest.approx(read_kN)
    assert splitting_window(curve, cracks, R_MM) == (None if read_kN > 20 else 51)


def test_a_disc_that_split_at_its_maximum_is_read_whole():
    # the split after the maximum, then the fall: no load after it to read past
    curve = _curve()
    assert splitting_window(curve, np.array(_event([1.0] * 5) + _split()), R_MM) is None


@pytest.mark.parametrize(("x_ratio", "valid"), [(0.24, True), (0.26, False)])
def test_the_split_counts_bonds_within_a_quarter_radius_of_the_loaded_diameter(x_ratio, valid):
    # the start bonds break at x = 0 (they fill slice 5 only); the split runs at |x| = 0.24 R or
    # 0.26 R: inside or outside the band |x| < R / 4
    out = _assess(_event([1.0] * 5) + _split(x_mm=x_ratio * R_MM))
    assert out["valid"] is valid, out["invalid_reason"]


@pytest.mark.parametrize(("peak_index", "valid"), [(10, True), (9, False)])
def test_a_maximum_in_the_first_ten_samples_is_no_test(peak_index, valid):
    curve = _curve(peak_index)
    at = (peak_index + 1.5) * SPACING_MM
    split = [(0.0, -R_MM + (k + 0.5) * 10.0, at, 0) for k in range(10)]
    out = _assess(_event([1.0] * 5, peak_index) + split, curve=curve)
    assert out["valid"] is valid, out["invalid_reason"]
    if not valid:
        assert "first samples" in out["invalid_reason"]


def test_a_drop_with_no_broken_bond_is_a_slip_not_a_split():
    out = _assess(_split()[:0])
    assert out["valid"] is False
    assert "no bond broken" in out["invalid_reason"]


@pytest.mark.parametrize(("status", "quasi_static", "words"),
                         [("no_peak", True, "ended no_peak"), ("ok", False, "not quasi-static")])
def test_a_run_that_did_not_split_or_was_not_quasi_static_is_not_valid(status, quasi_static,
                                                                      words):
    out = _assess(_event([1.0] * 5) + _split(), status=status, quasi_static=quasi_static)
    assert out["valid"] is False and words in out["invalid_reason"]


@pytest.mark.parametrize("valid, n, low, high", [
    # 8 of 8: Wilson's lower end is n / (n + z^2) = 8 / 11.8415 exactly, the upper end 1
    (8, 8, 0.675596, 1.0),
    # 6 of 8 and 2 of 4, worked by hand from Wilson's formula (centre (p + z^2 / 2n) / (1 +
    # z^2 / n), half-width z sqrt(p (1 - p) / n + z^2 / 4 n^2) / (1 + z^2 / n))
    (6, 8, 0.4093, 0.9285),
    (2, 4, 0.1500, 0.8500)])
def test_a_valid_fraction_carries_wilson_s_95_percent_interval(valid, n, low, high):
    # 5e-5: the hand-worked ends are given to four decimals
    assert fraction_interval(valid, n) == pytest.approx((low, high), abs=5e-5)


def _flamant_sigma_xx(strip_width_mm: float, diameter_mm: float, y_mm: float,
                      loads: int = 1000) -> float:
    """The stress across the loaded diameter at height y, from first principles, not from
    Hondros's closed form: each strip's pressure (p = 1) as `loads` radial point loads on the
    disc's rim, each a Flamant field (sigma_rr = -2 P cos(phi) / (pi r)), plus the uniform
    tension sum(P) / (pi D) that frees the rim of the Flamant fields' tractions (Timoshenko
    and Goodier, section 41)."""
    radius = diameter_mm / 2
    alpha = np.arcsin(strip_width_mm / diameter_mm)
    # load points over each arc, centred on the top (+y) and bottom (-y) of the rim
    phi = (np.arange(loads) + 0.5) / loads * 2 * alpha - alpha
    angles = np.r_[np.pi / 2 + phi, -np.pi / 2 + phi]
    rim = radius * np.c_[np.cos(angles), np.sin(angles)]
    inward = -rim / radius
    load = radius * 2 * alpha / loads             # per unit thickness
    r = np.array([0.0, y_mm]) - rim
    dist = np.linalg.norm(r, axis=1)
    cos_phi = np.einsum("ij,ij->i", r, inward) / dist
    radial = -2 * load * cos_phi / (np.pi * dist)
    e_x = r[:, 0] / dist
    return float(np.sum(radial * e_x * e_x) + 2 * loads * load / (np.pi * diameter_mm))


def _flamant_tension_ends(strip_width_mm: float, diameter_mm: float) -> float:
    """Where the Flamant superposition's stress across the diameter turns to compression
    (bisection, in R)."""
    radius = diameter_mm / 2
    low, high = 0.0, 0.99 * radius                # tension at the centre, compression near the rim
    assert _flamant_sigma_xx(strip_width_mm, diameter_mm, low) > 0
    assert _flamant_sigma_xx(strip_width_mm, diameter_mm, high) < 0
    for _ in range(40):
        mid = (low + high) / 2
        if _flamant_sigma_xx(strip_width_mm, diameter_mm, mid) > 0:
            low = mid
        else:
            high = mid
    return low / radius


@pytest.mark.parametrize("width_mm", [15.0, 25.0, 35.0])
def test_with_strips_the_centre_band_ends_where_the_tension_across_the_diameter_ends(width_mm):
    # the band from Hondros's closed form against the Flamant superposition above: with 1000
    # point loads an arc the two differ by 4-5e-8 R (measured for 15, 25 and 35 mm; 3e-9 at
    # 4000), so 1e-7 R; the chord-for-arc slip (alpha = w / D) alone moves it 1e-3 R
    assert centre_band_ratio(width_mm, 100.0) == pytest.approx(
        _flamant_tension_ends(width_mm, 100.0), abs=1e-7)


def test_the_c35_strip_makes_the_band_0_7_r_and_judges_a_start_by_it():
    # decks/c35's ASTM strip (25 mm on 100 mm): tension across the diameter to 0.70 R, so a
    # start at 0.68 R is valid and one at 0.72 R is not; without strips both are outside R / 2
    rules = validity_rules(load_study(C35))
    assert rules.centre_band_ratio == pytest.approx(_flamant_tension_ends(25.0, 100.0),
                                                    abs=1e-7)
    for ratio, valid in ((0.68, True), (-0.68, True), (0.72, False), (-0.72, False)):
        out = _assess(_event([ratio * R_MM] * 5) + _split(), rules=rules)
        assert out["valid"] is valid, out["invalid_reason"]
        assert out["centre_band_ratio"] == rules.centre_band_ratio
        assert _assess(_event([ratio * R_MM] * 5) + _split())["valid"] is False
    assert "starts within 0.699 R" in _assess(_event([0.72 * R_MM] * 5) + _split(),
                                               rules=rules)["invalid_reason"]


@pytest.mark.parametrize(("width_mm", "tension_at_centre"), [(80.0, True), (82.0, False)])
def test_strips_wider_than_about_0_81_d_leave_no_tension_at_the_centre(width_mm,
                                                                       tension_at_centre):
    # by the Flamant superposition the centre turns from tension to compression between strips
    # of 0.80 D and 0.82 D (Hondros: where sin 2 alpha = alpha, w = 0.812 D); with no tension
    # at the centre no start is inside the band, so no such test is valid
    assert (_flamant_sigma_xx(width_mm, 100.0, 0.0) > 0) is tension_at_centre
    band = centre_band_ratio(width_mm, 100.0)
    assert (band > 0) is tension_at_centre
    if not tension_at_centre:
        assert band == 0.0
