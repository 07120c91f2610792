"""How well do the jump's laws hold? Peak load ~ strength, displacement at peak ~ strength/E_c.

Scales both bond strengths, then E_c, by 0.5 and 2 around a study's initial values and prints
each measured ratio beside the law's (default: the small disc).

    .venv/bin/python benchmarks/jump_laws.py [STUDY]
"""

from __future__ import annotations

import sys

from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study


def main(path: str = "decks/small/study.yaml") -> None:
    study = load_study(path)
    x0 = study.initial
    cases = [("centre", {}, 1.0, 1.0)]
    for k in (0.5, 2.0):
        cases.append((f"strengths x{k:g}", {"sigma_c": x0.sigma_c * k, "tau_c": x0.tau_c * k},
                      k, k))
        cases.append((f"E_c x{k:g}", {"E_c": x0.E_c * k}, 1.0, 1.0 / k))
    results = run_studies([study.with_microparameters(**c[1]) for c in cases], Store(),
                          progress=False)
    f0, d0 = results[0]["peak_load_kN"], results[0]["peak_displacement_mm"]
    print("| change | load ratio | law | displacement ratio | law |")
    print("|---|---:|---:|---:|---:|")
    for (name, _, f_law, d_law), r in zip(cases, results, strict=True):
        print(f"| {name} | {r['peak_load_kN'] / f0:.3f} | {f_law:g} | "
              f"{r['peak_displacement_mm'] / d0:.3f} | {d_law:g} |")


if __name__ == "__main__":
    main(*sys.argv[1:])
