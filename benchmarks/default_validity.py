"""Validity at the default loading: decks/c35 calibrated to the battery's targets (read back
from benchmarks/targets.py's stores), then each estimate on packings 1..N at the deck's own
loading (two speeds) and at one speed and 80 transit times: the valid fraction of each, and the
mean peak (issue 47's question: does the two-speed default cost valid tests?).

    python benchmarks/default_validity.py --store /tmp/targets [--targets 45/0.3 ...]
        [--packings 16]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pycal.calibrate import Calibration
from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import load_study
from pycal.validity import fraction_interval

C35 = Path(__file__).resolve().parent.parent / "decks" / "c35" / "study.yaml"
ONE_SPEED = ["loading.fast_factor=1", "loading.transit_times=80"]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--store", required=True)
    parser.add_argument("--targets", nargs="+", default=["45/0.3", "25/0.6", "15/0.3", "35/0.9"])
    parser.add_argument("--packings", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    print("| target (kN / mm) | default: valid (95 %), mean peak kN | one speed, 80 transit times: "
          "valid (95 %), mean peak kN |")
    print("|---|---|---|", flush=True)
    for text in args.targets:
        load, disp = text.split("/")
        targets = [f"target.peak_load_kN={load}", f"target.peak_displacement_mm={disp}"]
        store = Store(Path(args.store) / text.replace("/", "_"))
        estimate = Calibration(load_study(C35, targets), store, workers=args.workers,
                               progress=False).run()["estimate"]
        cells = []
        for overrides in ([], ONE_SPEED):
            study = load_study(C35, targets + overrides).with_microparameters(**estimate)
            r = run_ensembles([study], store, workers=args.workers, progress=False,
                              count=args.packings)[0]
            k = sum(m.get("valid") is True for m in r["members"])
            lo, hi = fraction_interval(k, args.packings)
            cells.append(f"{k} of {args.packings} [{lo:.2f}, {hi:.2f}], {r['peak_load_kN']:.2f}")
        print(f"| {text} | {cells[0]} | {cells[1]} |", flush=True)


if __name__ == "__main__":
    main()
