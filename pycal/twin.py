"""Twin experiments: a calibration against targets the model itself made at secret parameters.

The truth is run on packings the calibration never sees (seeds from TRUTH_SEED), and each
test's target is the list of those packings' values: its mean, with the lab-like scatter
sd / sqrt(n) of their spread. A calibration that recovers the truth within its intervals, and
says which parameters it cannot pin, has earned trust before it meets a lab's numbers.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import yaml

from .ensemble import run_ensemble
from .store import Store
from .study import load_study

TRUTH_SEED = 101        # the truth's packings: seeds 101 .., far from any calibration's


def truth_values(deck: Path, truth: dict, quantities: tuple, store: Store, packings: int = 8,
                 workers: int | None = None, loading: dict | None = None) -> dict:
    """Each quantity's values on `packings` packings of `deck`'s specimen at the truth (its
    loading with `loading`'s keys changed)."""
    study = load_study(deck).with_microparameters(**truth)
    study = replace(study, specimen=replace(study.specimen, seed=TRUTH_SEED, ensemble=packings),
                    loading=replace(study.loading, **(loading or {})))
    result = run_ensemble(study, store, workers=workers, progress=False)
    if result["status"] != "ok":
        raise RuntimeError(f"the truth run of {deck} ended {result['status']}: "
                           f"{result['reason']}")
    return {q: [m[q] for m in result["members"]] for q in quantities}


def write_twin(folder: Path, name: str, tests: dict, truth: dict, shared: dict, store: Store,
               packings: int = 8, workers: int | None = None) -> Path:
    """A study whose targets are the truth's values. `tests`: test name -> (deck, target
    quantities, ensemble size[, loading keys changed from the deck's]); one test makes a
    single-test study, several a `tests:` one. `shared`: the study's initial, steps, fixed,
    constraints and calibration sections."""
    sections = {}
    for test, (deck, quantities, ensemble, *changed) in tests.items():
        raw = yaml.safe_load(Path(deck).read_text())
        loading = {**(raw.get("loading") or {}), **(changed[0] if changed else {})}
        sections[test] = {
            "scene": raw.get("scene", "brazilian"),
            "specimen": {**raw["specimen"], "ensemble": ensemble},
            "loading": loading,
            "target": truth_values(Path(deck), truth, quantities, store, packings, workers,
                                   changed[0] if changed else None)}
        numerics = raw.get("numerics") or {}
    study = {"name": name, "numerics": numerics, **shared}
    if len(sections) == 1:
        study.update(next(iter(sections.values())))
    else:
        study["tests"] = sections
    path = Path(folder) / "study.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


# the small twins (tests/test_joint.py, benchmarks/twins.py): the small disc and the small
# rectangle, secret parameters where tau_c matters (tau_c / sigma_c = 2), mu fixed
DECKS = Path(__file__).resolve().parent.parent / "decks"
SMALL_TRUTH = {"E_c": 10.0, "kn_ks": 1.5, "mu": 1.0, "sigma_c": 33.0, "tau_c": 66.0}
SMALL_SHARED = {
    "initial": {"E_c": 9.0, "kn_ks": 1.25, "mu": 1.0, "sigma_c": 30.0, "tau_c": 45.0},
    "steps": {"E_c": 1.0, "kn_ks": 0.25, "sigma_c": 3.0, "tau_c": 10.0},
    "calibration": {"holdout": 4}}
SPLITTING = (DECKS / "small" / "study.yaml", ("peak_load_kN", "peak_displacement_mm"), 4)
# 8 packings a compression point: Poisson's ratio, which alone pins kn_ks, scatters by an sd of
# about 0.02 a packing, and packings 1-4 spread by only 0.013 and read 0.02 high, so on 4 the
# kn_ks interval missed the truth in both twins (docs/limits.md "Intervals are statistical")
COMPRESSION = (DECKS / "small-compression" / "study.yaml",
               ("peak_stress_MPa", "youngs_modulus_GPa", "poisson_ratio"), 8)


# the test suite's twins (tests/test_joint.py): the same secret parameters at about a fifth of
# the wall: the cheap sweep design (X0 +- one step: 9 state points, not 17), the rectangle at 40
# transit times, not 160 (its truth too, so the twin stays one model; 90 of its 92 runs are
# quasi-static, 92 at 80, and the two twins took 58 s alone, 91 s at 80), and an X0 nearer the
# truth in kn_ks and tau_c (7 % and 9 % off, not 17 % and 32 %; the jump finds E_c's and the
# strengths' scale either way), from which the first estimate holds every interval on the truth
# with no iteration: 130 runs for the joint twin, where the far X0 took a failed secant step
# and a finer sweep (212); docs/limits.md gives the figures
SUITE_SHARED = {**SMALL_SHARED,
                "initial": {"E_c": 9.5, "kn_ks": 1.4, "mu": 1.0, "sigma_c": 31.0, "tau_c": 60.0},
                "calibration": {**SMALL_SHARED["calibration"], "design": "cheap",
                                "iterations": 0}}
SUITE_COMPRESSION = (*COMPRESSION, {"transit_times": 40.0})


def small_twins(folder: Path, store: Store, workers: int | None = None,
                suite: bool = False) -> dict:
    """The Brazilian-only twin and the Brazilian-plus-compression twin: name -> study path
    (`suite`: the test suite's cheaper twins)."""
    shared = SUITE_SHARED if suite else SMALL_SHARED
    compression = SUITE_COMPRESSION if suite else COMPRESSION
    return {
        "brazilian": write_twin(Path(folder) / "brazilian", "twin-brazilian",
                                {"splitting": SPLITTING}, SMALL_TRUTH, shared, store,
                                workers=workers),
        "joint": write_twin(Path(folder) / "joint", "twin-joint",
                            {"splitting": SPLITTING, "compression": compression}, SMALL_TRUTH,
                            shared, store, workers=workers)}
