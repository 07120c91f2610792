"""Where a run's time goes: LAMMPS's own timing sections, the steps before and after the peak,
and what lies outside LAMMPS's loop (start-up, reading the data file, pycal's reading).

    python benchmarks/run_breakdown.py RUN_DIR [RUN_DIR ...]

Prints the mean over the runs given (their result.json and curve.csv).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def breakdown(run_dir: Path) -> dict:
    r = json.loads((run_dir / "result.json").read_text())
    curve = np.loadtxt(run_dir / "curve.csv", delimiter=",", skiprows=1, ndmin=2)
    peak = int(np.argmax(curve[:, 1]))
    t = r.get("timing", {})
    loop = t.get("loop_s", 0.0)
    after = 1 - (peak + 1) / len(curve)          # the share of the samples past the peak
    return {"wall_s": r["wall_s"], "loop_s": loop, "outside_loop_s": r["wall_s"] - loop,
            "bond_s": t.get("time_bond_s", 0.0), "pair_s": t.get("time_pair_s", 0.0),
            "modify_s": t.get("time_modify_s", 0.0), "output_s": t.get("time_output_s", 0.0),
            "neigh_s": t.get("time_neigh_s", 0.0), "steps": r["steps"],
            "steps_after_peak_share": after, "loop_after_peak_s": loop * after}


def main(paths: list[str]) -> None:
    rows = [breakdown(Path(p)) for p in paths]
    print(f"mean of {len(rows)} run(s)\n\n| part | mean | sd |\n|---|---:|---:|")
    for key in rows[0]:
        values = np.array([row[key] for row in rows], dtype=float)
        sd = values.std(ddof=1) if len(values) > 1 else 0.0
        print(f"| {key} | {values.mean():.4g} | {sd:.2g} |")


if __name__ == "__main__":
    main(sys.argv[1:])
