"""Cheaper runs: each candidate cut of a C35 run against the default, on an 8-packing mean.

    PYCAL_RUNS=/tmp/cuts python benchmarks/cuts.py [--packings 8] [--workers 2] [CUT ...]

At the earlier demo's estimate on decks/c35 (strips, jaws) with the library's timestep factor
0.5 (decks/c35 now ships the 0.6 this table chose), every cut runs the same packings (seeds 1-8)
as the default. A cut is kept only when the 8-packing mean splitting load moves by at most
0.5 % (issue 16); one packing near a bifurcation can flip its crack and move its own peak by
half, so the table also gives the paired per-packing changes (median and largest) and the
valid fractions. Wall times are the runs' own (the worker, LAMMPS start to exit), mean per run.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from pycal import brazilian
from pycal.ensemble import member, seeds
from pycal.execution import run_studies
from pycal.scene import BRAZILIAN
from pycal.store import Store
from pycal.study import load_study

C35 = Path(__file__).resolve().parent.parent / "decks" / "c35" / "study.yaml"
# the earlier demo's estimate (before the timestep cut), rounded as printed
POINT = {"E_c": 2.359, "kn_ks": 1.003, "mu": 1.24, "sigma_c": 10.02, "tau_c": 110.0}


def _numerics(**changes):
    return lambda s: replace(s, numerics=replace(s.numerics, **changes))


def _loading(**changes):
    return lambda s: replace(s, loading=replace(s.loading, **changes))


# name -> (change to the study, STRIP_BINS): the bins are a module constant, read when the deck
# is rendered (in this process: the pool's threads only start LAMMPS); the scene's copy of it
# is in the run key
CUTS = {
    "default (factor 0.5)": (lambda s: s, brazilian.STRIP_BINS),
    "timestep factor 0.6": (_numerics(timestep_factor=0.6), brazilian.STRIP_BINS),
    "timestep factor 0.7": (_numerics(timestep_factor=0.7), brazilian.STRIP_BINS),
    "transit times 30": (_loading(transit_times=30.0), brazilian.STRIP_BINS),
    "stop at 20 % drop": (_loading(drop_fraction=0.2), brazilian.STRIP_BINS),
    "strip bins 4": (lambda s: s, 4),
    "timestep factor 0.6, strip bins 4": (_numerics(timestep_factor=0.6), 4),
}


def run_cut(name: str, study, store, workers: int) -> list[dict]:
    change, bins = CUTS[name]
    kept, brazilian.STRIP_BINS = brazilian.STRIP_BINS, bins
    BRAZILIAN.constants["STRIP_BINS"] = bins
    try:
        cut = change(study)
        return run_studies([member(cut, k) for k in seeds(cut)], store, workers=workers,
                           progress=False)
    finally:
        brazilian.STRIP_BINS = BRAZILIAN.constants["STRIP_BINS"] = kept


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("cuts", nargs="*", default=list(CUTS)[1:])
    parser.add_argument("--packings", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    study = load_study(C35, [f"specimen.ensemble={args.packings}",
                             "numerics.timestep_factor=0.5"]).with_microparameters(**POINT)
    store = Store()
    base = run_cut("default (factor 0.5)", study, store, args.workers)
    base_load = np.array([r["peak_load_kN"] for r in base], dtype=float)
    base_disp = np.mean([r["peak_displacement_mm"] for r in base])
    base_wall = np.mean([r["wall_s"] for r in base])
    print(f"decks/c35 at {POINT}, seeds {seeds(study)}\n")
    print("| cut | wall per run (s) | saving | mean load (kN) | change of the mean | median "
          "per-packing change | largest per-packing change | change of the mean displacement | "
          "valid |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in ["default (factor 0.5)", *args.cuts]:
        res = base if name.startswith("default") else run_cut(name, study, store, args.workers)
        load = np.array([r["peak_load_kN"] for r in res], dtype=float)
        wall = np.mean([r["wall_s"] for r in res])
        change = 100 * (load - base_load) / base_load
        worst = change[np.argmax(np.abs(change))]
        valid = sum(bool(r.get("valid")) for r in res)
        disp = np.mean([r["peak_displacement_mm"] for r in res])
        print(f"| {name} | {wall:.2f} | {100 * (1 - wall / base_wall):.0f} % | "
              f"{load.mean():.4g} | {100 * (load.mean() / base_load.mean() - 1):+.2f} % | "
              f"{np.median(change):+.2f} % | {worst:+.2f} % | "
              f"{100 * (disp / base_disp - 1):+.2f} % | {valid} / {len(res)} |",
              flush=True)


if __name__ == "__main__":
    main()
