"""Where the timestep stops being stable: the small disc at timestep factors and kn_ks values.

    python benchmarks/timestep_stability.py

dt = factor * sqrt(m_min / k_max) with k_max the stiffest mode (templates/interactions.lmp.j2),
so one factor should hold for every kn_ks. Prints status and peak per (kn_ks, factor).
Runs bypass pycal's own factor limit (run_study's check) to find where runs really blow up.
"""

from __future__ import annotations

import sys
from pathlib import Path

from pycal import run as run_module
from pycal.bench import with_field
from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
FACTORS = [0.5, 0.7, 0.9, 1.1, 1.4]
KN_KS = [0.05, 0.1, 1.0, 20.0]


def main() -> int:
    run_module.STABLE_TIMESTEP_FACTOR = 10.0       # measure past pycal's own refusal
    study = load_study(ROOT / "decks" / "small" / "study.yaml")
    cases = [(r, f) for r in KN_KS for f in FACTORS]
    studies = [with_field(study.with_microparameters(kn_ks=r), "numerics.timestep_factor", f)
               for r, f in cases]
    results = run_studies(studies, Store(), workers=2, progress=False)
    print("| kn_ks | " + " | ".join(f"factor {f}" for f in FACTORS) + " |")
    print("|---:|" + "---|" * len(FACTORS))
    for r in KN_KS:
        cells = []
        for (rr, _f), res in zip(cases, results, strict=True):
            if rr == r:
                peak = res.get("peak_load_kN")
                cells.append(f"{res['status']} {peak:.3g} kN" if peak and res["status"] == "ok"
                             else res["status"])
        print(f"| {r} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
