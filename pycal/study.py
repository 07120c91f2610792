"""The study file: read, validate and freeze it.

A study (`decks/<name>/study.yaml`) holds the specimen, loading, numerics, the initial
microparameters and, for calibration, steps, fixed values, constraints and a target. Every fault
is reported as one line naming the file, the key and what is wrong (`StudyError`), before
anything is written. The keys are declared in declarations.py, the constraints parsed in
constraints.py and `--set` applied in overrides.py; this module validates and is the one the
rest of pycal imports a study's names from.
"""

from __future__ import annotations

import csv
import math
from dataclasses import fields, replace
from pathlib import Path

import yaml

from .constraints import parse_constraint
from .declarations import (
    BEAM_DEPTH_MM,
    BEAM_LENGTH_OVER_DEPTH,
    CURVE_DOCS,
    DISPLACEMENTS,
    NAME_PATTERN,
    PARAMETER_DEFAULTS,
    PARAMETER_RULES,
    PARAMETER_UNITS,
    PARAMETERS,
    PREDICTION_PRECISION_RULES,
    QUIET_PARAMETERS,
    RECTANGLE_FAST_FACTOR,
    REQUIRED_TARGETS,
    SCENE_KEYS,
    SCENES,
    SECTION_RULES,
    SECTIONS,
    TARGET_DOCS,
    TARGET_QUANTITIES,
    TOP_KEYS,
    Calibration,
    Constraint,
    Loading,
    Microparameters,
    Numerics,
    Specimen,
    Strip,
    Study,
    StudyError,
    Target,
    rules_of,
    shown_parameters,
    target_keys,
    unit_key,
    unknown,
)
from .overrides import apply_overrides, override_key

# the names the rest of pycal imports from here
__all__ = ["BEAM_LENGTH_OVER_DEPTH", "CURVE_DOCS", "NAME_PATTERN", "PARAMETER_DEFAULTS",
           "PARAMETER_UNITS", "PARAMETERS", "QUIET_PARAMETERS", "SECTIONS", "TARGET_DOCS",
           "TARGET_QUANTITIES", "Calibration", "Constraint", "Loading", "Microparameters",
           "Numerics", "Specimen", "Strip", "Study", "StudyError", "load_study",
           "parse_constraint", "read_curve_csv", "rules_of", "shown_parameters", "target_keys",
           "unit_key"]

# ---- validation ----------------------------------------------------------------------------

def _number(file, key, value, *, positive=False, nonnegative=False, lo=None, hi=None,
            integer=False, open_lo=False, open_hi=False, choices=None, boolean=False):
    if boolean:
        if not isinstance(value, bool):
            raise StudyError(file, key, f"must be true or false, got {value!r}")
        return value
    if choices is not None:         # a word from a fixed list, not a number
        if value == "strips":
            raise StudyError(file, key, "strips are not a bearing: give loading.strip "
                             "{thickness_mm, width_mm, modulus_GPa} with jaws or flat")
        if value not in choices:
            raise StudyError(file, key, f"must be one of {', '.join(choices)}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise StudyError(file, key, f"must be a number, got {value!r}") from None
        else:
            raise StudyError(file, key, f"must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise StudyError(file, key, f"must be finite, got {value}")
    if integer:
        if float(value) != int(value):
            raise StudyError(file, key, f"must be a whole number, got {value}")
        value = int(value)
    if positive and value <= 0:
        raise StudyError(file, key, f"must be positive, got {value}")
    if nonnegative and value < 0:
        raise StudyError(file, key, f"must not be negative, got {value}")
    if lo is not None and (value < lo or (open_lo and value == lo)):
        raise StudyError(file, key, f"must be {'above' if open_lo else 'at least'} {lo}, "
                                    f"got {value}")
    if hi is not None and (value > hi or (open_hi and value == hi)):
        raise StudyError(file, key, f"must be {'below' if open_hi else 'at most'} {hi}, "
                                    f"got {value}")
    # one type per field, so 2400 and 2400.0 are one value in every key
    return value if integer else float(value)


def _mapping(file, key, value) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise StudyError(file, key, f"must be a mapping of keys to values, got "
                                    f"{type(value).__name__}")
    return value


def _section(file, name, raw):
    cls, rules = SECTION_RULES[name]
    raw = _mapping(file, name, raw)
    values = {}
    for key, value in raw.items():
        if key not in rules:
            raise StudyError(file, f"{name}.{key}", unknown("key", key, rules))
        if key == "strip":
            values[key] = _strip(file, value)
        else:
            values[key] = _number(file, f"{name}.{key}", value, **rules[key])
    return cls(**values)


def _scene_specimen(file, scene, specimen: Specimen, loading: Loading, raw_loading: dict):
    """The scene's own rules for its specimen and loading (its declarations, SCENE_KEYS): a
    splitting test is a disc, whose bearings have no platen_friction; the others a rectangle
    (a beam's from its depth) on their own bearings."""
    keys = SCENE_KEYS[scene]
    if keys.splitting:
        for key in ("width_mm", "height_mm"):
            if getattr(specimen, key) is not None:
                raise StudyError(file, f"specimen.{key}", "a Brazilian test is a disc "
                                 "(diameter_mm): give scene: compression for a rectangle")
        if loading.platen_friction is not None:
            raise StudyError(file, "loading.platen_friction", "only the compression and "
                             "biaxial scenes take it (the Brazilian bearings' friction is mu)")
    if not keys.grips and loading.grip_length_mm is not None:
        raise StudyError(file, "loading.grip_length_mm", "only the tension scene has grips")
    if not keys.lateral and loading.lateral_stress_MPa is not None:
        raise StudyError(file, "loading.lateral_stress_MPa", "only the biaxial scene presses "
                         "its sides")
    if not keys.beam and specimen.depth_mm is not None:
        raise StudyError(file, "specimen.depth_mm", "only the bending scene's beam has a depth")
    if not keys.beam and loading.load_points is not None:
        raise StudyError(file, "loading.load_points", "only the bending scene has rollers")
    if keys.splitting:
        return specimen, loading
    if keys.beam:
        for key in ("width_mm", "height_mm"):
            if getattr(specimen, key) is not None:
                raise StudyError(file, f"specimen.{key}", "a beam has EN 12390-5's proportions "
                                 "(4 d x d): give specimen.depth_mm")
        d = BEAM_DEPTH_MM if specimen.depth_mm is None else specimen.depth_mm
        specimen = replace(specimen, depth_mm=d, width_mm=BEAM_LENGTH_OVER_DEPTH * d, height_mm=d)
    for key in ("width_mm", "height_mm"):
        if getattr(specimen, key) is None:
            raise StudyError(file, f"specimen.{key}", f"missing required key: a {scene} "
                             "specimen is a rectangle")
    if loading.strip is not None:
        raise StudyError(file, "loading.strip", f"the {scene} scene has no packing strips")
    if loading.machine_compliance_mm_per_kN:
        raise StudyError(file, "loading.machine_compliance_mm_per_kN", f"the {scene} "
                         "scene reads its strain on the specimen, not through a crosshead")
    if raw_loading.get("platens", "flat") != "flat":
        raise StudyError(file, "loading.platens", f"the {scene} scene has its own bearings "
                         f"(flat platens, grips or rollers), got {raw_loading['platens']!r}")
    if not keys.platen_friction and loading.platen_friction is not None:
        raise StudyError(file, "loading.platen_friction", f"the {scene} scene has no platens "
                         "(only compression takes it)")
    if keys.grips:
        if loading.grip_length_mm is not None and 4 * loading.grip_length_mm >= \
                specimen.height_mm:
            raise StudyError(file, "loading.grip_length_mm", f"{loading.grip_length_mm:g} mm "
                             "grips leave less than half the height free")
    transit = loading.transit_times if "transit_times" in raw_loading else keys.transit_times
    fast = loading.fast_factor if "fast_factor" in raw_loading else RECTANGLE_FAST_FACTOR
    return specimen, replace(loading, platens="flat", transit_times=transit, fast_factor=fast)


def _strip(file, raw) -> Strip | None:
    if raw is None:
        return None
    raw = _mapping(file, "loading.strip", raw)
    known = [f.name for f in fields(Strip)]
    for key in raw:
        if key not in known:
            raise StudyError(file, f"loading.strip.{key}", unknown("key", key, known))
    for key in known:
        if key not in raw:
            raise StudyError(file, f"loading.strip.{key}", "missing required key")
    return Strip(**{k: _number(file, f"loading.strip.{k}", raw[k], positive=True)
                    for k in known})


def _parameters(file, section, raw, *, required, rules=None):
    raw = _mapping(file, section, raw)
    for key in raw:
        if key not in PARAMETERS:
            raise StudyError(file, f"{section}.{key}", unknown("microparameter", key, PARAMETERS))
    if required:
        for p in PARAMETERS:
            if p not in raw and p not in PARAMETER_DEFAULTS:
                raise StudyError(file, f"{section}.{p}", "missing required key")
    rules = rules or PARAMETER_RULES
    return {k: _number(file, f"{section}.{k}", v, **rules[k]) for k, v in raw.items()}


def read_curve_csv(path: Path, file, key) -> tuple:
    """A load-displacement curve: columns displacement_mm, load_kN; displacement increasing."""
    if not path.is_file():
        raise StudyError(file, key, f"curve file {path} does not exist")
    with open(path, newline="") as fh:
        rows = list(csv.reader(line for line in fh if line.strip() and not line.startswith("#")))
    if not rows:
        raise StudyError(path, "displacement_mm", "curve file is empty")
    header = [h.strip() for h in rows[0]]
    if header[:2] != ["displacement_mm", "load_kN"]:
        raise StudyError(path, "header", "first columns must be displacement_mm,load_kN, got "
                                         f"{','.join(header)}")
    points = []
    for n, row in enumerate(rows[1:], start=2):
        try:
            d, f = float(row[0]), float(row[1])
        except (ValueError, IndexError):
            raise StudyError(path, f"line {n}", f"not two numbers: {','.join(row)}") from None
        if not (math.isfinite(d) and math.isfinite(f)):
            raise StudyError(path, f"line {n}", "values must be finite")
        if points and d <= points[-1][0]:
            raise StudyError(path, f"line {n}", f"displacement {d} does not increase "
                                                f"(previous {points[-1][0]})")
        points.append((d, f))
    if len(points) < 2:
        raise StudyError(path, "displacement_mm", "curve needs at least two points")
    return tuple(points)


def _target_value(file, key, raw, sd_raw, sd_key) -> tuple[float, float]:
    """A target value and its uncertainty: a number (with the lab's sd, if given), or a list
    of several specimens' values (mean, and sd / sqrt(n) from their own scatter)."""
    if isinstance(raw, list):
        if sd_raw is not None:
            raise StudyError(file, sd_key, "give either a list of specimens' values or one "
                             "value with its sd, not both")
        values = [_number(file, f"{key}[{i}]", v, positive=True) for i, v in enumerate(raw)]
        if len(values) < 2:
            raise StudyError(file, key, "a list needs at least two specimens' values")
        mean = sum(values) / len(values)
        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
        return mean, sd / math.sqrt(len(values))
    value = _number(file, key, raw, positive=True)
    return value, (0.0 if sd_raw is None else _number(file, sd_key, sd_raw, nonnegative=True))


def _target(file, raw, folder: Path, scene: str = "brazilian", where: str = "target"
            ) -> Target | None:
    if raw is None:
        return None
    raw = _mapping(file, where, raw)
    known = target_keys(scene)
    for key in raw:
        if key not in known:
            raise StudyError(file, f"{where}.{key}", unknown(f"key for a {scene} test", key,
                                                             known))
    for key in REQUIRED_TARGETS[scene]:
        if key not in raw:
            raise StudyError(file, f"{where}.{key}", "missing required key")
    given = [q for q in TARGET_QUANTITIES[scene] if q in raw]
    if not given:
        raise StudyError(file, where, "names no quantity; give one or more of "
                                      f"{', '.join(TARGET_QUANTITIES[scene])}")
    for q in TARGET_QUANTITIES[scene]:
        if q not in raw and unit_key(q, "sd") in raw:
            raise StudyError(file, f"{where}.{unit_key(q, 'sd')}", f"a scatter without its value "
                                                                   f"{where}.{q}")
    measured = {q: _target_value(file, f"{where}.{q}", raw[q], raw.get(unit_key(q, "sd")),
                                 f"{where}.{unit_key(q, 'sd')}") for q in given}
    extra = tuple((q, *measured[q]) for q in given
                  if q not in ("peak_load_kN", "peak_displacement_mm"))
    dof = tuple((q, len(raw[q]) - 1) for q in given if isinstance(raw[q], list))
    if not SCENE_KEYS[scene].splitting:
        return Target(quantities=extra, dof=dof)
    curve = ()
    if raw.get("curve") is not None:
        if not isinstance(raw["curve"], str):
            raise StudyError(file, f"{where}.curve", "must be a path to a CSV file")
        curve = read_curve_csv((folder / raw["curve"]).resolve(), file, f"{where}.curve")
    errs = raw.get("error_displacements_mm") or []
    if not isinstance(errs, list):
        raise StudyError(file, f"{where}.error_displacements_mm", "must be a list of numbers")
    displacement = raw.get("displacement", "specimen")
    if displacement not in DISPLACEMENTS:
        raise StudyError(file, f"{where}.displacement", f"must be one of "
                         f"{', '.join(DISPLACEMENTS)}, got {displacement!r}")
    (load, load_se), (disp, disp_se) = measured["peak_load_kN"], measured["peak_displacement_mm"]
    return Target(
        peak_load_kN=load, peak_displacement_mm=disp, curve=curve, displacement=displacement,
        error_displacements_mm=tuple(
            _number(file, f"{where}.error_displacements_mm[{i}]", v, positive=True)
            for i, v in enumerate(errs)),
        peak_load_se_kN=load_se, peak_displacement_se_mm=disp_se, quantities=extra, dof=dof)


def load_study(path: str | Path, overrides: list[str] | None = None) -> Study:
    """Read and validate a study file; raise StudyError on the first fault."""
    path = Path(path)
    if path.is_dir():            # a study's folder (decks/c35) stands for its study.yaml
        if not (path / "study.yaml").is_file():
            raise StudyError(path, "file", "is a folder without a study.yaml")
        path = path / "study.yaml"
    if not path.is_file():
        raise StudyError(path, "file", "does not exist")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "yaml"
        raise StudyError(path, where, f"malformed YAML: {getattr(exc, 'problem', exc)}") from None
    except UnicodeDecodeError:
        raise StudyError(path, "file", "is not UTF-8 text") from None
    if not isinstance(raw, dict):
        raise StudyError(path, "top level", "must be a mapping of sections")
    for key in raw:
        if key not in TOP_KEYS:
            raise StudyError(path, str(key), unknown("key", key, sorted(TOP_KEYS)))
    file_raw, raw = raw, apply_overrides(raw, overrides or [])
    try:
        return _validate(path, raw, file_raw)
    except StudyError as exc:       # a fault in a --set value is the command line's, not the file's
        for item in overrides or []:
            key = override_key(item.split("=", 1)[0].strip())
            # the strip and the target are validated whole: a --set of one field can make
            # another field of the same mapping fail (a strip with no thickness)
            parent = key.rpartition(".")[0]
            whole = parent in ("loading.strip", "target") and exc.key.startswith(parent + ".")
            if exc.key == key or whole:
                raise StudyError(f"--set {item}", exc.key, exc.message) from None
        raise


_TEST_KEYS = ("scene", "specimen", "loading", "target")   # a test's own; the rest is shared
# ... and a prediction's: its own calibration.prediction_precision_percent
_PREDICTION_KEYS = (*_TEST_KEYS, "precision_percent")


def _test(path: Path, raw: dict) -> dict:
    """One test's scene, specimen, loading and target, each judged by the scene's rules."""
    scene = raw.get("scene", "brazilian")
    if scene not in SCENES:
        raise StudyError(path, "scene", f"must be one of {', '.join(SCENES)}, got {scene!r}")
    specimen = _section(path, "specimen", raw.get("specimen"))
    loading = _section(path, "loading", raw.get("loading"))
    raw_loading = _mapping(path, "loading", raw.get("loading"))
    if "platen_speed_m_s" in raw_loading and "fast_factor" not in raw_loading:
        # a speed in m/s is the speed a user wants, throughout: one speed unless told
        loading = replace(loading, fast_factor=1.0)
    specimen, loading = _scene_specimen(path, scene, specimen, loading, raw_loading)
    if specimen.radius_min_mm > specimen.radius_max_mm:
        raise StudyError(path, "specimen.radius_min_mm", "radius range is backwards: "
                         f"radius_min_mm {specimen.radius_min_mm} > radius_max_mm "
                         f"{specimen.radius_max_mm}")
    rectangle = not SCENE_KEYS[scene].splitting
    smallest = min(specimen.width_mm, specimen.height_mm) if rectangle else specimen.diameter_mm
    if specimen.radius_max_mm * 4 > smallest:
        what = "width_mm and height_mm" if rectangle else "diameter_mm"
        raise StudyError(path, "specimen.radius_max_mm", f"particles too large for the "
                         f"specimen (need {what} >= 4 radius_max_mm)")
    if loading.strip is not None and loading.strip.width_mm > specimen.diameter_mm:
        raise StudyError(path, "loading.strip.width_mm", f"{loading.strip.width_mm:g} mm is "
                         f"wider than the disc ({specimen.diameter_mm:g} mm)")
    return {"scene": scene, "specimen": specimen, "loading": loading,
            "target": _target(path, raw.get("target"), path.parent, scene)}


def _named_sections(path: Path, section: str, raw, what: str, keys=_TEST_KEYS):
    """`tests:` or `predict:`: each (name, its faults' key prefix, its mapping), the name and
    the keys checked (`keys`: a test's, or a prediction's)."""
    raw = _mapping(path, section, raw)
    if not raw:
        raise StudyError(path, section, f"names no {what}; give NAME: {{scene, specimen, "
                                        "loading, target} for each")
    for name, test in raw.items():
        where = f"{section}.{name}"
        if not isinstance(name, str) or not NAME_PATTERN.match(name):
            raise StudyError(path, where, f"a {what}'s name must be 1-64 characters of "
                                          "letters, digits, '_', '.', '-'")
        test = _mapping(path, where, test)
        for key in test:
            if key not in keys:
                raise StudyError(path, f"{where}.{key}", unknown("key", key, keys)
                                 + f" (a {what} holds these; the rest is shared)")
        yield name, where, dict(test)


def _keyed(where: str, raw: dict, path: Path) -> dict:
    """One test's parts, its faults keyed under `where`."""
    try:
        return _test(path, raw)
    except StudyError as exc:
        raise StudyError(exc.file, f"{where}.{exc.key}", exc.message) from None


def _tests(path: Path, raw) -> dict:
    """`tests:`: test name -> its scene, specimen, loading and target (faults keyed
    tests.NAME.KEY)."""
    out = {}
    for name, where, test in _named_sections(path, "tests", raw, "test"):
        if "target" not in test:
            raise StudyError(path, f"{where}.target", "missing required key: a test of a "
                                                      "calibration needs its target")
        out[name] = _keyed(where, test, path)
    return out


def _predictions(path: Path, raw, fitted: set) -> dict:
    """`predict:`: name -> (its scene, specimen, loading and target, the target's source, its
    precision_percent or None), faults keyed predict.NAME.KEY. A prediction is never fitted:
    its name may not be a fitted test's, and its target says where it comes from
    (`target.source`)."""
    out = {}
    for name, where, test in _named_sections(path, "predict", raw, "prediction",
                                             _PREDICTION_KEYS):
        if name in fitted:
            raise StudyError(path, where, "shares its name with a fitted test: a prediction is "
                                          "a test the calibration never sees; rename it")
        target = dict(_mapping(path, f"{where}.target", test.get("target")))
        source = target.pop("source", None)
        if not isinstance(source, str) or not source.strip():
            raise StudyError(path, f"{where}.target.source", "missing: say where the target "
                             "comes from (a code's relation, a lab's report)")
        precision = test.pop("precision_percent", None)
        if precision is not None:
            precision = _number(path, f"{where}.precision_percent", precision,
                                **PREDICTION_PRECISION_RULES)
        out[name] = (_keyed(where, {**test, "target": target}, path), source.strip(), precision)
    return out


def _steps_and_fixed(path: Path, raw: dict, file_raw: dict, initial: Microparameters):
    """`steps` (positive) and `fixed`, judged together against the file's own initial values:
    a --set of an initial value (e.g. mu=1.24 to run at the fixed value) must not make them
    invalid."""
    steps = _parameters(path, "steps", raw.get("steps"), required=False,
                        rules={p: {} for p in PARAMETERS})
    for p, v in steps.items():
        if v == 0:
            raise StudyError(path, f"steps.{p}", "step must not be zero")
        if v < 0:
            raise StudyError(path, f"steps.{p}", f"step must be positive, got {v}")
    fixed = _parameters(path, "fixed", raw.get("fixed"), required=False)
    file_initial = {**initial.as_dict(), **{k: v for k, v in _mapping(
        path, "initial", file_raw.get("initial")).items() if k in PARAMETERS}}
    for p in fixed:
        if p in steps and fixed[p] == file_initial[p]:
            raise StudyError(path, f"fixed.{p}", "is fixed at its initial value and also given a "
                             "step; drop one (a step is only needed when fixed differs from "
                             "initial, as the paper's mu)")
        if p not in steps and fixed[p] != file_initial[p]:
            raise StudyError(path, f"steps.{p}", f"{p} is fixed at {fixed[p]} but starts at "
                             f"{file_initial[p]}: give it a step so its coefficient can be "
                             "measured, or fix it at its initial value")
    return steps, fixed


def _constraints(path: Path, raw) -> tuple:
    raw = raw or []
    if not isinstance(raw, list):
        raise StudyError(path, "constraints", "must be a list of inequalities")
    return tuple(parse_constraint(c, path, f"constraints[{i}]") for i, c in enumerate(raw))


def _validate(path: Path, raw: dict, file_raw: dict) -> Study:
    name = raw.get("name", path.resolve().parent.name)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise StudyError(path, "name", "must be 1-64 characters of letters, digits, '_', '.', "
                                       f"'-', got {name!r}")
    if "tests" in raw:
        for key in _TEST_KEYS:
            if key in raw:
                raise StudyError(path, key, "a study with tests: gives its scene, specimen, "
                                 "loading and target per test (tests.NAME.KEY)")
        tests = _tests(path, raw["tests"])
    else:
        tests = {}
    # the study's own scene, specimen, loading and target: its first Brazilian test's (the
    # one its physics jump and its report's curves are of), else its first test's
    own = (next((t for t in tests.values() if SCENE_KEYS[t["scene"]].splitting),
                next(iter(tests.values()))) if tests else _test(path, raw))
    numerics = _section(path, "numerics", raw.get("numerics"))
    if "initial" not in raw:
        raise StudyError(path, "initial", "missing required key")
    initial = Microparameters(**_parameters(path, "initial", raw["initial"], required=True))

    steps, fixed = _steps_and_fixed(path, raw, file_raw, initial)
    if numerics.bond_types and (initial.strength_scatter or "strength_scatter" in steps
                                or fixed.get("strength_scatter")):
        raise StudyError(path, "numerics.bond_types", f"{numerics.bond_types} geometry bins "
                         "share one strength a bin: a strength_scatter needs a type per bond "
                         "(bond_types: 0)")
    constraints = _constraints(path, raw.get("constraints"))
    calibration = _section(path, "calibration", raw.get("calibration"))
    if "local_slopes_step" in (raw.get("calibration") or {}) and not calibration.local_slopes:
        raise StudyError(path, "calibration.local_slopes_step", "has no sweep to set: it is the "
                         "steps of the sweep round the estimate, which needs local_slopes: true")
    if calibration.verify_precision_percent and not (
            calibration.verify_precision_percent > calibration.precision_percent > 0):
        raise StudyError(path, "calibration.verify_precision_percent",
                         f"{calibration.verify_precision_percent:g} needs a calibration."
                         "precision_percent above 0 and below it: it is a coarser early stop "
                         "of the sequential verification")
    study = Study(path=path, name=name, numerics=numerics, initial=initial, steps=steps,
                  fixed=fixed, constraints=constraints, calibration=calibration, **own)
    predicted = (_predictions(path, raw["predict"], set(tests)) if "predict" in raw else {})
    # each test is a study of its own (the shared sections with its scene, specimen, loading
    # and target), named STUDY.TEST; the study itself carries the first test's
    # a prediction with a precision_percent of its own carries it as its calibration's
    # prediction_precision_percent
    return replace(study, tests=tuple((t, replace(study, name=f"{name}.{t}", **parts))
                                      for t, parts in tests.items()),
                   predictions=tuple((t, replace(
                       study, name=f"{name}.{t}", **parts, calibration=calibration if p is None
                       else replace(calibration, prediction_precision_percent=p)), source)
                       for t, (parts, source, p) in predicted.items()))
