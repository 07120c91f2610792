"""What sets a test's peak: its bonds broken before the peak, from the runs a store holds.

For every finished run in STORE (optionally only those of one microparameter point), per scene:
the bonds broken by the peak over those in the specimen (from cracks.csv, the crack map at the
platens' travel each broke), and the load at the first break over the peak load (curve.csv,
linear between samples). A peak that is its first break (ratio 1, no bond broken before it) is
set by one bond's strength and place; one that comes after many breaks by a crack that grew
(docs/model.md "The weakest link", the beam's scatter).

    python benchmarks/first_break.py STORE [--tau-c 56.7]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np


def reading(run: Path) -> tuple[int, float, int] | None:
    """(bonds broken by the peak, load at the first break over the peak load, bonds) of a run."""
    result = json.loads((run / "result.json").read_text())
    if result.get("status") != "ok" or result.get("peak_displacement_mm") is None:
        return None
    curve = np.loadtxt(run / "curve.csv", delimiter=",", skiprows=1, ndmin=2)
    cracks = np.loadtxt(run / "cracks.csv", delimiter=",", skiprows=1, ndmin=2)
    # the peak's sample (its load is the result's), at the bearings' travel the crack map
    # counts in (a splitting result's displacement may be the crosshead's, compliance added)
    peak_mm = float(curve[int(np.argmin(np.abs(curve[:, 1] - result["peak_load_kN"]))), 0])
    before = int(np.sum(cracks[:, 2] <= peak_mm)) if len(cracks) else 0
    if not len(cracks):
        return before, float("nan"), result.get("bonds") or 0
    first_mm = float(cracks[:, 2].min())
    first_kN = float(np.interp(first_mm, curve[:, 0], curve[:, 1]))
    return before, first_kN / result["peak_load_kN"], result.get("bonds") or 0


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("store", type=Path)
    parser.add_argument("--tau-c", type=float, default=None,
                        help="only the runs at this tau_c (one microparameter point)")
    args = parser.parse_args()
    rows = defaultdict(list)
    for result in sorted(args.store.glob("*/result.json")):
        r = json.loads(result.read_text())
        tau = (r.get("microparameters") or {}).get("tau_c")
        if args.tau_c is not None and (tau is None or abs(tau - args.tau_c) > 1e-3 * args.tau_c):
            continue
        got = reading(result.parent)
        if got is not None:
            rows[r.get("scene", "brazilian")].append((*got, r.get("peak_load_kN")))
    print("| scene | runs | bonds broken by the peak (median, range) | share of the bonds | "
          "first break's load over the peak (median, range) | peaks that are the first break |")
    print("|---|---:|---|---:|---|---:|")
    for scene, got in sorted(rows.items()):
        before = np.array([g[0] for g in got])
        ratio = np.array([g[1] for g in got])
        share = np.median(before / np.maximum([g[2] for g in got], 1))
        ones = int(np.sum(ratio > 0.999))
        print(f"| {scene} | {len(got)} | {np.median(before):.0f} ({before.min()}-{before.max()}) "
              f"| {share:.2%} | {np.nanmedian(ratio):.3f} ({np.nanmin(ratio):.3f}-"
              f"{np.nanmax(ratio):.3f}) | {ones} of {len(got)} |")


if __name__ == "__main__":
    main()
