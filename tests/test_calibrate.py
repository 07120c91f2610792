"""Calibration on the small disc with the real LAMMPS: a twin experiment, and Dask."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pycal.calibrate import Calibration
from pycal.run import run_study
from pycal.store import Store
from pycal.study import load_study
from pycal.sweep import design, run_points, table_rows

from .conftest import SMALL, pycal

TRUTH = {"E_c": 6.0, "kn_ks": 1.2, "mu": 1.0, "sigma_c": 22.0, "tau_c": 40.0}


def _twin_study(tmp_path, store, steps):
    truth = run_study(load_study(SMALL).with_microparameters(**TRUTH), store)
    assert truth["status"] == "ok"
    raw = yaml.safe_load(SMALL.read_text())
    raw.update(name="twin", steps=steps,
               target={"peak_load_kN": truth["peak_load_kN"],
                       "peak_displacement_mm": truth["peak_displacement_mm"]},
               calibration={"iterations": 4, "tolerance_percent": 2.0})
    # Table-2-like start: PFC-scale strengths, ten times what this disc needs
    raw["initial"] = {"E_c": 9.0, "kn_ks": 1.0, "mu": 1.0, "sigma_c": 200.0, "tau_c": 300.0}
    path = tmp_path / "twin" / "study.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(raw))
    return path, truth


def test_twin_experiment_recovers_the_target(tmp_path, store):
    path, truth = _twin_study(tmp_path, store, {"E_c": 2.0, "kn_ks": 0.1, "sigma_c": 20.0,
                                                "tau_c": 50.0})
    summary = Calibration(load_study(path), store, workers=2, progress=False).run()
    # the study's tolerance: 2 % on both the peak load and the displacement at peak
    assert summary["converged"], summary
    assert summary["error_percent"]["load"] <= 2.0
    assert summary["error_percent"]["displacement"] <= 2.0
    assert summary["runs"] <= 25
    # the jump moved the strengths by an order of magnitude toward the truth
    assert summary["jump"]["to"]["sigma_c"] < 0.3 * 200.0


def test_cli_calibrate_json_and_report(tmp_path, store_root):
    path, _ = _twin_study(tmp_path, Store(store_root), {"E_c": 2.0, "sigma_c": 20.0})
    proc = pycal("calibrate", path, "--json", "--workers", "2")
    assert proc.returncode in (0, 1), proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("estimate", "verified", "error_percent", "iterations", "runs", "wall_s",
                "report"):
        assert key in out
    report = Path(out["report"])
    text = report.read_text()
    assert "Table 4 analogue" in text and "Table 3 analogue" in text
    for png in ("curves.png", "fit.png", "history.png", "cracks.png"):
        assert (report.parent / png).stat().st_size > 1000


def test_dask_cluster_gives_the_same_table_as_the_local_pool(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    study = load_study(SMALL)
    points = design(study.initial.as_dict(), {"sigma_c": 5.0}, ["sigma_c"])
    local = table_rows(points, run_points(study, points, Store(tmp_path / "local"), workers=2,
                                          progress=False))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = table_rows(points, run_points(study, points, Store(tmp_path / "dask"),
                                               scheduler=cluster.scheduler_address,
                                               progress=False))
    assert [r["status"] for r in remote] == ["ok"] * len(points)
    for a, b in zip(local, remote, strict=True):
        # separate stores, so both computed every run: deterministic runs agree exactly
        assert a["peak_load_kN"] == b["peak_load_kN"]
        assert a["peak_displacement_mm"] == b["peak_displacement_mm"]
