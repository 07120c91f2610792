"""Hard cases on the small disc (loading rate from the scene): each ends ok and quasi-static,
or with a status or validity that says what went wrong, or is refused before it starts with a
one-line reason. Expected outcomes are derived from the physics, not copied from a run."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from pycal import run as run_module
from pycal.bench import with_field
from pycal.execution import run_studies
from pycal.run import run_study
from pycal.store import Store

from .conftest import SMALL, pycal

# name: (microparameters, numeric fields). Each must end ok and quasi-static: the timestep
# follows the stiffest mode (so any kn_ks), the loading rate follows E_c and the strengths
# (so any stiffness), and the displacement limit is ten times the expected peak's.
OK_GRID = {
    "E_c x0.1": ({"E_c": 0.9}, {}),
    "E_c x100": ({"E_c": 900.0}, {}),
    "kn_ks 0.05": ({"kn_ks": 0.05}, {}),
    "kn_ks 0.1": ({"kn_ks": 0.1}, {}),
    "kn_ks 20": ({"kn_ks": 20.0}, {}),
    "mu 5": ({"mu": 5.0}, {}),
    "strengths x0.01": ({"sigma_c": 0.3, "tau_c": 0.45}, {}),
    "sigma_c 0.01 MPa": ({"sigma_c": 0.01}, {}),
    "strengths x10": ({"sigma_c": 300.0, "tau_c": 450.0}, {}),
}


def _study(small_study, micro, fields):
    s = small_study.with_microparameters(**micro)
    for field, value in fields.items():
        s = with_field(s, field, value)
    return s


@pytest.fixture(scope="module")
def grid(small_study, store):
    studies = [_study(small_study, *case) for case in OK_GRID.values()]
    return dict(zip(OK_GRID, run_studies(studies, store, workers=2, progress=False),
                    strict=True))


@pytest.mark.slow
@pytest.mark.parametrize("case", list(OK_GRID), ids=list(OK_GRID))
def test_edge_of_the_accepted_range_runs_ok_and_quasi_static(grid, case):
    result = grid[case]
    assert result["status"] == "ok", result["reason"]
    assert result["quasi_static"] is True, result["invalid_reason"]


@pytest.mark.slow
def test_frictionless_contacts_need_a_slower_rate_and_are_flagged_until_then(small_study,
                                                                             store):
    """mu = 0: nothing damps sliding between discs whose bonds broke, so their kinetic energy,
    inertia of the loading, falls only as the rate does (about 1 / N). At one speed of the small
    disc's 160 transit times it is flagged; at four times slower it must be quasi-static, and
    the kinetic share must have fallen by more than half. With two speeds nothing damps what
    the fast phase set moving either: at 640 transit times it is still flagged."""
    fast, slow, two = (run_study(_study(small_study, {"mu": 0.0},
                                        {"loading.transit_times": n, "loading.fast_factor": f}),
                                 store) for n, f in ((160.0, 1.0), (640.0, 1.0), (640.0, 4.0)))
    assert fast["quasi_static"] is False and "not quasi-static" in fast["invalid_reason"]
    assert slow["quasi_static"] is True
    assert slow["kinetic_to_work_at_peak"] < 0.5 * fast["kinetic_to_work_at_peak"]
    assert two["quasi_static"] is False and "not quasi-static" in two["invalid_reason"]


def test_a_ten_times_softer_disc_peaks_ten_times_further(grid, small_result):
    # displacement at the peak ~ strength / E_c: E_c x0.1 moves the peak out tenfold by that
    # law; measured 8.9x on the platens (at 6 % strain the jaws meet more discs, which stiffens
    # the contact) and 9.65x on the disc itself, whose own shortening leaves the contacts out.
    # 0.5 bounds the rate's effect on this coarse disc (up to 2 % on its peak, loading_rate.py)
    soft, base = grid["E_c x0.1"], small_result
    assert abs(soft["platen_displacement_mm"] / base["platen_displacement_mm"] - 8.9) < 0.5
    assert abs(soft["specimen_displacement_mm"] / base["specimen_displacement_mm"] - 9.65) < 0.5


def test_far_too_strong_bonds_give_no_peak_within_a_set_limit(small_study, store):
    # strengths x100: the expected peak is at 2.1 D sigma_c / E_c = 21 mm, far past 0.5 mm
    result = run_study(_study(small_study, {"sigma_c": 3000.0, "tau_c": 4500.0},
                              {"loading.max_displacement_mm": 0.5}), store)
    assert result["status"] == "no_peak" and "0.5 mm" in result["reason"]
    assert result["valid"] is False


def test_tiny_shear_strength_is_a_collapse_not_a_blow_up(small_study, store):
    # tau_c = 0.01 MPa: the bonds of the discs the jaws touch break at the first contact and
    # those discs fly off; the load never rises, so it is no test, and not a numerical fault
    result = run_study(small_study.with_microparameters(tau_c=0.01), store)
    assert result["status"] == "collapsed"
    assert "raise them" in result["reason"] and "tau_c 0.01" in result["reason"]


@pytest.mark.parametrize("kn_ks", [1.0, 20.0])
def test_a_timestep_past_the_limit_blows_up_and_says_so(small_study, tmp_path, monkeypatch,
                                                        kn_ks):
    # factor 1.4 (twice the refused limit 0.7) blew up in benchmarks/timestep_stability.py;
    # the guard is bypassed here to see the run fail as a run. At kn_ks 20 the blow-up comes
    # in the first samples, like a collapse, but with 2000 times the energy of knocked discs
    monkeypatch.setattr(run_module, "STABLE_TIMESTEP_FACTOR", 10.0)
    result = run_study(replace(small_study.with_microparameters(kn_ks=kn_ks),
                               numerics=replace(small_study.numerics, timestep_factor=1.4)),
                       Store(tmp_path))
    assert result["status"] == "unstable", result["reason"]
    assert result["reason"]


def test_fast_platens_are_flagged_not_quasi_static(small_study, store):
    # 5 m/s is about 60 times the scene's rate for this disc (0.085 m/s at 160 transits): the
    # jaws load it faster than waves cross it
    result = run_study(_study(small_study, {}, {"loading.platen_speed_m_s": 5.0}), store)
    assert result["quasi_static"] is False and result["valid"] is False
    assert "not quasi-static" in result["invalid_reason"]


def test_cli_warns_when_not_quasi_static(store_root):
    proc = pycal("run", SMALL, "--set", "loading.platen_speed_m_s=5.0")
    assert proc.returncode == 0 and "not quasi-static" in proc.stdout


def test_timestep_above_stability_limit_is_refused(store_root):
    proc = pycal("run", SMALL, "--set", "numerics.timestep_factor=0.8")
    assert proc.returncode == 2
    assert "numerics.timestep_factor" in proc.stderr and "stability limit" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_ten_times_smaller_particles_are_refused_past_the_limit(store_root):
    proc = pycal("run", SMALL, "--set", "specimen.radius_min_mm=0.075",
                 "--set", "specimen.radius_max_mm=0.15")
    assert proc.returncode == 2
    assert "max_particles" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_finer_particles_within_the_limit_run(store_root):
    # half the radii, four times the particles (about 570): under the limit, so it runs
    proc = pycal("run", SMALL, "--json", "--set", "specimen.radius_min_mm=0.375",
                 "--set", "specimen.radius_max_mm=0.75")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["status"] == "ok" and result["particles"] > 400


@pytest.mark.slow
def test_bench_quick_measures_every_family_against_its_reference(store_root, small_result):
    """`pycal bench --quick` on the small disc: every family's rows, and each error recomputed
    from the table's own peaks against the reference row; the default row is the study's run."""
    import csv
    from pathlib import Path

    proc = pycal("bench", SMALL, "--quick", "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    table = Path(proc.stdout.strip().splitlines()[-1].split("tables and plot: ")[1]
                 .split(",")[1].strip())
    with open(table, newline="") as fh:
        rows = list(csv.DictReader(fh))
    families = {r["family"] for r in rows}
    assert families >= {"reference", "default", "transit times", "timestep factor",
                        "local damping", "bond damping", "bond types", "resolution"}
    ref = next(r for r in rows if r["family"] == "reference")
    # the reference is slower and finer than every point of the rate and timestep grids: it
    # takes more steps than any of them (a reference inside its grid would not be one)
    grid = [int(r["steps"]) for r in rows if r["family"] in ("transit times", "timestep factor")]
    assert int(ref["steps"]) > max(grid), (ref["steps"], grid)
    for r in rows:
        if r["status"] == "ok" and r["family"] != "resolution":
            expected = abs(float(r["peak_load_kN"]) - float(ref["peak_load_kN"])) / float(
                ref["peak_load_kN"]) * 100
            assert float(r["load_error_percent"]) == pytest.approx(expected, rel=1e-9)
    default = next(r for r in rows if r["family"] == "default")
    assert float(default["peak_load_kN"]) == small_result["peak_load_kN"]
