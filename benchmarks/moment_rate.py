"""The loading rate against the moment factor: the peak's displacement over the one the
loading-rate law expects, steps and wall per run, at beta 1, 0.5, 0.25, 0.1 (sigma_c 10,
tau_c 110, E_c 3), on the small disc and the small rectangle, seeds 1-2 (docs/index.md "Moment
factor"). A law that ignores beta lets the steps grow with the peak's displacement.

    PYCAL_RUNS=/tmp/rate .venv/bin/python benchmarks/moment_rate.py [WORKERS]
"""

from __future__ import annotations

import sys

from pycal import brazilian, compression
from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

DECKS = ("decks/small/study.yaml", "decks/small-compression/study.yaml")
POINT = {"sigma_c": 10.0, "tau_c": 110.0, "E_c": 3.0}


def main(workers: int = 1) -> None:
    cases = [(deck, beta, seed, load_study(deck, [f"specimen.seed={seed}"])
              .with_microparameters(**POINT, beta=beta))
             for deck in DECKS for beta in (1.0, 0.5, 0.25, 0.1) for seed in (1, 2)]
    results = run_studies([c[3] for c in cases], Store(), workers=workers, progress=False)
    print("| specimen | beta | seed | strength (MPa) | peak travel / expected | steps | wall (s) "
          "| quasi-static | valid |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---|")
    for (_, beta, seed, study), r in zip(cases, results, strict=True):
        if study.scene == "brazilian":
            expected, travel = brazilian.expected_peak_mm(study), r.get("platen_displacement_mm")
            strength = r.get("splitting_strength_MPa")
        else:
            expected, travel = compression.expected_peak_mm(study), r.get("peak_displacement_mm")
            strength = r.get("peak_stress_MPa")
        print(f"| {study.name} | {beta:g} | {seed} | {strength or 0:.3g} | "
              f"{(travel or 0) / expected:.2f} | {r.get('steps')} | {r.get('wall_s') or 0:.1f} | "
              f"{r.get('quasi_static')} | {r.get('valid')} |")


if __name__ == "__main__":
    main(*map(int, sys.argv[1:]))
