"""The one-at-a-time sweep: X0, X0 +- dX, X0 +- 2 dX per swept parameter, the others at X0.

A sweep is a list of state points plus the table gathered from their run folders. Runs go to a
local pool (threads: each run is already its own LAMMPS process) or to a Dask distributed
scheduler. Every finished run lands in the store as it finishes, so an interrupted sweep that
is run again computes only what is missing; a failed run is a row with its status.
"""

from __future__ import annotations

import csv
import os
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from .run import check_runnable, run_study
from .specimen import load_packing
from .store import Store, state_hash
from .study import PARAMETERS, Study, StudyError

TABLE_COLUMNS = [*PARAMETERS, "status", "peak_load_kN", "peak_displacement_mm",
                 "peak_load_se_kN", "peak_displacement_se_mm", "initial_slope_kN_per_mm",
                 "ensemble", "valid", "valid_fraction", "quasi_static", "quasi_static_fraction",
                 "wall_s", "run_dir"]
MEMBER_COLUMNS = [*PARAMETERS, "seed", "status", "peak_load_kN", "peak_displacement_mm", "valid",
                  "run_dir"]


def design(center: dict, steps: dict, swept: list[str]) -> list[dict]:
    """The 4k+1 state points around `center` (the centre shared), in a fixed order."""
    points = [dict(center)]
    for p in swept:
        for k in (-2, -1, 1, 2):
            x = dict(center)
            x[p] = center[p] + k * steps[p]
            points.append(x)
    return points


def check_design(study: Study, points: list[dict]) -> None:
    """Refuse a design whose X0 - 2 dX leaves the physical range."""
    for x in points:
        for p, v in x.items():
            if (p != "mu" and v <= 0) or (p == "mu" and v < 0):
                raise StudyError(study.path, f"steps.{p}", f"X0 - 2 dX reaches {v:g}, outside "
                                 f"the physical range of {p}: use a smaller step")


def check_scheduler(address: str, timeout_s: float) -> None:
    """Refuse, in one line, a Dask scheduler that cannot be reached within `timeout_s`."""
    from dask.distributed import Client

    try:
        Client(address, timeout=f"{timeout_s}s").close()
    except (OSError, TimeoutError, ValueError) as exc:
        raise RuntimeError(f"cannot reach the Dask scheduler at {address} within {timeout_s:g} s "
                           f"({type(exc).__name__}); start it (dask scheduler) or drop "
                           "--scheduler to run on this machine's cores") from None


def run_one(study: Study, store_root: str) -> dict:
    """One run (a picklable task for Dask)."""
    return run_study(study, Store(store_root))


def run_studies(studies: list[Study], store: Store, *, workers: int | None = None,
                scheduler: str | None = None, progress: bool = True,
                label: str = "runs") -> list[dict]:
    """Run every study at its initial values; results in the order given."""
    for spec in {s.specimen for s in studies}:     # build each packing once, before the pool
        load_packing(spec, store.root)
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


def run_points(study: Study, points: list[dict], store: Store, *, workers: int | None = None,
               scheduler: str | None = None, progress: bool = True,
               label: str = "sweep") -> list[dict]:
    """Run the study at every point of microparameters, each on the study's ensemble of
    packings; ensemble results in the order of `points`."""
    from .ensemble import run_ensembles

    check_runnable(study)
    return run_ensembles([study.with_microparameters(**x) for x in points], store,
                         workers=workers, scheduler=scheduler, progress=progress, label=label)


def _safe_result(get, x: dict) -> dict:
    try:
        return get()
    except Exception as exc:       # noqa: BLE001 - one broken point must not stop the others
        return {"status": "failed", "reason": f"{type(exc).__name__}: {exc}",
                "peak_load_kN": None, "peak_displacement_mm": None, "wall_s": None,
                "run_dir": None, "microparameters": x, "cached": False}


def table_rows(points: list[dict], results: list[dict]) -> list[dict]:
    """One row per state point: the ensemble means with their standard errors."""
    return [{**x, **{k: r.get(k) for k in TABLE_COLUMNS if k not in x},
             "ensemble": r.get("ensemble", 1)} for x, r in zip(points, results, strict=True)]


def member_rows(points: list[dict], results: list[dict]) -> list[dict]:
    """One row per packing: the table `pycal fit --results` takes with a seed column."""
    return [{**x, **m} for x, r in zip(points, results, strict=True)
            for m in r.get("members", [])]


def write_table(path: Path, rows: list[dict], columns: list[str] = TABLE_COLUMNS) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})
    os.replace(tmp, path)


def sweep_folder(study: Study, store: Store, center: dict, steps: dict) -> Path:
    key = state_hash({"name": study.name, "center": center, "steps": steps,
                      "swept": study.swept(), "seeds": [study.specimen.seed,
                                                       study.specimen.ensemble]})
    return store.root / "sweeps" / f"{study.name}-{key[:10]}"


def sweep(study: Study, store: Store, *, workers: int | None = None,
          scheduler: str | None = None, progress: bool = True) -> tuple[Path, list[dict]]:
    """The study's sweep around its initial values; returns (table path, rows)."""
    center = study.initial.as_dict()
    points = design(center, study.steps, study.swept())
    check_design(study, points)
    results = run_points(study, points, store, workers=workers, scheduler=scheduler,
                         progress=progress)
    rows = table_rows(points, results)
    folder = sweep_folder(study, store, center, study.steps)
    write_table(folder / "members.csv", member_rows(points, results), MEMBER_COLUMNS)
    write_table(folder / "sweep.csv", rows)
    return folder / "sweep.csv", rows
