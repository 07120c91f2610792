"""The Brazilian test on the small disc, with the real LAMMPS: a peak, and how it behaves."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from pycal.run import run_study
from pycal.store import Store

from .conftest import SMALL, pycal


def test_small_disc_reaches_a_peak(small_result, small_study):
    assert small_result["status"] == "ok"
    assert small_result["peak_load_kN"] > 0
    assert 0 < small_result["peak_displacement_mm"] < 1.0
    assert small_result["broken_tensile"] + small_result["broken_shear"] > 0
    curve = np.loadtxt(Path(small_result["run_dir"]) / "curve.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(curve))
    # the load falls past the peak by the study's drop fraction before the run stops
    assert curve[-1, 1] < (1 - small_study.loading.drop_fraction) * curve[:, 1].max()


def test_top_and_bottom_platen_loads_agree_at_peak(small_result):
    # quasi-static: the two platens carry the same load. Seeds 1-6 of this disc gave
    # 0.01-5.2 % imbalance at the peak (seed 1: 0.6 %); 5 % is pycal's quasi-static threshold.
    assert small_result["imbalance_at_peak"] < 0.05


def test_same_seed_gives_the_identical_peak(small_study, small_result, tmp_path):
    again = run_study(small_study, Store(tmp_path))      # a fresh store: computed again
    assert not again["cached"]
    assert again["peak_load_kN"] == small_result["peak_load_kN"]
    assert again["peak_displacement_mm"] == small_result["peak_displacement_mm"]
    assert again["key"] == small_result["key"]


def test_stored_run_is_not_recomputed(small_study, small_result, store):
    again = run_study(small_study, store)
    assert again["cached"] and again["run_dir"] == small_result["run_dir"]


def test_higher_sigma_c_gives_a_higher_peak(small_study, small_result, store):
    stronger = run_study(small_study.with_microparameters(sigma_c=60.0, tau_c=90.0), store)
    assert stronger["status"] == "ok"
    assert stronger["peak_load_kN"] > 1.3 * small_result["peak_load_kN"]


def test_other_packing_seed_peaks_within_the_packing_scatter(small_study, small_result, store):
    # Seeds 1-6 of this 143-disc packing peaked at 2.0-6.8 kN (coefficient of variation
    # about 40 %, seed 1 at 4.24 kN): a few bonds under the platens decide it. Another seed
    # must land within a factor 2 either way of seed 1 (the measured spread), and be a peak.
    other = run_study(replace(small_study, specimen=replace(small_study.specimen, seed=2)),
                      store)
    assert other["status"] == "ok"
    ratio = other["peak_load_kN"] / small_result["peak_load_kN"]
    assert 1 / 2 < ratio < 2


def test_cli_run_json_last_line(store_root):
    proc = pycal("run", SMALL, "--json", "--set", "sigma_c=31")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("status", "peak_load_kN", "peak_displacement_mm", "wall_s", "steps",
                "particles", "bonds", "broken_tensile", "broken_shear", "run_dir"):
        assert key in result
    assert result["status"] == "ok" and result["microparameters"]["sigma_c"] == 31.0


def test_rendered_deck_runs_with_plain_lammps(small_result, tmp_path):
    import subprocess

    from pycal.lammps_env import lmp_executable

    proc = pycal("render", SMALL, "-o", tmp_path / "deck")
    assert proc.returncode == 0, proc.stderr
    lmp = subprocess.run([lmp_executable(), "-in", "in.brazilian", "-var", "sigma_c", "40"],
                         cwd=tmp_path / "deck", capture_output=True, text=True, timeout=600)
    assert lmp.returncode == 0, lmp.stdout[-2000:]
    curve = np.loadtxt(tmp_path / "deck" / "curve.txt")
    # -var sigma_c 40 overrode the deck's 30 MPa: a stronger disc than pycal's run of the deck
    assert curve[:, 1].max() > small_result["peak_load_kN"]
