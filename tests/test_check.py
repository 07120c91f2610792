"""The way in: `pycal init` writes a study known to calibrate, `pycal check` validates a study
as calibrate does and plans the runs it makes, and a misspelt key is named with its nearest."""

from __future__ import annotations

import dataclasses
import json
import re

import pytest

from pycal.study import load_study

from .conftest import ROOT, pycal
from .test_calibrate import _tiny_quick

SECTIONS = ("specimen", "loading", "numerics", "initial", "steps", "fixed", "constraints",
            "target", "calibration")


@pytest.mark.parametrize(("flags", "deck"), [((), "c35"), (("--compression",), "c35-joint")])
def test_init_writes_the_shipped_study_it_names(tmp_path, flags, deck):
    """As written, init's study is the shipped deck's (c35-joint's without its predictions),
    section for section, under the folder's name: a study known to calibrate."""
    path = tmp_path / "mylab" / "study.yaml"
    proc = pycal("init", path, *flags, check=True)
    assert str(path) in proc.stdout
    mine, shipped = load_study(path), load_study(ROOT / "decks" / deck / "study.yaml")
    assert mine.name == "mylab" and not mine.predictions
    for section in SECTIONS:
        assert getattr(mine, section) == getattr(shipped, section), section
    assert [(n, dataclasses.replace(t, name="", path=None)) for n, t in mine.tests] == [
        (n, dataclasses.replace(t, name="", path=None)) for n, t in shipped.tests]
    # every value the user must replace is marked, and each choice names its page
    text = path.read_text()
    assert text.count("your lab") >= 6 and "docs/model.md" in text


def test_init_small_writes_the_quick_twin_under_the_folder_s_name(tmp_path):
    path = tmp_path / "tiny" / "study.yaml"
    pycal("init", path, "--small", check=True)
    mine, shipped = load_study(path), load_study(ROOT / "decks" / "quick" / "study.yaml")
    assert mine.name == "tiny"
    for section in SECTIONS:
        assert getattr(mine, section) == getattr(shipped, section), section
    both = pycal("init", tmp_path / "both.yaml", "--small", "--compression")
    assert both.returncode == 2 and len(both.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "both.yaml").exists()


def test_init_refuses_to_overwrite_a_study(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\n")
    proc = pycal("init", path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert str(path) in proc.stderr and "exists" in proc.stderr
    assert path.read_text() == "name: mine\n"


@pytest.mark.slow
def test_check_plans_the_runs_the_calibration_then_makes(tmp_path):
    """On the tiny twin: the runs the calibration read (its summary's runs_used) lie in the
    range `pycal check` planned, and check's timed run at X0 is the calibration's first, read
    back from the store (it starts one run fewer than it reads)."""
    store = tmp_path / "runs"
    path = _tiny_quick(tmp_path, "planned")
    proc = pycal("check", path, "--workers", "2", store=store, check=True)
    fewest, most = map(int, re.search(r"total\s+(\d+)-(\d+)", proc.stdout).groups())
    assert re.search(r"one run at X0 .*: quick \d+\.\d s", proc.stdout), proc.stdout
    assert re.search(r"expected: \d+-\d+ s of runs on 2 workers", proc.stdout), proc.stdout
    out = json.loads(pycal("calibrate", path, "--json", "--workers", "2", store=store,
                           check=True).stdout.strip().splitlines()[-1])
    assert fewest <= out["runs_used"] <= most, (fewest, out["runs_used"], most)
    assert out["runs"] == out["runs_used"] - 1


def test_check_refuses_what_calibrate_refuses_before_any_run(tmp_path):
    """A study without a target runs (`pycal run`) but cannot calibrate: check says so, as
    calibrate would, in one line with exit 2, and runs nothing."""
    raw = (ROOT / "decks" / "c35" / "study.yaml").read_text()
    path = tmp_path / "bare" / "study.yaml"
    path.parent.mkdir()
    path.write_text(re.sub(r"target:\n(  .*\n)+", "", raw))
    store = tmp_path / "runs"
    proc = pycal("check", path, store=store)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "target" in proc.stderr and "missing" in proc.stderr
    assert not store.exists()
