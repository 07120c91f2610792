"""The way out: `pycal export` and `pycal specimen` hand the calibrated material to a user's own
deck. For each of pycal's scenes, the specimen of that scene's outline carries the same discs,
bonds and bond coefficients as pycal's own render of the scene at the estimate, and the
material's every command is a line of that deck."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from pycal.scene import scene_of
from pycal.specimen import build_packing
from pycal.study import load_study

from .conftest import ROOT, pycal
from .test_calibrate import _tiny_quick

# each scene's small deck (the tiny calibration's radii, porosity, density and numerics) and
# the `pycal specimen` outline that is its specimen's
SCENES = {"brazilian": ("quick", ["--disc", "30"]),
          "compression": ("small-compression", ["--rectangle", "20", "40"]),
          "tension": ("small-tension", ["--rectangle", "20", "40"]),
          "bending": ("small-bending", ["--rectangle", "80", "20"]),
          "biaxial": ("small-biaxial", ["--rectangle", "20", "40"])}


@pytest.fixture(scope="module")
def calibration(tmp_path_factory) -> Path:
    """A finished tiny calibration of decks/quick (about 15 small-disc runs)."""
    tmp = tmp_path_factory.mktemp("export")
    path = _tiny_quick(tmp, "tiny")
    out = json.loads(pycal("calibrate", path, "--json", "--workers", "2", store=tmp / "runs",
                           check=True).stdout.strip().splitlines()[-1])
    assert out["converged"]
    return Path(out["report"]).parent


def _section(text: str, name: str) -> str:
    """A data file's section (Atoms, Bonds): its rows up to the next blank-line-led title."""
    return re.search(rf"^{name}\b.*?\n\n(.*?)(?:\n\n[A-Z]|\Z)", text, re.S | re.M).group(1)


def _commands(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip() and not line.startswith("#")]


@pytest.mark.slow
@pytest.mark.parametrize("scene", list(SCENES))
def test_a_specimen_of_a_scene_s_outline_is_pycal_s_own_render(scene, calibration, tmp_path):
    deck, outline = SCENES[scene]
    out = tmp_path / "mine"
    pycal("specimen", calibration, "-o", out, *outline, check=True)
    summary = json.loads((calibration / "summary.json").read_text())
    study = load_study(ROOT / "decks" / deck / "study.yaml").with_microparameters(
        **summary["estimate"])
    assert study.scene == scene
    own = tmp_path / "pycal"
    scene_of(study).render(study, build_packing(study.specimen), own)
    mine_data, own_data = (out / "specimen.data").read_text(), (own / "specimen.data").read_text()
    for section in ("Atoms", "Bonds"):
        assert _section(mine_data, section) == _section(own_data, section), section
    mine_bonds, own_bonds = ((f / "bonds.lmp").read_text() for f in (out, own))
    assert _commands(mine_bonds) == _commands(own_bonds)
    assert len(_commands(own_bonds)) == len(_section(own_data, "Bonds").splitlines())
    # every command of material.lmp is the deck's own, in the deck's order
    deck_lines = _commands((own / scene_of(study).deck_name).read_text())
    material = _commands((out / "material.lmp").read_text())
    at = [deck_lines.index(line) for line in material]
    assert at == sorted(at) and len(material) > 20


@pytest.mark.slow
def test_export_refuses_a_calibration_whose_study_has_changed(calibration, tmp_path):
    summary = json.loads((calibration / "summary.json").read_text())
    study = Path(summary["study"])
    text = study.read_text()
    try:
        study.write_text(text.replace("ensemble: 2", "ensemble: 3"))
        proc = pycal("export", calibration, "-o", tmp_path / "out")
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
        assert "calibration_key" in proc.stderr and "changed" in proc.stderr
        assert not (tmp_path / "out").exists()
    finally:
        study.write_text(text)
    pycal("export", calibration, "-o", tmp_path / "out", check=True)
    material = (tmp_path / "out" / "material.lmp").read_text()
    for p, value in summary["estimate"].items():
        if p == "strength_scatter" and value == 0:
            continue              # a deck without a scatter has no such variable
        assert re.search(rf"^variable {p} +index {value:.12g} ", material, re.M), p
    assert summary["calibration_key"] in material


def _beam_peak_kN(calibration: Path, folder: Path, *notch: str) -> float:
    """The example deck (examples/notched-beam/in.notched) on an 80 x 20 mm beam of the tiny
    calibration, its supports 60 mm apart, its roller at 0.05 m/s (five times the example's:
    what is claimed is an ordering of peaks, not their values): the peak of its curve.txt."""
    import shutil
    import subprocess

    import numpy as np

    from pycal.lammps_env import lmp_command

    pycal("specimen", calibration, "-o", folder, "--rectangle", "80", "20", *notch, check=True)
    shutil.copy(ROOT / "examples" / "notched-beam" / "in.notched", folder)
    proc = subprocess.run([lmp_command(), "-var", "half_span", "0.03", "-var", "R", "0.004",
                           "-var", "speed", "0.05",
                           "-var", "travel_max_mm", "0.3", "-in", "in.notched"], cwd=folder,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:]
    travel, load = np.loadtxt(folder / "curve.txt", comments="#", unpack=True)
    peak = int(np.argmax(load))
    assert load[peak] > 0 and load[-1] < 0.5 * load[peak]      # it peaked and broke
    return float(load[peak])


@pytest.mark.slow
def test_the_notched_beam_example_runs_on_pycal_s_files_and_its_notch_weakens_the_beam(
        calibration, tmp_path):
    """A user's deck on `pycal specimen`'s files: the same beam and packing with a notch of a
    sixth of its depth peaks lower than without (its ligament is 5/6 of the depth: a section
    modulus (5/6)^2 = 0.69 of the whole, before any stress concentration)."""
    plain = _beam_peak_kN(calibration, tmp_path / "plain")
    notched = _beam_peak_kN(calibration, tmp_path / "notched", "--notch", "3.33", "1.5")
    assert notched < 0.9 * plain, (notched, plain)


@pytest.mark.slow
def test_a_polygon_specimen_keeps_the_discs_wholly_inside_it(calibration, tmp_path):
    """A right triangle, legs 60 and 40 mm: every disc of specimen.data lies inside it by at
    least its radius (recomputed here from the legs: x, y >= r and the hypotenuse's distance
    (a b - b x - a y) / sqrt(a^2 + b^2) >= r, in the triangle's own frame), every bond joins
    two of them, and the discs are 30-50 % of those a full 60 x 40 rectangle holds: the triangle
    is half its area, less the discs its edges cut (measured: 0.45)."""
    import numpy as np

    vertices = tmp_path / "triangle.txt"
    vertices.write_text("# a right triangle, mm\n0 0\n60 0\n0 40\n")
    out = tmp_path / "tri"
    pycal("specimen", calibration, "-o", out, "--polygon", vertices, check=True)
    data = (out / "specimen.data").read_text()
    atoms = np.array([[float(v) for v in line.split()]
                      for line in _section(data, "Atoms").splitlines()])
    bonds = np.array([[int(v) for v in line.split()]
                      for line in _section(data, "Bonds").splitlines()])
    # the packing is centred on the triangle's bounding box: back to the triangle's frame, mm
    x, y, r = atoms[:, 5] * 1e3 + 30, atoms[:, 6] * 1e3 + 20, atoms[:, 3] * 1e3 / 2
    a, b = 60.0, 40.0
    assert (x >= r - 1e-9).all() and (y >= r - 1e-9).all()
    assert ((a * b - b * x - a * y) / np.hypot(a, b) >= r - 1e-9).all()
    assert set(np.unique(bonds[:, 2:])) == set(range(1, len(atoms) + 1))
    full = tmp_path / "rect"
    pycal("specimen", calibration, "-o", full, "--rectangle", "60", "40", check=True)
    whole = len(_section((full / "specimen.data").read_text(), "Atoms").splitlines())
    assert 0.3 * whole < len(atoms) < 0.5 * whole, (len(atoms), whole)


def test_a_bad_polygon_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "two.txt"
    bad.write_text("0 0\n10 zero\n")
    proc = pycal("specimen", tmp_path, "-o", tmp_path / "out", "--polygon", bad)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert str(bad) in proc.stderr and "line 2" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_finished_calibration_writes_its_estimate_as_a_study_s_initial(calibration, tmp_path):
    """estimate.yaml, pasted over a study's initial:, validates and holds the summary's
    estimate to its 6 digits."""
    summary = json.loads((calibration / "summary.json").read_text())
    snippet = yaml.safe_load((calibration / "estimate.yaml").read_text())
    raw = yaml.safe_load((ROOT / "decks" / "quick" / "study.yaml").read_text())
    raw["initial"] = snippet["initial"]
    path = tmp_path / "pasted" / "study.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(raw))
    pasted = load_study(path).initial.as_dict()
    assert set(snippet["initial"]) == {"E_c", "kn_ks", "mu", "sigma_c", "tau_c", "beta"}
    for p in snippet["initial"]:
        # %.6g rounds to half a unit of the 6th digit: 5e-6 of the value at most
        assert pasted[p] == pytest.approx(summary["estimate"][p], rel=5e-6), p


def test_a_specimen_at_other_radii_warns_and_is_built_at_them(calibration, tmp_path):
    """--radii builds the outline at those radii (the data file's diameters say so) and warns
    in one line; at the calibrated radii it is silent."""
    out = pycal("specimen", calibration, "-o", tmp_path / "fine", "--rectangle", "20", "40",
                "--radii", "0.5", "1.0", check=True)
    assert out.stderr.count("\n") == 1 and "pycal: warning: radii 0.5-1 mm are not the " \
        "calibrated" in out.stderr
    atoms = _section((tmp_path / "fine" / "specimen.data").read_text(), "Atoms")
    diameters = [float(line.split()[3]) for line in atoms.splitlines()]
    # radii drawn in 0.5-1 mm: no diameter above 2 mm, and the trimming of the jammed
    # packing's overlaps shrinks a few (measured: the smallest 0.937 mm), never to 0.9 mm;
    # the calibrated radii (decks/quick's 0.75-1.5 mm) would put the median near 2.25 mm
    assert 0.9e-3 <= min(diameters) and max(diameters) <= 2.0e-3 + 1e-12
    assert np.median(diameters) == pytest.approx(1.5e-3, rel=0.05)
    summary = json.loads((calibration / "summary.json").read_text())
    study = load_study(summary["study"])
    r = study.specimen
    same = pycal("specimen", calibration, "-o", tmp_path / "same", "--rectangle", "20", "40",
                 "--radii", f"{r.radius_min_mm:g}", f"{r.radius_max_mm:g}", check=True)
    assert same.stderr == ""


@pytest.mark.slow
def test_a_user_deck_on_pycal_s_files_gives_pycal_s_own_curve(calibration, tmp_path):
    """pycal's compression deck, rewritten as a user's: its microparameters and its
    interactions replaced by `include material.lmp` after read_data, on `pycal specimen`'s
    files for the scene's 20 x 40 mm outline. Run with plain lmp, it writes pycal's own curve
    to round-off."""
    import subprocess

    from pycal.lammps_env import lmp_command

    user = tmp_path / "user"
    pycal("specimen", calibration, "-o", user, "--rectangle", "20", "40", check=True)
    summary = json.loads((calibration / "summary.json").read_text())
    study = load_study(ROOT / "decks" / "small-compression" / "study.yaml").with_microparameters(
        **summary["estimate"])
    own = tmp_path / "pycal"
    scene_of(study).render(study, build_packing(study.specimen), own)
    deck = (own / "in.compression").read_text()
    cut = [deck.index(f"# ---- {name}") for name in (
        "microparameters", "loading", "set-up", "derived coefficients", "platens")]
    head, loading, setup, rest = (deck[: cut[0]], deck[cut[1]: cut[2]], deck[cut[2]: cut[3]],
                                  deck[cut[4]:])
    (user / "in.user").write_text(head + setup + "include         material.lmp\n\n" + loading
                                  + rest)
    for folder, name in ((own, "in.compression"), (user, "in.user")):
        proc = subprocess.run([lmp_command(), "-in", name], cwd=folder, capture_output=True,
                              text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout[-2000:]
    import numpy as np

    mine, theirs = (np.loadtxt(f / "curve.txt") for f in (user, own))
    assert mine.shape == theirs.shape and len(mine) > 50
    # the same discs, bonds and commands; only the box differs (the specimen's margin is not the
    # scene's), so LAMMPS bins the neighbours otherwise and sums the forces in another order:
    # measured 1.0e-8 of the peak at most along the curve, 1.8e-9 at the peak itself
    peak = theirs[:, 1].max()
    assert np.abs(mine[:, 1] - theirs[:, 1]).max() < 3e-8 * peak
