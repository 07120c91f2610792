"""What in the two fitted tests moves with the bonds' strength scatter: decks/c35-joint's
splitting and compression tests at its estimate (as benchmarks/scatter_map.py's POINT, beta
0.1), on the same packings, at scatters 0, 0.25 and 0.5 and at a step of each bond strength
(tau_c x 1.3, sigma_c x 1.15, no scatter). A lab reads these from those two tests: the UCS, the
axial strain at the peak, E and nu, and the splitting load and crosshead displacement at its
peak; the curve's shape, UCS / (E strain at peak), says whether the scatter bends the
compression curve before its peak (docs/model.md "The weakest link"). Every mean is of every
member, +- its se; E and nu of the packings whose gauge read them.

    PYCAL_RUNS=/tmp/signature .venv/bin/python benchmarks/scatter_signature.py [--packings 12]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import scatter_map  # benchmarks/, beside this script

from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
# c35-joint's documented estimate (benchmarks/scatter_map.py's POINT), beta fixed at 0.1
POINT = {**scatter_map.POINT, "beta": 0.1, "strength_scatter": 0.0}
ROWS = (("none", {}), ("scatter 0.25 (m 4)", {"strength_scatter": 0.25}),
        ("scatter 0.5 (m 2)", {"strength_scatter": 0.5}),
        ("tau_c x 1.3", {"tau_c": POINT["tau_c"] * 1.3}),
        ("sigma_c x 1.15", {"sigma_c": POINT["sigma_c"] * 1.15}))


def _cell(values: list[float], scale: float = 1.0) -> str:
    v = np.asarray(values) * scale
    return f"{v.mean():.3g} +- {v.std(ddof=1) / np.sqrt(len(v)):.2g}"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--packings", type=int, default=12)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    joint = dict(load_study(ROOT / "decks" / "c35-joint" / "study.yaml").tests)
    studies = [joint[t].with_microparameters(**{**POINT, **change})
               for _, change in ROWS for t in ("compression", "splitting")]
    start = time.perf_counter()
    results = run_ensembles(studies, Store(), workers=args.workers, progress=False,
                            count=[args.packings] * len(studies))
    print(f"{len(studies) * args.packings} runs, {time.perf_counter() - start:.0f} s")
    print("| point | UCS MPa | axial strain at peak (1e-3) | E GPa (packings) | nu | "
          "UCS / (E strain) | splitting load kN | platens' travel at peak mm |")
    print("|---|---|---|---|---|---|---|---|")
    for k, (name, _) in enumerate(ROWS):
        comp, split = results[2 * k]["members"], results[2 * k + 1]["members"]

        def of(members, key):
            return [m[key] for m in members if m.get(key) is not None]

        gauged = [m for m in comp if m.get("youngs_modulus_GPa")]
        shape = [m["peak_stress_MPa"] / (m["youngs_modulus_GPa"] * 1e3 * m["axial_strain_at_peak"])
                 for m in gauged]
        print(f"| {name} | {_cell(of(comp, 'peak_stress_MPa'))} | "
              f"{_cell(of(comp, 'axial_strain_at_peak'), 1e3)} | "
              f"{_cell(of(gauged, 'youngs_modulus_GPa'))} ({len(gauged)}) | "
              f"{_cell(of(gauged, 'poisson_ratio'))} | {_cell(shape)} | "
              f"{_cell(of(split, 'peak_load_kN'))} | {_cell(of(split, 'peak_displacement_mm'))} |",
              flush=True)


if __name__ == "__main__":
    main()
