"""A calibration's lab: it runs a state point's tests on their packings, reads the crosshead with
the machine compliance, and keeps every step it measured; its judge (judge.py) holds the
targets and judges a step against them.

The measurement plans: which packings each stage runs (`Lab.plan`): the jump its first, the
estimate calibration.verify_packings (in batches of BATCH_PACKINGS up to max_packings with
calibration.precision_percent, `Lab.stops`), the held-out check fresh seeds after every seed the
verification may reach.
"""

from __future__ import annotations

import math
import os

from . import joint
from .compliance import fitted_compliance, readable
from .ensemble import member, seeds
from .judge import Judge, Step, errors_percent, half_width_percent
from .prefetch import Prefetch
from .store import Store
from .study import Study

BATCH_PACKINGS = 4        # sequential verification and hold-out add packings four at a time


class CalibrationStopped(RuntimeError):
    """A valid study whose calibration cannot reach its target (exit 1, not 2): where it
    stopped and why. The runs so far stay in the store; `Calibration.lab.history` holds them."""


class Lab:
    def __init__(self, study: Study, store: Store, workers=None, scheduler=None):
        self.study, self.store = study, store
        self.workers, self.scheduler = workers, scheduler
        self.judge = Judge(study)   # the targets, and the one verdict rule on them
        self.history: list[Step] = []
        # the packing the jump runs on (its seed offset): the first whose run at X0 reads every
        # quantity the jump aims (Calibration._jump_phase)
        self.jump_packing = 0
        self.runs = 0            # LAMMPS runs this calibration started
        self.used: set = set()   # every run it read (started now or found in the store)
        # packings built ahead on a core the runs leave idle (prefetch.py): on this machine's
        # pool of two or more workers only (a Dask worker builds its own; one worker is one core)
        local_cores = workers or os.cpu_count() or 1
        self.prefetch = Prefetch() if scheduler is None and local_cores > 1 else None

    def run(self, kind: str, x: dict, plan=None, jump_only: bool = False,
            record: bool = True, compliance: float | None = None,
            lab_mean: bool = False) -> Step:
        """One state point on every test (`plan(test)`: its seed offset and packings; default
        its ensemble; `jump_only`: the tests the jump aims, judged by its two quantities).
        With calibration.compliance: fit the crosshead's reading takes `compliance` (mm/kN),
        or, when None, the compliance fitted to this very result. `lab_mean`: the means of the
        valid tests alone (ensemble.aggregate), as at the estimate."""
        judge = self.judge
        only = judge.jump_tests if jump_only else None
        fitted_c = None
        study = self.study if compliance is None else self.with_compliance(compliance)
        result = joint.run_points(study, [x], self.store, only=only, plan=plan,
                                  workers=self.workers, scheduler=self.scheduler,
                                  progress=False, lab_mean=lab_mean)[0]
        self.count_runs([result])
        if (judge.fit_compliance and compliance is None and not jump_only
                and result["status"] == "ok"
                and result["tests"][judge.jump_test].get("peak_load_kN") is not None):
            fitted_c = fitted_compliance(result["tests"][judge.jump_test], *(
                f[judge.load_keys[1]] for f in (judge.target, judge.target_se, judge.target_dof)))
            # the same stored runs, read with C F added
            result = joint.run_points(self.with_compliance(readable(fitted_c["mm_per_kN"])),
                                      [x], self.store, plan=plan, workers=self.workers,
                                      scheduler=self.scheduler, progress=False,
                                      lab_mean=lab_mean)[0]
        elif compliance is not None:
            fitted_c = {"mm_per_kN": compliance, "se_mm_per_kN": None, "dof": math.inf}
        aims = ({k: judge.target[k] for k in judge.jump_keys} if jump_only else judge.target)
        step = Step(kind, dict(x), result, errors_percent(result, aims), judge.load_keys,
                    () if jump_only else judge.fitted, fitted_c)
        if record:
            self.history.append(step)
        return step

    def with_compliance(self, compliance_mm_per_kN: float) -> Study:
        return joint.with_compliance(self.study, self.judge.jump_test, compliance_mm_per_kN)


    def plan(self, stage: str, batch: int = 0):
        """Each test's (seed offset, packings) at a stage: `first` (the jump: its packing,
        `jump_packing`), `verify` (the estimate: calibration.verify_packings, default the ensemble's
        N, plus `batch` batches), `holdout` (calibration.holdout, default N, plus `batch`
        batches, on seeds after every seed the verification may reach)."""
        cal = self.study.calibration

        def plan(test: Study) -> tuple[int, int]:
            n = test.specimen.ensemble
            verify = cal.verify_packings or n
            if stage == "first":
                return self.jump_packing, 1
            if stage == "verify":
                return 0, min(verify + batch * BATCH_PACKINGS, max(verify, cal.max_packings))
            reach = max(verify, cal.max_packings) if cal.precision_percent else verify
            held = cal.holdout or n
            return max(n, reach), min(held + batch * BATCH_PACKINGS,
                                      max(held, cal.max_packings))
        return plan

    def stops(self, step: Step, stage: str) -> bool:
        """Whether a sequential stage (calibration.precision_percent) has measured enough after
        `step`'s batch: a run failed, max_packings are in, or the 95 % half-width of its mean
        load is within precision_percent. The verification also stops when the estimate
        `clearly_misses` the target (more packings would only measure the miss better; the
        demo's first estimate ran on to 48 packings and read +9 %, where its first 16 showed
        the miss), and at the coarser calibration.verify_precision_percent when every mean is
        already within precision_percent of its target: the verification only decides whether
        the estimate matches, the held-out check measures it to precision_percent. A mean
        further off goes on to precision_percent before it is judged: stopped at 7 % whatever
        its distance, a draw of decks/c35 (seed 301) took a mean 8.7 % off as a match, and the
        held-out check read that estimate 13 % off."""
        cal = self.study.calibration
        if (step.result.get("status") != "ok"
                or len(step.result.get("seeds") or []) >= cal.max_packings):
            return True
        half = half_width_percent(step.result, self.judge.load_keys[0])
        if half <= cal.precision_percent:
            return True
        if stage != "verify":
            return False
        if self.judge.clearly_misses(step):
            return True
        early = cal.verify_precision_percent
        return bool(early) and half <= early and all(
            e <= cal.precision_percent for e in step.errors.values())

    def measure(self, kind: str, x: dict, stage: str = "verify",
                compliance: float | None = None) -> Step:
        """The estimate (or the held-out check) on its packings; with
        calibration.precision_percent, in batches of BATCH_PACKINGS until the stage `stops`.
        The held-out check always goes on to its precision: it is the figure a user trusts.
        `compliance`: a fitted compliance to read it with (the held-out check takes the
        verified one's; None: fitted to this step when calibration.compliance is fit)."""
        cal, batch = self.study.calibration, 0
        while True:
            # what may come next: this stage's next batch, and after the verification the
            # held-out check's first
            self.build_ahead(*([(stage, batch + 1)] if cal.precision_percent else []),
                             *([("holdout", 0)] if stage == "verify" else []))
            step = self.run(kind, x, plan=self.plan(stage, batch), record=False,
                            compliance=compliance, lab_mean=True)
            if not cal.precision_percent or self.stops(step, stage):
                break
            batch += 1
        self.history.append(step)
        return step

    def specimens(self, plan=None) -> list:
        """The packings a plan runs, every test's in turn (None: each test's ensemble)."""
        out = []
        for _, test in self.study.named_tests():
            offset, count = plan(test) if plan else (0, None)
            out += [member(test, s).specimen for s in seeds(test, offset, count)]
        return out

    def build_ahead(self, *stages) -> None:
        """Queue the packings of `stages` ((stage, batch) pairs for `plan`, or "sweep": each
        test's ensemble), in the order given, for the builder (none without one)."""
        if self.prefetch is None:
            return
        for stage in stages:
            plan = None if stage == "sweep" else self.plan(*stage)
            self.prefetch.hint(self.specimens(plan), self.store.root)

    def close(self, drain: bool = False) -> None:
        """Stop building ahead (a calibration's end, or its stop); `drain`: once all that was
        queued is built."""
        if self.prefetch is not None:
            self.prefetch.close(drain)


    def count_runs(self, results: list[dict]) -> None:
        """Ensemble results' runs: those started now, and every member run read."""
        self.runs += sum(r["runs"] for r in results)
        self.used.update(m["run_dir"] for r in results for m in r["members"] if m.get("run_dir"))


