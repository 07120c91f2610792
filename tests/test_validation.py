"""Bad input, catalogued: exit code 2, one line naming the file, the key and the fault, and
nothing written under runs/. Also: no user text reaches a deck or a shell."""

from __future__ import annotations

import copy
import os
import re
from pathlib import Path

import pytest
import yaml

from .conftest import SMALL, pycal

BASE = yaml.safe_load(SMALL.read_text())


def _snapshot(root: Path) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")} if root.exists() else set()


def _study(tmp_path, mutate=None, text=None, folder="bad") -> Path:
    path = tmp_path / folder / "study.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    if text is None:
        raw = copy.deepcopy(BASE)
        raw.update(steps={"sigma_c": 5.0},
                   target={"peak_load_kN": 4.0, "peak_displacement_mm": 0.15})
        if mutate:
            mutate(raw)
        text = yaml.safe_dump(raw)
    path.write_text(text)
    return path


def _refused(store_root, args, *expect):
    before = _snapshot(store_root)
    proc = pycal(*args)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for word in expect:
        assert word in lines[0], (word, lines[0])
    assert _snapshot(store_root) == before, "bad input wrote under runs/"
    return lines[0]


def _set(path_keys, value):
    def mutate(raw):
        node = raw
        for k in path_keys[:-1]:
            node = node.setdefault(k, {})
        node[path_keys[-1]] = value
    return mutate


def _drop(path_keys):
    def mutate(raw):
        node = raw
        for k in path_keys[:-1]:
            node = node[k]
        del node[path_keys[-1]]
    return mutate


CASES = {
    "missing required key": (_drop(["initial", "sigma_c"]), "initial.sigma_c", "missing"),
    "unknown key (typo)": (_set(["initial", "sigam_c"], 30.0), "initial.sigam_c", "unknown"),
    "unknown top-level key": (_set(["numerix"], {}), "numerix", "unknown"),
    "wrong type": (_set(["initial", "E_c"], "nine"), "initial.E_c", "number"),
    "NaN": (_set(["initial", "E_c"], float("nan")), "initial.E_c", "finite"),
    "infinity": (_set(["loading", "platen_speed_m_s"], float("inf")),
                 "loading.platen_speed_m_s", "finite"),
    "zero where positive": (_set(["initial", "sigma_c"], 0.0), "initial.sigma_c", "positive"),
    "moment factor zero": (_set(["initial", "beta"], 0.0), "initial.beta", "positive"),
    "moment factor negative": (_set(["initial", "beta"], -0.3), "initial.beta", "positive"),
    "strength scatter negative": (_set(["initial", "strength_scatter"], -0.1),
                                  "initial.strength_scatter", "negative"),
    "strength scatter past m 1": (_set(["initial", "strength_scatter"], 1.5),
                                  "initial.strength_scatter", "at most 1"),
    "strength scatter on binned bonds": (lambda r: r.update(
        initial={**r["initial"], "strength_scatter": 0.2}, numerics={"bond_types": 8}),
        "numerics.bond_types", "a type per bond"),
    "negative where positive": (_set(["specimen", "thickness_mm"], -5.0),
                                "specimen.thickness_mm", "positive"),
    "radius range backwards": (lambda r: r["specimen"].update(radius_min_mm=1.5,
                                                               radius_max_mm=0.75),
                               "specimen.radius_min_mm", "backwards"),
    "porosity 0": (_set(["specimen", "porosity"], 0.0), "specimen.porosity", "above 0"),
    "porosity above 1": (_set(["specimen", "porosity"], 1.2), "specimen.porosity", "below 1"),
    "step of zero": (_set(["steps", "sigma_c"], 0.0), "steps.sigma_c", "zero"),
    "fixed and stepped": (_set(["fixed", "sigma_c"], 30.0), "fixed.sigma_c", "step"),
    "constraint with unknown parameter": (_set(["constraints"], ["tau_c - sigam_c >= 1"]),
                                          "constraints[0]", "unknown parameter"),
    "constraint not linear": (_set(["constraints"], ["tau_c * sigma_c >= 1"]),
                              "constraints[0]", "not linear"),
    "constraint without comparison": (_set(["constraints"], ["tau_c - sigma_c"]),
                                      "constraints[0]", ">="),
    "bad seed": (_set(["specimen", "seed"], 1.5), "specimen.seed", "whole number"),
    "bad study name": (_set(["name"], "x; shell touch pwned"), "name", "characters"),
    "jaw radius at the disc's": (_set(["loading", "jaw_radius_ratio"], 1.0),
                                 "loading.jaw_radius_ratio", "above 1"),
    "unknown loading": (_set(["loading", "platens"], "curved"), "loading.platens",
                        "one of jaws, flat"),
    "bearing strips": (_set(["loading", "platens"], "strips"), "loading.platens",
                       "give loading.strip"),
    "strip wider than the disc": (_set(["loading", "strip"], {"thickness_mm": 3.2,
                                                              "width_mm": 31.0,
                                                              "modulus_GPa": 0.27}),
                                  "loading.strip.width_mm", "wider than the disc"),
    "strip of zero thickness": (_set(["loading", "strip"], {"thickness_mm": 0.0,
                                                            "width_mm": 10.0,
                                                            "modulus_GPa": 0.27}),
                                "loading.strip.thickness_mm", "positive"),
    "strip of negative modulus": (_set(["loading", "strip"], {"thickness_mm": 3.2,
                                                              "width_mm": 10.0,
                                                              "modulus_GPa": -1}),
                                  "loading.strip.modulus_GPa", "positive"),
    "strip width not a number": (_set(["loading", "strip"], {"thickness_mm": 3.2,
                                                             "width_mm": "wide",
                                                             "modulus_GPa": 0.27}),
                                 "loading.strip.width_mm", "number"),
    "strip without a modulus": (_set(["loading", "strip"], {"thickness_mm": 3.2,
                                                            "width_mm": 10.0}),
                                "loading.strip.modulus_GPa", "missing"),
    "strip not a mapping": (_set(["loading", "strip"], 3.2), "loading.strip", "mapping"),
    "unknown displacement": (_set(["target", "displacement"], "crosshead"),
                             "target.displacement", "one of specimen, platens"),
    "require_valid not a flag": (_set(["calibration", "require_valid"], "yes please"),
                                 "calibration.require_valid", "true or false"),
    "local slopes' step without local slopes": (
        _set(["calibration", "local_slopes_step"], 1.0), "calibration.local_slopes_step",
        "needs local_slopes: true"),
    "local slopes' step past two": (
        _set(["calibration"], {"local_slopes": True, "local_slopes_step": 2.5}),
        "calibration.local_slopes_step", "at most 2"),
    "ensemble of zero": (_set(["specimen", "ensemble"], 0), "specimen.ensemble", "at least 1"),
    "target list of one": (_set(["target", "peak_load_kN"], [27.0]), "target.peak_load_kN",
                           "at least two"),
    "target list and sd": (lambda r: r["target"].update(peak_load_kN=[27.0, 29.0],
                                                        peak_load_sd_kN=2.0),
                           "target.peak_load_sd_kN", "not both"),
    "negative lab scatter": (_set(["target", "peak_load_sd_kN"], -1.0),
                             "target.peak_load_sd_kN", "negative"),
    "unknown scene": (_set(["scene"], "triaxial"), "scene", "one of brazilian, compression"),
    "a disc with a rectangle's width": (_set(["specimen", "width_mm"], 20.0),
                                        "specimen.width_mm", "scene: compression"),
    "platen friction on the Brazilian test": (_set(["loading", "platen_friction"], 0.0),
                                              "loading.platen_friction", "compression"),
    "compression without a height": (lambda r: r.update(scene="compression", specimen={
        **r["specimen"], "width_mm": 20.0}), "specimen.height_mm", "missing"),
    "compression between jaws": (lambda r: r.update(scene="compression", specimen={
        **r["specimen"], "width_mm": 20.0, "height_mm": 40.0}), "loading.platens", "flat"),
    "compression with a strip": (lambda r: r.update(scene="compression", specimen={
        **r["specimen"], "width_mm": 20.0, "height_mm": 40.0}, loading={
            "platens": "flat", "strip": {"thickness_mm": 3.2, "width_mm": 10.0,
                                         "modulus_GPa": 0.27}}), "loading.strip", "no packing"),
    "negative platen friction": (lambda r: r.update(scene="compression", specimen={
        **r["specimen"], "width_mm": 20.0, "height_mm": 40.0}, loading={
            "platens": "flat", "platen_friction": -0.1}), "loading.platen_friction", "negative"),
    "compression specimen narrower than four radii": (lambda r: r.update(
        scene="compression", specimen={**r["specimen"], "width_mm": 5.0, "height_mm": 40.0},
        loading={"platens": "flat"}), "specimen.radius_max_mm", "width_mm and height_mm"),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_bad_study_is_refused(tmp_path, store_root, case):
    mutate, key, fault = CASES[case]
    path = _study(tmp_path, mutate)
    _refused(store_root, ["run", path], str(path), key, fault)


def test_malformed_yaml(tmp_path, store_root):
    path = _study(tmp_path, text="initial: {E_c: 9.0\nspecimen: [")
    _refused(store_root, ["run", path], str(path), "malformed YAML")


def test_missing_study_file(tmp_path, store_root):
    _refused(store_root, ["run", tmp_path / "nope" / "study.yaml"], "does not exist")
    (tmp_path / "empty").mkdir()
    _refused(store_root, ["run", tmp_path / "empty"], "folder without a study.yaml")


@pytest.mark.parametrize(("design", "step", "refused"), [
    ("paper", 15.01, True), ("paper", 14.99, False), ("cheap", 30.01, True),
    ("cheap", 29.99, False)])
def test_a_sweep_outside_the_physical_range_is_refused_before_any_run(tmp_path, store_root,
                                                                      design, step, refused):
    """sigma_c starts at 30: the paper design's lowest point is 30 - 2 step, the cheap one's
    30 - step, and a point at or below 0 is refused (exit 2, naming steps.sigma_c and the value
    it reaches); just inside, the study is taken (checked without running it)."""
    from pycal.study import load_study
    from pycal.sweep import DESIGN_OFFSETS, check_design
    from pycal.sweep import design as sweep_design

    path = _study(tmp_path, lambda r: r.update(
        initial={**r["initial"], "sigma_c": 30.0}, steps={"sigma_c": step},
        calibration={"design": design}))
    study = load_study(path)
    points = sweep_design(study.initial.as_dict(), study.steps, ["sigma_c"],
                          DESIGN_OFFSETS[design])
    lowest = 30.0 - (2 if design == "paper" else 1) * step
    assert min(x["sigma_c"] for x in points) == pytest.approx(lowest, rel=1e-12)
    if refused:
        _refused(store_root, ["calibrate", path], str(path), "steps.sigma_c",
                 f"sigma_c = {lowest:g}", "outside its physical range")
    else:
        check_design(study, points)         # taken: no StudyError


def test_target_missing_for_optimize(tmp_path, store_root):
    path = _study(tmp_path, _drop(["target"]))
    _refused(store_root, ["optimize", path, "--fit", tmp_path / "fit.json"], "target",
             "missing")


@pytest.mark.parametrize("item, key, fault", [
    ("sigam_c=30", "sigam_c", "unknown name"),
    ("sigma_c=thirty", "sigma_c", "number"),
    ("sigma_c=nan", "sigma_c", "finite"),
    ("loading.speed=1", "loading.speed", "unknown name"),
    ("target.peak_load=20", "target.peak_load", "unknown name"),
    ("calibration.require_valid=maybe", "calibration.require_valid", "true or false"),
    ("E_c=-1", "initial.E_c", "positive"),
    ("beta=0", "initial.beta", "positive"),
    ("calibration.iterations=-1", "calibration.iterations", "at least 0"),
    ("name=x;y", "name", "characters"),
    ("sigma_c", "sigma_c", "NAME=VALUE"),
    ("loading.strip.width_mm=40", "loading.strip.thickness_mm", "missing"),
])
def test_bad_set_is_refused(store_root, item, key, fault):
    _refused(store_root, ["run", SMALL, "--set", item], "--set", key, fault)


def _csv(tmp_path, text) -> Path:
    path = tmp_path / "results.csv"
    path.write_text(text)
    return path


def test_results_csv_missing_columns(tmp_path, store_root):
    study = _study(tmp_path)
    results = _csv(tmp_path, "E_c,kn_ks,mu,sigma_c,tau_c,peak_load_kN\n9,1,1,30,45,4.0\n")
    _refused(store_root, ["fit", study, "--results", results], str(results),
             "peak_displacement_mm", "missing column")


def test_results_csv_non_numeric_cell(tmp_path, store_root):
    study = _study(tmp_path)
    results = _csv(tmp_path, "E_c,kn_ks,mu,sigma_c,tau_c,peak_load_kN,peak_displacement_mm\n"
                             "9,1,1,30,45,4.0,0.1\n9,1,1,shell touch x,45,4.0,0.1\n")
    _refused(store_root, ["fit", study, "--results", results], str(results), "line 3",
             "sigma_c", "not a number")


def test_curve_csv_with_non_increasing_displacement(tmp_path, store_root):
    curve = tmp_path / "bad" / "curve.csv"
    curve.parent.mkdir(parents=True)
    curve.write_text("displacement_mm,load_kN\n0.0,0.0\n0.2,3.0\n0.1,4.0\n")
    path = _study(tmp_path, _set(["target", "curve"], "curve.csv"))
    _refused(store_root, ["run", path], str(curve), "line 4", "does not increase")


# ---- nothing let in -------------------------------------------------------------------------

INJECTIONS = ["9\nshell touch {canary}", "shell touch {canary}", "${{x}}", "$(touch {canary})",
              "{{{{ 7*7 }}}}", "{{% include '/etc/passwd' %}}", "9; python print(1)"]


@pytest.mark.parametrize("payload", INJECTIONS)
def test_injection_through_study_values_is_refused(tmp_path, store_root, payload):
    canary = tmp_path / "pwned"
    text = payload.format(canary=canary)
    for field in (["initial", "E_c"], ["loading", "platen_speed_m_s"], ["name"],
                  ["constraints"], ["target", "curve"]):
        value = [text] if field == ["constraints"] else text
        path = _study(tmp_path, _set(field, value), folder=f"f{len(field)}{field[-1]}")
        proc = pycal("run", path)
        assert proc.returncode == 2, (field, proc.stderr)
    for item in (f"E_c={text}", f"{text}=1", f"loading.platen_speed_m_s={text}"):
        assert pycal("run", SMALL, "--set", item).returncode == 2
    assert not canary.exists()


def test_injection_through_folder_name_and_paths(tmp_path, store_root):
    canary = tmp_path / "pwned"
    for folder in (f"$(touch {canary})", "a{{ 7*7 }}", "x;shell touch y"):
        path = _study(tmp_path, _drop(["name"]), folder=folder)   # the name is the folder's
        proc = pycal("run", path)
        assert proc.returncode == 2 and "name" in proc.stderr, proc.stderr
    assert not canary.exists()


ALLOWED_COMMANDS = {
    "variable", "units", "dimension", "boundary", "atom_style", "newton", "comm_modify",
    "special_bonds", "read_data", "neighbor", "neigh_modify", "set", "pair_style", "pair_coeff",
    "bond_style", "bond_coeff", "timestep", "region", "group", "fix", "compute", "dump",
    "dump_modify", "thermo", "thermo_style", "thermo_modify", "timer", "run", "print", "echo",
    "unfix"}


def test_rendered_deck_holds_only_known_commands(tmp_path, store_root):
    proc = pycal("render", SMALL, "-o", tmp_path / "deck",
                 "--set", "sigma_c=31.5", "--set", "loading.platen_speed_m_s=0.1")
    assert proc.returncode == 0, proc.stderr
    deck = (tmp_path / "deck" / "in.brazilian").read_text()
    # the one include is the deck's own bond-coefficient file, which holds bond_coeff lines only
    assert re.findall(r"^include\s+(\S+)\s*$", deck, re.M) == ["bonds.lmp"]
    bonds = (tmp_path / "deck" / "bonds.lmp").read_text()
    assert {ln.split()[0] for ln in bonds.splitlines()
            if ln.split("#")[0].strip()} == {"bond_coeff"}
    for text in (deck, bonds):
        for line in text.splitlines():
            line = line.split("#")[0].strip()
            if line.startswith("if "):
                # a condition on the deck's own variables and one known command, quoted
                cond = re.fullmatch(r'if\s+"\$\{\w+\} > 0"\s+then\s+"([^"]+)"', line)
                assert cond and cond.group(1).split()[0] in ALLOWED_COMMANDS, line
            elif line and line != "include         bonds.lmp":
                assert line.split()[0] in ALLOWED_COMMANDS, line
        assert not re.search(r"\b(shell|python|jump|label)\b", re.sub(r"#.*", "", text))
    assert os.path.basename(re.search(r"read_data\s+(\S+)", deck).group(1)) == "specimen.data"


def test_a_study_name_that_reaches_the_deck_executes_nothing(tmp_path, store_root):
    """The one piece of user text a deck holds is the study name, in a comment. A name made of
    LAMMPS words (shell, touch, a canary's file name) is rendered, the deck is run by plain
    LAMMPS, and no file appears: the name reached the deck and stayed a comment."""
    import subprocess

    from pycal.lammps_env import lmp_executable

    folder = tmp_path / "shell.touch.canary"
    path = _study(tmp_path, _drop(["name"]), folder=folder.name)    # named by its folder
    out = tmp_path / "deck"
    proc = pycal("render", path, "-o", out, "--set", "loading.max_displacement_mm=0.02")
    assert proc.returncode == 0, proc.stderr
    deck = (out / "in.brazilian").read_text()
    hits = [ln for ln in deck.splitlines() if "shell.touch.canary" in ln]
    assert hits and all(ln.lstrip().startswith("#") for ln in hits)
    run = subprocess.run([lmp_executable(), "-in", "in.brazilian"], cwd=out,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-2000:]
    assert not list(out.glob("canary*")) and not list(tmp_path.glob("canary*"))


def test_set_reaches_every_section_by_its_dotted_path():
    from pycal.study import load_study

    study = load_study(SMALL.parent, [       # a study's folder stands for its study.yaml
        "E_c=7.5", "initial.sigma_c=31", "steps.E_c=1", "steps.mu=0.1", "fixed.mu=1.2",
        "target.peak_load_kN=20", "target.peak_displacement_mm=0.2", "target.displacement=platens",
        "calibration.tolerance_percent=5", "calibration.require_valid=true",
        "calibration.objective=paper", "loading.platens=flat", "loading.strip.thickness_mm=1",
        "loading.strip.width_mm=10", "loading.strip.modulus_GPa=0.3", "specimen.ensemble=3",
        "numerics.output_every=50", "name=renamed"])
    assert study.path == SMALL and study.name == "renamed"
    assert (study.initial.E_c, study.initial.sigma_c) == (7.5, 31.0)
    assert study.steps == {"E_c": 1.0, "mu": 0.1} and study.fixed == {"mu": 1.2}
    assert (study.target.peak_load_kN, study.target.displacement) == (20.0, "platens")
    assert study.calibration.tolerance_percent == 5.0 and study.calibration.require_valid
    assert study.calibration.objective == "paper" and study.loading.platens == "flat"
    assert study.loading.strip.width_mm == 10.0 and study.specimen.ensemble == 3
    assert study.numerics.output_every == 50


@pytest.mark.parametrize("args, words", [
    (["calibrate", SMALL, "--iterations", "-1"], ["--iterations", "at least 0"]),
    (["run", SMALL, "--workers", "0"], ["--workers", "at least 1"]),
    (["run", SMALL, "--workers", "two"], ["--workers", "whole number"]),
])
def test_bad_command_line_arguments_are_one_line_and_exit_2(store_root, args, words):
    _refused(store_root, args, *words)


def test_version_and_a_run_that_did_not_peak(store_root):
    version = pycal("--version")
    assert version.returncode == 0 and version.stdout.startswith("pycal ")
    # the displacement limit comes long before the peak (0.15 mm): a run that did not peak is
    # not "done", so exit 1, with the reason and the status on stderr
    proc = pycal("run", SMALL, "--set", "loading.max_displacement_mm=0.02")
    assert proc.returncode == 1
    assert "status no_peak" in proc.stdout and "the run ended no_peak" in proc.stderr


@pytest.mark.parametrize(("mutate", "key", "near"), [
    (_set(["initial", "sigam_c"], 30.0), "initial.sigam_c", "'sigma_c'"),
    (_set(["specimen", "ensembel"], 4), "specimen.ensembel", "'ensemble'"),
    (_set(["targt"], {}), "targt", "'target'"),
    (_set(["specimen", "zzz"], 4), "specimen.zzz", None),
    # "size" is 0.5 like "seed": below the 0.6 cutoff, so no suggestion (a cutoff of 0.5
    # would name "seed", and this case fails)
    (_set(["specimen", "size"], 4), "specimen.size", None),
])
def test_a_misspelt_key_is_named_with_its_nearest(tmp_path, store_root, mutate, key, near):
    """difflib's closest known key at 0.6 similarity: a typo of one or two letters is named,
    a key like no other (or only half like one) is not."""
    line = _refused(store_root, ["run", _study(tmp_path, mutate)], key, "unknown")
    assert (f"did you mean {near}?" in line) if near else ("did you mean" not in line)


def test_a_misspelt_set_name_is_named_with_its_nearest(store_root):
    line = _refused(store_root, ["run", SMALL, "--set", "target.peak_load=20"], "--set",
                    "target.peak_load")
    assert "did you mean 'target.peak_load_kN'?" in line
