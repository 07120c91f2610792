"""The compression match against the specimen's size (issue 33): c35-joint's compression test at
an estimate, on its 50 x 100 mm rectangle and on ASTM C39's smallest cylinder section, 100 x 200
mm (the same radii, 1-2 mm: about four times the discs), N packings each. Prints per size: the
UCS, E and nu (ensemble mean +- se, and each one's CoV over the packings), the valid fraction,
the packings whose gauge the rule voided (compression.GAUGE_DAMAGE_SHARE), and the wall and
steps per run.

    PYCAL_RUNS=/tmp/size .venv/bin/python benchmarks/compression_size.py [--workers 2]
        [--packings 8] [--estimate E_c=40.413,kn_ks=2.1248,...]
"""

from __future__ import annotations

import argparse
import json
import statistics
from dataclasses import replace
from pathlib import Path

from pycal.ensemble import run_ensemble
from pycal.scene import se_key
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
JOINT = ROOT / "decks" / "c35-joint" / "study.yaml"
ESTIMATE = {"E_c": 40.413, "kn_ks": 2.1248, "mu": 1.24, "sigma_c": 8.122, "tau_c": 56.701,
            "beta": 0.1}         # c35-joint's estimate with the gauge rule (docs/tutorial.md)
SIZES = {"50 x 100 mm": (50.0, 100.0), "100 x 200 mm": (100.0, 200.0)}
QUANTITIES = ("peak_stress_MPa", "youngs_modulus_GPa", "poisson_ratio")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=8)
    parser.add_argument("--estimate", default="",
                        help="NAME=VALUE,... (default: c35-joint's documented estimate)")
    args = parser.parse_args()
    estimate = dict(ESTIMATE)
    for item in filter(None, args.estimate.split(",")):
        name, value = item.split("=")
        estimate[name] = float(value)
    test = dict(load_study(JOINT).named_tests())["compression"].with_microparameters(**estimate)
    store = Store()
    print(f"c35-joint's compression test at {estimate}, {args.packings} packings a size\n")
    print("| size | discs | UCS (MPa) | CoV | E (GPa) | CoV | nu | CoV | valid | gauges voided "
          "| wall a run (s) | steps a run |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, (width, height) in SIZES.items():
        study = replace(test, specimen=replace(test.specimen, width_mm=width, height_mm=height,
                                               ensemble=args.packings))
        r = run_ensemble(study, store, workers=args.workers, progress=False)
        members = r["members"]
        cells = []
        for q in QUANTITIES:
            values = [m[q] for m in members if m.get(q) is not None]
            cov = statistics.stdev(values) / statistics.mean(values) if len(values) > 1 else 0
            cells += [f"{r[q]:.4g} +- {r[se_key(q)]:.3g}", f"{cov:.1%}"]
        voided = sum(m.get("youngs_modulus_GPa") is None for m in members)
        runs = [json.loads((Path(m["run_dir"]) / "result.json").read_text()) for m in members]
        walls = [run["wall_s"] for run in runs]
        steps = [run["steps"] for run in runs]
        print(f"| {name} | {runs[0]['particles']} | " + " | ".join(cells)
              + f" | {r['valid_fraction']:.2f} | {voided} of {len(members)} "
              f"| {statistics.mean(walls):.1f} | {statistics.mean(steps):,.0f} |")


if __name__ == "__main__":
    main()
