"""Packing strips on C35: the loading configurations of the valid-test issue at one point of
microparameters (default: the demo's estimate), on packing seeds 1-16 (or as given). Prints,
per configuration: the valid fraction, the mean and CoV of the maximum load, the mean platen
and specimen displacements at it, the lateral expansion, steps and wall time per run; and how
many splitting cracks started above and below the centre.

    python benchmarks/strips.py [--seeds N] [--only NAME ...] [--transit-times N]
                                [--set NAME=VALUE ...] [E_c kn_ks mu sigma_c tau_c]

(`--set specimen.radius_min_mm=0.5 --set specimen.radius_max_mm=1.0`: a disc twice as fine.)
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import replace
from pathlib import Path

from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import Strip, load_study

ROOT = Path(__file__).resolve().parent.parent
POINT = {"E_c": 4.214, "kn_ks": 1.003, "mu": 1.24, "sigma_c": 11.75, "tau_c": 119.8}
ASTM = (3.2, 25.0)          # ASTM C496's strip: 3.2 mm thick, 25 mm wide
CONFIGS = {                 # name: (platens, jaw radius ratio, strip or None)
    "jaws, rigid": ("jaws", 1.5, None),
    "jaws, ASTM strip 25 mm, 0.27 GPa": ("jaws", 1.5, Strip(*ASTM, 0.27)),
    "jaws, strip 25 mm, 0.09 GPa": ("jaws", 1.5, Strip(*ASTM, 0.09)),
    "jaws, strip 25 mm, 0.8 GPa": ("jaws", 1.5, Strip(*ASTM, 0.8)),
    "jaws, strip 35 mm, 0.27 GPa": ("jaws", 1.5, Strip(3.2, 35.0, 0.27)),
    "jaws, strip 50 mm, 0.27 GPa": ("jaws", 1.5, Strip(3.2, 50.0, 0.27)),
    "flat, ASTM strip 25 mm, 0.27 GPa": ("flat", 1.5, Strip(*ASTM, 0.27)),
    "flat, strip 35 mm, 0.27 GPa": ("flat", 1.5, Strip(3.2, 35.0, 0.27)),
}


def _mean_cov(values):
    v = [x for x in values if x is not None]
    if len(v) < 2:
        return (v[0] if v else float("nan")), float("nan")
    return statistics.mean(v), statistics.stdev(v) / statistics.mean(v)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--only", nargs="*", default=None, help="configuration names (substring)")
    ap.add_argument("--transit-times", type=float, default=None,
                    help="loading.transit_times (default: the study's)")
    ap.add_argument("--set", action="append", default=[], help="a study field, as pycal's")
    ap.add_argument("point", nargs="*", type=float)
    args = ap.parse_args()
    point = dict(zip(POINT, args.point, strict=False)) if args.point else POINT
    base = load_study(ROOT / "decks" / "c35" / "study.yaml", args.set)
    base = base.with_microparameters(**point)
    if args.transit_times:
        base = replace(base, loading=replace(base.loading, transit_times=args.transit_times))
    configs = {k: v for k, v in CONFIGS.items()
               if not args.only or any(o in k for o in args.only)}
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [(name, replace(base, specimen=replace(base.specimen, seed=s, ensemble=1),
                           loading=replace(base.loading, platens=c[0], jaw_radius_ratio=c[1],
                                           strip=c[2])))
            for name, c in configs.items() for s in seeds]
    results = run_studies([j[1] for j in jobs], Store(), workers=2, progress=False)
    print(f"point: {point}; seeds {seeds.start}-{seeds.stop - 1}; transit times "
          f"{base.loading.transit_times:g}; radii {base.specimen.radius_min_mm:g}-"
          f"{base.specimen.radius_max_mm:g} mm; particles {results[0]['particles']}\n")
    print("| loading | valid | mean max (kN) | CoV | platen at max (mm) | specimen at max (mm) "
          "| lateral (mm) | steps | wall per run (s) | starts above / below centre "
          "| not quasi-static |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in configs:
        rs = [r for (n, _), r in zip(jobs, results, strict=True) if n == name]
        ok = [r for r in rs if r["status"] == "ok"]
        load, cov = _mean_cov([r["peak_load_kN"] for r in ok])
        plat, _ = _mean_cov([r["platen_displacement_mm"] for r in ok])
        spec, _ = _mean_cov([r["specimen_displacement_mm"] for r in ok])
        lat, _ = _mean_cov([r["lateral_expansion_mm"] for r in ok])
        steps, _ = _mean_cov([r["steps"] for r in ok])
        wall, _ = _mean_cov([r["wall_s"] for r in rs])
        ys = [r.get("initiation_y_mm") for r in ok if r.get("initiation_y_mm") is not None]
        valid = sum(r.get("valid") is True for r in rs)
        notok = f" ({len(rs) - len(ok)} not ok)" if len(ok) < len(rs) else ""
        print(f"| {name} | {valid}/{len(rs)}{notok} | {load:.1f} | {cov:.0%} | {plat:.3f} | "
              f"{spec:.3f} | {lat:.4f} | {steps:.0f} | {wall:.1f} | "
              f"{sum(y > 0 for y in ys)} / {sum(y < 0 for y in ys)} | "
              f"{sum(r.get('quasi_static') is False for r in ok)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
