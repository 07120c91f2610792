"""Where a calibration's wall goes, from the store it ran in: how long 0, 1 and 2 or more LAMMPS
runs were going at once, and when its packings were written.

    PYCAL_RUNS=/tmp/demo pycal calibrate decks/c35 --workers 2 --json > /tmp/demo.json
    python benchmarks/demo_timeline.py /tmp/demo --json /tmp/demo.json

A run goes from its deck's mtime (rendered just before it starts) to its result.json's; a
packing's time is its .npz's mtime (written when built). The calibration's window ends at its
--json file's mtime and began `wall_s` before that, so what precedes the first run (the first
packing) and follows the last (the summary, the report) counts as no run going. Prints a table
and how many packings were written with no run going: the wall that building ahead
(pycal/prefetch.py) can take back.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def runs(store: Path) -> list[tuple[float, float, float]]:
    """(start, end, wall_s) of every run in the store, by start."""
    out = []
    for result in store.glob("*/result.json"):
        decks = list(result.parent.glob("in.*"))
        if not decks:
            continue
        wall = json.loads(result.read_text()).get("wall_s") or 0.0
        out.append((min(p.stat().st_mtime for p in decks), result.stat().st_mtime, wall))
    return sorted(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("store", type=Path)
    ap.add_argument("--json", type=Path, required=True, help="the calibration's --json output")
    args = ap.parse_args()
    spans = runs(args.store)
    end = args.json.stat().st_mtime
    wall = json.loads(args.json.read_text().strip().splitlines()[-1])["wall_s"]
    t0 = end - wall
    events = sorted([(s, 1) for s, _, _ in spans] + [(e, -1) for _, e, _ in spans])
    going, last, at = 0, t0, {0: 0.0, 1: 0.0, 2: 0.0}   # wall with k runs going
    for t, change in events:
        at[min(going, 2)] += t - last
        last, going = t, going + change
    at[0] += max(end - last, 0.0)
    packings = sorted(p.stat().st_mtime for p in (args.store / "specimens").glob("*.npz"))
    # a packing written while no run was going was built between batches
    between = sum(not any(s <= t <= e for s, e, _ in spans) for t in packings)
    total = end - t0
    print("| runs going | wall (s) | share |\n|---|---:|---:|")
    for k, label in ((0, "none (packings, fits, report)"), (1, "one (a core idle)"),
                     (2, "two or more")):
        print(f"| {label} | {at[k]:.1f} | {100 * at[k] / total:.0f} % |")
    print(f"| total (the calibration's wall_s) | {total:.1f} | |")
    print(f"\nruns {len(spans)}, their wall summed {sum(w for *_, w in spans):.1f} s; "
          f"packings {len(packings)}, {between} written with no run going")


if __name__ == "__main__":
    main()
