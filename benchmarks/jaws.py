"""Rigid loading configurations on C35 (no packing strips; benchmarks/strips.py has those):
packing seeds 1-12 for flat platens and jaws of radius 1.25, 1.5 and 2 R, at one point of
microparameters (default: the rigid-jaw calibration's estimate pycal shipped before strips).
Prints a per-seed table (first bond failure, first 5 % drop, maximum, validity, where cracking
started, wall time) and a summary per configuration.

    python benchmarks/jaws.py [E_c kn_ks mu sigma_c tau_c]
"""

from __future__ import annotations

import statistics
import sys
from dataclasses import replace
from pathlib import Path

from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
POINT = {"E_c": 4.206, "kn_ks": 1.008, "mu": 1.24, "sigma_c": 11.63, "tau_c": 112.7}
CONFIGS = [("flat", 1.5), ("jaws", 1.25), ("jaws", 1.5), ("jaws", 2.0)]
SEEDS = range(1, 13)


def _f(v, fmt=".3g"):
    return "-" if v is None else format(v, fmt)


def main(argv: list[str]) -> int:
    point = dict(zip(POINT, map(float, argv), strict=False)) if argv else POINT
    base = load_study(ROOT / "decks" / "c35" / "study.yaml").with_microparameters(**point)
    base = replace(base, specimen=replace(base.specimen, ensemble=1))
    jobs = [(c, seed, replace(base, specimen=replace(base.specimen, seed=seed),
                              loading=replace(base.loading, platens=c[0],
                                              jaw_radius_ratio=c[1], strip=None)))
            for c in CONFIGS for seed in SEEDS]
    results = run_studies([j[2] for j in jobs], Store(), workers=2, progress=False)
    print(f"point: {point}\n")
    print("| loading | seed | first break (kN) | first 5 % drop (kN) | maximum (kN) | at (mm) | "
          "valid | crack started at (y/R) | wall (s) |")
    print("|---|---:|---:|---:|---:|---:|---|---:|---:|")
    for (c, seed, _), r in zip(jobs, results, strict=True):
        name = "flat" if c[0] == "flat" else f"jaws {c[1]} R"
        y = r.get("initiation_y_mm")
        print(f"| {name} | {seed} | {_f(r.get('first_break_load_kN'))} | "
              f"{_f(r.get('first_drop_load_kN'))} | {_f(r.get('peak_load_kN'))} | "
              f"{_f(r.get('peak_displacement_mm'))} | {r.get('valid')} | "
              f"{_f(None if y is None else y / 50.0, '+.2f')} | {_f(r.get('wall_s'), '.1f')} |")
    print("\n| loading | mean maximum (kN) | CoV | se of the mean | valid | mean first drop "
          "(kN) | first drop = maximum | mean wall (s) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for c in CONFIGS:
        rs = [r for (cc, _, _), r in zip(jobs, results, strict=True) if cc == c
              and r["status"] == "ok"]
        peaks = [r["peak_load_kN"] for r in rs]
        mean, sd = statistics.mean(peaks), statistics.stdev(peaks)
        same = sum(abs(r["first_drop_load_kN"] - r["peak_load_kN"]) < 1e-9 for r in rs)
        name = "flat" if c[0] == "flat" else f"jaws {c[1]} R"
        print(f"| {name} | {mean:.2f} | {sd / mean:.0%} | {sd / mean / len(peaks) ** 0.5:.0%} | "
              f"{sum(r['valid'] for r in rs)}/{len(rs)} | "
              f"{statistics.mean(r['first_drop_load_kN'] for r in rs):.2f} | "
              f"{same}/{len(rs)} | {statistics.mean(r['wall_s'] for r in rs):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
