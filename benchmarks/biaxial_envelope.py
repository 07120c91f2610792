"""The biaxial envelope at decks/c35-joint's documented estimate: its compression test's
rectangle in the biaxial scene at lateral stresses p (the same packings at every p), each
peak's ensemble mean of its valid tests, its CoV and valid fraction, the lateral stress held,
and Kupfer, Hilsdorf and Ruesch's envelope (1969, as fitted by Kupfer and Gerstle 1973:
sigma_1 = f_c (1 + 3.65 a) / (1 + a)^2, a = sigma_2 / sigma_1) at the same p, with f_c the
model's own UCS (p = 0) and the lab's 38.5 MPa. With --tau-factors, the same at tau_c times
each factor: how strongly each p's peak pins tau_c against the UCS (docs/model.md "The biaxial
scene").

    PYCAL_RUNS=/tmp/bx python benchmarks/biaxial_envelope.py [--lateral 0 3.85 9.25]
        [--packings 8] [--tau-factors 1 0.5] [--platen-friction F]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
POINT = {"E_c": 40.41, "kn_ks": 2.125, "mu": 1.24, "sigma_c": 8.122, "tau_c": 56.7,
         "beta": 0.1}
LAB_UCS_MPA = 38.5


def kupfer_MPa(fc_MPa: float, lateral_MPa: float) -> float:
    """The axial stress sigma_1 on Kupfer's envelope whose lateral stress is `lateral_MPa`:
    sigma_1 = f_c (1 + 3.65 a) / (1 + a)^2 with a = lateral / sigma_1 (0 <= a <= 1)."""
    if lateral_MPa <= 0:
        return fc_MPa

    def gap(s):
        a = lateral_MPa / s
        return fc_MPa * (1 + 3.65 * a) / (1 + a) ** 2 - s
    return float(brentq(gap, lateral_MPa, 3 * fc_MPa))


def valid_mean(result: dict, key: str) -> tuple[float, float, float, int]:
    """The mean of the valid members' `key`, its se, CoV, and the valid count."""
    v = np.array([m[key] for m in result["members"] if m.get("valid") and m.get(key) is not None])
    if len(v) < 2:
        return (float(v.mean()) if len(v) else math.nan), math.nan, math.nan, len(v)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v))), float(
        v.std(ddof=1) / v.mean()), len(v)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=8)
    parser.add_argument("--lateral", type=float, nargs="+", default=[0.0, 3.85, 9.25])
    parser.add_argument("--tau-factors", type=float, nargs="+", default=[1.0])
    parser.add_argument("--platen-friction", type=float, default=None)
    args = parser.parse_args()
    joint = load_study(ROOT / "decks" / "c35-joint" / "study.yaml")
    rect = dict(joint.tests)["compression"]
    loading = rect.loading if args.platen_friction is None else replace(
        rect.loading, platen_friction=args.platen_friction)
    store = Store()
    rows = {}
    for f in args.tau_factors:
        studies = [replace(rect, scene="biaxial", name=f"c35-biaxial-{p:g}",
                           loading=replace(loading, lateral_stress_MPa=p),
                           specimen=replace(rect.specimen, ensemble=args.packings)
                           ).with_microparameters(**{**POINT, "tau_c": f * POINT["tau_c"]})
                   for p in args.lateral]
        start = time.perf_counter()
        results = run_ensembles(studies, store, workers=args.workers, progress=False)
        wall = time.perf_counter() - start
        for p, r in zip(args.lateral, results, strict=True):
            rows[(f, p)] = r
        print(f"tau_c x {f:g}: {len(studies) * args.packings} runs, {wall:.0f} s")
    print("\n| tau_c | p (MPa) | peak axial stress MPa (se, CoV, valid) | held MPa | "
          "Kupfer at the model's UCS | Kupfer at 38.5 | peak over Kupfer (38.5) |")
    print("|---:|---:|---|---:|---:|---:|---:|")
    for f in args.tau_factors:
        ucs = valid_mean(rows[(f, 0.0)], "peak_stress_MPa")[0] if (f, 0.0) in rows else math.nan
        for p in args.lateral:
            mean, se, cov, n = valid_mean(rows[(f, p)], "peak_stress_MPa")
            held = valid_mean(rows[(f, p)], "lateral_stress_MPa")[0]
            own = kupfer_MPa(ucs, p) if math.isfinite(ucs) else math.nan
            lab = kupfer_MPa(LAB_UCS_MPA, p)
            print(f"| {f * POINT['tau_c']:.4g} | {p:g} | {mean:.4g} +- {se:.2g} ({cov:.0%}, "
                  f"{n} of {args.packings}) | {held:.4g} | {own:.4g} | {lab:.4g} | "
                  f"{mean / lab:.2f} |")
    if len(args.tau_factors) > 1:
        lo, hi = min(args.tau_factors), max(args.tau_factors)
        print("\n| p (MPa) | d ln(peak) / d ln(tau_c) | CoV | packings to pin tau_c to +-10 % |")
        print("|---:|---:|---:|---:|")
        for p in args.lateral:
            a, b = (valid_mean(rows[(g, p)], "peak_stress_MPa") for g in (lo, hi))
            slope = math.log(b[0] / a[0]) / math.log(hi / lo)
            cov = max(a[2], b[2])
            # one packing's peak pins ln tau_c to CoV / slope; n packings to that / sqrt(n)
            need = (cov / (abs(slope) * 0.1)) ** 2 if slope else math.inf
            print(f"| {p:g} | {slope:.3f} | {cov:.0%} | {need:.1f} |")


if __name__ == "__main__":
    main()
