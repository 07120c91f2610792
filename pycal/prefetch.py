"""Packings built ahead: a calibration names the packings its coming batches will or may need,
and one background process at the lowest CPU priority (nice 19) builds them in that order.

Why: the runs leave a core idle (the jump's runs go one at a time, a batch's last run goes
alone), while a batch's new packings were built between batches with no run going. The demo
spent about 75 s of its 445 s so (63 C35 packings at about 2.4 s each, two at a time;
docs/measurements.md "Where the demo's time goes"). At nice 19 the builder takes a core only
while no run wants it.

A packing depends on its specimen alone and is written atomically (`load_packing`), so who
builds it, and when, changes no result: a packing the builder has not reached when its batch
starts is built there as before (`execution.build_packings`), and the builder skips one that is
already there. A process, not a thread: a thread would hold the GIL while the runs' threads
wait for it, and a fork (build_packings' pool) copies no thread.

`python -m pycal.prefetch`: the builder; a JSON line {"root", "specimen"} per packing on stdin.
"""

from __future__ import annotations

import atexit
import json
import os
import signal
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

from .specimen import load_packing, packing_path
from .study import Specimen

LOWEST_PRIORITY = 19      # nice: the builder runs only on a core nothing else wants


class Prefetch:
    """The parent's side: `hint` queues packings (in the order they will be needed), `close`
    stops the builder (which removes its half-written file, if any)."""

    def __init__(self):
        self.proc: subprocess.Popen | None = None
        self.sent: set[Path] = set()
        self.off = False         # no setpriority on this system: no builder

    def hint(self, specs, store_root: Path) -> None:
        """Queue every packing of `specs` not yet in the store and not queued before."""
        if self.off:
            return
        lines = []
        for spec in specs:
            path = packing_path(spec, store_root)
            if path in self.sent or path.exists():
                continue
            self.sent.add(path)
            lines.append(json.dumps({"root": str(store_root), "specimen": asdict(spec)}) + "\n")
        if not lines:
            return
        if self.proc is None:
            # silent: a packing it cannot build, its batch builds and reports
            self.proc = subprocess.Popen([sys.executable, "-m", "pycal.prefetch"],
                                         stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL, text=True)
            atexit.register(self.close)     # a Lab never closed: its builder ends with it
            try:
                os.setpriority(os.PRIO_PROCESS, self.proc.pid, LOWEST_PRIORITY)
            except (AttributeError, OSError):      # it would compete with the runs: none
                self.close()
                self.off = True
                return
        try:
            self.proc.stdin.write("".join(lines))
            self.proc.stdin.flush()
        except BrokenPipeError:        # the builder died: the batches build their own
            self.close()

    def close(self, drain: bool = False) -> None:
        """Stop the builder now, or (`drain`) once it has built everything it was sent."""
        if self.proc is None:
            return
        if not drain:
            self.proc.terminate()
        try:
            self.proc.stdin.close()      # drained: it reads to the end, then exits
        except BrokenPipeError:
            pass
        self.proc.wait()
        self.proc = None
        self.sent.clear()           # what it was sent and did not build, a next builder gets
        atexit.unregister(self.close)


def main() -> int:
    folders: set[Path] = set()
    parent = os.getppid()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    try:
        for line in sys.stdin:
            if os.getppid() != parent:     # its calibration is gone: what it queued is moot
                break
            request = json.loads(line)
            spec, root = Specimen(**request["specimen"]), Path(request["root"])
            path = packing_path(spec, root)
            folders.add(path.parent)
            if not path.exists():      # a batch may have built it meanwhile
                load_packing(spec, root)
    finally:
        # a packing cut off by close(): its temporary file (load_packing's .<stem>.<pid>.npz)
        for folder in folders:
            for tmp in folder.glob(f".*.{os.getpid()}.npz"):
                tmp.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
