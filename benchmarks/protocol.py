"""The loading protocol (issue 32): decks/c35 at the demo's estimate (E_c 2.503, mu 1.24,
sigma_c 10.36, tau_c 110.4) on packings 1-N, loaded at one speed (40 and 80 transit times to the
expected peak) and at two speeds (fast_factor times faster until the switch, past slow_from of
the expected peak's travel or once 0.2 % of the bonds have broken, then the quasi-static speed).
For each: steps and wall per run, the mean peak with its se and its paired difference from the
reference protocol's (same packings), the valid and the quasi-static counts, and where the
switch came (travel at the switch over the travel at the peak).

With `--test NAME` the same for a test or prediction of a joint study (decks/c35-joint's
compression, direct_tension or bending, at c35-joint's estimate): the scene's own rate at one
speed against two speeds.

    PYCAL_RUNS=/tmp/protocol .venv/bin/python benchmarks/protocol.py [--workers 2]
        [--packings 32] [--only NAME] [--deck decks/c35] [--test NAME]
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import replace
from pathlib import Path

from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
ESTIMATE = {"E_c": 2.503, "mu": 1.24, "sigma_c": 10.36, "tau_c": 110.4}
# c35-joint's estimate before the gauge rule: the rectangle scenes' protocol tables stand on it
JOINT_ESTIMATE = {"E_c": 39.2, "kn_ks": 1.744, "mu": 1.24, "sigma_c": 7.545, "tau_c": 56.7,
                  "beta": 0.1}
# a rectangle scene at its own quasi-static rate (transit times as the scene sets them)
SCENE_PROTOCOLS = {"one speed": {"fast_factor": 1.0},
                   "x8 to 0.7": {"fast_factor": 8.0, "slow_from": 0.7},
                   "x8 to 0.5": {"fast_factor": 8.0, "slow_from": 0.5}}
PROTOCOLS = {
    "40": ["loading.transit_times=40", "loading.fast_factor=1"],
    "80": ["loading.transit_times=80", "loading.fast_factor=1"],
    "80, x8 to 0.6": ["loading.transit_times=80", "loading.fast_factor=8",
                      "loading.slow_from=0.6"],
    "80, x8 to 0.7": ["loading.transit_times=80", "loading.fast_factor=8",
                      "loading.slow_from=0.7"],
    "80, x4 to 0.7": ["loading.transit_times=80", "loading.fast_factor=4",
                      "loading.slow_from=0.7"],
    # cheaper quasi-static parts for the demo (issue 32, item 2): a later switch, a faster
    # slow speed
    "80, x8 to 0.8": ["loading.transit_times=80", "loading.fast_factor=8",
                      "loading.slow_from=0.8"],
    "60, x8 to 0.7": ["loading.transit_times=60", "loading.fast_factor=8",
                      "loading.slow_from=0.7"],
    "40, x8 to 0.7": ["loading.transit_times=40", "loading.fast_factor=8",
                      "loading.slow_from=0.7"],
    # a faster elastic part: 16 or 12 times the quasi-static speed to the switch
    "80, x16 to 0.7": ["loading.transit_times=80", "loading.fast_factor=16",
                       "loading.slow_from=0.7"],
    "80, x12 to 0.7": ["loading.transit_times=80", "loading.fast_factor=12",
                       "loading.slow_from=0.7"],
    # a longer timestep under the default protocol (decks/c35 ships 0.6 of the stiffest mode's
    # limit; pycal refuses more than 0.7)
    "80, x8 to 0.7, dt 0.65": ["loading.transit_times=80", "loading.fast_factor=8",
                               "loading.slow_from=0.7", "numerics.timestep_factor=0.65"],
    "80, x8 to 0.7, dt 0.7": ["loading.transit_times=80", "loading.fast_factor=8",
                              "loading.slow_from=0.7", "numerics.timestep_factor=0.7"],
    # the small disc's own rate (decks/small, at its initial values: --deck decks/small --initial)
    "160": ["loading.transit_times=160", "loading.fast_factor=1"],
    "160, x8 to 0.7": ["loading.transit_times=160", "loading.fast_factor=8",
                       "loading.slow_from=0.7"],
    "160, x4 to 0.7": ["loading.transit_times=160", "loading.fast_factor=4",
                       "loading.slow_from=0.7"],
}
REFERENCE = "80"         # the paired differences are against this protocol's peaks


def _cases(args) -> tuple[dict, list, str]:
    """(protocols, [(protocol, seed, study)], reference protocol)."""
    deck = Path(args.deck)
    deck = deck / "study.yaml" if deck.is_dir() else deck
    seeds = range(args.first, args.first + args.packings)
    if args.test is None:
        protocols = {n: s for n, s in PROTOCOLS.items() if not args.only or n in args.only}
        at = {} if args.initial else ESTIMATE
        return protocols, [(name, seed, load_study(deck, [f"specimen.seed={seed}", *sets])
                            .with_microparameters(**at))
                           for name, sets in protocols.items() for seed in seeds], args.reference
    joint = load_study(deck)
    test = dict([*joint.tests, *((n, t) for n, t, _ in joint.predictions)])[args.test]
    protocols = {n: s for n, s in SCENE_PROTOCOLS.items() if not args.only or n in args.only}
    return protocols, [(name, seed, replace(
        test, specimen=replace(test.specimen, seed=seed),
        loading=replace(test.loading, **sets)).with_microparameters(**JOINT_ESTIMATE))
        for name, sets in protocols.items() for seed in seeds], "one speed"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=32)
    parser.add_argument("--first", type=int, default=1, help="the first packing's seed")
    parser.add_argument("--only", action="append", help="a protocol's name (repeatable)")
    parser.add_argument("--deck", default=str(ROOT / "decks" / "c35"))
    parser.add_argument("--test", help="a test or prediction of the joint study --deck")
    parser.add_argument("--initial", action="store_true", help="at the deck's initial values")
    parser.add_argument("--reference", default=REFERENCE, help="the protocol of the paired "
                        "differences")
    args = parser.parse_args()
    protocols, cases, reference = _cases(args)
    seeds = range(args.first, args.first + args.packings)
    results = run_studies([c[2] for c in cases], Store(), workers=args.workers, progress=False)
    print(f"{args.deck} {args.test or ''}, packings {seeds.start}-{seeds.stop - 1}, at "
          f"{JOINT_ESTIMATE if args.test else 'its initial values' if args.initial else ESTIMATE}")
    peak_of = {(n, seed): r["peak_load_kN"] for (n, seed, _), r in zip(cases, results,
                                                                         strict=True)}
    print(f"| protocol | steps per run | wall per run (s) | mean peak (kN) | peak - {reference}'s, "
          "same packing (kN) | valid | not quasi-static | switch travel / peak travel | "
          "invalid seeds |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---|")
    for name in protocols:
        mine = [(seed, r) for (n, seed, _), r in zip(cases, results, strict=True) if n == name]
        peaks = [r["peak_load_kN"] for _, r in mine if r["peak_load_kN"] is not None]
        se = statistics.stdev(peaks) / len(peaks) ** 0.5 if len(peaks) > 1 else float("nan")
        switch = [r["slow_from_mm"] / r["platen_displacement_mm"] for _, r in mine
                  if r.get("slow_from_mm") and r.get("platen_displacement_mm")]
        diff = [peak_of[(name, s)] - peak_of[(reference, s)] for s, _ in mine
                 if (reference, s) in peak_of and peak_of[(name, s)] is not None
                 and peak_of[(reference, s)] is not None]
        paired = (f"{statistics.mean(diff):+.3g} +- {statistics.stdev(diff) / len(diff) ** 0.5:.2g}"
                  if len(diff) > 1 and name != reference else "-")
        where = (f"{min(switch):.2f}-{max(switch):.2f} (median {statistics.median(switch):.2f})"
                 if switch else "-")
        print(f"| {name} | {statistics.mean(r['steps'] for _, r in mine):.0f} | "
              f"{statistics.mean(r['wall_s'] for _, r in mine):.2f} | "
              f"{statistics.mean(peaks):.4g} +- {se:.3g} | {paired} | "
              f"{sum(bool(r['valid']) for _, r in mine)} of {len(mine)} | "
              f"{sum(not r['quasi_static'] for _, r in mine)} | {where} | "
              f"{', '.join(str(s) for s, r in mine if not r['valid'])} |")


if __name__ == "__main__":
    main()
