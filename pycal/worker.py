"""`python -m pycal.worker FOLDER DECK`: run one deck with the LAMMPS Python module.
`python -m pycal.worker`: serve decks one after another, a request a line on stdin.

Started as a plain subprocess by `run.execute`, so it works under a thread pool, a process
pool or a (daemonic) Dask worker alike. Each deck writes worker.json into its folder with its
outcome: `done`, or `error` with LAMMPS's message. A crash or kill leaves no worker.json, which
the parent reports.

Serving: each request is a JSON line {"folder", "deck"}; the deck runs in a LAMMPS instance of
its own (made after the chdir, closed after the run, so no variable, fix or log outlives it),
and the outcome comes back as one line on stdout. What serving saves is the start: Python,
mpich and the 43 MB liblammps.so load once (0.3 s of a small disc's 1.5 s deck,
benchmarks/served_worker.py). After any outcome but `done` the server exits: LAMMPS's state
after an error is not trusted.
"""

from __future__ import annotations

import json
import os
import sys

STDERR_NAME = "worker.stderr"   # the run's own stderr while served (what a crash leaves)


def run_deck(folder: str, deck: str, close: bool) -> str:
    """Run `deck` in `folder` in a new LAMMPS instance, write worker.json, return the outcome
    (`close`: close the instance after a run that finished)."""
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
        else:
            if close:
                lmp.close()
    with open("worker.json.tmp", "w") as fh:
        json.dump(outcome, fh)
    os.replace("worker.json.tmp", "worker.json")
    return outcome["outcome"]


def main(folder: str, deck: str) -> int:
    run_deck(folder, deck, close=False)
    sys.stdout.flush()
    os._exit(0)       # skip LAMMPS teardown: after some errors its destructor aborts


def serve() -> int:
    devnull = os.open(os.devnull, os.O_WRONLY)
    for line in sys.stdin:
        request = json.loads(line)
        err = os.open(os.path.join(request["folder"], STDERR_NAME),
                      os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        os.dup2(err, 2)
        os.close(err)
        outcome = run_deck(request["folder"], request["deck"], close=True)
        sys.stderr.flush()
        os.dup2(devnull, 2)
        if os.path.getsize(STDERR_NAME) == 0:
            os.unlink(STDERR_NAME)
        os.chdir("/")             # idle: in no run's folder (tests/test_faults.py finds a
        print(outcome, flush=True)  # busy worker by its folder)
        if outcome != "done":
            break
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]) if len(sys.argv) > 2 else serve())
