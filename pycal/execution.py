"""Execution: run a list of studies on a local pool or a Dask scheduler, results in order.

Runs go to a local pool (threads: each run already runs in a LAMMPS worker process, see
`run.execute`) or to a Dask distributed scheduler. Every finished run lands in the store as it
finishes. A task that raises is a `failed` result with its reason, never a lost batch. The
ensemble and sweep layers both sit on this module, so nothing imports in a circle.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed

from tqdm import tqdm

from .run import run_study
from .specimen import load_packing, packing_path
from .store import Store
from .study import Study


def check_scheduler(address: str, timeout_s: float) -> None:
    """Refuse, in one line, a Dask scheduler that cannot be reached within `timeout_s`."""
    from dask.distributed import Client

    try:
        Client(address, timeout=f"{timeout_s}s").close()
    except (OSError, TimeoutError, ValueError) as exc:
        raise RuntimeError(f"cannot reach the Dask scheduler at {address} within {timeout_s:g} s "
                           f"({type(exc).__name__}); start it (dask scheduler) or drop "
                           "--scheduler to run on this machine's cores") from None


def build_packings(specs: set, store: Store, workers: int) -> None:
    """Build each packing not yet in the store once, before the runs, in `workers` processes
    (a C35 packing takes 1.5-1.7 s of Python: 2.2 s before its relaxation went column by
    column, 2.9 s before it summed its pushes with one bincount)."""
    missing = sorted((s for s in specs if not packing_path(s, store.root).exists()),
                     key=lambda s: s.seed)
    if len(missing) > 1 and workers > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(missing))) as pool:
            list(pool.map(load_packing, missing, [store.root] * len(missing)))
    for spec in specs:
        load_packing(spec, store.root)       # the rest, and a check that each one is there


def run_one(study: Study, store_root: str) -> dict:
    """One run (a picklable task for Dask)."""
    return run_study(study, Store(store_root))


def run_studies(studies: list[Study], store: Store, *, workers: int | None = None,
                scheduler: str | None = None, progress: bool = True,
                label: str = "runs") -> list[dict]:
    """Run every study at its initial values; results in the order given."""
    build_packings({s.specimen for s in studies}, store, workers or os.cpu_count() or 1)
    results: list[dict | None] = [None] * len(studies)
    # a progress bar on a terminal only: piped or logged output stays free of its redraws
    bar = tqdm(total=len(studies), desc=label, unit="run", leave=False,
               disable=not progress or not sys.stderr.isatty())
    root = str(store.root)
    if scheduler:
        from dask.distributed import Client
        from dask.distributed import as_completed as completed

        pool = Client(scheduler)

        def submit(s):
            return pool.submit(run_one, s, root, pure=False)
    else:
        completed = as_completed
        pool = ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1)

        def submit(s):
            return pool.submit(run_one, s, root)
    with pool:
        futures = {submit(s): i for i, s in enumerate(studies)}
        for fut in completed(futures):
            i = futures[fut]
            results[i] = _safe_result(fut.result, studies[i].initial.as_dict())
            bar.update()
    bar.close()
    return results


def _safe_result(get, x: dict) -> dict:
    try:
        return get()
    except Exception as exc:       # noqa: BLE001 - one broken point must not stop the others
        return {"status": "failed", "reason": f"{type(exc).__name__}: {exc}",
                "peak_load_kN": None, "peak_displacement_mm": None, "wall_s": None,
                "run_dir": None, "microparameters": x, "cached": False}
