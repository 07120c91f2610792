"""Faults and the run store: nothing lost, nothing half-written taken for finished."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from pycal import run as run_module
from pycal.render import SHIPPED_TEMPLATES
from pycal.run import run_key, run_study
from pycal.store import Store
from pycal.study import load_study
from pycal.sweep import design, run_points, table_rows

from .conftest import ROOT, SMALL, pycal

SLOW = {"E_c": 9.0, "kn_ks": 1.0, "mu": 1.0, "sigma_c": 30.0, "tau_c": 45.0}


def _slow_study(tmp_path, speed=0.05, name="faults"):
    """The small disc loaded 4x slower (runs of ~4 s, long enough to be killed mid-run)."""
    raw = yaml.safe_load(SMALL.read_text())
    raw["name"] = name
    raw["loading"]["platen_speed_m_s"] = speed
    raw["steps"] = {"sigma_c": 5.0}
    path = tmp_path / name / "study.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(raw))
    return path


def _runs(root: Path) -> dict:
    """Finished runs in a store: key -> result.json mtime."""
    return {p.name: (p / "result.json").stat().st_mtime_ns for p in root.iterdir()
            if p.is_dir() and (p / "result.json").exists()}


def _unfinished(root: Path) -> list:
    skip = {".tmp", "specimens", "sweeps", "calibrations", "bench"}
    return [p for p in root.iterdir() if p.is_dir() and p.name not in skip
            and not (p / "result.json").exists()]


def test_lammps_error_mid_run_is_failed_and_the_sweep_goes_on(tmp_path, monkeypatch):
    broken = tmp_path / "templates"
    shutil.copytree(SHIPPED_TEMPLATES, broken)
    # between the two runs of decks/small's two-speed loading (templates/run.lmp.j2): after
    # the fast one, before the slow one
    deck = broken / "run.lmp.j2"
    text = deck.read_text()
    marker = "run             ${last_step} upto\n"
    fast_run = text.index(marker) + len(marker)
    deck.write_text(text[:fast_run] + 'if "${sigma_c} > 34" then "this_is_not_a_lammps_command"\n'
                    + text[fast_run:])
    monkeypatch.setenv("PYCAL_TEMPLATES", str(broken))
    study = load_study(SMALL)
    points = design(study.initial.as_dict(), {"sigma_c": 5.0}, ["sigma_c"])
    rows = table_rows(points, run_points(study, points, Store(tmp_path / "runs"), workers=2,
                                         progress=False))
    status = {r["sigma_c"]: r["status"] for r in rows}
    assert status == {30.0: "ok", 20.0: "ok", 25.0: "ok", 35.0: "failed", 40.0: "failed"}
    failed = json.loads((Path(rows[3]["run_dir"]) / "result.json").read_text())
    assert "this_is_not_a_lammps_command" in failed["reason"]
    assert "last lines of log.lammps" in failed["reason"]


def _kill_first_worker(store_root: Path, killed: list, stop: threading.Event):
    while not stop.is_set():
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
                cwd = os.readlink(f"/proc/{pid}/cwd")
            except OSError:
                continue
            # a served worker is busy with this store's run while its folder is in the store
            if b"pycal.worker" in cmd and cwd.startswith(str(store_root)):
                time.sleep(0.5)                       # well into the run
                if not os.readlink(f"/proc/{pid}/cwd").startswith(str(store_root)):
                    continue                          # that run ended: the next one
                os.kill(int(pid), signal.SIGKILL)
                killed.append(pid)
                return
        time.sleep(0.05)


@pytest.mark.slow
def test_worker_killed_mid_run_is_reported_and_recomputed(tmp_path):
    study = load_study(_slow_study(tmp_path))
    store = Store(tmp_path / "runs")
    points = design(study.initial.as_dict(), study.steps, ["sigma_c"])
    killed, stop = [], threading.Event()
    killer = threading.Thread(target=_kill_first_worker, args=(store.root, killed, stop))
    killer.start()
    results = run_points(study, points, store, workers=2, progress=False)
    stop.set()
    killer.join()
    assert len(killed) == 1
    statuses = [r["status"] for r in results]
    assert statuses.count("failed") == 1 and statuses.count("ok") == len(points) - 1
    dead = results[statuses.index("failed")]
    assert "signal 9" in dead["reason"] and dead["run_dir"] is None
    again = run_points(study, points, store, workers=2, progress=False)
    assert [r["status"] for r in again] == ["ok"] * len(points)
    assert sum(not r["cached"] for r in again) == 1      # only the killed run is recomputed


@pytest.mark.slow
def test_driver_killed_mid_sweep_resumes_without_loss(tmp_path, store_root):
    path = _slow_study(tmp_path, name="resume")
    root = tmp_path / "runs"
    env = {**os.environ, "PYCAL_RUNS": str(root)}
    proc = subprocess.Popen([sys.executable, "-m", "pycal.cli", "sweep", str(path), "--workers",
                             "1"], cwd=ROOT, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and not (root.exists() and len(_runs(root)) >= 1):
        time.sleep(0.1)
    time.sleep(1.0)                                  # the second run is now half-done
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _runs(root)
    assert 1 <= len(before) < 5
    assert not _unfinished(root)                     # nothing half-written in the store
    done = subprocess.run([sys.executable, "-m", "pycal.cli", "sweep", str(path)], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    after = _runs(root)
    assert len(after) == 5
    for key, mtime in before.items():                # finished runs were kept, not redone
        assert after[key] == mtime


@pytest.mark.slow
def test_two_sweeps_on_one_store_at_once(tmp_path):
    path = _slow_study(tmp_path, speed=0.2, name="twins")
    root = tmp_path / "runs"
    env = {**os.environ, "PYCAL_RUNS": str(root)}
    procs = [subprocess.Popen([sys.executable, "-m", "pycal.cli", "sweep", str(path),
                               "--workers", "1"], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    runs = _runs(root)
    assert len(runs) == 5 and not _unfinished(root)
    for key in runs:
        json.loads((root / key / "result.json").read_text())     # every result readable
    import csv
    with open(next((root / "sweeps").glob("twins-*/sweep.csv")), newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 5 and [r["status"] for r in rows] == ["ok"] * 5
    for row in rows:            # each row is the stored run's own peak, to the digit
        stored = json.loads((Path(row["run_dir"]) / "result.json").read_text())
        assert float(row["peak_load_kN"]) == stored["peak_load_kN"]
        assert float(row["peak_displacement_mm"]) == stored["peak_displacement_mm"]


def test_wall_clock_limit_gives_timeout_and_stores_nothing(tmp_path, store_root):
    path = _slow_study(tmp_path, speed=0.01, name="slow")       # a ~20 s run
    before = _runs(store_root) if store_root.exists() else {}
    proc = pycal("run", path, "--json", "--set", "numerics.wall_limit_s=1")
    assert proc.returncode == 1
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["status"] == "timeout" and result["run_dir"] is None
    # a run stopped by the wall clock is a failed run, never a peak: it reports none
    assert result.get("peak_load_kN") is None and result.get("peak_displacement_mm") is None
    assert result["wall_s"] < 15
    assert _runs(store_root) == before


def test_half_written_run_folder_is_not_taken_for_finished(tmp_path, small_study):
    store = Store(tmp_path)
    stale = store.path(run_key(small_study))
    stale.mkdir(parents=True)
    (stale / "curve.csv").write_text("half a curve")
    result = run_study(small_study, store)
    assert not result["cached"] and result["status"] == "ok"
    assert json.loads((stale / "result.json").read_text())["key"] == result["key"]


# ---- reproducibility: the same state gives the same key; any change gives another -------------

def test_run_key_changes_with_every_field_family(small_study, tmp_path, monkeypatch):
    base = run_key(small_study)
    assert run_key(load_study(SMALL)) == base                       # same study, same key
    changed = {
        "specimen": replace(small_study, specimen=replace(small_study.specimen, seed=7)),
        "microparameters": small_study.with_microparameters(sigma_c=31.0),
        "moment factor": small_study.with_microparameters(beta=0.5),
        "numerics": replace(small_study, numerics=replace(small_study.numerics,
                                                          timestep_factor=0.15)),
        "loading": replace(small_study, loading=replace(small_study.loading,
                                                        platen_speed_m_s=0.3)),
    }
    keys = {family: run_key(s) for family, s in changed.items()}
    templates = tmp_path / "templates"
    shutil.copytree(SHIPPED_TEMPLATES, templates)
    (templates / "in.brazilian.j2").write_text((templates / "in.brazilian.j2").read_text()
                                               + "# a changed template\n")
    monkeypatch.setenv("PYCAL_TEMPLATES", str(templates))
    keys["template"] = run_key(small_study)
    # the mapping checks' deck is not part of a Brazilian run: changing it keeps the key
    shutil.copy(SHIPPED_TEMPLATES / "in.brazilian.j2", templates / "in.brazilian.j2")
    (templates / "in.mapping.j2").write_text("# a changed mapping check\n")
    assert run_key(small_study) == base
    monkeypatch.delenv("PYCAL_TEMPLATES")
    monkeypatch.setattr(run_module, "lammps_info", lambda: {"version": 20990101,
                                                            "package": "other"})
    keys["lammps version"] = run_key(small_study)
    monkeypatch.setattr(run_module, "__version__", "0.0.0-other")
    keys["pycal version"] = run_key(small_study)
    monkeypatch.undo()
    monkeypatch.setattr(run_module, "POSTPROCESS_VERSION", run_module.POSTPROCESS_VERSION + 1)
    keys["result rules"] = run_key(small_study)
    assert base not in keys.values()
    assert len(set(keys.values())) == len(keys)


@pytest.mark.parametrize("limit_field", ["wall_limit_s", "max_particles"])
def test_limits_do_not_change_the_key(small_study, limit_field):
    bigger = replace(small_study, numerics=replace(small_study.numerics, **{
        limit_field: getattr(small_study.numerics, limit_field) * 2}))
    assert run_key(bigger) == run_key(small_study)


def test_an_unreachable_scheduler_is_one_line_and_exit_1(store_root):
    # nothing listens on loopback port 1: refused at once, or given up after the 2 s asked for
    import time

    start = time.perf_counter()
    proc = pycal("sweep", SMALL, "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "2")
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the Dask scheduler at tcp://127.0.0.1:1" in lines[0]
    assert time.perf_counter() - start < 20       # not Dask's own 30 s wait, nor a traceback


# ---- the served worker (run.execute, pycal/worker.py) ----------------------------------------

def test_a_served_deck_runs_in_a_new_lammps_instance_of_its_own(tmp_path):
    """Two decks one after another on one served worker, each defining the index variable
    `leak` and printing it: an index variable keeps its first value in one LAMMPS instance, so
    the second deck prints its own value only if it has an instance of its own."""
    printed = []
    for value in ("first", "second"):
        folder = tmp_path / value
        folder.mkdir()
        (folder / "in.leak").write_text(f'variable leak index {value}\n'
                                        'print "${leak}" file leak.txt\n')
        assert run_module.execute(folder, 60.0, deck="in.leak") == ("done", "")
        printed.append((folder / "leak.txt").read_text().strip())
    assert printed == ["first", "second"]


def test_a_served_run_is_the_one_shot_worker_s_bit_for_bit(tmp_path, store):
    """The small disc's deck run by a one-shot worker (`python -m pycal.worker FOLDER DECK`,
    a fresh process) and twice on served workers that ran other decks before: curve.txt, as
    LAMMPS wrote it, is the same bytes each time."""
    study = load_study(SMALL).with_microparameters(E_c=8.5)
    first = Path(run_study(study, store)["run_dir"])      # served, maybe after other decks
    deck = tmp_path / "deck"
    shutil.copytree(first, deck)
    (deck / "curve.txt").unlink()
    subprocess.run([sys.executable, "-m", "pycal.worker", str(deck), "in.brazilian"],
                   check=True, timeout=300)
    one_shot = (deck / "curve.txt").read_bytes()
    assert one_shot == (first / "curve.txt").read_bytes()
    (deck / "curve.txt").unlink()
    assert run_module.execute(deck, 300.0, "in.brazilian")[0] == "done"
    assert (deck / "curve.txt").read_bytes() == one_shot


def test_a_served_worker_is_replaced_after_its_runs(tmp_path, monkeypatch):
    """With RUNS_PER_WORKER at 2, the third deck runs on a new worker process: each deck
    prints its worker's process id (the parent of the shell LAMMPS starts)."""
    monkeypatch.setattr(run_module, "RUNS_PER_WORKER", 2)
    monkeypatch.setattr(run_module, "_IDLE", [])
    pids = []
    for k in range(3):
        folder = tmp_path / str(k)
        folder.mkdir()
        (folder / "in.pid").write_text('shell "echo $PPID > pid.txt"\n')
        assert run_module.execute(folder, 60.0, deck="in.pid")[0] == "done"
        pids.append((folder / "pid.txt").read_text().strip())
    run_module._stop_idle()        # the test's own idle worker, before its list is put back
    assert pids[0] == pids[1] != pids[2], pids
