"""What the compression match could gain (issue 33, item 4): c35-joint's two tests at its
estimate, with the moment factor beta below 0.1 and with more range bonds (specimen
bond_gap_ratio), each at tau_c and at tau_c +- a half step. Prints per setting, over N
packings of each test (ensemble means +- se):
- the UCS, its CoV over the packings, E and nu;
- the splitting strength 2 F / (pi D t) and UCS over it (concrete's is 10-12);
- the UCS's slope to tau_c, paired over the packings (the same seeds above and below), its t;
- how well the UCS alone pins tau_c: t(n - 1) x se(UCS mean) / |slope|, relative to tau_c (the
  calibration's interval also carries sigma_c's share, so it is wider).

    PYCAL_RUNS=/tmp/match .venv/bin/python benchmarks/compression_match.py [--workers 2]
        [--packings 8]
"""

from __future__ import annotations

import argparse
import math
import statistics
from dataclasses import replace

from compression_size import ESTIMATE, JOINT  # c35-joint's estimate, one place

from pycal.ensemble import run_ensembles
from pycal.optimize import packings_dof, q95
from pycal.store import Store
from pycal.study import load_study

TAU_HALF_STEP = 20.0             # half c35-joint's tau_c step
# name: (microparameters changed, specimen keys changed)
SETTINGS = {
    "c35-joint (beta 0.1, gap 0.1 r_min)": ({}, {}),
    "beta 0.05": ({"beta": 0.05}, {}),
    "beta 0.02": ({"beta": 0.02}, {}),
    "range bonds to 0.3 r_min": ({}, {"bond_gap_ratio": 0.3}),
}


def _at(test, x: dict, specimen: dict, packings: int, **change):
    study = test.with_microparameters(**{**x, **change})
    return replace(study, specimen=replace(study.specimen, ensemble=packings, **specimen))


def _values(result: dict, q: str) -> list:
    return [m.get(q) for m in result["members"]]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=8)
    args = parser.parse_args()
    tests = dict(load_study(JOINT).named_tests())
    press, split = tests["compression"], tests["splitting"]
    store = Store()
    n = args.packings
    print(f"c35-joint at {ESTIMATE}, {n} packings of each test a point; tau_c +- "
          f"{TAU_HALF_STEP:g} for the slope\n")
    print("| setting | UCS (MPa) | CoV | E (GPa) | nu | f_ct (MPa) | UCS / f_ct | dUCS/dtau_c "
          "| t | tau_c pinned by the UCS to |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, (micro, specimen) in SETTINGS.items():
        x = {**ESTIMATE, **micro}
        tau = x["tau_c"]
        mid, up, down, disc = run_ensembles(
            [_at(press, x, specimen, n), _at(press, x, specimen, n, tau_c=tau + TAU_HALF_STEP),
             _at(press, x, specimen, n, tau_c=tau - TAU_HALF_STEP), _at(split, x, specimen, n)],
            store, workers=args.workers, progress=False)
        ucs = [v for v in _values(mid, "peak_stress_MPa") if v is not None]
        mean, sd = statistics.mean(ucs), statistics.stdev(ucs)
        se = sd / math.sqrt(len(ucs))
        slopes = [(a - b) / (2 * TAU_HALF_STEP) for a, b in
                  zip(_values(up, "peak_stress_MPa"), _values(down, "peak_stress_MPa"),
                      strict=True) if a is not None and b is not None]
        slope = statistics.mean(slopes)
        slope_se = statistics.stdev(slopes) / math.sqrt(len(slopes))
        fct = statistics.mean(v for v in _values(disc, "splitting_strength_MPa")
                              if v is not None)
        half = q95(packings_dof(len(ucs))) * se / abs(slope) / x["tau_c"]
        e = [v for v in _values(mid, "youngs_modulus_GPa") if v is not None]
        nu = [v for v in _values(mid, "poisson_ratio") if v is not None]
        print(f"| {name} | {mean:.4g} +- {se:.2g} | {sd / mean:.1%} | "
              f"{statistics.mean(e):.4g} ({len(e)} read) | {statistics.mean(nu):.3f} | "
              f"{fct:.3f} | {mean / fct:.2f} | {slope:.3g} +- {slope_se:.2g} | "
              f"{slope / slope_se:.1f} | +-{half:.0%} |", flush=True)


if __name__ == "__main__":
    main()
