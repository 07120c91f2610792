"""`python -m pycal.worker FOLDER DECK`: run one deck with the LAMMPS Python module.

Started as a plain subprocess by `run.execute`, so it works under a thread pool, a process
pool or a (daemonic) Dask worker alike. It writes worker.json with its outcome: `done`, or
`error` with LAMMPS's message. A crash or kill leaves no worker.json, which the parent reports.
"""

from __future__ import annotations

import json
import os
import sys


def main(folder: str, deck: str) -> int:
    os.chdir(folder)
    from .lammps_env import new_lammps

    outcome = {"outcome": "done", "message": ""}
    try:
        lmp = new_lammps(["-screen", "none", "-log", "log.lammps", "-nocite"])
    except Exception as exc:      # noqa: BLE001 - reported to the parent
        outcome = {"outcome": "failed", "message": f"cannot start LAMMPS: {exc}"}
    else:
        try:
            lmp.file(deck)
        except Exception as exc:  # noqa: BLE001 - LAMMPS errors arrive as exceptions
            outcome = {"outcome": "error", "message": str(exc).strip()}
    with open("worker.json.tmp", "w") as fh:
        json.dump(outcome, fh)
    os.replace("worker.json.tmp", "worker.json")
    sys.stdout.flush()
    os._exit(0)       # skip LAMMPS teardown: after some errors its destructor aborts


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
