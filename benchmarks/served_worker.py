"""What the served worker saves: the same decks run by one-shot workers (`python -m
pycal.worker FOLDER DECK`, a new process that loads Python, mpich and liblammps.so for each
deck, as every run did before) and by served ones (`run.execute`, one worker per thread, kept
from deck to deck), in alternating rounds so that the machine's drift falls on both.

    python benchmarks/served_worker.py [--decks N] [--rounds R] [--study decks/small]

Prints, per way, the mean wall of a deck and the CPU (user + sys) of the worker processes per
deck, one at a time (no pool). The decks are the study's deck at N values of E_c on packing 1.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pycal import run
from pycal.brazilian import DECK_NAME, render_deck
from pycal.specimen import load_packing
from pycal.study import load_study


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def one_round(folders: list[Path], served: bool) -> tuple[float, float]:
    """Mean wall and worker CPU per deck over `folders`."""
    cpu, start = _children_cpu_s(), time.perf_counter()
    for folder in folders:
        if served:
            run.execute(folder, 600.0, DECK_NAME)
        else:
            subprocess.run([sys.executable, "-m", "pycal.worker", str(folder), "in.brazilian"],
                           check=True, timeout=600)
    run._stop_idle()           # reaped, so its CPU is counted
    n = len(folders)
    return (time.perf_counter() - start) / n, (_children_cpu_s() - cpu) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--decks", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--study", default="decks/small")
    args = ap.parse_args()
    study = load_study(Path(args.study))
    tmp = Path(tempfile.mkdtemp(prefix="served-"))
    packing = load_packing(study.specimen, tmp / "store")
    x0 = study.initial.as_dict()["E_c"]
    folders = []
    for k in range(args.decks):
        folder = tmp / f"deck{k}"
        render_deck(study.with_microparameters(E_c=x0 * (1 + 0.01 * k)), packing, folder)
        folders.append(folder)
    rows = {"one-shot": [], "served": []}
    for _ in range(args.rounds):
        for way in rows:
            rows[way].append(one_round(folders, way == "served"))
    print(f"{study.name}: {args.decks} decks x {args.rounds} rounds, one at a time\n")
    print("| worker | wall per deck (s) | worker CPU per deck (s) |\n|---|---:|---:|")
    for way, values in rows.items():
        wall = sum(v[0] for v in values) / len(values)
        cpu = sum(v[1] for v in values) / len(values)
        print(f"| {way} | {wall:.3f} | {cpu:.3f} |")


if __name__ == "__main__":
    main()
