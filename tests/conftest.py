"""Shared fixtures: one run store per test session (per pytest-xdist worker), one packing folder
for the whole session, and the small disc run once; the one reader of a run's curve.csv by its
column names; and the heavy test files first, so that two workers finish together."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from pycal.run import run_study
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
SMALL = ROOT / "decks" / "small" / "study.yaml"
C35 = ROOT / "decks" / "c35" / "study.yaml"


def curve_columns(run_dir: str) -> dict[str, np.ndarray]:
    """curve.csv's columns by their header names, read without pycal."""
    with open(Path(run_dir) / "curve.csv") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, k] for k, name in enumerate(rows[0])}


def lammps_curve(path: Path) -> np.ndarray:
    """curve.txt as LAMMPS wrote it, less the sample written twice where the bearings switch to
    the quasi-static speed (the end of the fast run and the start of the slow one share a
    step); a one-speed deck has no such sample."""
    curve = np.loadtxt(path, comments="#", ndmin=2)
    repeat = np.flatnonzero(curve[1:, 0] == curve[:-1, 0]) + 1
    assert len(repeat) <= 1, repeat          # one switch at most
    return np.delete(curve, repeat, axis=0)


def write_study(tmp_path: Path, raw: dict, folder: str = "study") -> Path:
    """`raw` as tmp_path/folder/study.yaml (a study's folder stands for it)."""
    path = tmp_path / folder / "study.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(raw))
    return path


# a small compression rectangle's study, the base of the one-key refusals below
SMALL_RECTANGLE = {"name": "x", "scene": "compression",
                   "specimen": {"width_mm": 20, "height_mm": 40},
                   "initial": {"E_c": 9, "kn_ks": 1, "mu": 1, "sigma_c": 30, "tau_c": 45}}


def refusal(tmp_path: Path, raw: dict, folder: str = "study") -> tuple[Path, str]:
    """`pycal run` on `raw` written as a study: its path and the one line it was refused with
    (exit 2)."""
    path = write_study(tmp_path, raw, folder)
    out = pycal("run", path)
    assert out.returncode == 2, out.stdout + out.stderr
    return path, out.stderr.strip()


@pytest.fixture(scope="session", autouse=True)
def shared_packings(tmp_path_factory) -> Path:
    """One packing folder (PYCAL_PACKINGS) for the session's two xdist workers and every store
    a test makes: a packing depends on its specimen alone, and the suite's stores built 104
    packings of 54 kinds, 0.6-0.8 s a small one. The runs stay in each test's own store."""
    base = tmp_path_factory.getbasetemp()
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "packings"
    root.mkdir(exist_ok=True)
    os.environ["PYCAL_PACKINGS"] = str(root)
    return root


@pytest.fixture(scope="session")
def store_root(tmp_path_factory) -> Path:
    """The session store. Under pytest-xdist (`make test` runs two workers, one test file each
    at a time) each worker has its own, so a test that checks that bad input wrote nothing sees
    only its own worker's runs."""
    root = tmp_path_factory.mktemp("runs")
    os.environ["PYCAL_RUNS"] = str(root)     # the CLI in subprocesses uses the same store
    return root


@pytest.fixture(scope="session")
def store(store_root) -> Store:
    return Store(store_root)


@pytest.fixture(scope="session")
def small_study():
    return load_study(SMALL)


@pytest.fixture(scope="session")
def small_result(small_study, store) -> dict:
    """The small disc at its initial microparameters, run once per session."""
    return run_study(small_study, store)


def pycal(*args, cwd=ROOT, check=False, store: Path | None = None
          ) -> subprocess.CompletedProcess:
    """Run the real `pycal` command line (a subprocess, as a user would), on the session's
    store or on `store`."""
    env = {**os.environ, **({"PYCAL_RUNS": str(store)} if store is not None else {})}
    proc = subprocess.run([sys.executable, "-m", "pycal.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, env=env, timeout=1800)
    if check and proc.returncode != 0:
        raise AssertionError(f"pycal {' '.join(map(str, args))} failed:\n{proc.stderr}")
    return proc


# the files whose tests take longest (the suite's twins, the calibrations, the README's tours)
# start first: `--dist loadfile --no-loadscope-reorder` (the Makefile) hands out files in
# collection order, and a long file last would leave one worker idle while the other runs it
# (without the flag xdist orders the files by their number of tests, whatever this says)
HEAVY_FIRST = ("test_joint.py", "test_calibrate.py", "test_readme.py", "test_jump_battery.py",
               "test_hard_cases.py")


def pytest_collection_modifyitems(items):
    def rank(item):
        name = item.path.name
        return HEAVY_FIRST.index(name) if name in HEAVY_FIRST else len(HEAVY_FIRST)
    items.sort(key=rank)          # stable: each file keeps its own order
