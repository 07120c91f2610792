"""The peers on the same work (issue 32): pycal, GrainLearning and ACCES on one ensemble twin.

    PYCAL_RUNS=/tmp/peers .venv/bin/python benchmarks/peers.py [--workers 2]
        [--tools pycal,grainlearning,acces]

The twin: the small disc (decks/small) with E_c and sigma_c free and kn_ks 1.5, mu 1, tau_c 66
fixed at the truth. The target is the truth's mean on 8 packings (seeds 101-108) at the secret
E_c 10 GPa, sigma_c 33 MPa. Every tool judges a state point on the same 4 packings (seeds 1-4),
and each tool's end point (the best state point it ran) is held out on 8 packings no tool saw
(seeds 5-12). Both targets are the peak load and the displacement at peak; a point is "within
5 %" when both of its 4-packing means are.

Every LAMMPS run of every tool goes through pycal's run store (one store, packings built before
any clock starts). The peers live in virtualenvs of their own under .venv-peers/ (GrainLearning
pins numpy < 2, pycal runs on 2.x), made here with pip on first use; GrainLearning's callback and
each ACCES job call `peers.py evaluate` in pycal's interpreter, which runs the points and logs
them. Prints, per tool: its runs and wall to the first point within 5 % and within 2 %, its runs
and wall in all, its end point and that point's held-out errors (mean +- se over 8 packings).

Settings (the peers' documented defaults where they have them):
- pycal: the study below (X0 E_c 9, sigma_c 30, steps 1 and 3, 4 iterations), with its stop rule
  held at 2 % on both means (as shipped it also stops inside the 95 % interval of a 4-packing
  mean, about +-30 % here; the table says where that rule would have stopped it);
- GrainLearning: 20 samples an iteration (10 a parameter), ess_target 0.3, a Gaussian mixture of
  at most 2 components, 6 iterations at most, the box E_c 4.5-18, sigma_c 15-60 (X0 / 2 to 2 X0);
- ACCES: 8 solutions an epoch, the same box, start at X0 with sigma a quarter of the box,
  target_sigma 0.1, at most 40 epochs' worth of wall (`--acces-wall-s`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SMALL = ROOT / "decks" / "small" / "study.yaml"
TRUTH = {"E_c": 10.0, "kn_ks": 1.5, "mu": 1.0, "sigma_c": 33.0, "tau_c": 66.0}
X0 = {"E_c": 9.0, "sigma_c": 30.0}
BOX = {"E_c": (4.5, 18.0), "sigma_c": (15.0, 60.0)}
FREE = ("E_c", "sigma_c")
KEYS = ("peak_load_kN", "peak_displacement_mm")
PACKINGS, TRUTH_PACKINGS, HELD_OUT = 4, 8, 8
PEERS = {"grainlearning": "grainlearning==2.0.5", "acces": "coexist==0.3.2"}
VENVS = ROOT / ".venv-peers"


def point_study(x: dict, packings: int = PACKINGS, offset: int = 0):
    """decks/small at the truth's fixed parameters and `x`, on seeds 1 + offset ..."""
    from pycal.study import load_study
    study = load_study(SMALL).with_microparameters(**{**TRUTH, **x})
    return replace(study, specimen=replace(study.specimen, seed=1 + offset, ensemble=packings))


def evaluate(points: list[dict], workers: int, tool: str, log: Path) -> list[dict]:
    """Every point on the 4 packings in one pool; one line a point appended to `log`."""
    from pycal.ensemble import run_ensembles
    from pycal.store import Store
    results = run_ensembles([point_study(x) for x in points], Store(), workers=workers,
                            progress=False)
    out, batch = [], f"{os.getpid()}-{time.time()}"
    with log.open("a") as f:
        for x, r in zip(points, results, strict=True):
            row = {"tool": tool, "t": time.time(), "batch": batch, "x": x, "runs": PACKINGS,
                   **{k: r.get(k) for k in KEYS}}
            f.write(json.dumps(row) + "\n")
            out.append(row)
    return out


def venv_python(tool: str) -> Path:
    """The peer's own interpreter, its virtualenv made and its package installed on first use."""
    python = VENVS / tool / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENVS / tool)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", PEERS[tool]], check=True)
    return python


def errors(row: dict, target: dict) -> float | None:
    """The worse of the two relative errors of a point's means [%]."""
    if any(row.get(k) is None for k in KEYS):
        return None
    return max(abs(row[k] / target[k] - 1) * 100 for k in KEYS)


# --- the peers' drivers, run in their own interpreters ---------------------------------------

def drive_grainlearning(args) -> None:
    import numpy as np
    from grainlearning import BayesianCalibration
    from grainlearning.dynamic_systems import DynamicSystem
    target = json.loads(args.target)

    def callback(calib):
        points = [dict(zip(FREE, map(float, p), strict=True)) for p in calib.system.param_data]
        rows = call_evaluate(points, args)
        # a point with no peak (none seen in the box) reads as zero load: far from the target
        calib.system.set_sim_data([np.array([[r[k] or 0.0] for k in KEYS]) for r in rows])

    cal = BayesianCalibration.from_dict({
        "num_iter": 6, "callback": callback, "save_fig": -1,
        "system": {"system_type": DynamicSystem, "param_names": list(FREE),
                   "param_min": [BOX[p][0] for p in FREE],
                   "param_max": [BOX[p][1] for p in FREE], "num_samples": 20,
                   "obs_data": [[target[k]] for k in KEYS], "obs_names": list(KEYS),
                   "ctrl_data": [0.0], "ctrl_name": "step", "sim_name": "peers"},
        "inference": {"Bayes_filter": {"ess_target": 0.3},
                      "sampling": {"max_num_components": 2, "random_state": 1}}})
    with open(os.devnull, "w") as quiet:     # its per-iteration prints, not ours
        stdout, sys.stdout = sys.stdout, quiet
        try:
            cal.run()
        finally:
            sys.stdout = stdout


ACCES_SCRIPT = '''
import json, subprocess, sys
# ACCESS PARAMETERS START
import coexist
parameters = coexist.create_parameters(
    variables=["E_c", "sigma_c"], minimums={lo}, maximums={hi}, values={x0}, sigma={sigma})
# ACCESS PARAMETERS END
x = {{"E_c": float(parameters.loc["E_c", "value"]),
      "sigma_c": float(parameters.loc["sigma_c", "value"])}}
row = json.loads(subprocess.run({cmd} + [json.dumps([x])], check=True, capture_output=True,
                                text=True).stdout)[0]
target = {target}
error = sum(((row[k] or 0.0) / target[k] - 1) ** 2 for k in target)
'''


def drive_acces(args) -> None:
    import coexist
    folder = Path(args.folder)
    cmd = [args.pycal_python, __file__, "evaluate", "--workers", "1", "--tool", "acces",
           "--log", args.log]
    script = folder / "acces_point.py"
    script.write_text(ACCES_SCRIPT.format(
        lo=[BOX[p][0] for p in FREE], hi=[BOX[p][1] for p in FREE], x0=[X0[p] for p in FREE],
        sigma=[(BOX[p][1] - BOX[p][0]) / 4 for p in FREE], cmd=cmd, target=args.target))
    os.chdir(folder)
    coexist.Access(str(script)).learn(num_solutions=8, target_sigma=0.1, random_seed=1,
                                      verbose=0)


def call_evaluate(points: list[dict], args) -> list[dict]:
    """From a peer's interpreter: the points run by pycal's (`evaluate` below)."""
    cmd = [args.pycal_python, __file__, "evaluate", "--workers", str(args.workers), "--tool",
           args.tool, "--log", args.log, json.dumps(points)]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


# --- the benchmark, in pycal's interpreter ----------------------------------------------------

def run_pycal(folder: Path, target_lists: dict, workers: int, log: Path) -> None:
    """pycal's calibration of the twin, each state point it runs logged as it ends."""
    import yaml

    from pycal import joint
    from pycal.calibrate import Calibration
    from pycal.lab import Lab
    from pycal.store import Store
    from pycal.study import load_study
    raw = yaml.safe_load(SMALL.read_text())
    study_file = folder / "pycal" / "study.yaml"
    study_file.parent.mkdir(parents=True, exist_ok=True)
    study_file.write_text(yaml.safe_dump({
        **{k: raw[k] for k in ("name", "loading", "numerics")},
        "specimen": {**raw["specimen"], "ensemble": PACKINGS},
        "initial": {**TRUTH, **X0}, "steps": {"E_c": 1.0, "sigma_c": 3.0},
        "target": target_lists, "calibration": {"iterations": 4, "holdout": HELD_OUT}},
        sort_keys=False))
    study = load_study(study_file)
    run_points, matches = joint.run_points, Lab.matches
    own_stop: list[float] = []

    def logged(st, points, store, **kwargs):
        results = run_points(st, points, store, **kwargs)
        batch = time.time()
        with log.open("a") as f:
            for x, r in zip(points, results, strict=True):
                f.write(json.dumps({"tool": "pycal", "t": time.time(), "batch": batch,
                                    "x": {p: x[p] for p in FREE}, "runs": r["runs"],
                                    "seeds": r.get("seeds"),
                                    **{k: r.get(k) for k in KEYS}}) + "\n")
        return results

    def strict(lab, step):
        # as shipped: within 2 % or inside the 95 % interval; here 2 % on both
        if matches(lab, step) and not own_stop:
            own_stop.append(time.time())
        return step.result.get("status") == "ok" and all(
            abs(step.result[k] / lab.judge.target[k] - 1) <= 0.02 for k in KEYS)

    joint.run_points, Lab.matches = logged, strict
    try:
        Calibration(study, Store(), workers=workers, progress=False).run()
    finally:
        joint.run_points, Lab.matches = run_points, matches
    if own_stop:
        with log.open("a") as f:
            f.write(json.dumps({"tool": "pycal", "t": own_stop[0], "own_stop": True}) + "\n")


def on_the_four(row: dict) -> bool:
    """A point judged on the 4 packings every tool fits (a peer's row names no seeds)."""
    return row.get("seeds") in (None, list(range(1, PACKINGS + 1)))


def summarise(tool: str, rows: list[dict], start: float, target: dict) -> dict:
    """Runs and wall to 5 % and to 2 %: all the runs of every batch (one call that ran its
    points in one pool) up to the end of the batch that held the first point whose 4-packing
    means are within it. pycal's jump points (one packing) never count as within; its own
    held-out check (seeds past 4) is left out, since every tool's end point is held out here."""
    out = {"tool": tool}
    searched = [r for r in rows if "runs" in r and (r.get("seeds") or [1])[0] <= PACKINGS]
    batches: dict = {}
    for r in searched:
        batches.setdefault(r["batch"], []).append(r)
    runs = 0
    for batch in batches.values():
        runs += sum(r["runs"] for r in batch)
        errs = [errors(r, target) for r in batch if on_the_four(r)]
        for tol in (5, 2):
            if any(e is not None and e <= tol for e in errs) and f"runs_{tol}" not in out:
                out[f"runs_{tol}"] = runs
                out[f"wall_{tol}_s"] = max(r["t"] for r in batch) - start
    out["runs"], out["wall_s"] = runs, max(r["t"] for r in searched) - start
    stop = [r for r in rows if r.get("own_stop")]
    if stop:
        out["own_stop_s"] = stop[0]["t"] - start
        out["own_stop_runs"] = sum(r["runs"] for r in searched if r["t"] <= stop[0]["t"])
    scored = [(e, r) for r in searched if on_the_four(r) and (e := errors(r, target)) is not None]
    out["best_error"], best = min(scored, key=lambda e: e[0])
    out["end"] = best["x"]
    return out


def held_out(x: dict, target: dict, workers: int) -> dict:
    from pycal.ensemble import run_ensemble
    from pycal.scene import se_key
    from pycal.store import Store
    r = run_ensemble(point_study(x, HELD_OUT, offset=PACKINGS), Store(), workers=workers,
                     progress=False)
    return {k: ((r[k] / target[k] - 1) * 100, r[se_key(k)] / target[k] * 100) for k in KEYS}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("command", nargs="?", default="bench",
                        choices=("bench", "evaluate", "grainlearning", "acces"))
    parser.add_argument("points", nargs="?")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--tools", default="pycal,grainlearning,acces")
    parser.add_argument("--tool", default="")
    parser.add_argument("--log", default="")
    parser.add_argument("--target", default="")
    parser.add_argument("--folder", default="")
    parser.add_argument("--pycal-python", default=sys.executable)
    parser.add_argument("--acces-wall-s", type=float, default=1200.0)
    args = parser.parse_intermixed_args()    # the points may follow the options
    if args.command == "evaluate":
        print(json.dumps(evaluate(json.loads(args.points), args.workers, args.tool,
                                  Path(args.log))))
        return
    if args.command == "grainlearning":
        return drive_grainlearning(args)
    if args.command == "acces":
        return drive_acces(args)

    from pycal.execution import build_packings
    from pycal.store import Store
    from pycal.twin import truth_values
    store = Store()
    folder = Path(tempfile.mkdtemp(prefix="pycal-peers-"))
    build_packings({point_study(X0, 1, offset=k).specimen
                    for k in range(PACKINGS + HELD_OUT)}, store, args.workers)
    lists = truth_values(SMALL, TRUTH, KEYS, store, packings=TRUTH_PACKINGS,
                         workers=args.workers)
    target = {k: statistics.mean(v) for k, v in lists.items()}
    print(f"truth E_c {TRUTH['E_c']:g}, sigma_c {TRUTH['sigma_c']:g}: target "
          + ", ".join(f"{k} {target[k]:.4g}" for k in KEYS) + f" (mean of {TRUTH_PACKINGS})")
    table = []
    for tool in args.tools.split(","):
        log = folder / f"{tool}.jsonl"
        log.touch()
        start = time.time()
        if tool == "pycal":
            run_pycal(folder, lists, args.workers, log)
        else:
            python = venv_python(tool)
            start = time.time()          # the clock starts once the peer is installed
            cmd = [str(python), __file__, tool, "--workers", str(args.workers), "--tool", tool,
                   "--log", str(log), "--target", json.dumps(target), "--folder", str(folder),
                   "--pycal-python", sys.executable]
            try:
                subprocess.run(cmd, check=True, timeout=args.acces_wall_s if tool == "acces"
                               else None)
            except subprocess.TimeoutExpired:
                print(f"{tool}: stopped after {args.acces_wall_s:.0f} s")
        rows = [json.loads(line) for line in log.read_text().splitlines()]
        s = summarise(tool, rows, start, target)
        s["held_out"] = held_out(s["end"], target, args.workers)
        table.append(s)
        print(json.dumps(s))

    print("\n| tool | runs to 5 % | wall to 5 % (s) | runs to 2 % | wall to 2 % (s) | runs "
          "| wall (s) | end point E_c, sigma_c | its error, 4 packings | held out (8): load, "
          "displacement (% +- se) |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---:|---|")
    for s in table:
        h = s["held_out"]
        print(f"| {s['tool']} | {s.get('runs_5', '-')} | {s.get('wall_5_s', float('nan')):.0f} "
              f"| {s.get('runs_2', '-')} | {s.get('wall_2_s', float('nan')):.0f} | {s['runs']} "
              f"| {s['wall_s']:.0f} | {s['end']['E_c']:.4g}, {s['end']['sigma_c']:.4g} "
              f"| {s['best_error']:.1f} % | "
              + ", ".join(f"{h[k][0]:+.1f} +- {h[k][1]:.1f}" for k in KEYS) + " |")
    # the reference: the truth itself, on the 4 packings every tool fits and held out; how far
    # it lies from the target is what 4 packings of this disc can say about the material
    truth = {p: TRUTH[p] for p in FREE}
    row = evaluate([truth], args.workers, "truth", folder / "truth.jsonl")[0]
    h = held_out(truth, target, args.workers)
    print(f"| the truth | | | | | | | {truth['E_c']:.4g}, {truth['sigma_c']:.4g} "
          f"| {errors(row, target):.1f} % | "
          + ", ".join(f"{h[k][0]:+.1f} +- {h[k][1]:.1f}" for k in KEYS) + " |")
    for s in table:
        if "own_stop_runs" in s:
            print(f"\npycal's own stop rule (2 % or inside the 95 % interval) held after "
                  f"{s['own_stop_runs']} runs, {s['own_stop_s']:.0f} s")


if __name__ == "__main__":
    main()
