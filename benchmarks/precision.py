"""Precision per minute: the C35 calibration over a grid of sweep designs and packing counts.

    PYCAL_RUNS=/tmp/precision python benchmarks/precision.py [--workers 2] [--designs ...]
        [--sweeps ...] [--packings ...]

Grid: design paper or cheap; sweep packings 4 or 8; verification and hold-out packings 8, 16,
or sequential to +-5 % (95 %) in batches of four, at most 48 each. Every configuration
calibrates decks/c35 (strips, jaws, its target) in one shared store, so runs that two
configurations share are computed once; the table's "fresh wall" is what the configuration
would take alone on a fresh store: the wall time of every LAMMPS run it used, over the
workers (the driver's own overhead, a few seconds, is not in it). Prints runs, fresh wall,
the estimate, the 95 % half-widths of the verified and held-out mean load, the held-out error,
whether the held-out mean is consistent, and the valid fractions.
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

from pycal.calibrate import Calibration
from pycal.store import Store
from pycal.study import load_study

C35 = Path(__file__).resolve().parent.parent / "decks" / "c35" / "study.yaml"
# fixed counts switch the sequential rule off: decks/c35 ships it on
PACKINGS = {"8": ["calibration.verify_packings=8", "calibration.holdout=8",
                  "calibration.precision_percent=0"],
            "16": ["calibration.verify_packings=16", "calibration.holdout=16",
                   "calibration.precision_percent=0"],
            "seq 5 %": ["calibration.verify_packings=8", "calibration.holdout=8",
                        "calibration.precision_percent=5", "calibration.max_packings=48"]}


def fresh_wall_s(used: set, workers: int) -> float:
    total = 0.0
    for run_dir in used:
        path = Path(run_dir) / "result.json"
        if path.exists():
            total += json.loads(path.read_text()).get("wall_s") or 0.0
    return total / workers


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--designs", nargs="*", default=["paper", "cheap"])
    parser.add_argument("--sweeps", nargs="*", default=["4", "8"], help="sweep packings")
    parser.add_argument("--packings", nargs="*", default=list(PACKINGS),
                        help=f"verification and hold-out: any of {', '.join(PACKINGS)}")
    args = parser.parse_args()
    store = Store()
    designs, sweeps = args.designs, args.sweeps
    print("| design | sweep packings | verify / hold-out | runs | fresh wall (s) | E_c | "
          "sigma_c | verified load (kN) | +-95 % | held out (kN) | +-95 % | held-out error "
          "| consistent | valid (verified, held out) |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
    for design, sweep, packings in itertools.product(designs, sweeps, args.packings):
        overrides = [f"calibration.design={design}", f"specimen.ensemble={sweep}",
                     *PACKINGS[packings]]
        cal = Calibration(load_study(C35, overrides), store, workers=args.workers,
                          progress=False)
        s = cal.run().summary
        v, h = s["verified"], s["holdout"]
        p, hw = s["packings"], s["half_width_percent"]
        print(f"| {design} | {sweep} | {packings} ({p['verified']} / {p['holdout']}) | "
              f"{s['runs_used']} | {fresh_wall_s(cal.lab.used, args.workers):.0f} | "
              f"{s['estimate']['E_c']:.4g} | {s['estimate']['sigma_c']:.4g} | "
              f"{v['peak_load_kN']:.4g} | {hw['verified']:.1f} % | {h['peak_load_kN']:.4g} | "
              f"{hw['holdout']:.1f} % | {h['error_percent']['load']:.1f} % | "
              f"{h['verdict']} | {v['valid_fraction']:.2f}, {h['valid_fraction']:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
