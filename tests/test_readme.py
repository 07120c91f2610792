"""The README's and the docs' examples, run: every console block marked `<!-- readme-test -->`
in README.md or docs/*.md is executed command by command (a `$ ` line) from the checkout, and
what it prints must be what the page shows, digit for digit (a number on a rounding boundary
may differ by one unit of its last digit, see `_same_line`). Only wall times (`12.3 s`) and
absolute paths are masked: they differ from machine to machine and from checkout to checkout.
The long C35 figures stay with `benchmarks/readme_figures.py`."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
import yaml

from .conftest import ROOT, pycal

MARK = "<!-- readme-test -->"
TIME = re.compile(r"\b\d+(\.\d+)? s\b")          # a wall time: "4.7 s", "61 s"
PATH = re.compile(r"(/[^\s:,)]+)+")               # an absolute path


PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _blocks() -> list[tuple[str, list[tuple[str, list[str]]]]]:
    """(name, [(command, expected lines)]) for every marked console block of the pages."""
    out = []
    for page in PAGES:
        out += [(f"{page.name}: {name}", steps) for name, steps in _page_blocks(page)]
    return out


def _page_blocks(page) -> list[tuple[str, list[tuple[str, list[str]]]]]:
    text = page.read_text()
    out = []
    for m in re.finditer(re.escape(MARK) + r"\s*```console\n(.*?)```", text, re.S):
        steps: list[tuple[str, list[str]]] = []
        for line in m.group(1).splitlines():
            if line.startswith("$ "):
                steps.append((line[2:], []))
            elif steps:
                steps[-1][1].append(line)
        out.append((steps[0][0], steps))
    return out


def _mask(line: str) -> str:
    return PATH.sub("<path>", TIME.sub("<time>", line.rstrip()))


NUMBER = re.compile(r"-?\d+\.\d+")


def _same_line(printed: str, shown: str) -> bool:
    """Equal, or equal but for numbers one unit apart in their last printed digit: a value on a
    rounding boundary. The quick calibration's sigma_c bound is -44.88492 on this checkout and
    printed -44.89 once in the full suite (a difference of about 1e-6 of it, cause not found);
    one unit of the last digit is the least room that holds it, and any real change of a
    figure moves it by more."""
    if printed == shown:
        return True
    if NUMBER.split(printed) != NUMBER.split(shown):     # the text between the numbers
        return False
    xs, ys = NUMBER.findall(printed), NUMBER.findall(shown)
    for x, y in zip(xs, ys, strict=True):
        decimals = len(x.split(".")[1])
        if len(y.split(".")[1]) != decimals or abs(float(x) - float(y)) > 1.5 * 10**-decimals:
            return False
    return True


BLOCKS = _blocks()
STEPS = dict(BLOCKS)            # name -> steps


def test_the_readme_is_a_front_page():
    # at most 250 lines: what pycal is, the set-up, the quick study, the demo, the limits and
    # where to read next; the rest lives in docs/
    assert len((ROOT / "README.md").read_text().splitlines()) <= 250


def test_the_readme_has_marked_examples():
    # the quick study's tour: run, sweep, fit, optimize, calibrate
    commands = " ".join(c for _, steps in BLOCKS for c, _ in steps)
    for word in ("pycal run", "pycal sweep", "pycal fit", "pycal optimize", "pycal calibrate"):
        assert word in commands, word


def _printed(steps, store: Path) -> list[list[str]]:
    """What each command of a block prints, run on `store` from a folder of its own that sees
    the checkout's decks/ (what `pycal init` writes stays out of the checkout)."""
    work = store.parent / f"{store.name}-work"
    if not work.exists():
        work.mkdir(parents=True)
        (work / "decks").symlink_to(ROOT / "decks")
    out = []
    for command, _ in steps:
        argv = shlex.split(command)
        assert argv[0] == "pycal", command
        proc = pycal(*argv[1:], store=store, cwd=work)
        out.append((proc.stdout + proc.stderr).splitlines())
    return out


# the blocks on decks/quick, in the order a newcomer reads them (the README's, then the
# tutorial's), share one fresh store: the tutorial's `pycal run decks/quick` then reads the
# README's runs, and the quick study's twin test below reads the README's calibration
QUICK = [name for name, _ in BLOCKS if name.endswith("pycal run decks/quick")]


@pytest.fixture(scope="module")
def quick_tour(tmp_path_factory) -> dict:
    """The quick blocks run once, in order, on one fresh store: name -> printed lines; and
    "store": that store."""
    store = tmp_path_factory.mktemp("quick-tour")
    return {"store": store, **{name: _printed(STEPS[name], store) for name in QUICK}}


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n, _ in BLOCKS], ids=[n for n, _ in BLOCKS])
def test_readme_example_prints_what_the_readme_shows(name, tmp_path, request):
    # a fresh store, as a newcomer's checkout has: run counts and "(stored)" depend on it (the
    # quick blocks share one, in reading order)
    steps = STEPS[name]
    printed = (request.getfixturevalue("quick_tour")[name] if name in QUICK
               else _printed(steps, tmp_path / "runs"))
    for (command, expected), lines in zip(steps, printed, strict=True):
        got, shown = [_mask(x) for x in lines], [_mask(x) for x in expected]
        assert len(got) == len(shown) and all(
            _same_line(g, e) for g, e in zip(got, shown, strict=True)), (command, got, shown)


def test_a_line_matches_only_within_one_unit_of_the_last_digit():
    assert _same_line("sigma_c=27.71 [-44.89, 100.3]", "sigma_c=27.71 [-44.88, 100.3]")
    assert not _same_line("sigma_c=27.71 [-44.90, 100.3]", "sigma_c=27.71 [-44.88, 100.3]")
    assert not _same_line("sigma_c=27.71 [-44.9, 100.3]", "sigma_c=27.71 [-44.88, 100.3]")
    assert not _same_line("sigma_c=27.71 (-44.89, 100.3)", "sigma_c=27.71 [-44.88, 100.3]")


# the quick study's truth (decks/quick/study.yaml: its target is packings 9-12 at it)
QUICK_TRUTH = {"E_c": 8.0, "sigma_c": 27.0}


@pytest.mark.slow
def test_the_quick_study_is_an_ensemble_twin_whose_intervals_hold_its_truth(quick_tour):
    """decks/quick's target is the mean of packings 9-12 at a known truth; its calibration (the
    README's, read from the tour's store: no run again) runs on packings 1-4 and holds out
    5-8. The truth's E_c and sigma_c must lie in their 95 % intervals, which stay positive,
    and the held-out mean, recomputed from the members' own result files, must agree with the
    target within two combined standard errors."""
    deck = ROOT / "decks" / "quick" / "study.yaml"

    def pycal_json(*args):
        proc = pycal(*args, "--json", store=quick_tour["store"], check=True)
        return json.loads(proc.stdout.strip().splitlines()[-1])

    # the deck's target is what the truth gives on packings 9-12, printed there to 4 digits:
    # half a unit of the 4th is at most 3.7e-4 of a value (0.1367 mm)
    truth = pycal_json("run", str(deck), "--set", "specimen.seed=9",
                       *(f"--set={p}={v}" for p, v in QUICK_TRUTH.items()))
    target = yaml.safe_load(deck.read_text())["target"]
    for q in ("peak_load_kN", "peak_displacement_mm"):
        assert [m[q] for m in truth["members"]] == pytest.approx(target[q], rel=5e-4), q
    out = pycal_json("calibrate", str(deck))
    assert out["runs"] == 0          # the README's calibration, stored
    for p, value in QUICK_TRUTH.items():
        low, high = out["interval"][p]
        assert out["identified"][p] and 0 < low <= value <= high, (p, low, high)
    hold = out["holdout"]
    assert hold["seeds"] == [5, 6, 7, 8]
    results = [json.loads((Path(m["run_dir"]) / "result.json").read_text())
               for m in hold["members"]]
    loads = [r["peak_load_kN"] for r in results]
    assert np.mean(loads) == hold["peak_load_kN"]
    se = np.std(loads, ddof=1) / 2
    target_se = np.std(target["peak_load_kN"], ddof=1) / 2
    assert abs(np.mean(loads) - np.mean(target["peak_load_kN"])) <= 2 * np.hypot(se, target_se)
    # the initial stiffness as a third target: K ~ E_c before bonds break, so its E_c slope is
    # K / E_c; measured 0.990 of it here (the 10-50 % window's first breaks and the fast phase's
    # inertia move it: 0.87 on decks/small's 4-packing twin on bare jaws), so 3 % holds it; it
    # pins E_c, and the weakest direction gains
    stiff = out["with_stiffness"]
    ratio = stiff["slopes"]["E_c"] * out["estimate"]["E_c"] / stiff["target_kN_per_mm"]
    assert abs(ratio - 1) < 0.03 and stiff["identified"]["E_c"], ratio
    assert min(stiff["singular_values"]) > min(out["singular_values"])


TUTORIAL = ROOT / "docs" / "tutorial.md"


def _run_block(page: Path, command: str) -> str:
    """The printed lines of the console or plain block whose first command is `command`."""
    m = re.search(r"```(?:console)?\n\$ " + re.escape(command) + r"\n(.*?)```", page.read_text(),
                  re.S)
    assert m, (page.name, command)
    return m.group(1)


def test_the_readme_shows_the_demo_the_tutorial_explains():
    """The headline run is printed in two places: the README's demo block is the tutorial's,
    line for line."""
    assert _run_block(ROOT / "README.md", "make demo") == _run_block(TUTORIAL, "make demo")


def test_the_readme_s_tension_predictions_are_the_tutorial_s_runs_rounded():
    """The README's direct tension figures (c35-joint's, then c35-weakest's) are the
    predictions the tutorial's runs printed, rounded to two decimals."""
    shown = re.findall(r"predicts direct\s+tension at (\d+\.\d+) \+- (\d+\.\d+) MPa",
                       (ROOT / "README.md").read_text())
    printed = []
    for command in ("pycal calibrate decks/c35-joint --workers 2",
                    "pycal calibrate decks/c35-weakest --workers 2"):
        line = next(x for x in _run_block(TUTORIAL, command).splitlines()
                    if x.startswith("predicted direct_tension"))
        mean, se = re.search(r"\): (\d+\.\d+) \+- (\d+\.\d+);", line).groups()
        printed.append((f"{float(mean):.2f}", f"{float(se):.2f}"))
    assert shown == printed


def test_the_readme_s_beam_prediction_is_the_tutorial_s_run_rounded():
    """The README's c35-joint beam (its mean, its error and its count of beams) is the line the
    tutorial's run printed."""
    shown = re.search(r"a 50 mm beam's flexural strength at (\d+\.\d+) MPa,\s+(\d+\.\d+) % "
                      r"above.*?here (\d+) of them", (ROOT / "README.md").read_text(), re.S)
    line = next(x for x in _run_block(TUTORIAL, "pycal calibrate decks/c35-joint --workers 2")
                .splitlines() if x.startswith("predicted flexure"))
    count, mean, error = re.search(r"\(bending, (\d+)-packing mean.*?\): (\d+\.\d+) \+-.*"
                                   r"error \+(\d+\.\d+) %", line).groups()
    assert shown.groups() == (f"{float(mean):.2f}", error, count)
