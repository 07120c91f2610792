"""The one-at-a-time sweep: X0, X0 +- dX, X0 +- 2 dX per swept parameter, the others at X0.

A sweep is a list of state points plus the table gathered from their run folders; the runs go
through `execution.py` (a local pool or Dask). Every finished run lands in the store as it
finishes, so an interrupted sweep that is run again computes only what is missing; a failed run
is a row with its status.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

from .ensemble import run_ensembles
from .optimize import PHYSICAL_LOWER
from .run import check_runnable
from .store import Store, state_hash
from .study import PARAMETERS, Study, StudyError

TABLE_COLUMNS = [*PARAMETERS, "status", "peak_load_kN", "peak_displacement_mm",
                 "peak_load_se_kN", "peak_displacement_se_mm", "initial_slope_kN_per_mm",
                 "ensemble", "valid", "valid_fraction", "quasi_static", "quasi_static_fraction",
                 "wall_s", "run_dir"]
MEMBER_COLUMNS = [*PARAMETERS, "seed", "status", "peak_load_kN", "peak_displacement_mm", "valid",
                  "run_dir"]


# calibration.design: the steps from the centre each swept parameter takes. The paper's 4k+1
# points, or the cheap 2k+1 (X0 +- D: with common seeds a slope's error is small against a
# mean's, so two points a side buy little; benchmarks/precision.py measures it)
DESIGN_OFFSETS = {"paper": (-2, -1, 1, 2), "cheap": (-1, 1)}


def design(center: dict, steps: dict, swept: list[str],
           offsets: tuple = DESIGN_OFFSETS["paper"]) -> list[dict]:
    """The state points around `center` (the centre shared), in a fixed order: each swept
    parameter at center + k step for k in `offsets`, the others at the centre."""
    points = [dict(center)]
    for p in swept:
        for k in offsets:
            x = dict(center)
            x[p] = center[p] + k * steps[p]
            points.append(x)
    return points


def check_design(study: Study, points: list[dict]) -> None:
    """Refuse a design with a point outside the physical range (the paper design's lowest is
    X0 - 2 dX, the cheap one's X0 - dX)."""
    for x in points:
        for p, v in x.items():
            # mu and strength_scatter may be 0 (no friction, no scatter); the rest are positive
            if v < 0 or (v == 0 and PHYSICAL_LOWER[p] > 0):
                raise StudyError(study.path, f"steps.{p}", f"the sweep reaches {p} = {v:g}, "
                                 f"outside its physical range: use a smaller step")


def run_points(study: Study, points: list[dict], store: Store, *, workers: int | None = None,
               scheduler: str | None = None, progress: bool = True,
               label: str = "sweep") -> list[dict]:
    """Run the study at every point of microparameters, each on the study's ensemble of
    packings; ensemble results in the order of `points`."""
    check_runnable(study)
    return run_ensembles([study.with_microparameters(**x) for x in points], store,
                         workers=workers, scheduler=scheduler, progress=progress, label=label)


def table_rows(points: list[dict], results: list[dict], extra: tuple = ()) -> list[dict]:
    """One row per state point: the ensemble means with their standard errors (and the
    `extra` keys: a joint calibration's stacked quantities), and its members (the fit's paired
    slope errors come from them)."""
    return [{**x, **{k: r.get(k) for k in (*TABLE_COLUMNS, *extra) if k not in x},
             "ensemble": r.get("ensemble", 1), "members": r.get("members")}
            for x, r in zip(points, results, strict=True)]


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
    state = {"name": study.name, "center": center, "steps": steps, "swept": study.swept(),
             "seeds": [study.specimen.seed, study.specimen.ensemble]}
    if study.calibration.design != "paper":       # the paper's keys stay what they were
        state["design"] = study.calibration.design
    key = state_hash(state)
    return store.root / "sweeps" / f"{study.name}-{key[:10]}"


def sweep(study: Study, store: Store, *, workers: int | None = None,
          scheduler: str | None = None, progress: bool = True) -> tuple[Path, list[dict]]:
    """The study's sweep around its initial values; returns (table path, rows)."""
    center = study.initial.as_dict()
    points = design(center, study.steps, study.swept(),
                    DESIGN_OFFSETS[study.calibration.design])
    check_design(study, points)
    results = run_points(study, points, store, workers=workers, scheduler=scheduler,
                         progress=progress)
    rows = table_rows(points, results)
    folder = sweep_folder(study, store, center, study.steps)
    write_table(folder / "members.csv", member_rows(points, results), MEMBER_COLUMNS)
    write_table(folder / "sweep.csv", rows)
    return folder / "sweep.csv", rows


def usable_rows(rows: list[dict], responses: tuple = ()) -> list[dict]:
    """Sweep rows a fit may use: ok, quasi-static (a run that is not is no test), and with a
    mean of each of `responses` (a state point whose every compression gauge cracked has no
    modulus to place on a line)."""
    return [row for row in rows if row["status"] == "ok" and row.get("quasi_static") is not False
            and all(row.get(r) is not None for r in responses)]
