"""The beam's depth in particles: decks/c35-joint's flexure prediction at its documented estimate
(no strength scatter, or --scatter S), its beam 4 d x d on a span of 3 d, at depths of 50 mm
(about 17 mean diameters, the shipped one) and deeper (EN 12390-5's beams are 100-150 mm): the
flexural strength's mean, CoV and valid fraction, and its ratio to EN 1992-1-1's mean for that
depth, (1.6 - h / 1000) f_ctm with f_ctm = 3.12 MPa (docs/model.md, "The weakest link").

    PYCAL_RUNS=/tmp/beams python benchmarks/beam_depth.py [--depths 50 100] [--packings 4]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import BEAM_LENGTH_OVER_DEPTH, load_study

ROOT = Path(__file__).resolve().parent.parent
POINT = {"E_c": 40.41, "kn_ks": 2.125, "mu": 1.24, "sigma_c": 8.122, "tau_c": 56.7,
         "beta": 0.1}
F_CTM_MPA = 3.12


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=4)
    parser.add_argument("--depths", type=float, nargs="+", default=[50.0, 100.0])
    parser.add_argument("--scatter", type=float, default=0.0)
    args = parser.parse_args()
    joint = load_study(ROOT / "decks" / "c35-joint" / "study.yaml")
    beam = next(t for n, t, _ in joint.predictions if n == "flexure")
    x = {**POINT, "strength_scatter": args.scatter}
    print("| depth (mm) | discs across (mean diameter 3 mm) | flexural strength MPa | CoV | "
          "valid | EN 1992-1-1 mean MPa | over EN | wall s |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    for d in args.depths:
        spec = replace(beam.specimen, depth_mm=d, width_mm=BEAM_LENGTH_OVER_DEPTH * d,
                       height_mm=d)
        study = replace(beam, specimen=spec).with_microparameters(**x)
        start = time.perf_counter()
        r = run_ensembles([study], Store(), workers=args.workers, progress=False,
                          count=args.packings)[0]
        wall = time.perf_counter() - start
        v = [m["flexural_strength_MPa"] for m in r["members"]
             if m.get("flexural_strength_MPa") is not None]
        code = (1.6 - d / 1000) * F_CTM_MPA
        print(f"| {d:g} | {d / 3:.0f} | {np.mean(v):.3g} | {np.std(v, ddof=1) / np.mean(v):.0%} "
              f"| {r['valid_fraction']:.2f} | {code:.3g} | {np.mean(v) / code:.2f} | "
              f"{wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
