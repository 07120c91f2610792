"""The resolution a calibrated set holds at: decks/c35-joint's estimate on its splitting,
compression and direct tension tests at the calibrated radii (1-2 mm), 1.5 times finer and 2
times finer (the same specimens, porosity and bonding rule), each on its own packings: the mean
strength, its 95 % half-width and the valid fraction, then the power p of the radius that each
test's strength follows (strength ~ r^p, least squares on the log means).

    python benchmarks/resolution.py --calibration runs/calibrations/c35-joint-KEY
        [--packings 10 16 8] [--workers 2]

The packings per test default to about what knows each mean to +-5 % at the calibrated radii
(splitting CoV about 7 %: 10; direct tension about 6 %: 8), but 16 for the UCS (its CoV of
about 18 % would need some 50: its half-width is printed).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pycal.ensemble import run_ensembles
from pycal.optimize import Z95
from pycal.scene import se_key
from pycal.store import Store
from pycal.study import load_study

DECK = Path(__file__).resolve().parent.parent / "decks" / "c35-joint" / "study.yaml"
FINER = (1.0, 1.5, 2.0)
QUANTITY = {"splitting": "splitting_strength_MPa", "compression": "peak_stress_MPa",
            "direct_tension": "tensile_strength_MPa"}


def tests(study):
    """The three tests of c35-joint: its two fitted ones and its direct tension prediction."""
    named = dict(study.tests)
    named["direct_tension"] = next(t for n, t, _ in study.predictions if n == "direct_tension")
    return named


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--calibration", required=True)
    parser.add_argument("--packings", type=int, nargs=3, default=[10, 16, 8])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--store", default=None)
    args = parser.parse_args()
    estimate = json.loads((Path(args.calibration) / "summary.json").read_text())["estimate"]
    study = load_study(DECK)
    store = Store(Path(args.store)) if args.store else Store()
    print("| test | radii (mm) | packings | mean strength (MPa) | 95 % half-width | valid | "
          "wall s |")
    print("|---|---|---:|---:|---:|---:|---:|", flush=True)
    powers = {}
    for (name, test), packings in zip(tests(study).items(), args.packings, strict=True):
        logs = []
        for finer in FINER:
            s = test.specimen
            spec = replace(s, radius_min_mm=s.radius_min_mm / finer,
                           radius_max_mm=s.radius_max_mm / finer)
            member = replace(test, specimen=spec).with_microparameters(**estimate)
            start = time.perf_counter()
            r = run_ensembles([member], store, workers=args.workers, progress=False,
                              count=packings, lab_mean=True)[0]
            wall = time.perf_counter() - start
            q = QUANTITY[name]
            mean, se = r.get(q), r.get(se_key(q))
            half = 100 * Z95 * se / mean if mean and se else float("nan")
            logs.append((math.log(spec.radius_max_mm), math.log(mean) if mean else float("nan")))
            print(f"| {name} | {spec.radius_min_mm:.3g}-{spec.radius_max_mm:.3g} | {packings} | "
                  f"{mean:.4g} | +-{half:.1f} % | {r.get('valid_fraction') or 0:.2f} | "
                  f"{wall:.0f} |", flush=True)
        x, y = np.array(logs).T
        powers[name] = float(np.polyfit(x, y, 1)[0])
    print()
    for name, p in powers.items():
        print(f"{name}: strength ~ r^{p:.3f}")


if __name__ == "__main__":
    main()
