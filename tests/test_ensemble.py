"""Packing ensembles on the small disc, with the real LAMMPS: the mean and its error are the
members', the store computes only new members, a member that fails is reported."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pycal.ensemble import run_ensemble
from pycal.store import Store

from .conftest import SMALL, pycal


def _with(study, **specimen):
    return replace(study, specimen=replace(study.specimen, **specimen))


def _finished(root: Path) -> dict:
    return {p.name: (p / "result.json").stat().st_mtime_ns for p in root.iterdir()
            if (p / "result.json").exists()}


def test_ensemble_mean_and_error_are_the_members(small_study, store):
    result = run_ensemble(_with(small_study, ensemble=4), store, workers=2, progress=False)
    assert result["status"] == "ok" and result["seeds"] == [1, 2, 3, 4]
    members = [json.loads((Path(m["run_dir"]) / "result.json").read_text())
               for m in result["members"]]
    # each member is the packing of its own seed, as a run of that seed alone would be
    assert [m["key"] for m in members] == [
        run_ensemble(_with(small_study, seed=s), store, progress=False)["key"]
        for s in (1, 2, 3, 4)]
    loads = np.array([m["peak_load_kN"] for m in members])
    disps = np.array([m["peak_displacement_mm"] for m in members])
    assert result["peak_load_kN"] == np.mean(loads)
    assert math.isclose(result["peak_load_se_kN"], np.std(loads, ddof=1) / 2, rel_tol=1e-12)
    assert math.isclose(result["peak_displacement_se_mm"], np.std(disps, ddof=1) / 2,
                        rel_tol=1e-12)
    assert math.isclose(result["peak_load_cov"], np.std(loads, ddof=1) / np.mean(loads),
                        rel_tol=1e-12)
    assert result["valid"] == all(m["valid"] for m in members)


@pytest.mark.slow
def test_raising_the_ensemble_computes_only_the_new_members(small_study, tmp_path):
    store = Store(tmp_path)
    run_ensemble(_with(small_study, ensemble=2), store, workers=2, progress=False)
    before = _finished(tmp_path)
    assert len(before) == 2
    bigger = run_ensemble(_with(small_study, ensemble=4), store, workers=2, progress=False)
    after = _finished(tmp_path)
    assert len(after) == 4 and bigger["runs"] == 2
    for key, mtime in before.items():           # the first two were read, not redone
        assert after[key] == mtime


@pytest.mark.slow
def test_a_member_that_does_not_peak_is_reported_not_averaged(small_study, tmp_path):
    # seeds 1-4 peak at 0.203, 0.130, 0.147 and 0.188 mm and have fallen 30 % by 0.205,
    # 0.139, 0.154 and 0.190 mm (measured at the full 2 mm limit): a 0.16 mm limit leaves
    # seeds 1 and 4 without a peak
    study = replace(_with(small_study, ensemble=4),
                    loading=replace(small_study.loading, max_displacement_mm=0.16))
    result = run_ensemble(study, Store(tmp_path), workers=2, progress=False)
    statuses = {m["seed"]: m["status"] for m in result["members"]}
    assert statuses == {1: "no_peak", 2: "ok", 3: "ok", 4: "no_peak"}
    assert result["status"] == "no_peak" and "seeds 1, 4" in result["reason"]
    ok = [m["peak_load_kN"] for m in result["members"] if m["status"] == "ok"]
    assert result["peak_load_kN"] == np.mean(ok)      # the mean says over which members


def test_cli_run_on_an_ensemble(store_root):
    proc = pycal("run", SMALL, "--json", "--set", "specimen.ensemble=3", "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("status", "peak_load_kN", "peak_displacement_mm", "peak_load_se_kN",
                "peak_displacement_se_mm", "peak_load_cov", "valid", "members", "wall_s"):
        assert key in out
    assert [m["seed"] for m in out["members"]] == [1, 2, 3]
    for m in out["members"]:
        assert set(m) >= {"seed", "status", "peak_load_kN", "peak_displacement_mm", "valid",
                          "run_dir"}
    assert out["peak_load_kN"] == np.mean([m["peak_load_kN"] for m in out["members"]])


@pytest.mark.parametrize(("steady", "quasi_static"), [
    ([True] * 8, True), ([True] * 7 + [False], True), ([True] * 5 + [False] * 3, True),
    ([True] * 3 + [False] * 2, True), ([True] * 4 + [False] * 4, False), ([False] * 8, False),
    ([True], True), ([False], False)])
def test_an_ensemble_is_quasi_static_when_more_than_half_its_packings_are(steady, quasi_static):
    # constructed members (ok runs that differ only in their quasi-static flag): one packing's
    # kinetic burst does not make the state point's loading rate too fast, a half does
    from pycal.ensemble import aggregate

    members = [{"status": "ok", "peak_load_kN": 10.0 + k, "peak_displacement_mm": 0.5,
                "quasi_static": q, "valid": q} for k, q in enumerate(steady)]
    out = aggregate(members, list(range(1, len(members) + 1)), 1.0)
    assert out["quasi_static"] is quasi_static
    assert out["quasi_static_fraction"] == sum(steady) / len(steady)
    assert out["valid_fraction"] == sum(steady) / len(steady)   # no member is averaged away


@pytest.mark.parametrize(("valid", "counted"), [
    # 3 valid of 4: the mean of those 3; 2 of 4 (or of 8): no mean; 3 of 8: the 3
    ([True, True, False, True], [0, 1, 3]), ([True, False, False, True], None),
    ([False, True, False, False] * 2, None),
    ([True, False, True, False, False, True, False, False], [0, 2, 5]),
    # fewer than 3 packings are no lab's mean: every member, valid or not
    ([False, True], [0, 1]), ([False], [0])])
def test_a_lab_s_mean_is_the_mean_of_three_valid_tests_or_more(valid, counted):
    """Constructed members whose loads are 10, 11, ... kN: with lab_mean the ensemble's mean,
    se and count are those of its valid members (recomputed here), None below 3 valid tests;
    the valid fraction still counts every member."""
    from pycal.ensemble import aggregate

    members = [{"status": "ok", "peak_load_kN": 10.0 + k, "peak_displacement_mm": 0.5 + k / 10,
                "quasi_static": True, "valid": v} for k, v in enumerate(valid)]
    out = aggregate(members, list(range(1, len(members) + 1)), 1.0, lab_mean=True)
    assert out["valid_fraction"] == sum(valid) / len(valid)
    if counted is None:
        assert out["peak_load_kN"] is None and out["counts"]["peak_load_kN"] == 0
        return
    loads = [10.0 + k for k in counted]
    assert out["peak_load_kN"] == pytest.approx(np.mean(loads))
    assert out["counts"]["peak_load_kN"] == len(loads)
    if len(loads) > 1:
        assert out["peak_load_se_kN"] == pytest.approx(np.std(loads, ddof=1) / np.sqrt(len(loads)))
    assert [m["counted"] for m in out["members"]] == [k in counted for k in range(len(valid))]
