"""The run store: one folder per run under `runs/`, named by the hash of its state.

A run is computed in a private temporary folder and renamed into place when complete, so a
half-written run is never taken for a finished one and two processes on one store cannot
corrupt it (the first rename wins; the loser's copy is discarded).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

RESULT = "result.json"


def default_root() -> Path:
    return Path(os.environ.get("PYCAL_RUNS", "runs")).resolve()


def state_hash(state: dict) -> str:
    return hashlib.sha256(json.dumps(state, sort_keys=True).encode()).hexdigest()[:20]


class Store:
    def __init__(self, root: Path | str | None = None):
        self.root = Path(root).resolve() if root is not None else default_root()

    def path(self, key: str) -> Path:
        return self.root / key

    def load(self, key: str) -> dict | None:
        """The finished result under `key`, or None (a folder without result.json is not
        finished)."""
        try:
            return json.loads((self.path(key) / RESULT).read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None

    def scratch(self, key: str) -> Path:
        tmp = self.root / ".tmp"
        tmp.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=f"{key}-", dir=tmp))

    def commit(self, scratch: Path, key: str, result: dict) -> Path:
        """Write result.json into `scratch` and move it to its final place atomically."""
        (scratch / RESULT).write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
        scratch.chmod(0o755)                # mkdtemp makes it private
        final = self.path(key)
        try:
            os.rename(scratch, final)
        except OSError:
            if self.load(key) is None:      # a stale unfinished folder: replace it
                shutil.rmtree(final, ignore_errors=True)
                os.rename(scratch, final)
            else:                           # another process finished it first
                shutil.rmtree(scratch, ignore_errors=True)
        return final

    def discard(self, scratch: Path) -> None:
        shutil.rmtree(scratch, ignore_errors=True)
