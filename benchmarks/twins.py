"""Twin experiments: the Brazilian test alone against the Brazilian test plus compression.

    python benchmarks/twins.py [--workers 2] [--beta 0.25]

Both twins calibrate the small disc (and the small rectangle) against targets the model made at
secret parameters (pycal/twin.py: E_c 10, kn_ks 1.5, sigma_c 33, tau_c 66, mu fixed at 1) on
packings the calibration never sees. Prints, per twin and parameter: the truth, the estimate,
its 95 % interval, whether the data pins it and whether the interval holds the truth; then
what pins what, and each test's held-out check. `--beta B` runs the joint twin alone at a moment
factor B (fixed in the truth and the start) with secret E_c 7, kn_ks 1.4, sigma_c 24, tau_c 90
and `calibration.local_slopes` on: the separable-strengths check of docs/model.md's map.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from pycal.calibrate import Calibration
from pycal.store import Store
from pycal.study import load_study
from pycal.twin import COMPRESSION, SMALL_SHARED, SMALL_TRUTH, SPLITTING, small_twins, write_twin

BETA_TRUTH = {"E_c": 7.0, "kn_ks": 1.4, "mu": 1.0, "sigma_c": 24.0, "tau_c": 90.0}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--beta", type=float, help="the joint twin alone at this moment factor")
    args = parser.parse_args()
    store = Store()
    folder = Path(tempfile.mkdtemp(prefix="pycal-twins-"))
    truth = SMALL_TRUTH
    if args.beta is None:
        studies = small_twins(folder, store, workers=args.workers)
    else:
        truth = {**BETA_TRUTH, "beta": args.beta}
        shared = {**SMALL_SHARED, "initial": {**SMALL_SHARED["initial"], "beta": args.beta},
                  "calibration": {**SMALL_SHARED["calibration"], "local_slopes": True}}
        studies = {f"joint at beta {args.beta:g}": write_twin(
            folder / "joint-beta", "twin-joint-beta",
            {"splitting": SPLITTING, "compression": COMPRESSION}, truth, shared, store,
            workers=args.workers)}
    for name, path in studies.items():
        start = time.perf_counter()
        cal = Calibration(load_study(path), store, workers=args.workers, progress=False)
        s = cal.run().summary
        print(f"\n## {name} ({s['runs']} runs started, {time.perf_counter() - start:.0f} s)\n")
        print("| parameter | truth | estimate | 95 % interval | identified | holds the truth |")
        print("|---|---:|---:|---|---|---|")
        for p, value in truth.items():
            iv = s["interval"].get(p)
            if p not in s["interval"]:
                print(f"| {p} | {value:g} | {s['estimate'][p]:.4g} | fixed | | |")
                continue
            holds = "-" if iv is None else str(iv[0] <= value <= iv[1])
            cell = "-" if iv is None else f"[{iv[0]:.4g}, {iv[1]:.4g}]"
            print(f"| {p} | {value:g} | {s['estimate'][p]:.4g} | {cell} | "
                  f"{s['identified'][p]} | {holds} |")
        print("\nsingular values: " + ", ".join(f"{v:.3g}" for v in s["singular_values"]))
        for d in s["pinning"]["directions"]:
            print(f"pinned: {d['combination']} by " + ", ".join(
                f"{q} ({v:.2f})" for q, v in d["pinned_by"].items()))
        for text in s["pinning"]["needs"].values():
            print(f"not pinned: {text}")
        for test, t in s["tests"].items():
            for q, r in t["quantities"].items():
                print(f"{test} {q}: target {r['target']:.4g} +- {r['target_se']:.2g}, verified "
                      f"{r['verified']:.4g} +- {r['verified_se']:.2g}, held out "
                      f"{r['holdout']:.4g} +- {r['holdout_se']:.2g}, {r['verdict']}")


if __name__ == "__main__":
    main()
