"""The map of the moment factor: on C35-sized specimens (decks/c35, ASTM strips and jaws; and
decks/c35-compression, 50 x 100 mm), ensembles of 4 packings at the demo's estimate (E_c 2.509,
kn_ks 1, mu 1.24, sigma_c 10.22), beta 1 / 0.5 / 0.25 / 0.1 against tau_c / sigma_c 2 / 5 / 11:
the UCS over the splitting strength (ensemble means), the compression modulus and Poisson's
ratio, the CoV of both strengths and the valid fractions of both tests (docs/model.md, "The
moment factor").

    PYCAL_RUNS=/tmp/map .venv/bin/python benchmarks/moment_map.py [--workers 2] [--packings 4]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
POINT = {"E_c": 2.509, "kn_ks": 1.0, "mu": 1.24, "sigma_c": 10.22}
BETAS = (1.0, 0.5, 0.25, 0.1)
RATIOS = (2.0, 5.0, 11.0)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--packings", type=int, default=4)
    parser.add_argument("--json", help="also write the rows here")
    args = parser.parse_args()
    split = load_study(ROOT / "decks" / "c35" / "study.yaml",
                       [f"specimen.ensemble={args.packings}"])
    comp = load_study(ROOT / "decks" / "c35-compression" / "study.yaml",
                      [f"specimen.ensemble={args.packings}"])
    grid = [(b, k) for b in BETAS for k in RATIOS]
    studies = []
    for beta, ratio in grid:
        x = {**POINT, "beta": beta, "tau_c": ratio * POINT["sigma_c"]}
        studies += [split.with_microparameters(**x), comp.with_microparameters(**x)]
    results = run_ensembles(studies, Store(), workers=args.workers, progress=False)
    print("| beta | tau_c / sigma_c | splitting (MPa) | CoV | UCS (MPa) | CoV | UCS / splitting "
          "| E (GPa) | Poisson | valid (split, UCS) | mean wall of a run (split, UCS; s) |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
    rows = []
    for k, (beta, ratio) in enumerate(grid):
        s, c = results[2 * k], results[2 * k + 1]
        sp, ucs = s.get("splitting_strength_MPa"), c.get("peak_stress_MPa")
        row = {"beta": beta, "ratio": ratio, "splitting_MPa": sp, "ucs_MPa": ucs,
               "splitting_cov": _cov(s, "splitting_strength_MPa"),
               "ucs_cov": _cov(c, "peak_stress_MPa"), "E_GPa": c.get("youngs_modulus_GPa"),
               "poisson": c.get("poisson_ratio"), "valid_split": s.get("valid_fraction"),
               "valid_ucs": c.get("valid_fraction"), "wall_split_s": _wall(s),
               "wall_ucs_s": _wall(c)}
        rows.append(row)
        print(f"| {beta:g} | {ratio:g} | {sp:.3g} | {row['splitting_cov']:.0%} | {ucs:.3g} | "
              f"{row['ucs_cov']:.0%} | {ucs / sp:.1f} | {row['E_GPa']:.3g} | "
              f"{row['poisson']:.3f} | {row['valid_split']:.2f}, {row['valid_ucs']:.2f} | "
              f"{row['wall_split_s']:.1f}, {row['wall_ucs_s']:.1f} |", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


def _members(result: dict, key: str) -> list[float]:
    return [m[key] for m in result.get("members", []) if m.get(key) is not None]


def _cov(result: dict, key: str) -> float:
    import numpy as np
    values = _members(result, key)
    return float(np.std(values, ddof=1) / np.mean(values)) if len(values) > 1 else float("nan")


def _wall(result: dict) -> float:
    """The members' mean wall time, from each run's result.json."""
    walls = [json.loads((Path(m["run_dir"]) / "result.json").read_text()).get("wall_s") or 0.0
             for m in result.get("members", []) if m.get("run_dir")]
    return sum(walls) / len(walls) if walls else float("nan")


if __name__ == "__main__":
    main()
