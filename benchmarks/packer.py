"""How long a packing takes to build, and whether it is the one a store already holds.

    python benchmarks/packer.py [--deck decks/c35] [--seeds 1-8] [--store STORE]

Builds each seed's packing of the deck's specimen (every test's, for a study with tests:) in
this process, one at a time, and prints the mean build time per test. With --store (a store
some earlier checkout filled, or the PYCAL_PACKINGS folder), each packing found there is
compared with the new build array by array, to the last bit: a faster packer must build the
same packings, or every figure measured on them moves.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pycal.specimen import build_packing, packing_path
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent


def seed_range(text: str) -> range:
    first, _, last = text.partition("-")
    return range(int(first), int(last or first) + 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--deck", default=str(ROOT / "decks" / "c35"))
    ap.add_argument("--seeds", default="1-8", help="first-last (default 1-8)")
    ap.add_argument("--store", type=Path, help="compare with the packings this store holds")
    args = ap.parse_args()
    study = load_study(args.deck)
    print("| test | packings | discs (mean) | build (s, mean) | build (s, max) "
          "| found in the store | the same to the bit |\n|---|---:|---:|---:|---:|---:|---:|")
    for name, test in study.named_tests():
        walls, discs, found, same = [], [], 0, 0
        for seed in seed_range(args.seeds):
            spec = replace(test.specimen, seed=seed)
            start = time.perf_counter()
            packing = build_packing(spec)
            walls.append(time.perf_counter() - start)
            discs.append(packing.particles)
            path = packing_path(spec, args.store) if args.store else None
            if path is not None and path.exists():
                kept = np.load(path)
                found += 1
                same += all(np.array_equal(kept[k], getattr(packing, k))
                            for k in ("x_m", "r_m", "bonds"))
        print(f"| {name or study.name} | {len(walls)} | {np.mean(discs):.0f} | "
              f"{np.mean(walls):.2f} | {max(walls):.2f} | {found} | {same} |")


if __name__ == "__main__":
    main()
