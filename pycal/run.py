"""One test of any scene: render the deck, run it in a worker process, read off the result.

LAMMPS runs through its Python module in a separate worker process (pycal/worker.py), kept
from run to run but with a new LAMMPS instance for each deck, so a LAMMPS error, a crash or a
kill cannot take the driver down. The run folder holds the deck, its data file, the log, the
curve (curve.csv), the broken bonds with their mode (cracks.csv) and result.json.

The scene (`scene.py`: the Brazilian test or uniaxial compression) renders the deck and reads
the finished curve. The peak is the maximum load before the load fell by the study's drop
fraction (30 % by default: the macroscopic failure); the scene says what else a lab reads off
it and whether the test was valid.

Status: `ok` (a maximum, then the load fell by the drop fraction, or the scene's own failure:
a compression specimen that split open), `no_peak` (reached the
displacement limit first), `collapsed` (the specimen came apart before the jaws loaded it:
strengths far too low), `unstable` (lost atoms, NaN, runaway kinetic energy), `failed`
(a LAMMPS error or a dead worker), `timeout` (past the study's wall-clock limit). Killed and
timed-out runs are not stored as finished, so a re-run computes them again.
"""

from __future__ import annotations

import atexit
import json
import os
import re
import select
import subprocess
import sys
import threading
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from . import __version__
from .curve import read_curve, work_J
from .lammps_env import lammps_info
from .render import template_hash
from .scene import scene_of
from .specimen import Packing, bond_types, estimated_particles, load_packing, specimen_hash
from .store import Store, state_hash
from .study import Study, StudyError
from .validity import EARLY_SAMPLES
from .worker import STDERR_NAME

RUNAWAY_KINETIC_RATIO = 1.0     # kinetic energy above the work done: energy from nowhere
# measured limit (docs/measurements.md "Numerics"): above it runs blow up
STABLE_TIMESTEP_FACTOR = 0.7
# bump when the reading of a run (status, peak, validity in this module and validity.py)
# changes: it is part of the run key, so stored results are never read with stale rules
POSTPROCESS_VERSION = 12
GRACE_S = 30.0                  # beyond LAMMPS's own timer, before the worker is killed
# LAMMPS errors that mean the dynamics blew up (its own words: "simulation unstable")
UNSTABLE_PATTERNS = ("Lost atoms", "Out of range atoms", "Bond atoms missing",
                     "Bond atom missing", "Non-numeric", "unstable", "Too many neighbor")


def run_state(study: Study) -> dict:
    """Everything that determines a run's result: the run folder is named by its hash."""
    numerics = asdict(study.numerics)
    for key in ("wall_limit_s", "max_particles"):    # limits, not physics
        numerics.pop(key)
    loading = asdict(study.loading)
    loading.pop("machine_compliance_mm_per_kN")     # applied when a run is read, not run
    for name in ("grip_length_mm", "load_points"):   # unset: keys stay as they were
        if loading[name] is None:
            loading.pop(name)
    return {"scene": study.scene, "scene_constants": scene_of(study).constants,
            "specimen": specimen_hash(study.specimen),
            "density_kg_m3": study.specimen.density_kg_m3,
            "microparameters": study.initial.as_dict(), "loading": loading,
            "numerics": numerics,
            "templates": template_hash(names=scene_of(study).templates),
            "lammps": lammps_info(), "pycal": __version__, "postprocess": POSTPROCESS_VERSION}


def run_key(study: Study) -> str:
    return state_hash(run_state(study))


def check_runnable(study: Study) -> None:
    """Refuse, before anything runs, what cannot end well."""
    n = estimated_particles(study.specimen)
    if n > study.numerics.max_particles:
        raise StudyError(study.path, "specimen.radius_min_mm",
                         f"about {n} particles exceed numerics.max_particles "
                         f"{study.numerics.max_particles}: use larger radii or raise the limit")
    if study.numerics.timestep_factor > STABLE_TIMESTEP_FACTOR:
        raise StudyError(study.path, "numerics.timestep_factor",
                         f"{study.numerics.timestep_factor} is above the stability limit "
                         f"{STABLE_TIMESTEP_FACTOR} of this model (runs blow up)")


class Worker:
    """A served LAMMPS worker (`python -m pycal.worker` with no folder): runs one deck at a time
    and is kept for the next (pycal/worker.py says what that saves)."""

    def __init__(self):
        self.owner = os.getpid()          # a forked child must not write to its parent's
        self.runs = 0
        self.proc = subprocess.Popen([sys.executable, "-m", "pycal.worker"], text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL)

    def send(self, folder: Path, deck: str) -> None:
        self.proc.stdin.write(json.dumps({"folder": str(folder), "deck": deck}) + "\n")
        self.proc.stdin.flush()

    def outcome(self, timeout_s: float) -> str | None:
        """The served deck's outcome line; None if the worker died (TimeoutError past
        `timeout_s`)."""
        poll = select.poll()              # not select.select: it fails on a file number
        poll.register(self.proc.stdout, select.POLLIN)   # over 1023 in a busy driver
        if not poll.poll(timeout_s * 1000):
            raise TimeoutError
        return self.proc.stdout.readline().strip() or None

    def alive(self) -> bool:
        return self.owner == os.getpid() and self.proc.poll() is None

    def stop(self) -> None:
        if self.owner == os.getpid():
            self.proc.stdin.close()           # it exits at the end of its input
            self.proc.wait()


_IDLE: list[Worker] = []                # served workers waiting for a deck
_IDLE_LOCK = threading.Lock()
MAX_IDLE = 8                            # a pool's threads each keep one; more are stopped
# a served worker's memory grows by about 1.5 MB a small-disc run (51 MB after 1, 96 MB after
# 30, LAMMPS's or ctypes's), so it is replaced after this many; a start costs 0.2 s
RUNS_PER_WORKER = 40


def _take_worker() -> Worker:
    with _IDLE_LOCK:
        while _IDLE:
            worker = _IDLE.pop()
            if worker.alive():
                return worker
    return Worker()


def _give_back(worker: Worker) -> None:
    with _IDLE_LOCK:
        if len(_IDLE) < MAX_IDLE:
            _IDLE.append(worker)
            return
    worker.stop()


@atexit.register
def _stop_idle() -> None:
    with _IDLE_LOCK:
        idle = list(_IDLE)
        _IDLE.clear()
    for worker in idle:
        worker.stop()


def execute(folder: Path, wall_limit_s: float, deck: str) -> tuple[str, str]:
    """Run `deck` in `folder` on a served worker: (outcome, message), outcome one of done,
    error (LAMMPS raised), failed, killed, timeout."""
    folder = Path(folder)
    (folder / "worker.json").unlink(missing_ok=True)
    worker = _take_worker()
    try:
        worker.send(folder, deck)
    except BrokenPipeError:               # it died while idle: one new worker, once
        worker = Worker()
        worker.send(folder, deck)
    try:
        line = worker.outcome(wall_limit_s + GRACE_S)
    except TimeoutError:
        worker.proc.kill()
        worker.proc.wait()
        return "timeout", f"worker passed the wall-clock limit of {wall_limit_s} s"
    worker.runs += 1
    if line == "done" and worker.runs < RUNS_PER_WORKER:
        _give_back(worker)
    elif line == "done":
        worker.stop()
    else:
        worker.proc.wait()               # it ends after any other outcome, or has died
    try:
        report = json.loads((folder / "worker.json").read_text())
        return report["outcome"], report["message"]
    except (FileNotFoundError, json.JSONDecodeError, KeyError):
        code = worker.proc.returncode
        how = f"killed by signal {-code}" if code < 0 else f"exit {code}"
        tail = _tail(folder / STDERR_NAME, 3).split("\n") if line is None else []
        return "killed", f"LAMMPS worker died ({how}) {' '.join(tail)}".strip()


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except FileNotFoundError:
        return ""


TIMING_SECTIONS = ("Pair", "Bond", "Neigh", "Comm", "Output", "Modify", "Other")


def _log_facts(folder: Path) -> dict:
    """Timestep, loading, steps and the timing breakdown from log.lammps (one pass; steps and
    times summed over the deck's two runs, the last occurrence of anything else wins)."""
    path = folder / "log.lammps"
    facts = {"steps": 0, "timeout": False}
    if not path.exists():
        return facts
    with open(path, errors="replace") as fh:
        for line in fh:
            if line.startswith("timestep"):
                parts = line.split()
                if len(parts) == 2:
                    try:
                        facts["timestep_s"] = float(parts[1])
                    except ValueError:
                        pass
            elif line.startswith("pycal: platen_speed_m_s"):
                m = re.match(r"pycal: platen_speed_m_s (\S+) max_disp_mm (\S+)", line)
                if m:
                    facts["platen_speed_m_s"], facts["max_displacement_mm"] = map(
                        float, m.groups())
            elif line.startswith("pycal: slow_from_step"):
                m = re.match(r"pycal: slow_from_step (\S+) fast_speed_m_s (\S+)", line)
                if m:
                    facts["switch_step"] = int(float(m.group(1)))
                    facts["fast_speed_m_s"] = float(m.group(2))
            elif line.startswith("pycal: discs_left"):
                facts["discs_left"] = int(float(line.split()[2]))
            elif line.startswith("Loop time of"):
                m = re.match(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps", line)
                if m:       # one per run: the fast one, then the slow one
                    facts["loop_s"] = facts.get("loop_s", 0.0) + float(m.group(1))
                    facts["steps"] += int(m.group(2))
            elif "Wall time limit reached" in line:
                facts["timeout"] = True
            elif "|" in line:          # the timing table: section | min | avg | max | ...
                cells = [c.strip() for c in line.split("|")]
                if cells[0] in TIMING_SECTIONS and len(cells) > 2:
                    name = f"time_{cells[0].lower()}_s"
                    try:
                        facts[name] = facts.get(name, 0.0) + float(cells[2])
                    except ValueError:
                        pass
    return facts


def _read_dump_blocks(path: Path):
    """Yield (timestep, rows) from a LAMMPS dump (local or custom) file."""
    if not path.exists():
        return
    with open(path) as fh:
        lines = fh.read().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            j = i + 4
            while not lines[j].startswith("ITEM: ENTRIES") and not lines[j].startswith(
                    "ITEM: ATOMS"):
                j += 1
            # one split of the block's text: the same doubles as float() of each field (both
            # round correctly), in two thirds of the time
            rows = np.array(" ".join(lines[j + 1:j + 1 + n]).split(), dtype=np.float64)
            yield step, rows.reshape(n, -1) if n else np.empty((0, 0))
            i = j + 1 + n
        else:
            i += 1


def travel_mm(step: float, facts: dict) -> float:
    """The bearings' travel at `step`: fast_factor times the quasi-static speed up to the switch,
    the quasi-static speed after it (templates/run.lmp.j2)."""
    slow = facts["platen_speed_m_s"]
    fast, switch = facts.get("fast_speed_m_s", slow), facts.get("switch_step", float("inf"))
    return 1e3 * facts["timestep_s"] * (fast * min(step, switch) + slow * max(step - switch, 0))


def classify_breaks(folder: Path, study: Study, packing: Packing, facts: dict) -> np.ndarray:
    """Broken bonds as rows (x_mm, y_mm, displacement_mm, mode) with mode 0 tensile, 1 shear.

    LAMMPS breaks a bond when Fr/F_rc + |Fs|/F_sc + |Tb|/T_bc >= 1 (twist is inert in 2D). A
    bond counts as tensile when tension plus bending (the PFC parallel bond's normal-stress
    terms) make up the larger share of that sum, as shear otherwise; the shares are taken from
    the last bond-state snapshot before the break (every SNAPSHOTS_PER_OUTPUT samples)."""
    path = folder / "broken_bonds.txt"
    rows = []
    if path.exists():
        for line in path.read_text().splitlines():
            parts = line.split()
            if len(parts) == 5 and not line.startswith("ITEM"):
                try:
                    rows.append([float(v) for v in parts])
                except ValueError:
                    continue
    if not rows:
        return np.empty((0, 4))
    broken = np.array(rows)                       # id1 id2 step x_m y_m
    type_of, types = bond_types(packing, study.numerics.bond_types)
    bond_type = {(int(i) + 1, int(j) + 1): int(k)
                 for (i, j), k in zip(packing.bonds, type_of, strict=True)}
    snapshots = {step: rows for step, rows in _read_dump_blocks(folder / "bonds.dump")}
    spins = {step: rows for step, rows in _read_dump_blocks(folder / "atoms.dump")}
    steps = np.array(sorted(snapshots))
    m = study.initial
    out = []
    for id1, id2, step_broken, x_m, y_m in broken:
        a, b = sorted((int(id1), int(id2)))
        mode = 0
        k = bond_type.get((a, b))
        before = steps[steps < step_broken] if len(steps) else steps
        if k is not None and len(before):
            step = int(before[-1])
            snap, spin = snapshots[step], spins.get(step)
            hit = np.flatnonzero(((snap[:, 0] == a) & (snap[:, 1] == b)) |
                                 ((snap[:, 0] == b) & (snap[:, 1] == a)))
            if len(hit) and spin is not None and len(spin) >= max(a, b):
                row = snap[hit[0]]
                i_atom, j_atom = int(row[0]), int(row[1])
                xi, xj = spin[i_atom - 1, 1:3], spin[j_atom - 1, 1:3]
                n = (xi - xj) / max(np.linalg.norm(xi - xj), 1e-30)
                force = row[3:5]                              # total force on atom I
                tension = max(0.0, -float(force @ n))
                shear = float(np.linalg.norm(force - (force @ n) * n))
                theta = [2 * np.arctan2(spin[q - 1, 4], spin[q - 1, 3]) for q in (i_atom,
                                                                                    j_atom)]
                # the mapping of templates/interactions.lmp.j2 (F_rc = sigma A, F_sc = tau A,
                # T_bc = sigma I / Rb, k_b = E I / L): change both together
                bt = types[k - 1]
                sigma, tau, e = m.sigma_c * 1e6, m.tau_c * 1e6, m.E_c * 1e9
                tensile_share = (tension / (sigma * bt.area_m2)
                                 + e * bt.rb_m * abs(theta[0] - theta[1]) / (sigma * bt.length_m))
                shear_share = shear / (tau * bt.area_m2)
                mode = int(shear_share > tensile_share)
        out.append((x_m * 1e3, y_m * 1e3,
                    travel_mm(step_broken, facts), mode))
    return np.array(out)


def _status(outcome: str, message: str, curve: np.ndarray, study: Study, facts: dict):
    if outcome in ("timeout", "killed", "failed"):
        return outcome, message
    if outcome == "error":
        kind = "unstable" if any(p in message for p in UNSTABLE_PATTERNS) else "failed"
        return kind, message
    if facts.get("timeout"):
        return "timeout", f"LAMMPS stopped at the wall-clock limit {study.numerics.wall_limit_s} s"
    if len(curve) == 0:
        return "failed", "no curve was written"
    if not np.all(np.isfinite(curve)):
        return "unstable", "NaN or infinite values in the load curve"
    work = work_J(curve)
    late = work > 0.05 * max(work.max(), 1e-30)
    if np.any(curve[late, 4] > RUNAWAY_KINETIC_RATIO * work[late]):
        # a collapse moves discs no faster than the jaws knock them (at most twice their
        # speed); a blow-up far faster (small disc: this bound is 3e-4 J, the tau_c = 0.01
        # collapse reached 7e-7 J, timestep-factor-1.4 blow-ups 0.06-0.6 J)
        speed = facts.get("fast_speed_m_s", facts.get("platen_speed_m_s", 0.0))
        knocked_J = 0.5 * facts.get("mass_kg", 0.0) * (2 * speed) ** 2
        if int(np.argmax(curve[:, 1])) < EARLY_SAMPLES and curve[:, 4].max() <= knocked_J:
            # energy with no work: the jaws knocked discs loose at the first touch, and those
            # fly on (measured at tau_c = 0.01 MPa: the load is 0 from the second sample)
            m = study.initial
            return "collapsed", (
                f"the specimen came apart before the jaws loaded it (maximum "
                f"{curve[:, 1].max():.3g} kN in the first samples; loose discs then carried "
                f"more kinetic energy than the jaws' work): bonds of sigma_c {m.sigma_c:g} and "
                f"tau_c {m.tau_c:g} MPa cannot hold this packing together: raise them")
        return "unstable", ("kinetic energy exceeded the work done by the jaws after they had "
                            "loaded the disc: a numerical blow-up; lower "
                            "numerics.timestep_factor")
    peak = int(np.argmax(curve[:, 1]))
    if curve[-1, 1] < (1 - study.loading.drop_fraction) * curve[peak, 1] and peak > 0:
        return "ok", ""
    failed_early = scene_of(study).failed_early
    if failed_early is not None and failed_early(curve, study):
        return "ok", ""         # e.g. a compression specimen split open: the deck ends there
    return "no_peak", (f"no drop of {study.loading.drop_fraction:.0%} below the peak before "
                       f"{facts.get('max_displacement_mm', 0):.4g} mm")


def _write_csv(path: Path, header: str, rows: np.ndarray, fmt: str = "%.8g") -> None:
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt=fmt)


def run_study(study: Study, store: Store | None = None, *, packing: Packing | None = None) -> dict:
    """Run the study's test at its initial microparameters (or reuse the stored run)."""
    store = store or Store()
    check_runnable(study)
    key = run_key(study)
    stored = store.load(key)
    if stored is not None:
        return scene_of(study).as_read({**stored, "run_dir": str(store.path(key)),
                                        "cached": True}, study)
    packing = packing or load_packing(study.specimen, store.root)
    scratch = store.scratch(key)
    scene = scene_of(study)
    ctx = scene.render(study, packing, scratch)
    start = time.perf_counter()
    outcome, message = execute(scratch, study.numerics.wall_limit_s, scene.deck_name)
    wall_s = time.perf_counter() - start
    curve = read_curve(scratch, len(scene.curve_columns))
    facts = _log_facts(scratch)
    facts["mass_kg"] = float(study.specimen.density_kg_m3 * packing.thickness_m * np.pi
                             * np.sum(packing.r_m**2))
    status, reason = _status(outcome, message, curve, study, facts)
    if status in ("failed", "unstable") and outcome != "done":
        reason = f"{reason}\n--- last lines of log.lammps ---\n{_tail(scratch / 'log.lammps')}"
    dt_s, speed = facts.get("timestep_s"), facts.get("platen_speed_m_s")
    cracks = (classify_breaks(scratch, study, packing, facts) if dt_s and speed
              else np.empty((0, 4)))
    for name in ("bonds.dump", "atoms.dump"):        # snapshots served their purpose
        (scratch / name).unlink(missing_ok=True)
    _write_csv(scratch / "curve.csv", ",".join(scene.curve_columns), curve)
    _write_csv(scratch / "cracks.csv", "x_mm,y_mm,displacement_mm,mode", cracks)
    result = {
        "status": status, "reason": reason, "scene": scene.name,
        **scene.read_result(curve, cracks, study, packing, status),
        "platen_speed_m_s": speed, "fast_speed_m_s": facts.get("fast_speed_m_s"),
        "slow_from_mm": (travel_mm(facts["switch_step"], facts)
                         if dt_s and speed and "switch_step" in facts else None),
        "max_displacement_mm": facts.get("max_displacement_mm"), "wall_s": round(wall_s, 3),
        "steps": facts.get("steps", 0), "particles": packing.particles,
        "bonds": int(len(packing.bonds)), "bond_types": len(ctx["bond_coeffs"]),
        "broken_tensile": int((cracks[:, 3] == 0).sum()) if len(cracks) else 0,
        "broken_shear": int((cracks[:, 3] == 1).sum()) if len(cracks) else 0,
        "microparameters": study.initial.as_dict(), "timestep_s": dt_s,
        "porosity": round(packing.porosity, 4), "coordination": round(packing.coordination, 3),
        "removed_floaters": packing.removed_floaters, "key": key,
        "lost_discs": packing.particles - facts.get("discs_left", packing.particles),
        "timing": {k: v for k, v in facts.items() if k.startswith("time_") or k == "loop_s"},
    }
    if status in ("timeout", "killed"):     # transient: record nothing as finished
        store.discard(scratch)
        # stopped before its end: the partial curve's maximum is no peak, so it reads nothing
        unread = {q: None for q in scene.quantities if q != "coordination"}
        return scene.as_read({**result, **unread, "status": "failed" if status == "killed"
                              else status, "run_dir": None, "cached": False}, study)
    final = store.commit(scratch, key, result)
    return scene.as_read({**result, "run_dir": str(final), "cached": False}, study)
