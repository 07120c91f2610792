"""The compression gauge (issue 33): does a gauge length that cracked before half the peak still
read elastic figures? For every compression run in a store, the share of its gauge length's
bonds broken before half the peak (`gauge_damage_share`, as compression.py reads it) against how
far its modulus and Poisson's ratio at half the peak lie from its own reading at a quarter of the
peak (both from its curve.csv, so a run whose E and nu the rule voids is read too).

    PYCAL_RUNS=... .venv/bin/python benchmarks/gauge_damage.py [STORE]

Make the store first, e.g. `pycal calibrate decks/c35-joint` (90-odd C35 rectangles at the
state points of its sweep, estimate and hold-out).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np

from pycal.compression import GAUGE_DAMAGE_SHARE, elastic_figures
from pycal.store import Store

BINS = [(0.0, 0.0), (0.0, 0.005), (0.005, 0.01), (0.01, 0.02), (0.02, 0.04), (0.04, 1.0)]


def readings(run: Path) -> dict | None:
    """A compression run's damage share and its E and nu at a half and a quarter of the peak."""
    result = json.loads((run / "result.json").read_text())
    if result.get("scene") != "compression" or result.get("status") != "ok" \
            or result.get("gauge_damage_share") is None:
        return None
    c = np.genfromtxt(run / "curve.csv", delimiter=",", names=True)
    curve = np.column_stack([c[n] for n in c.dtype.names])
    peak = int(np.argmin(np.abs(curve[:, 1] - result["peak_load_kN"])))
    section_m2 = result["peak_load_kN"] * 1e3 / (result["peak_stress_MPa"] * 1e6)
    half = elastic_figures(curve, section_m2, 0.5, peak)
    quarter = elastic_figures(curve, section_m2, 0.25, peak)
    if None in (*half.values(), *quarter.values()):
        return None
    return {"share": result["gauge_damage_share"],
            "E_ratio": half["youngs_modulus_GPa"] / quarter["youngs_modulus_GPa"],
            "nu_rise": half["poisson_ratio"] - quarter["poisson_ratio"],
            "voided": result["youngs_modulus_GPa"] is None}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("store", nargs="?")
    args = parser.parse_args()
    root = Store(args.store).root
    rows = [r for run in sorted(root.glob("*/")) if (run / "result.json").exists()
            and (r := readings(run)) is not None]
    print(f"{len(rows)} compression runs in {root}; the rule voids E and nu past "
          f"{GAUGE_DAMAGE_SHARE:.0%}\n")
    print("| gauge length's bonds broken by half the peak | runs | E(1/2) / E(1/4) | "
          "nu(1/2) - nu(1/4) | largest rise | voided |")
    print("|---|---:|---:|---:|---:|---:|")
    for lo, hi in BINS:
        sel = [r for r in rows if (r["share"] == 0 if hi == 0 else lo < r["share"] <= hi)]
        if not sel:
            continue
        e = [r["E_ratio"] for r in sel]
        nu = [r["nu_rise"] for r in sel]

        def se(v):
            return statistics.stdev(v) / len(v) ** 0.5 if len(v) > 1 else 0.0
        label = "none" if hi == 0 else f"{lo:.1%}-{hi:.1%}"
        print(f"| {label} | {len(sel)} | {statistics.mean(e):.4f} +- {se(e):.4f} | "
              f"{statistics.mean(nu):+.4f} +- {se(nu):.4f} | {max(nu):+.3f} | "
              f"{sum(r['voided'] for r in sel)} |")


if __name__ == "__main__":
    main()
