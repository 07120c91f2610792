"""Several tests of one material (`tests:` in a study), run at one state point together.

A calibration sees a state point's result as one flat mapping of quantities. For a single-test
study these are the test's own keys (peak_load_kN, ...), as they always were. For a study with
`tests:` every quantity of every test is stacked under `TEST.QUANTITY` (its standard error under
`scene.se_key`), the first Brazilian test's own keys are kept unprefixed beside them (the report's
curves and crack map are of that test), and `tests` holds each test's ensemble result. The
status is the worst test's, the valid and quasi-static fractions the lowest test's.
"""

from __future__ import annotations

from dataclasses import replace

from .ensemble import SEVERITY, run_ensembles
from .run import check_runnable
from .scene import scene_of, se_key
from .study import Study

JUMP_KEYS = ("peak_load_kN", "peak_displacement_mm")   # what the physics jump aims at


def prefix(name: str | None) -> str:
    return "" if name is None else f"{name}."


def targets(study: Study) -> tuple[dict, dict, dict]:
    """Every test's target values, their standard errors and those errors' degrees of
    freedom, under the stacked names."""
    values, errors, dofs = {}, {}, {}
    for name, test in study.named_tests():
        if test.target is None:
            continue
        values.update({prefix(name) + k: v for k, v in test.target.values().items()})
        errors.update({prefix(name) + k: v for k, v in test.target.errors().items()})
        dofs.update({prefix(name) + k: v for k, v in test.target.degrees_of_freedom().items()})
    return values, errors, dofs


def primary(study: Study) -> tuple[str | None, Study] | None:
    """The test the physics jump and the report's curves are of: the first Brazilian test
    with a target (None when the study has none)."""
    for name, test in study.named_tests():
        if scene_of(test).splitting and test.target is not None:
            return name, test
    return None


def with_compliance(study: Study, name: str, compliance_mm_per_kN: float) -> Study:
    """The study with test `name`'s machine compliance set (it is read off, not run, so the
    same stored runs are read again with C F added to the crosshead's displacement)."""
    def set_c(test: Study) -> Study:
        return replace(test, loading=replace(
            test.loading, machine_compliance_mm_per_kN=compliance_mm_per_kN))
    return replace(study, tests=tuple((n, set_c(t) if n == name else t) for n, t in study.tests))


def modulus_test(study: Study) -> str | None:
    """The first test with a gauge-modulus target (what pins E_c when the crosshead's
    displacement is taken up by a calibrated compliance)."""
    return next((n for n, t in study.named_tests() if t.target is not None
                 and "youngs_modulus_GPa" in t.target.values()), None)


def check_tests(study: Study) -> None:
    for _, test in study.named_tests():
        check_runnable(test)


def run_points(study: Study, points: list[dict], store, *, only: list | None = None,
               plan=None, **kwargs) -> list[dict]:
    """Every point on every test (or the tests named in `only`), all runs in one pool; one
    stacked result per point. `plan(test)` gives each test's (seed offset, packings); by
    default (0, None): its own ensemble's seeds."""
    tests = [(n, t) for n, t in study.named_tests() if only is None or n in only]
    studies, offsets, counts = [], [], []
    for x in points:
        for _, test in tests:
            studies.append(test.with_microparameters(**x))
            offset, count = plan(test) if plan else (0, None)
            offsets.append(offset)
            counts.append(count)
    results = run_ensembles(studies, store, offset=offsets, count=counts, **kwargs)
    if not study.tests:
        return results
    out = []
    for k in range(len(points)):
        mine = results[k * len(tests):(k + 1) * len(tests)]
        out.append(stack([(n, t, r) for (n, t), r in zip(tests, mine, strict=True)]))
    return out


def stack(named: list[tuple[str, Study, dict]]) -> dict:
    """One state point's stacked result from its tests' ensemble results."""
    first = next((r for _, t, r in named if scene_of(t).splitting), named[0][2])
    out = dict(first)
    out["counts"] = {}
    for name, test, r in named:
        for q in scene_of(test).quantities:
            out[prefix(name) + q] = r.get(q)
            out[se_key(prefix(name) + q)] = r.get(se_key(q))
            out["counts"][prefix(name) + q] = (r.get("counts") or {}).get(q)
    statuses = [r["status"] for _, _, r in named]
    out["status"] = min(statuses, key=SEVERITY.index)
    out["reason"] = "; ".join(f"{n}: {r['reason']}" for n, _, r in named if r.get("reason"))
    out["valid"] = all(r.get("valid") is True for _, _, r in named)
    fractions = [r.get("valid_fraction") for _, _, r in named]
    out["valid_fraction"] = None if None in fractions else min(fractions)
    out["invalid_reason"] = "; ".join(f"{n}: {r['invalid_reason']}" for n, _, r in named
                                      if r.get("invalid_reason"))
    steady = [r.get("quasi_static_fraction") for _, _, r in named]
    out["quasi_static_fraction"] = None if None in steady else min(steady)
    out["quasi_static"] = all(r.get("quasi_static") is not False for _, _, r in named)
    out["members"] = [{**m, "test": n} for n, _, r in named for m in r.get("members", [])]
    out["runs"] = sum(r.get("runs", 0) for _, _, r in named)
    out["cached"] = all(r.get("cached") for _, _, r in named)
    out["tests"] = {n: r for n, _, r in named}
    return out
