"""The README's quick examples, run: every console block marked `<!-- readme-test -->` is
executed command by command (a `$ ` line) from the checkout, and what it prints must be what the
README shows, digit for digit. Only wall times (`12.3 s`) and absolute paths are masked: they
differ from machine to machine and from checkout to checkout. The long C35 figures stay with
`benchmarks/readme_figures.py`."""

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


def _blocks() -> list[tuple[str, list[tuple[str, list[str]]]]]:
    """(name, [(command, expected lines)]) for every marked console block of the README."""
    text = (ROOT / "README.md").read_text()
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


BLOCKS = _blocks()


def test_the_readme_has_marked_examples():
    # the quick study's tour: run, sweep, fit, optimize, calibrate
    commands = " ".join(c for _, steps in BLOCKS for c, _ in steps)
    for word in ("pycal run", "pycal sweep", "pycal fit", "pycal optimize", "pycal calibrate"):
        assert word in commands, word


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
        assert [_mask(x) for x in printed] == [_mask(x) for x in expected], command
