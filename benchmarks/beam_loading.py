"""The 50 mm beam under EN 12390-5's two loadings: centre-point (`loading.load_points` 1, the
default) and two-point (2, rollers at the span's thirds), at decks/c35-joint's documented
estimate (benchmarks/scatter_map.py's POINT, beta 0.1), without a scatter and at m 4, on the
same packings (seeds 1..N of c35-joint's flexure prediction): whether a constant moment over
the middle third narrows the beam's scatter (docs/model.md "The weakest link").

    PYCAL_RUNS=/tmp/beams .venv/bin/python benchmarks/beam_loading.py [--beams 16]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import scatter_map  # benchmarks/, beside this script

from pycal.ensemble import run_ensembles
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
POINT = {**scatter_map.POINT, "beta": 0.1}    # c35-joint's documented estimate
ROWS = ((1, 0.0), (2, 0.0), (1, 0.25), (2, 0.25))     # (load points, strength scatter)


def _mean_cov(values: list[float]) -> str:
    v = np.asarray(values)
    return f"{v.mean():.3f} (CoV {v.std(ddof=1) / v.mean():.1%})"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--beams", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    joint = load_study(ROOT / "decks" / "c35-joint" / "study.yaml")
    beam = {name: test for name, test, _ in joint.predictions}["flexure"]
    studies = [replace(beam, loading=replace(beam.loading, load_points=points))
               .with_microparameters(**POINT, strength_scatter=scatter)
               for points, scatter in ROWS]
    start = time.perf_counter()
    results = run_ensembles(studies, Store(), workers=args.workers, progress=False,
                            count=[args.beams] * len(ROWS))
    print(f"{len(ROWS) * args.beams} runs, {time.perf_counter() - start:.0f} s")
    print("| loading | scatter | valid | flexural strength of the valid, MPa | every member, MPa "
          "| mean wall a run, s |")
    print("|---|---:|---:|---|---|---:|")
    for (points, scatter), result in zip(ROWS, results, strict=True):
        members = result["members"]
        every = [m["flexural_strength_MPa"] for m in members]
        valid = [m["flexural_strength_MPa"] for m in members if m.get("valid")]
        walls = [json.loads((Path(m["run_dir"]) / "result.json").read_text())["wall_s"]
                 for m in members]
        name = "centre-point" if points == 1 else "two-point"
        print(f"| {name} | {scatter:g} | {len(valid)} of {len(members)} | {_mean_cov(valid)} | "
              f"{_mean_cov(every)} | {np.mean(walls):.1f} |", flush=True)


if __name__ == "__main__":
    main()
