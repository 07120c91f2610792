"""The map of the bonds' strength scatter (initial.strength_scatter, 1 / m of a Weibull law):
decks/c35-joint's two fitted tests (splitting, compression) and its two predictions (direct
tension, the 50 mm beam) at its documented estimate, at several scatters, on the same packings
(seeds 1..N of each test; the bonds' weights are the same at every scatter): each strength over
the splitting strength, each test's CoV and valid fraction (docs/model.md, "The weakest link").

    PYCAL_RUNS=/tmp/scatter .venv/bin/python benchmarks/scatter_map.py [--packings 16]
        [--beams 8] [--rows 0/0.1,0.1667/0.1,0.25/0.1,0.5/0.1,0.25/1] [--point E_c=2.463,...]

A row is scatter/beta; the rest of the point is POINT, or POINT with --point's values.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
# decks/c35-joint's estimate as docs/tutorial.md gives it (beta fixed at 0.1, mu at 1.24)
POINT = {"E_c": 40.41, "kn_ks": 2.125, "mu": 1.24, "sigma_c": 8.122, "tau_c": 56.7}
KEYS = {"splitting": "splitting_strength_MPa", "compression": "peak_stress_MPa",
        "direct_tension": "tensile_strength_MPa", "flexure": "flexural_strength_MPa"}


def _values(result: dict, key: str) -> list[float]:
    return [m[key] for m in result.get("members", []) if m.get(key) is not None]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=16)
    parser.add_argument("--beams", type=int, default=8)
    parser.add_argument("--rows", default="0/0.1,0.1667/0.1,0.25/0.1,0.5/0.1,0.25/1")
    parser.add_argument("--json", help="also write the rows here")
    parser.add_argument("--point", default="", help="NAME=VALUE,... over POINT")
    args = parser.parse_args()
    joint = load_study(ROOT / "decks" / "c35-joint" / "study.yaml")
    # the four tests the map reads (c35-joint's biaxial predictions are not among them)
    tests = {n: t for n, t in {**dict(joint.tests), **{n: t for n, t, _ in
                                                        joint.predictions}}.items() if n in KEYS}
    point = {**POINT, **{k: float(v) for k, v in (kv.split("=") for kv in args.point.split(",")
                                                 if kv)}}
    print("| scatter (m) | beta | splitting MPa (CoV, valid) | UCS MPa (CoV, valid) | tension "
          "MPa (CoV, valid) | flexure MPa (CoV, valid) | tension / split | UCS / split | "
          "flexure / split | wall s |")
    print("|---|---:|---|---|---|---|---:|---:|---:|---:|", flush=True)
    rows = []
    for spec in args.rows.split(","):
        scatter, beta = map(float, spec.split("/"))
        x = {**point, "beta": beta, "strength_scatter": scatter}
        names = list(tests)
        studies = [tests[n].with_microparameters(**x) for n in names]
        counts = [args.beams if n == "flexure" else args.packings for n in names]
        start = time.perf_counter()
        results = run_ensembles(studies, Store(), workers=args.workers, progress=False,
                                count=counts)
        wall = time.perf_counter() - start
        row = {"scatter": scatter, "beta": beta, "wall_s": wall}
        for n, r in zip(names, results, strict=True):
            v = _values(r, KEYS[n])
            row[n] = {"mean": float(np.mean(v)), "cov": float(np.std(v, ddof=1) / np.mean(v)),
                      "se": float(np.std(v, ddof=1) / np.sqrt(len(v))), "n": len(v),
                      "valid_fraction": r.get("valid_fraction")}
        rows.append(row)
        sp = row["splitting"]["mean"]
        cells = " | ".join(f"{row[n]['mean']:.3g} ({row[n]['cov']:.0%}, "
                           f"{row[n]['valid_fraction']:.2f})" for n in KEYS)
        m = f"{1 / scatter:.3g}" if scatter else "none"
        print(f"| {scatter:g} ({m}) | {beta:g} | {cells} | "
              f"{row['direct_tension']['mean'] / sp:.2f} | {row['compression']['mean'] / sp:.2f}"
              f" | {row['flexure']['mean'] / sp:.2f} | {wall:.0f} |", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
