"""Hard cases on the small disc: each ends with a meaningful status and a finite curve, or is
refused before it starts with a one-line reason. No lost atoms, NaN or runaway energy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pycal.bench import with_field
from pycal.sweep import run_studies

from .conftest import SMALL, pycal

CASES = {
    # name: (microparameter changes, numeric field changes, expected statuses)
    "E_c x10": ({"E_c": 90.0}, {}, {"ok"}),
    "E_c x0.1": ({"E_c": 0.9}, {}, {"ok", "no_peak"}),      # soft: may not peak by 1 mm
    "kn_ks 0.25": ({"kn_ks": 0.25}, {}, {"ok"}),
    "kn_ks 10": ({"kn_ks": 10.0}, {}, {"ok"}),
    "mu 0": ({"mu": 0.0}, {}, {"ok"}),
    "mu 5": ({"mu": 5.0}, {}, {"ok"}),
    "strengths x100": ({"sigma_c": 3000.0, "tau_c": 4500.0},
                       {"loading.max_displacement_mm": 0.5}, {"no_peak"}),
    "platen speed x20": ({}, {"loading.platen_speed_m_s": 2.0}, {"ok"}),   # default 0.1
}


@pytest.fixture(scope="module")
def hard_results(small_study, store):
    studies = []
    for micro, numeric, _ in CASES.values():
        s = small_study.with_microparameters(**micro)
        for field, value in numeric.items():
            s = with_field(s, field, value)
        studies.append(s)
    return dict(zip(CASES, run_studies(studies, store, workers=2, progress=False), strict=True))


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_hard_case_ends_meaningfully(hard_results, case):
    result = hard_results[case]
    assert result["status"] in CASES[case][2], result["reason"]
    curve = np.loadtxt(Path(result["run_dir"]) / "curve.csv", delimiter=",", skiprows=1)
    assert len(curve) > 5 and np.all(np.isfinite(curve))
    work = np.concatenate([[0], np.cumsum(np.diff(curve[:, 0] * 1e-3) * 0.5e3 *
                                          (curve[1:, 1] + curve[:-1, 1]))])
    late = work > 0.05 * work.max()
    # bounded kinetic energy: below the work the platens did (the run's own unstable test)
    assert np.all(curve[late, 4] < work[late])


def test_fast_platens_are_flagged_not_quasi_static(hard_results):
    fast = hard_results["platen speed x20"]
    assert fast["quasi_static"] is False and fast["imbalance_at_peak"] > 0.05


def test_slow_default_is_quasi_static(small_result):
    assert small_result["quasi_static"] is True


def test_cli_warns_when_not_quasi_static(store_root):
    proc = pycal("run", SMALL, "--set", "loading.platen_speed_m_s=2.0")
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


def test_finer_particles_within_the_limit_run(store_root):
    # half the radii, four times the particles (about 570): under the limit, so it runs
    proc = pycal("run", SMALL, "--json", "--set", "specimen.radius_min_mm=0.375",
                 "--set", "specimen.radius_max_mm=0.75")
    assert proc.returncode == 0, proc.stderr
    import json
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["status"] == "ok" and result["particles"] > 400
