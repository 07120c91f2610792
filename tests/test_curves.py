"""One displacement per curve: every splitting curve pycal plots or compares is in the
displacement the target names (the disc's own by default, the platens' on request), so a
member's peak lies on its own plotted curve and a lab's extensometer curve is compared with the
disc's own shortening. Held on a strip study, where the two displacements differ by the strips'
indentation. Expectations come from curve.csv read by its column names, not through pycal."""

from __future__ import annotations

import numpy as np
import pytest

from pycal.brazilian import displacement_of
from pycal.ensemble import run_ensemble
from pycal.report import band_members, curve_comparison, splitting_curve
from pycal.study import load_study

from .conftest import SMALL, curve_columns

STRIP = ["loading.strip.thickness_mm=1", "loading.strip.width_mm=10",
         "loading.strip.modulus_GPa=0.27", "specimen.ensemble=2",
         "target.peak_load_kN=5", "target.peak_displacement_mm=0.2"]


def _strip_ensemble(which: str, store):
    study = load_study(SMALL, [*STRIP, f"target.displacement={which}"])
    return which, study, run_ensemble(study, store, progress=False)


@pytest.fixture(scope="module", params=["specimen", "platens"])
def strip_ensemble(request, store):
    return _strip_ensemble(request.param, store)


@pytest.fixture(scope="module")
def specimen_ensemble(store):
    """The strip study read as a lab with an extensometer reads it (the runs are the same)."""
    return _strip_ensemble("specimen", store)


def test_each_member_peak_lies_on_its_own_plotted_curve(strip_ensemble):
    which, study, result = strip_ensemble
    assert displacement_of(study) == which
    column = {"specimen": "specimen_mm", "platens": "displacement_mm"}[which]
    members = band_members(result, which)
    assert len(members) == 2
    for (curve, (x_peak, f_peak)), m in zip(members, result["members"], strict=True):
        cols = curve_columns(m["run_dir"])
        # the plotted curve is the CSV's own column for that displacement, and the load
        assert np.array_equal(curve[:, 0], cols[column])
        assert np.array_equal(curve[:, 1], cols["load_kN"])
        peak = int(np.argmax(cols["load_kN"]))
        # the peak dot is a point of the curve (curve.csv keeps 8 significant digits)
        assert x_peak == pytest.approx(cols[column][peak], rel=1e-7)
        assert f_peak == pytest.approx(cols["load_kN"][peak], rel=1e-7)
    # with these soft strips the platens travel about six times the disc's own shortening at
    # the peak (measured 5.9 and 7.6 on seeds 1-2), so the two curves are far apart
    cols = curve_columns(result["members"][0]["run_dir"])
    peak = int(np.argmax(cols["load_kN"]))
    assert cols["displacement_mm"][peak] > 5 * cols["specimen_mm"][peak]


def test_a_specimen_lab_curve_matches_the_run_it_came_from_only_in_its_own_displacement(
        specimen_ensemble):
    """A lab curve made from a known run's specimen column, up to its peak (an extensometer on
    the disc), has curve R^2 1 against that run read in the specimen displacement; read in the
    platens' travel (the old behaviour), the same run's curve is stretched by the strips'
    indentation and does not match."""
    _, _, result = specimen_ensemble
    run_dir = result["members"][0]["run_dir"]
    cols = curve_columns(run_dir)
    peak = int(np.argmax(cols["load_kN"]))
    lab = tuple(zip(cols["specimen_mm"][: peak + 1].tolist(),
                    cols["load_kN"][: peak + 1].tolist(), strict=True))
    own = curve_comparison(splitting_curve(run_dir, "specimen"), lab, ())
    other = curve_comparison(splitting_curve(run_dir, "platens"), lab, ())
    # the same samples interpolated at themselves: R^2 1 up to the rounding of the CSV
    assert own["curve_r2"] > 0.99
    # the platens' column at the lab's displacements is the load of a travel six times
    # smaller: worse than the lab curve's own mean (measured R^2 -1.54 on seed 1)
    assert other["curve_r2"] < -1.0


def test_the_initial_slope_is_in_the_target_displacement(strip_ensemble):
    """The 'third target' stiffness: the rise's slope between 10 % and 50 % of the peak, in the
    displacement the target names, recomputed from curve.csv (8 digits: 1e-6 relative)."""
    which, _, result = strip_ensemble
    column = {"specimen": "specimen_mm", "platens": "displacement_mm"}[which]
    for m in result["members"]:
        cols = curve_columns(m["run_dir"])
        peak = int(np.argmax(cols["load_kN"]))
        load, x = cols["load_kN"][: peak + 1], cols[column][: peak + 1]
        sel = (load >= 0.1 * load[-1]) & (load <= 0.5 * load[-1])
        slope = np.polyfit(x[sel], load[sel], 1)[0]
        assert m["initial_slope_kN_per_mm"] == pytest.approx(slope, rel=1e-6)


def test_the_machine_compliance_shifts_the_crosshead_curve_by_exactly_c_f(specimen_ensemble,
                                                                          store):
    """loading.machine_compliance_mm_per_kN C: the crosshead reads the bearings' travel plus
    C F at every sample, and at the peak; the runs are the same runs (C is read off, not
    run), and the disc's own displacement does not move."""
    from pycal.run import run_key

    _, study, result = specimen_ensemble
    c = 0.02           # mm per kN: a stiff frame's 0.5 mm at 25 kN
    stiff = load_study(SMALL, [*STRIP, "target.displacement=platens",
                               f"loading.machine_compliance_mm_per_kN={c}"])
    assert run_key(stiff) == run_key(study)
    framed = run_ensemble(stiff, store, progress=False)
    for m, f in zip(result["members"], framed["members"], strict=True):
        assert f["run_dir"] == m["run_dir"]
        cols = curve_columns(m["run_dir"])
        curve = splitting_curve(m["run_dir"], "platens", c)
        assert np.allclose(curve[:, 0] - cols["displacement_mm"], c * cols["load_kN"],
                           rtol=0, atol=1e-12)
        peak = int(np.argmax(cols["load_kN"]))
        assert f["peak_displacement_mm"] == pytest.approx(
            cols["displacement_mm"][peak] + c * cols["load_kN"][peak], rel=1e-7)
        assert f["specimen_displacement_mm"] == m["specimen_displacement_mm"]
