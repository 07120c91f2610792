"""LAMMPS's own softening bond: bpm/rotational's `smooth yes` on the map's four tests.

With `smooth yes` LAMMPS multiplies a bond's forces by 1 - B^4, B its breaking sum: a bond
pulled apart rises to B = 5^(-1/4) = 0.669 and softens to nothing at B = 1, its peak
B (1 - B^4) = 0.53499 of F_rc. pycal's decks use `smooth no` (a brittle bond: docs/model.md
"Physical model"). This benchmark copies templates/ with the one line switched to `smooth yes`
and the bond strengths sigma_c and tau_c divided by 0.53499, so that a bond's peak force under
a proportional load is still sigma_c A (tau_c A), and runs `benchmarks/scatter_map.py`'s row
through it ($PYCAL_TEMPLATES; its hash is in every run key, so the runs never mix with the
shipped templates'), beside the same row with the shipped templates: the softening branch's
effect on each strength, its ratio to the splitting strength, and the beam's scatter
(docs/model.md "The weakest link").

    PYCAL_RUNS=/tmp/smooth .venv/bin/python benchmarks/bond_smoothing.py [--packings 8]
        [--beams 8] [--rows 0/0.1]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SMOOTH_PEAK = 0.53499     # max of B (1 - B^4): at B = 5^(-1/4)
LINES = {
    "bond_style      bpm/rotational smooth no ": "bond_style      bpm/rotational smooth yes ",
    "variable sigma          equal ${sigma_c}*1.0e6    # Pa":
        f"variable sigma          equal ${{sigma_c}}*1.0e6/{SMOOTH_PEAK}    # Pa",
    "variable tau            equal ${tau_c}*1.0e6    # Pa":
        f"variable tau            equal ${{tau_c}}*1.0e6/{SMOOTH_PEAK}    # Pa",
}


def smoothed_templates(folder: Path) -> Path:
    """templates/ with interactions.lmp.j2's bond style smoothed and its strengths raised."""
    out = folder / "templates"
    shutil.copytree(ROOT / "templates", out)
    path = out / "interactions.lmp.j2"
    text = path.read_text()
    for old, new in LINES.items():
        if old not in text:
            raise SystemExit(f"{path}: no line {old!r} to change (the template moved on)")
        text = text.replace(old, new)
    path.write_text(text)
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--packings", default="8")
    parser.add_argument("--beams", default="8")
    parser.add_argument("--rows", default="0/0.1")
    args = parser.parse_args()
    command = [sys.executable, str(ROOT / "benchmarks" / "scatter_map.py"), "--packings",
               args.packings, "--beams", args.beams, "--rows", args.rows]
    with tempfile.TemporaryDirectory() as tmp:
        smoothed = smoothed_templates(Path(tmp))
        for label, templates in (("brittle (shipped)", None),
                                 (f"smooth yes, strengths / {SMOOTH_PEAK}", smoothed)):
            env = dict(os.environ)
            env.pop("PYCAL_TEMPLATES", None)
            if templates is not None:
                env["PYCAL_TEMPLATES"] = str(templates)
            print(f"## {label}", flush=True)
            subprocess.run(command, env=env, check=True)


if __name__ == "__main__":
    main()
