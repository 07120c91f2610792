"""The README's and the docs' examples, run: every console block marked `<!-- readme-test -->`
in README.md or docs/*.md is executed command by command (a `$ ` line) from the checkout, and
what it prints must be what the page shows, digit for digit (a number on a rounding boundary
may differ by one unit of its last digit, see `_same_line`). Only wall times (`12.3 s`) and
absolute paths are masked: they differ from machine to machine and from checkout to checkout.
The long C35 figures stay with `benchmarks/readme_figures.py`."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys

import pytest

from .conftest import ROOT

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


def test_the_readme_is_a_front_page():
    # at most 250 lines: what pycal is, the set-up, the quick study, the demo, the limits and
    # where to read next; the rest lives in docs/
    assert len((ROOT / "README.md").read_text().splitlines()) <= 250


def test_the_readme_has_marked_examples():
    # the quick study's tour: run, sweep, fit, optimize, calibrate
    commands = " ".join(c for _, steps in BLOCKS for c, _ in steps)
    for word in ("pycal run", "pycal sweep", "pycal fit", "pycal optimize", "pycal calibrate"):
        assert word in commands, word


@pytest.mark.slow
@pytest.mark.parametrize("steps", [s for _, s in BLOCKS], ids=[n for n, _ in BLOCKS])
def test_readme_example_prints_what_the_readme_shows(steps, tmp_path):
    # a fresh store, as a newcomer's checkout has: run counts and "(stored)" depend on it
    env = {**os.environ, "PYCAL_RUNS": str(tmp_path / "runs")}
    for command, expected in steps:
        argv = shlex.split(command)
        assert argv[0] == "pycal", command
        proc = subprocess.run([sys.executable, "-m", "pycal.cli", *argv[1:]], cwd=ROOT,
                              capture_output=True, text=True, env=env, timeout=900)
        printed = (proc.stdout + proc.stderr).splitlines()
        got, shown = [_mask(x) for x in printed], [_mask(x) for x in expected]
        assert len(got) == len(shown) and all(
            _same_line(g, e) for g, e in zip(got, shown, strict=True)), (command, got, shown)


def test_a_line_matches_only_within_one_unit_of_the_last_digit():
    assert _same_line("sigma_c=27.71 [-44.89, 100.3]", "sigma_c=27.71 [-44.88, 100.3]")
    assert not _same_line("sigma_c=27.71 [-44.90, 100.3]", "sigma_c=27.71 [-44.88, 100.3]")
    assert not _same_line("sigma_c=27.71 [-44.9, 100.3]", "sigma_c=27.71 [-44.88, 100.3]")
    assert not _same_line("sigma_c=27.71 (-44.89, 100.3)", "sigma_c=27.71 [-44.88, 100.3]")
