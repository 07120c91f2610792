"""Why some of the demo's verified packings are not valid tests: decks/c35 at the demo's estimate
(E_c 2.509, kn_ks 0.998, mu 1.24, sigma_c 10.22, tau_c 111.5) on packings 1-16 at the shipped
loading rate (40 transit times to the expected peak) and at half its speed (80). For each
packing: the peak, the two quasi-static measures (the jaws' load imbalance and the kinetic
energy over the work, limits 5 % and 1 %) and the verdict, so that a run flagged "not
quasi-static" can be told from one whose loading had inertia: if halving the speed leaves its
peak where it was, the kinetic energy came from the cracking, not from the loading.

    PYCAL_RUNS=/tmp/validity .venv/bin/python benchmarks/demo_validity.py [--workers 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

C35 = Path(__file__).resolve().parent.parent / "decks" / "c35" / "study.yaml"
ESTIMATE = {"E_c": 2.509, "kn_ks": 0.9981, "mu": 1.24, "sigma_c": 10.22, "tau_c": 111.5}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=16)
    args = parser.parse_args()
    cases = [(seed, tt, load_study(C35, [f"specimen.seed={seed}", f"loading.transit_times={tt}"])
              .with_microparameters(**ESTIMATE))
             for seed in range(1, args.packings + 1) for tt in (40, 80)]
    results = run_studies([c[2] for c in cases], Store(), workers=args.workers, progress=False)
    print("| seed | transit times | peak (kN) | imbalance | kinetic / work | quasi-static | valid "
          "| why not |")
    print("|---:|---:|---:|---:|---:|---|---|---|")
    for (seed, tt, _), r in zip(cases, results, strict=True):
        print(f"| {seed} | {tt} | {r['peak_load_kN']:.4g} | {r['imbalance_at_peak']:.4f} | "
              f"{r['kinetic_to_work_at_peak']:.4f} | {r['quasi_static']} | {r['valid']} | "
              f"{(r.get('invalid_reason') or '')[:90]} |")
    for tt in (40, 80):
        mine = [r for (_, t, _), r in zip(cases, results, strict=True) if t == tt]
        print(f"\ntransit times {tt}: {sum(r['valid'] for r in mine)} of {len(mine)} valid, "
              f"{sum(r['quasi_static'] for r in mine)} quasi-static, mean peak "
              f"{sum(r['peak_load_kN'] for r in mine) / len(mine):.4g} kN, mean wall "
              f"{sum(r['wall_s'] for r in mine) / len(mine):.1f} s")


if __name__ == "__main__":
    main()
