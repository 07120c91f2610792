"""`pycal bench`: wall time against peak error, per numerical knob, against a converged reference.

Families (one knob varied, the others at the study's defaults): loading rate (transit times to
the expected peak; a study with a fixed platen speed is benched at the scene's rate), timestep
factor, Cundall local damping, bond (viscous) damping, bond-type binning, and particle
resolution (radius scale at fixed disc size, a new packing per scale, three packing seeds each,
so the resolution error is told apart from packing scatter). The reference is every knob at its
slowest, finest setting at once (`--quick`: a reduced grid, and a reference at half the full
one's transit times and 1.5 times its timestep factor, still past the grid). Also measured:
pycal's overhead against bare `lmp`, and the cost per particle-step at three resolutions with
and without `mpirun -np 2`. Timings are taken with up to `workers` runs at once (one per core),
except the overhead and MPI rows, which run alone.
"""

from __future__ import annotations

import csv
import json
import statistics
import subprocess
import time
from dataclasses import replace
from pathlib import Path

from .brazilian import DECK_NAME, render_deck
from .curve import read_curve
from .execution import run_studies
from .lammps_env import lmp_executable
from .specimen import load_packing
from .store import Store, state_hash
from .study import Study

# (family, field, values); the reference value of each knob is listed in REFERENCE
FAMILIES = [
    ("transit times", "loading.transit_times", [20, 40, 80, 160]),
    ("timestep factor", "numerics.timestep_factor", [0.7, 0.5, 0.3]),
    ("local damping", "numerics.local_damping", [0.0, 0.1, 0.3, 0.7]),
    ("bond damping", "numerics.bond_damping", [0.02, 0.1, 0.3]),
    ("bond types", "numerics.bond_types", [1, 4, 16, 64, 0]),
]
QUICK = {"transit times": [40, 160], "timestep factor": [0.7, 0.5],
         "local damping": [0.0, 0.7], "bond damping": [0.1, 0.3], "bond types": [1, 16, 0]}
REFERENCE = {"loading.transit_times": 640, "loading.fast_factor": 1.0,    # one slow speed
             "numerics.timestep_factor": 0.2,
             "numerics.local_damping": 0.0, "numerics.bond_damping": 0.1,
             "numerics.bond_types": 0}          # one type per bond: every bond exact
# --quick: a reference still past its grid's slowest rate (160) and finest timestep (0.5), at a
# third of the full reference's steps (small disc: 60,000, not 181,200; 27 s of its 43 s before)
QUICK_REFERENCE = {**REFERENCE, "loading.transit_times": 320, "numerics.timestep_factor": 0.3}
RADIUS_SCALES = [1.0, 0.8, 0.65]
SEEDS = [1, 2, 3]


def with_field(study: Study, field: str, value) -> Study:
    section, key = field.split(".")
    part = getattr(study, section)
    current = getattr(part, key)
    cast = float if current is None else type(current)    # None: a derived default
    return replace(study, **{section: replace(part, **{key: cast(value)})})


def with_fields(study: Study, fields: dict) -> Study:
    for field, value in fields.items():
        study = with_field(study, field, value)
    return study


def with_radius_scale(study: Study, scale: float, seed: int) -> Study:
    s = study.specimen
    return replace(study, specimen=replace(s, radius_min_mm=s.radius_min_mm * scale,
                                           radius_max_mm=s.radius_max_mm * scale, seed=seed))


def _row(family, setting, result, ref) -> dict:
    def err(key):
        if result.get(key) is None or ref.get(key) is None:
            return None
        return abs(result[key] - ref[key]) / ref[key] * 100
    return {"family": family, "setting": setting, "status": result["status"],
            "particles": result.get("particles"), "bonds": result.get("bonds"),
            "steps": result.get("steps"), "wall_s": result.get("wall_s"),
            "peak_load_kN": result.get("peak_load_kN"),
            "peak_displacement_mm": result.get("peak_displacement_mm"),
            "load_error_percent": err("peak_load_kN"),
            "displacement_error_percent": err("peak_displacement_mm"),
            "imbalance_percent": None if result.get("imbalance_at_peak") is None
            else 100 * result["imbalance_at_peak"]}


def _timed(cmd, cwd) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def overhead(study: Study, store: Store, folder: Path, repeats: int = 3) -> dict:
    """Median wall time of the same deck three ways: bare `lmp -in in.brazilian`, pycal's
    served worker (what a run uses: `run.execute`, after one run that starts the worker) and a
    one-shot worker (`python -m pycal.worker FOLDER DECK`, which loads LAMMPS each time)."""
    import sys

    from .run import execute

    deck = folder / "overhead"
    render_deck(study, load_packing(study.specimen, store.root), deck)
    lmp = [_timed([lmp_executable(), "-in", "in.brazilian", "-log", "none", "-screen", "none"],
                  deck) for _ in range(repeats)]
    one_shot = [_timed([sys.executable, "-m", "pycal.worker", str(deck), "in.brazilian"], deck)
                for _ in range(repeats)]
    served = []
    for _ in range(repeats + 1):
        start = time.perf_counter()
        execute(deck, study.numerics.wall_limit_s, DECK_NAME)
        served.append(time.perf_counter() - start)
    median = {"lmp_s": statistics.median(lmp), "pycal_s": statistics.median(served[1:]),
              "one_shot_s": statistics.median(one_shot)}
    return {**median, "ratio": median["pycal_s"] / median["lmp_s"], "repeats": repeats}


def mpi_speedup(study: Study, store: Store, folder: Path) -> dict:
    """The same deck under `mpirun -np 2` (mpich from the wheel): speed-up and peak."""
    import shutil
    import sys

    mpirun = shutil.which("mpirun", path=str(Path(sys.executable).parent)) or \
        shutil.which("mpirun")
    deck = folder / "mpi"
    render_deck(study, load_packing(study.specimen, store.root), deck)
    serial = _timed([lmp_executable(), "-in", "in.brazilian", "-log", "none", "-screen", "none"],
                    deck)
    peak1 = float(read_curve(deck)[:, 1].max())
    if not mpirun:
        return {"serial_s": serial, "note": "no mpirun found"}
    two = _timed([mpirun, "-np", "2", lmp_executable(), "-in", "in.brazilian", "-log", "none",
                  "-screen", "none"], deck)
    peak2 = float(read_curve(deck)[:, 1].max())
    return {"serial_s": serial, "np2_s": two, "speedup": serial / two, "peak_serial_kN": peak1,
            "peak_np2_kN": peak2, "peak_difference_percent": abs(peak2 - peak1) / peak1 * 100}


def bench(study: Study, store: Store, *, quick: bool = False, workers: int | None = None,
          progress: bool = True) -> Path:
    """Run the convergence study; write bench.md, bench.csv, bench.json and bench.png."""
    families = [(f, field, QUICK[f] if quick else values) for f, field, values in FAMILIES]
    scales = RADIUS_SCALES[:2] if quick else RADIUS_SCALES
    # the rate family varies transit times: a fixed platen speed would override them
    study = replace(study, specimen=replace(study.specimen, ensemble=1),
                    loading=replace(study.loading, platen_speed_m_s=None))
    reference = with_fields(study, QUICK_REFERENCE if quick else REFERENCE)
    jobs = [("reference", "finest", reference), ("default", "study", study)]
    for family, field, values in families:
        for v in values:
            label = "one per bond" if field.endswith("bond_types") and v == 0 else f"{v:g}"
            jobs.append((family, f"{field.split('.')[1]}={label}", with_field(study, field, v)))
    for scale in scales:
        for seed in SEEDS:
            jobs.append(("resolution", f"radius x{scale:g} seed {seed}",
                         with_radius_scale(study, scale, seed)))
    results = run_studies([j[2] for j in jobs], store, workers=workers, progress=progress,
                          label="bench")
    ref = results[0]
    rows = [_row(f, s, r, ref) for (f, s, _), r in zip(jobs, results, strict=True)]
    # resolution: error of each scale's seed-mean against the finest scale's seed-mean
    res = {}
    for scale in scales:
        peaks = [r["peak_load_kN"] for (f, s, _), r in zip(jobs, results, strict=True)
                 if f == "resolution" and s.startswith(f"radius x{scale:g} ")
                 and r.get("peak_load_kN")]
        res[scale] = (statistics.mean(peaks), statistics.stdev(peaks) if len(peaks) > 1 else 0.0)
    finest = res[scales[-1]][0]
    key = state_hash({"study": str(study), "quick": quick})[:10]
    folder = store.root / "bench" / f"{study.name}-{key}"
    folder.mkdir(parents=True, exist_ok=True)
    extra = {"resolution": {f"{k:g}": {"mean_peak_kN": m, "seed_std_kN": sd,
                                       "error_vs_finest_percent": abs(m - finest) / finest * 100,
                                       "scatter_percent": sd / m * 100}
                            for k, (m, sd) in res.items()},
             "overhead": overhead(study, store, folder, repeats=1 if quick else 3),
             "mpi": mpi_speedup(study, store, folder)}
    default = next(r for r in rows if r["family"] == "default")
    extra["default_vs_reference"] = {
        "load_error_percent": default["load_error_percent"],
        "displacement_error_percent": default["displacement_error_percent"],
        "speedup": ref["wall_s"] / default["wall_s"] if default["wall_s"] else None}
    scaling = []
    for scale in scales:
        sel = [r for r in rows if r["family"] == "resolution"
               and r["setting"].startswith(f"radius x{scale:g} ") and r["steps"]]
        if sel:
            p = statistics.mean(r["particles"] for r in sel)
            st = statistics.mean(r["steps"] for r in sel)
            w = statistics.mean(r["wall_s"] for r in sel)
            scaling.append({"radius_scale": scale, "particles": round(p),
                            "bonds": round(statistics.mean(r["bonds"] for r in sel)),
                            "steps": round(st), "wall_s": round(w, 2),
                            "us_per_particle_step": w / (p * st) * 1e6})
    extra["scaling"] = scaling
    _write(folder, rows, extra)
    return folder


def _write(folder: Path, rows: list[dict], extra: dict) -> None:
    cols = list(rows[0])
    with open(folder / "bench.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    (folder / "bench.json").write_text(json.dumps({"rows": rows, **extra}, indent=2,
                                                  default=str))

    def f(v, nd=2):
        return "-" if v is None else f"{v:.{nd}f}" if isinstance(v, float) else str(v)
    lines = ["| family | setting | status | particles | steps | wall (s) | peak (kN) | "
             "disp. (mm) | load err % | disp. err % | imbalance % |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['family']} | {r['setting']} | {r['status']} | {r['particles']} | "
                     f"{r['steps']} | {f(r['wall_s'])} | {f(r['peak_load_kN'], 3)} | "
                     f"{f(r['peak_displacement_mm'], 4)} | {f(r['load_error_percent'])} | "
                     f"{f(r['displacement_error_percent'])} | {f(r['imbalance_percent'])} |")
    d = extra["default_vs_reference"]
    lines += ["", f"Default against reference: load {f(d['load_error_percent'])} %, "
                  f"displacement {f(d['displacement_error_percent'])} %, "
                  f"{f(d['speedup'], 1)} times faster.", "",
              "| radius scale | mean peak (kN) | seed scatter % | error vs finest % |",
              "|---:|---:|---:|---:|"]
    for k, v in extra["resolution"].items():
        lines.append(f"| {k} | {v['mean_peak_kN']:.3f} | {v['scatter_percent']:.1f} | "
                     f"{v['error_vs_finest_percent']:.1f} |")
    lines += ["", "| radius scale | particles | bonds | steps | wall (s) | us per particle-step |",
              "|---:|---:|---:|---:|---:|---:|"]
    for s in extra["scaling"]:
        lines.append(f"| {s['radius_scale']:g} | {s['particles']} | {s['bonds']} | {s['steps']}"
                     f" | {s['wall_s']} | {s['us_per_particle_step']:.3f} |")
    o, m = extra["overhead"], extra["mpi"]
    lines += ["", f"Overhead: pycal's served worker {o['pycal_s']:.2f} s (one-shot "
                  f"{o['one_shot_s']:.2f} s) against bare lmp {o['lmp_s']:.2f} s (median of "
                  f"{o['repeats']}): ratio {o['ratio']:.3f}.",
              "", f"MPI: serial {m.get('serial_s', 0):.2f} s, mpirun -np 2 "
                  f"{m.get('np2_s', float('nan')):.2f} s, speed-up {m.get('speedup', 0):.2f}; "
                  f"peak differs by {m.get('peak_difference_percent', float('nan')):.3f} %.", ""]
    (folder / "bench.md").write_text("\n".join(lines))
    _plot(folder / "bench.png", rows)


def _plot(path: Path, rows: list[dict]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    markers = "osD^v<>p"
    families = [f for f in dict.fromkeys(r["family"] for r in rows) if f != "reference"]
    for n, fam in enumerate(families):
        sel = [r for r in rows if r["family"] == fam and r["wall_s"]
               and r["load_error_percent"] is not None]
        if sel:
            ax.loglog([r["wall_s"] for r in sel],
                      [max(r["load_error_percent"], 1e-3) for r in sel],
                      markers[n % len(markers)], label=fam, ms=7, alpha=0.8)
    ax.axhline(1.0, color="k", ls=":", lw=1)
    ax.set_xlabel("wall time per run (s)")
    ax.set_ylabel("peak-load error against the reference (%)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
