"""What a calibration will run and how long it should take (`pycal check`), before it runs.

A calibration's run count is not fixed: the jump stops when it lands, and with
calibration.precision_percent the verification and the held-out check add packings in batches
until their means are precise. So each stage is planned as a range, fewest to most:

- the jump: the run at X0, up to jump.MAX_RUNS on the first packing of each test it aims;
- the sweep: the design's state points on every test's ensemble;
- the verification and the held-out check: their packings on every test (up to
  calibration.max_packings with a precision);
- the iterations (the most only): each a verification, and after a secant step that did not
  help a finer sweep;
- the predictions: their ensemble at the estimate (up to max_packings with a precision), and
  their slopes' runs (SLOPE_PACKINGS packings each side of every free parameter).

The time is the runs times one run's wall on this machine, shared over the workers: one run of
each test at X0 on its first packing, timed here (`time_first_runs`). Those runs are the
calibration's own first runs (stored: `calibrate` reads them back). A run near the target
takes a different number of steps from one at X0, so the time is a guide, not a promise.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import joint
from .compliance import check_fit
from .jump import MAX_RUNS
from .lab import BATCH_PACKINGS
from .predict import SLOPE_PACKINGS, prediction_precision
from .study import Study
from .sweep import DESIGN_OFFSETS, design


@dataclass(frozen=True)
class Stage:
    name: str
    fewest: dict          # test name -> runs, when every stop comes first
    most: dict            # test name -> runs, when none does
    what: str             # one line of what it runs

    @property
    def runs(self) -> tuple[int, int]:
        return sum(self.fewest.values()), sum(self.most.values())


def _verify_range(study: Study, test: Study, held: bool) -> tuple[int, int]:
    cal, n = study.calibration, test.specimen.ensemble
    first = (cal.holdout if held else cal.verify_packings) or n
    return first, max(first, cal.max_packings) if cal.precision_percent else first


def stages(study: Study) -> list[Stage]:
    """The stages of `study`'s calibration (the module docstring), each a range of runs."""
    cal, free = study.calibration, study.free()
    lab_tests = dict(study.named_tests())
    names = list(lab_tests)
    points = len(design(study.initial.as_dict(), {p: 1.0 for p in free}, free,
                        DESIGN_OFFSETS[cal.design]))
    sweep = {t: points * lab_tests[t].specimen.ensemble for t in names}
    # the jump aims the splitting test (and, with a fitted compliance, a modulus test)
    main = joint.primary(study)
    aimed = [main[0]] if main else []
    if main and cal.compliance == "fit":
        aimed.append(check_fit(study, main))
    jump_few = {t: 1 for t in aimed}
    jump_most = {t: MAX_RUNS for t in aimed}
    verify = {t: _verify_range(study, lab_tests[t], held=False) for t in names}
    held = {t: _verify_range(study, lab_tests[t], held=True) for t in names}
    aimed_text = ", ".join(t or study.name for t in aimed) or "no test"
    out = [Stage("jump", jump_few, jump_most,
                 f"1-{MAX_RUNS} runs on the first packing of {aimed_text}"),
           Stage("sweep", sweep, sweep, f"{points} state points ({cal.design} design) x each "
                                        "test's ensemble"),
           Stage("verification", {t: v[0] for t, v in verify.items()},
                 {t: v[1] for t, v in verify.items()},
                 "the estimate" + (f", in batches of {BATCH_PACKINGS} up to "
                                   f"{cal.max_packings} packings" if cal.precision_percent
                                   else "")),
           Stage("iterations", {t: 0 for t in names},
                 {t: cal.iterations * (verify[t][1] + sweep[t]) for t in names},
                 f"up to {cal.iterations}: a verification each, and a finer sweep after a "
                 "step that did not help")]
    out.append(Stage("held out", {t: v[0] for t, v in held.items()},
                     {t: v[1] for t, v in held.items()},
                     "the estimate on fresh packings, once every decision is taken"))
    if study.predictions:
        few, most = {}, {}
        for name, test, _ in study.predictions:
            n = test.specimen.ensemble
            slopes = 2 * len(free) * min(SLOPE_PACKINGS, n)
            few[name] = n + slopes
            most[name] = (max(n, cal.max_packings) if prediction_precision(test) else n) + slopes
        out.append(Stage("predictions", few, most, "each at the estimate, and its slopes"))
    return out


def time_first_runs(study: Study, store) -> dict:
    """Each test's (and prediction's) one run at X0 on its first packing: name -> the run's
    LAMMPS wall, s (its own, when it is read from the store).
    A fitted test's run is the calibration's own first run; a prediction's is not (it runs
    at the estimate, on seeds from 1001), and costs one run more."""
    x0 = study.initial.as_dict()
    tests = [*study.named_tests(), *((n, t) for n, t, _ in study.predictions)]
    out = {}
    for name, test in tests:
        # an ensemble of one is that run's own result: its wall_s is the run's
        result = joint.run_points(test, [x0], store, plan=lambda _: (0, 1), workers=1,
                                  progress=False)[0]
        out[name] = float(result.get("wall_s") or 0.0)
    return out


def expected_seconds(plan: list[Stage], first: dict, workers: int) -> tuple[float, float]:
    """The fewest and most seconds of `plan`, each run taking its test's wall from `first`
    (`time_first_runs`), shared over `workers`."""
    few = sum(first[t] * k for s in plan for t, k in s.fewest.items())
    most = sum(first[t] * k for s in plan for t, k in s.most.items())
    return few / workers, most / workers
