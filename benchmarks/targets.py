"""A battery of targets: decks/c35, unchanged but for its target, calibrated to splitting loads
15 / 25 / 35 / 45 kN at displacements 0.3 / 0.6 / 0.9 mm (12 targets), each in a fresh store.

    python benchmarks/targets.py [--jump-only] [--targets 35.3/0.45 ...] [--workers 2]
        [--store /tmp/targets]

Per target: the jump's landing error (its best run, one packing), the runs and wall time, the
exit code `pycal calibrate` would give (0 converged, 1 not), the iterations and packings, the
verified and held-out errors, the held-out check's verdict (consistent, not consistent or not
known: verdict.py) and the valid fractions. `--jump-only` runs the jump alone (it
also works on an older checkout, for a before/after table: PYTHONPATH=OLD_CHECKOUT). Last, the
mean wall of one C35 run on this machine (the runs' own wall times), so that walls compare
across machines.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from pycal.calibrate import Calibration
from pycal.store import Store
from pycal.study import load_study

C35 = Path(__file__).resolve().parent.parent / "decks" / "c35" / "study.yaml"
BATTERY = [f"{f}/{d}" for f in (15, 25, 35, 45) for d in (0.3, 0.6, 0.9)]


def run_walls(run_dirs) -> list[float]:
    walls = []
    for run_dir in run_dirs:
        path = Path(run_dir) / "result.json"
        if path.exists():
            walls.append(json.loads(path.read_text()).get("wall_s") or 0.0)
    return walls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--targets", nargs="*", default=BATTERY, help="LOAD_kN/DISP_mm")
    parser.add_argument("--jump-only", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--store", default="/tmp/targets", help="one fresh store per target "
                        "below this folder")
    args = parser.parse_args()
    walls: list[float] = []
    if args.jump_only:
        print("| target (kN / mm) | jump runs (kN / mm) | landing | load error | disp. error "
              "| wall (s) |")
        print("|---|---|---|---:|---:|---:|")
    else:
        print("| target (kN / mm) | jump landing (load, disp. %) | runs | wall (s) | exit | "
              "iterations | packings (verified / held out) | verified errors (load, disp. %) "
              "| held-out errors (load, disp. %) | held-out verdict | valid "
              "(verified, held out) | stopped |")
        print("|---|---|---:|---:|---:|---:|---|---|---|---|---|---|")
    for text in args.targets:
        load, disp = text.split("/")
        study = load_study(C35, [f"target.peak_load_kN={load}",
                                 f"target.peak_displacement_mm={disp}"])
        store = Store(Path(args.store) / text.replace("/", "_"))
        cal = Calibration(study, store, workers=args.workers, progress=False)
        start = time.perf_counter()
        if args.jump_only:
            best = cal._jump_phase()[0]
            cal.lab.close()      # no sweep follows: the packings built ahead for it are moot
            wall = time.perf_counter() - start
            runs = ", ".join(f"{s.result.get('peak_load_kN') or 0:.1f} / "
                             f"{s.result.get('peak_displacement_mm') or 0:.3g}"
                             + ("" if s.result.get("status") == "ok"
                                else f" ({s.result.get('status')})") for s in cal.lab.history)
            e = best.errors
            print(f"| {text} | {runs} | {best.result['peak_load_kN']:.1f} kN (sigma_c "
                  f"{best.x['sigma_c']:.3g}, E_c {best.x['E_c']:.3g}) | "
                  f"{e['peak_load_kN']:.1f} % | {e['peak_displacement_mm']:.1f} % | "
                  f"{wall:.0f} |", flush=True)
            walls += run_walls(s.result["run_dir"] for s in cal.lab.history
                               if s.result.get("run_dir"))
            continue
        try:
            s = cal.run().summary
            stopped, code = "", 0 if s["converged"] else 1
        except RuntimeError as exc:     # CalibrationStopped: pycal calibrate exits 1
            s, stopped, code = None, str(exc), 1
        wall = time.perf_counter() - start
        walls += run_walls(cal.lab.used)
        if s is None:
            print(f"| {text} | - | {cal.lab.runs} | {wall:.0f} | {code} | - | - | - | - | - | "
                  f"- | {stopped} |", flush=True)
            continue
        e, h, n = s["error_percent"], s["holdout"], s["packings"]
        print(f"| {text} | {_landing(cal)} | {s['runs_used']} | {wall:.0f} | {code} | "
              f"{s['iterations']} | {n['verified']} / {n['holdout']} | "
              f"{e['load']:.1f}, {e['displacement']:.1f} | {h['error_percent']['load']:.1f}, "
              f"{h['error_percent']['displacement']:.1f} | {h['verdict']} | "
              f"{s['valid_fraction']:.2f}, {h['valid_fraction']:.2f} | |", flush=True)
    if walls:
        print(f"\nmean wall of one C35 run on this machine: {sum(walls) / len(walls):.2f} s "
              f"({len(walls)} runs)")


def _landing(cal) -> str:
    """The jump's best run (the sweep's centre) against the target, %: load, displacement."""
    centre = cal.fits[0][0]
    for st in cal.lab.history:
        if st.kind in ("initial", "jump") and st.x == centre:
            load, disp = cal.lab.judge.load_keys
            return f"{st.errors[load]:.1f}, {st.errors[disp]:.1f}"
    return "-"


if __name__ == "__main__":
    main()
