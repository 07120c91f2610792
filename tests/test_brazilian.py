"""The Brazilian test on the small disc, with the real LAMMPS: the jaws, the splitting load, how
it behaves. Every expectation is recomputed from the run's own files (curve.csv, the deck, the
data file) or derived by hand, never read back from the code's flags."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pycal.brazilian import judge_again, strip_indentation_mm, validity_rules
from pycal.run import run_study
from pycal.store import Store
from pycal.study import load_study

from .conftest import C35, SMALL, lammps_curve, pycal


def _curve(result) -> np.ndarray:
    return np.loadtxt(Path(result["run_dir"]) / "curve.csv", delimiter=",", skiprows=1)


def _csv(value):
    """curve.csv and cracks.csv keep 8 significant digits of what result.json holds in full."""
    return pytest.approx(value, rel=1e-7, abs=1e-12)


def test_peak_is_the_maximum_of_the_curve_and_the_run_stops_after_the_split(small_result):
    curve = _curve(small_result)
    peak = int(np.argmax(curve[:, 1]))
    assert small_result["peak_load_kN"] == _csv(curve[peak, 1])
    assert small_result["peak_displacement_mm"] == _csv(curve[peak, 5])   # the disc's own
    # the run went on past the maximum until the load had fallen 30 % (the study's drop), and
    # stopped within two samples of that (the halt fix checks every sample)
    below = np.flatnonzero(curve[peak:, 1] < 0.7 * curve[peak, 1])
    assert len(below) and peak + below[0] >= len(curve) - 2
    # splitting tensile strength 2 F / (pi D t) by hand: D = 30 mm, t = 15 mm
    assert small_result["splitting_strength_MPa"] == \
        _csv(2 * curve[peak, 1] * 1e3 / (math.pi * 0.030 * 0.015) / 1e6)


def test_first_break_and_first_drop_come_from_the_curve_and_the_cracks(small_result):
    curve = _curve(small_result)
    cracks = np.loadtxt(Path(small_result["run_dir"]) / "cracks.csv", delimiter=",",
                        skiprows=1, ndmin=2)
    first = cracks[:, 2].min()
    assert small_result["first_break_displacement_mm"] == _csv(first)
    assert small_result["first_break_load_kN"] == _csv(np.interp(first, curve[:, 0], curve[:, 1]))
    running = np.maximum.accumulate(curve[:, 1])
    drop = np.flatnonzero(curve[:, 1] < 0.95 * running)[0]
    assert small_result["first_drop_load_kN"] == _csv(curve[: drop + 1, 1].max())
    # bonds break before the peak: the first break comes at a lower load than the maximum
    assert small_result["first_break_load_kN"] < small_result["peak_load_kN"]


def test_a_stored_run_judged_again_with_its_own_rule_gives_its_own_verdict(small_result,
                                                                          small_study):
    # what the validity benchmarks lean on: the files of a run carry its verdict, and a band
    # just short of its crack start turns it into a start near a jaw
    rules = validity_rules(small_study)
    radius_mm = small_study.specimen.diameter_mm / 2
    again = judge_again(small_result["run_dir"], radius_mm, rules)
    for key in ("valid", "invalid_reason", "split_coverage", "centre_band_ratio"):
        assert again[key] == small_result[key], key
    # cracks.csv keeps 8 significant digits of a break's position
    assert math.isclose(again["initiation_y_mm"], small_result["initiation_y_mm"], rel_tol=1e-8)
    start = again["initiation_offset_ratio"]
    assert start is not None
    tighter = replace(rules, centre_band_ratio=0.99 * start)
    assert "the splitting crack started near" in judge_again(small_result["run_dir"], radius_mm,
                                                             tighter)["invalid_reason"]


def test_jaws_touch_the_disc_without_preload(small_result):
    """From the rendered deck and data file alone: each jaw circle holds every disc and
    touches the outermost one (gap zero to round-off), and the first sample's load is zero."""
    folder = Path(small_result["run_dir"])
    deck = (folder / "in.brazilian").read_text()
    value = {k: float(v) for k, v in re.findall(r"^variable\s+(\w+)\s+equal\s+([-\d.e+]+)\s",
                                                deck, re.M)}
    atoms = []
    data = (folder / "specimen.data").read_text().split("Atoms # bpm/sphere")[1]
    for line in data.split("Bonds")[0].strip().splitlines():
        _, _, _, diameter, _, x, y, _ = map(float, line.split())
        atoms.append((x, y, diameter / 2))
    x, y, r = np.array(atoms).T
    # the coordination (bonds per disc) a run reports is the data file's: two ends per bond
    # line over its atoms (rounded to 3 decimals in result.json)
    bonds = len(data.split("Bonds")[1].strip().splitlines())
    assert abs(small_result["coordination"] - 2 * bonds / len(atoms)) <= 5e-4
    rj = value["jaw_radius"]
    assert rj == 1.5 * 0.015                                 # ISRM: 1.5 times the disc radius
    for yc in (value["yc_top"], value["yc_bot"]):
        gap = rj - r - np.hypot(x, y - yc)                   # >= 0: inside without overlap
        # touching to round-off: the deck holds 12 significant digits of values near 0.02 m,
        # 1e-14 m each; the largest overlap measured is 5.5e-15 m (1.5e-6 N on the jaw)
        assert abs(gap.min()) < 1e-13
    curve = _curve(small_result)
    # at rest the jaws carry nothing: below 1e-6 of the peak (the measured 7e-10 kN is the
    # platen contact's round-off)
    assert abs(curve[0, 1]) < 1e-6 * curve[:, 1].max()


def test_top_and_bottom_jaws_carry_the_same_load_before_the_peak(small_result):
    # recomputed from the jaw columns over the rise to the peak (10-100 % of it): seed 1
    # measured a largest difference of 0.7 % of the load there; 2 % bounds it with room for
    # the ringing after single bond breaks, and a non-quasi-static run (2 m/s) shows 17 %
    curve = _curve(small_result)
    peak = int(np.argmax(curve[:, 1]))
    rise = curve[: peak + 1]
    rise = rise[rise[:, 1] > 0.1 * curve[peak, 1]]
    window = max(3, len(rise) // 10)
    top = np.convolve(rise[:, 2], np.ones(window) / window, "valid")
    bottom = np.convolve(rise[:, 3], np.ones(window) / window, "valid")
    load = np.convolve(rise[:, 1], np.ones(window) / window, "valid")
    assert np.max(np.abs(top - bottom) / load) < 0.02


def test_same_seed_gives_the_identical_peak(small_study, small_result, tmp_path):
    again = run_study(small_study, Store(tmp_path))      # a fresh store: computed again
    assert (tmp_path / again["key"] / "result.json").exists()
    assert again["peak_load_kN"] == small_result["peak_load_kN"]
    assert again["peak_displacement_mm"] == small_result["peak_displacement_mm"]


def test_stored_run_is_not_recomputed(small_study, small_result, store):
    folder = Path(small_result["run_dir"])
    before = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    scratch = store.root / ".tmp"
    pending = set(scratch.iterdir()) if scratch.exists() else set()
    again = run_study(small_study, store)
    assert again["run_dir"] == small_result["run_dir"]
    assert {p.name: p.stat().st_mtime_ns for p in folder.iterdir()} == before
    assert (set(scratch.iterdir()) if scratch.exists() else set()) == pending   # no new run


def test_doubled_strengths_double_the_splitting_load(small_study, small_result, store):
    # load ~ strength at fixed E_c (the jump's law). With the loading rate set by the scene the
    # doubled disc is the same problem at twice the strain, so the ratio departs from 2 only by
    # the contact geometry (more discs meet the jaw at a larger strain): measured 2.12 here;
    # 0.15 bounds that, while a strength that did not reach the bonds gives 1
    stronger = run_study(small_study.with_microparameters(sigma_c=60.0, tau_c=90.0), store)
    assert stronger["status"] == "ok"
    ratio = stronger["peak_load_kN"] / small_result["peak_load_kN"]
    assert abs(ratio - 2.0) < 0.15


def test_scene_rate_makes_stiffer_discs_the_same_problem(small_study, store):
    """At strains small enough for the contact geometry not to change, E_c x10 and x100 at
    the same strengths are one dimensionless problem when the loading rate follows the scene
    (time to the peak = 160 wave transits here): the same peak load, and a displacement ten
    times smaller. A fixed platen speed breaks this (benchmarks/loading_rate.py span)."""
    stiff = run_study(small_study.with_microparameters(E_c=90.0), store)
    stiffer = run_study(small_study.with_microparameters(E_c=900.0), store)
    assert stiff["status"] == stiffer["status"] == "ok"
    assert stiffer["platen_speed_m_s"] == pytest.approx(stiff["platen_speed_m_s"] / 10 ** 0.5,
                                                        rel=1e-9)      # v ~ sigma_c / sqrt(E_c)
    # measured: loads equal to 2.1e-4 (1.9e-4 at one speed; the strain left at 1e-4 still
    # shifts the contacts a little), so 5e-4; the peaks fall on the same sample, so the
    # platens' displacements scale exactly, and the disc's own (read from where the contacts
    # sit) as the loads do (5.6e-5)
    assert stiffer["peak_load_kN"] == pytest.approx(stiff["peak_load_kN"], rel=5e-4)
    assert stiffer["platen_displacement_mm"] == pytest.approx(
        stiff["platen_displacement_mm"] / 10, rel=1e-9)
    assert stiffer["peak_displacement_mm"] == pytest.approx(stiff["peak_displacement_mm"] / 10,
                                                            rel=5e-4)


def test_another_packing_seed_is_another_packing(small_study, small_result, store):
    other = run_study(replace(small_study, specimen=replace(small_study.specimen, seed=2)),
                      store)
    assert other["status"] == "ok"
    mine = (Path(small_result["run_dir"]) / "specimen.data").read_text()
    theirs = (Path(other["run_dir"]) / "specimen.data").read_text()
    assert mine != theirs                      # the seed reached the packing
    # seeds 1-8 of this 143-disc packing peak at 4.1-7.1 kN (40 % scatter): seed 2 is another
    # sample of it, neither identical to seed 1 nor outside that range
    assert other["peak_load_kN"] != small_result["peak_load_kN"]
    assert 3.0 < other["peak_load_kN"] < 9.0


def test_cli_run_json_last_line(store_root):
    proc = pycal("run", SMALL, "--json", "--set", "sigma_c=31")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("status", "peak_load_kN", "peak_displacement_mm", "wall_s", "steps",
                "particles", "bonds", "broken_tensile", "broken_shear", "run_dir", "valid",
                "invalid_reason", "splitting_strength_MPa"):
        assert key in result
    assert result["status"] == "ok" and result["microparameters"]["sigma_c"] == 31.0


def test_rendered_deck_runs_with_plain_lammps(small_result, tmp_path):
    import subprocess

    from pycal.lammps_env import lmp_executable

    proc = pycal("render", SMALL, "-o", tmp_path / "deck")
    assert proc.returncode == 0, proc.stderr
    lmp = subprocess.run([lmp_executable(), "-in", "in.brazilian"], cwd=tmp_path / "deck",
                         capture_output=True, text=True, timeout=600)
    assert lmp.returncode == 0, lmp.stdout[-2000:]
    curve = lammps_curve(tmp_path / "deck" / "curve.txt")
    # the same deck pycal runs: the same curve, to the printed digits
    ours = _curve(small_result)
    assert curve.shape == ours.shape
    assert np.allclose(curve, ours, rtol=1e-6, atol=1e-9)
    # -var overrides reach the bond coefficients in bonds.lmp: doubled strengths, a higher peak
    lmp = subprocess.run([lmp_executable(), "-in", "in.brazilian", "-var", "sigma_c", "60",
                          "-var", "tau_c", "90"], cwd=tmp_path / "deck", capture_output=True,
                         text=True, timeout=600)
    assert lmp.returncode == 0, lmp.stdout[-2000:]
    assert np.loadtxt(tmp_path / "deck" / "curve.txt")[:, 1].max() > 1.5 * ours[:, 1].max()


@pytest.mark.slow
def test_the_moment_factor_is_bit_identical_at_1_and_lmp_var_beta_reaches_every_bond(
        small_result, store, tmp_path):
    """At beta 1 the deck gives the same curve, bit for bit, as the same deck with the bending
    limits written without beta (sigma_c I / Rb, the mapping before beta); and `lmp -var beta
    0.3` gives the curve pycal's own run at beta 0.3 gives (to the printed digits)."""
    import subprocess

    from pycal.lammps_env import lmp_executable

    deck = tmp_path / "deck"
    assert pycal("render", SMALL, "-o", deck).returncode == 0

    def lmp(*extra):
        out = subprocess.run([lmp_executable(), "-in", "in.brazilian", *extra], cwd=deck,
                             capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stdout[-2000:]
        return (deck / "curve.txt").read_bytes()

    with_beta = lmp()
    bonds = (deck / "bonds.lmp").read_text()
    assert bonds.count("*v_beta))") == 2 * bonds.count("bond_coeff")
    (deck / "bonds.lmp").write_text(bonds.replace("*v_beta))", "))"))
    assert lmp() == with_beta
    (deck / "bonds.lmp").write_text(bonds)
    lmp("-var", "beta", "0.3")
    curve = lammps_curve(deck / "curve.txt")
    ours = run_study(load_study(SMALL).with_microparameters(beta=0.3), store)
    theirs = _curve(ours)
    assert curve.shape == theirs.shape
    assert np.allclose(curve, theirs, rtol=1e-6, atol=1e-9)
    # and beta reached the bonds: the run at 0.3 is not the run at 1
    assert ours["peak_load_kN"] != small_result["peak_load_kN"]


def test_cundall_damping_is_defined_only_when_its_coefficient_is_not_zero(small_result,
                                                                         tmp_path):
    """At local_damping 0 the deck defines no damping/cundall fix (it would change no force and
    cost a pass over the discs each step); `-var local_damping 0.7` defines it, and it takes
    kinetic energy out of the loading before the peak."""
    import subprocess

    from pycal.lammps_env import lmp_executable

    proc = pycal("render", SMALL, "-o", tmp_path / "deck")
    assert proc.returncode == 0, proc.stderr
    # the log echoes each command as it is executed (once per variable substituted)
    defined = re.compile(r"^fix\s+damping\s+all\s+damping/cundall\s+(\S+)\s+(\S+)\s*$", re.M)
    assert not defined.search((Path(small_result["run_dir"]) / "log.lammps").read_text())
    lmp = subprocess.run([lmp_executable(), "-in", "in.brazilian", "-var", "local_damping",
                          "0.7"], cwd=tmp_path / "deck", capture_output=True, text=True,
                         timeout=600)
    assert lmp.returncode == 0, lmp.stdout[-2000:]
    log = (tmp_path / "deck" / "log.lammps").read_text()
    assert ("0.7", "0.7") in [m.groups() for m in defined.finditer(log)]
    damped, ours = lammps_curve(tmp_path / "deck" / "curve.txt"), _curve(small_result)
    # the kinetic energy (column 4) over the first half of the travel to the peak

    def early_kinetic(c):
        return c[: max(2, int(np.argmax(c[:, 1])) // 2), 4].mean()
    # measured 0.72 of the undamped deck's; without the fix the two runs are identical (1.0)
    assert early_kinetic(damped) < 0.85 * early_kinetic(ours)


def test_a_packing_mirrored_top_to_bottom_gives_the_mirrored_test(small_study, small_result,
                                                                  store, tmp_path):
    """The deck favours neither jaw: the same packing mirrored top to bottom (its jaws are
    placed from the packing, so they mirror with it) splits at the same load, with the crack
    start mirrored and the two jaws' loads swapped."""
    from pycal.specimen import load_packing

    packing = load_packing(small_study.specimen, store.root)
    mirrored = replace(packing, x_m=packing.x_m * np.array([1.0, -1.0]))
    flipped = run_study(small_study, Store(tmp_path), packing=mirrored)
    assert flipped["status"] == small_result["status"] == "ok"
    ours, theirs = _curve(small_result), _curve(flipped)
    # the mirrored sums run in another order (neighbour bins), so round-off differs: measured
    # at most 1.7e-8 of the peak on the load and 3.6e-8 on a jaw's load over the whole curve,
    # 1.2e-10 at the peak; 1e-7 of the peak bounds that, while a bottom jaw placed 0.1 um
    # too high (a 90 N preload on one disc) moved the load by 1e-3 of the peak
    peak = ours[:, 1].max()
    assert theirs.shape == ours.shape
    assert np.abs(theirs[:, 1] - ours[:, 1]).max() < 1e-7 * peak
    assert np.abs(theirs[:, 2] - ours[:, 3]).max() < 1e-7 * peak      # top <-> bottom
    assert flipped["peak_load_kN"] == pytest.approx(small_result["peak_load_kN"], rel=1e-9)
    # the crack start is the median of discrete bond positions: mirrored to the digit
    assert flipped["initiation_y_mm"] == pytest.approx(-small_result["initiation_y_mm"],
                                                       rel=1e-9)


def test_with_rigid_jaws_the_specimen_and_platen_displacements_differ_by_the_contact_overlap(
        small_result):
    """The platens travel the disc's own shortening plus each jaw contact's overlap; a rigid
    jaw presses a disc by its load over k = 2 E_c t, so at the peak the difference is about
    2 F / (2 E_c t) when each jaw's load sits on one disc, as it does on this coarse disc."""
    curve = _curve(small_result)
    peak = int(np.argmax(curve[:, 1]))
    platen, specimen = curve[peak, 0], curve[peak, 5]
    assert small_result["platen_displacement_mm"] == _csv(platen)
    assert small_result["specimen_displacement_mm"] == _csv(specimen)
    assert small_result["peak_displacement_mm"] == _csv(specimen)    # target.displacement
    k_wall = 2 * 9.0e9 * 0.015                                   # 2 E_c t, N/m
    overlap_mm = 2 * curve[peak, 1] * 1e3 / k_wall * 1e3
    # measured 1.011 times it (C35 at the demo's estimate: 0.97): a contact disc off the
    # jaw's axis is pressed along a tilted normal, and discs that meet the jaw later add their
    # gap, a few per cent; a gauge that missed the disc's own shortening (reading the platens,
    # or nothing) would give 0 or 3.9 times it
    assert 0.9 < (platen - specimen) / overlap_mm < 1.05
    # the disc widens under diametral load (at the peak about a tenth of its shortening)
    assert 0.0 < small_result["lateral_expansion_mm"] < specimen


STRIP_SET = ("--set", "loading.strip.thickness_mm=1", "--set", "loading.strip.width_mm=10",
             "--set", "loading.strip.modulus_GPa=0.27")


@pytest.mark.slow
def test_a_strip_deck_runs_with_plain_lammps_and_its_modulus_is_live(store_root, tmp_path):
    """The small disc with packing strips (1 mm x 10 mm, 0.27 GPa): pycal's run and the
    rendered deck under plain lmp give the same curve, and `-var strip_modulus` reaches every
    bin's contact stiffness. At the peak the platens travel beyond the disc's own shortening
    by the two strips' indentation, which contact mechanics gives independently of the deck:
    the disc's arc pressed into a Winkler layer (render.strip_indentation_mm, the loading
    rate's law)."""
    import subprocess

    from pycal.lammps_env import lmp_executable

    proc = pycal("run", SMALL, *STRIP_SET, "--json")
    assert proc.returncode == 0, proc.stderr
    ours = json.loads(proc.stdout.strip().splitlines()[-1])
    assert pycal("render", SMALL, *STRIP_SET, "-o", tmp_path / "deck").returncode == 0
    runs = {}
    for modulus in (None, "2.7"):
        extra = [] if modulus is None else ["-var", "strip_modulus", modulus]
        lmp = subprocess.run([lmp_executable(), "-in", "in.brazilian", *extra],
                             cwd=tmp_path / "deck", capture_output=True, text=True, timeout=600)
        assert lmp.returncode == 0, lmp.stdout[-2000:]
        runs[modulus] = lammps_curve(tmp_path / "deck" / "curve.txt")
    assert np.allclose(runs[None], _curve(ours), rtol=1e-6, atol=1e-9)

    study = load_study(SMALL, [item for item in STRIP_SET if item != "--set"])
    for modulus, curve in runs.items():
        peak = int(np.argmax(curve[:, 1]))
        strip = study.loading.strip if modulus is None else replace(
            study.loading.strip, modulus_GPa=float(modulus))
        law = 2 * strip_indentation_mm(curve[peak, 1], replace(
            study, loading=replace(study.loading, strip=strip)))
        # measured 0.944 of the law at 0.27 GPa and 0.850 at 2.7 GPa (the law treats the
        # contact as continuous; a disc surface is a few grains): within 20 % below, 5 % above
        assert 0.8 < (curve[peak, 0] - curve[peak, 5]) / law < 1.05, (modulus, law)


def test_strip_indentation_takes_the_branch_the_contact_width_says():
    """The Winkler law of the loading rate, on constructed loads: the disc's arc (R_eff = R Rj /
    (Rj - R) = 0.15 m for C35's 1.5 R jaws) in a layer of k = (1 - porosity) E_s t / h. The
    contact's half-width sqrt(2 R delta) reaches w / 2 at delta_fill = w^2 / (8 R), under
    F_fill = 4/3 k sqrt(2 R) delta_fill^1.5 = k w^3 / (12 R). Below F_fill the curved law holds,
    above it the filled strip's F / (k w) + w^2 / (24 R); the two meet at F_fill."""
    import math

    study = load_study(C35)                 # ASTM strip 3.2 mm x 25 mm, 0.27 GPa
    k = (1 - 0.16) * 0.27e9 * 0.05 / 3.2e-3
    r_eff, w = 0.05 * 0.075 / 0.025, 25e-3
    f_fill = k * w**3 / (12 * r_eff)
    assert strip_indentation_mm(f_fill / 1e3, study) == pytest.approx(
        1e3 * w**2 / (8 * r_eff), rel=1e-9)                       # the branches meet
    # far from the branch point and just either side of it (the filled law is the curved one's
    # tangent there, so 0.8 and 1.2 F_fill tell the branches apart by 0.2-0.4 %; a threshold
    # moved to w^2 / (6 R) or (10 R) takes the wrong one)
    for low in (f_fill / 8, 0.8 * f_fill):
        curved = (3 * low / (4 * k * math.sqrt(2 * r_eff))) ** (2 / 3)
        assert strip_indentation_mm(low / 1e3, study) == pytest.approx(1e3 * curved, rel=1e-9)
    for high in (1.2 * f_fill, 8 * f_fill):
        filled = high / (k * w) + w**2 / (24 * r_eff)
        assert strip_indentation_mm(high / 1e3, study) == pytest.approx(1e3 * filled, rel=1e-9)
