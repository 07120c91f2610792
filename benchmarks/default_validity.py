"""Validity at the default loading: decks/c35 calibrated to the battery's targets (read back
from benchmarks/targets.py's stores), then each estimate on packings 1..N at the deck's own
loading (two speeds) and at one speed and 80 transit times: the valid fraction of each, and the
mean peak (issue 47's question: does the two-speed default cost valid tests?).

    python benchmarks/default_validity.py --store /tmp/targets [--targets 45/0.3 ...]
        [--packings 16] [--variant loading.fast_factor=4 ...]

With --variant, a third column: the default with those overrides. Each cell also counts the
invalid tests by their reason (a crack that started near a jaw, or not quasi-static).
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
    parser.add_argument("--variant", nargs="*", default=[])
    args = parser.parse_args()
    columns = [[], ONE_SPEED] + ([args.variant] if args.variant else [])
    print("| target (kN / mm) | default: valid (95 %), mean peak kN | one speed, 80 transit times: "
          "valid (95 %), mean peak kN |" + (f" {' '.join(args.variant)} |" if args.variant else ""))
    print("|---|---|---|" + ("---|" if args.variant else ""), flush=True)
    for text in args.targets:
        load, disp = text.split("/")
        targets = [f"target.peak_load_kN={load}", f"target.peak_displacement_mm={disp}"]
        store = Store(Path(args.store) / text.replace("/", "_"))
        estimate = Calibration(load_study(C35, targets), store, workers=args.workers,
                               progress=False).run().summary["estimate"]
        cells = []
        for overrides in columns:
            study = load_study(C35, targets + overrides).with_microparameters(**estimate)
            r = run_ensembles([study], store, workers=args.workers, progress=False,
                              count=args.packings)[0]
            k = sum(m.get("valid") is True for m in r["members"])
            lo, hi = fraction_interval(k, args.packings)
            reasons = [m.get("invalid_reason") or "" for m in r["members"]
                       if m.get("valid") is not True]
            jaw = sum("near the" in why for why in reasons)
            cells.append(f"{k} of {args.packings} [{lo:.2f}, {hi:.2f}], "
                         f"{r['peak_load_kN']:.2f} (invalid: {jaw} near a jaw, "
                         f"{len(reasons) - jaw} other)")
        print("| " + " | ".join([text, *cells]) + " |", flush=True)


if __name__ == "__main__":
    main()
