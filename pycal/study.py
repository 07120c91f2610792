"""The study file: read, validate and freeze it.

A study (`decks/<name>/study.yaml`) holds the specimen, loading, numerics, the initial
microparameters and, for calibration, steps, fixed values, constraints and a target. Every fault
is reported as one line naming the file, the key and what is wrong (`StudyError`), before
anything is written.
"""

from __future__ import annotations

import csv
import difflib
import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import yaml

PARAMETERS = ("E_c", "kn_ks", "mu", "sigma_c", "tau_c", "beta", "strength_scatter")
# microparameters a study may leave out, with the value that keeps the paper's model: beta is
# the moment-contribution factor of PFC's parallel bond (PFC 5 and later; the paper's PFC2D 3.1
# has none, which is beta = 1); strength_scatter 0 gives every bond the same strengths
PARAMETER_DEFAULTS = {"beta": 1.0, "strength_scatter": 0.0}
# ... and those shown (printed, tabled) only where they are not at that default, so a study
# without a scatter prints what it printed before the scatter existed
QUIET_PARAMETERS = ("strength_scatter",)
DISPLACEMENTS = ("specimen", "platens")    # target.displacement: what the lab's gauge read
SCENES = ("brazilian", "compression", "tension", "bending")   # the lab tests (scene.py)
RECTANGLE_SCENES = ("compression", "tension", "bending")    # their specimen is a rectangle
BEAM_DEPTH_MM = 50.0           # bending: the default depth d
BEAM_LENGTH_OVER_DEPTH = 4.0   # ... of a beam 4 d long (EN 12390-5; its span 3 d is bending.py's)
COMPLIANCE_MODES = ("given", "fit")
DESIGNS = ("paper", "cheap")               # calibration.design: the sweep's state points
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


class StudyError(ValueError):
    """Bad input: `file: key: what is wrong`. The CLI prints it and exits with code 2."""

    def __init__(self, file: str | Path, key: str, message: str):
        self.file, self.key, self.message = str(file), key, message
        super().__init__(f"{file}: {key}: {message}")


def unknown(what: str, key: str, known) -> str:
    """The refusal of an unknown `key`: its nearest known key, when one is close, then the
    known ones ("unknown key; did you mean 'ensemble'? known: ...")."""
    known = [str(k) for k in known]
    near = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
    return f"unknown {what}; " + (f"did you mean {near[0]!r}? " if near else "") + (
        f"known: {', '.join(known)}")


# ---- typed, frozen study -------------------------------------------------------------------
# Every section's keys are declared once, here: type, default, unit, one line of text and the
# validator's rules (`_number`'s keywords). The validation, `pycal schema` (JSON Schema) and the
# reference page (docs/study-file.md) are all read off these declarations.

def key(default, doc: str, unit: str = "", **rules):
    """A study-file key: its default (`REQUIRED` for none), its unit, a one-line description
    and the rules `_number` checks it by."""
    meta = {"doc": doc, "unit": unit, "rules": rules}
    if default is REQUIRED:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


REQUIRED = object()


@dataclass(frozen=True)
class Specimen:
    diameter_mm: float = key(100.0, "the disc's diameter", "mm", positive=True)
    thickness_mm: float = key(50.0, "the specimen's thickness t (quasi-2D discs of thickness t)",
                              "mm", positive=True)
    radius_min_mm: float = key(1.0, "the smallest disc radius (radii uniform in the range)", "mm",
                               positive=True)
    radius_max_mm: float = key(2.0, "the largest disc radius", "mm", positive=True)
    porosity: float = key(0.16, "the target porosity; the packing reports what it reached (it "
                          "jams near 0.18)", "-", lo=0, hi=1, open_lo=True, open_hi=True)
    density_kg_m3: float = key(2400.0, "the solid's density", "kg/m^3", positive=True)
    seed: int = key(1, "the first packing's seed", "-", integer=True, nonnegative=True)
    bond_gap_ratio: float = key(0.1, "bond every pair whose gap is below this times "
                                "radius_min (1.0: an interaction range of about 1.4)", "-",
                                nonnegative=True, hi=1.0)
    ensemble: int = key(1, "packings per state point: seeds seed .. seed + N - 1", "-",
                        integer=True, lo=1, hi=64)
    width_mm: float | None = key(None, "a rectangle's width (scene: compression or tension) "
                                 "instead of the disc", "mm", positive=True)
    height_mm: float | None = key(None, "a rectangle's height (scene: compression or tension)",
                                  "mm", positive=True)
    depth_mm: float | None = key(None, "bending: the beam's depth d (span 3 d, length 4 d, EN "
                                 "12390-5); none: 50", "mm", positive=True)


PLATENS = ("jaws", "flat")


@dataclass(frozen=True)
class Strip:
    """A compliant packing strip (plywood, hardboard) between each bearing and the disc, as
    ASTM C496, EN 12390-6 and GB/T 50081 prescribe. A Winkler layer: a disc of diameter 2 r
    pressed into it by delta carries F = E_s t 2 r delta / h, and only discs within
    |x| <= width / 2 touch it (ASTM C496: 3.2 mm x 25 mm)."""

    thickness_mm: float = key(REQUIRED, "the strip's thickness h", "mm", positive=True)
    width_mm: float = key(REQUIRED, "the strip's width w (no wider than the disc)", "mm",
                          positive=True)
    modulus_GPa: float = key(REQUIRED, "the strip's modulus E_s (plywood: about 0.27)", "GPa",
                             positive=True)


@dataclass(frozen=True)
class Loading:
    platens: str = key("jaws", "ISRM curved jaws, or flat: the paper's rigid walls", "",
                       choices=PLATENS)
    jaw_radius_ratio: float = key(1.5, "the jaws' radius over the disc's (ISRM: 1.5)", "-",
                                  lo=1, open_lo=True)
    platen_speed_m_s: float | None = key(None, "the bearings' closing speed (each half of it); "
                                         "none: from transit_times", "m/s", positive=True)
    transit_times: float = key(80.0, "time to the expected peak in wave transit times across "
                               "the specimen at the quasi-static speed: the quasi-static margin "
                               "(compression, tension: 160; bending: 80)", "-", positive=True)
    fast_factor: float = key(8.0, "the bearings move this many times faster until the switch "
                             "to the quasi-static speed (1: one speed throughout; compression, "
                             "tension, bending, and a given platen_speed_m_s: 1)", "-", lo=1)
    slow_from: float = key(0.7, "the switch: past this fraction of the expected peak's travel, "
                           "or once 0.2 % of the bonds have broken, whichever comes first", "-",
                           lo=0, hi=1)
    drop_fraction: float = key(0.3, "stop once the load fell this far below its maximum", "-",
                               lo=0, hi=1, open_lo=True, open_hi=True)
    max_displacement_mm: float | None = key(None, "... or at this bearing travel; none: ten "
                                            "times the expected peak's", "mm", positive=True)
    strip: Strip | None = key(None, "packing strips {thickness_mm, width_mm, modulus_GPa}; none: "
                              "the bearing touches the disc")
    platen_friction: float | None = key(None, "compression: the platens' friction coefficient "
                                        "(0: lubricated ends); none: the contacts' mu", "-",
                                        nonnegative=True)
    machine_compliance_mm_per_kN: float = key(0.0, "the frame and seating a crosshead reads: "
                                              "the platens' displacement is the bearings' "
                                              "travel plus C F (read off, not run)", "mm/kN",
                                              nonnegative=True)
    grip_length_mm: float | None = key(None, "tension: the length of each end glued to a rigid "
                                       "grip; none: a tenth of the height", "mm",
                                       positive=True)


@dataclass(frozen=True)
class Numerics:
    timestep_factor: float = key(0.5, "dt = factor x sqrt(m_min / k_max), k_max the stiffest "
                                 "mode (stable to 0.7)", "-", positive=True)
    local_damping: float = key(0.0, "Cundall local damping (0: off)", "-", lo=0, hi=1,
                               open_hi=True)
    bond_damping: float = key(0.1, "bond damping, fraction of critical", "-", nonnegative=True,
                              hi=1.0)
    contact_restitution: float = key(0.5, "restitution of unbonded contacts (tsuji damping)",
                                     "-", lo=0, hi=1, open_lo=True)
    bond_types: int = key(0, "bond_coeff types: 0 one per bond (exact), N geometry bins", "-",
                          integer=True, lo=0)
    output_every: int = key(100, "steps between curve samples and halt checks", "-",
                            integer=True, lo=1)
    wall_limit_s: float = key(1800.0, "a run past this wall time ends as timeout (LAMMPS counts "
                              "whole seconds)", "s", lo=1.0)
    max_particles: int = key(10000, "refuse specimens larger than this (C35 has 899)", "-",
                             integer=True, lo=2)


@dataclass(frozen=True)
class Microparameters:
    E_c: float = key(REQUIRED, "contact modulus: k_n = E_c t, bond k_r = E_c A / L", "GPa",
                     positive=True)
    kn_ks: float = key(REQUIRED, "normal over shear stiffness of contacts and bonds", "-",
                       positive=True)
    mu: float = key(REQUIRED, "friction coefficient of unbonded contacts", "-",
                    nonnegative=True)
    sigma_c: float = key(REQUIRED, "bond tensile strength: F_rc = sigma_c A", "MPa",
                         positive=True)
    tau_c: float = key(REQUIRED, "bond shear strength: F_sc = tau_c A", "MPa", positive=True)
    beta: float = key(PARAMETER_DEFAULTS["beta"], "moment factor: a bond breaks where F/A + beta "
                      "M Rb / I = sigma_c (1: the paper's PFC2D 3.1)", "-", positive=True)
    strength_scatter: float = key(
        PARAMETER_DEFAULTS["strength_scatter"], "1 / m of a Weibull law of the bonds' strength "
        "factor: each bond's sigma_c and tau_c times (-ln(1 - u) / ln 2)^strength_scatter, u "
        "its own uniform number (median 1; 0: no scatter; 0.25 is m 4, a CoV of 28 %)", "-",
        nonnegative=True, hi=1.0)

    def as_dict(self) -> dict:
        return {p: getattr(self, p) for p in PARAMETERS}


def shown_parameters(x: dict, free=()) -> list[str]:
    """The microparameters of `x` to print: all but a QUIET_PARAMETERS one at its default
    (unless it is free)."""
    return [p for p in PARAMETERS if p in x and not (
        p in QUIET_PARAMETERS and p not in free and x[p] == PARAMETER_DEFAULTS[p])]


PARAMETER_UNITS = {f.name: f.metadata["unit"] for f in fields(Microparameters)}


@dataclass(frozen=True)
class Constraint:
    """sum(coefficients[p] * X_p) >= rhs (a `<=` is stored negated)."""

    text: str
    coefficients: tuple      # ((name, coefficient), ...)
    rhs: float

    def value(self, x: dict) -> float:
        return sum(c * x[p] for p, c in self.coefficients) - self.rhs


@dataclass(frozen=True)
class Target:
    peak_load_kN: float | None = None     # the lab's value, or the mean of several specimens'
    peak_displacement_mm: float | None = None   # (both required of a Brazilian test)
    curve: tuple = ()                 # ((displacement_mm, load_kN), ...), strictly increasing
    error_displacements_mm: tuple = ()
    peak_load_se_kN: float = 0.0      # uncertainty of the target value: the lab's scatter sd
    peak_displacement_se_mm: float = 0.0  # for one specimen, sd / sqrt(n) for n specimens
    displacement: str = "specimen"    # which displacement the lab measured: the disc's own
                                      # (an extensometer; the paper's bare rigid platens) or
                                      # "platens" (the crosshead, strips included)
    quantities: tuple = ()            # further measured quantities: ((key, value, se), ...),
                                      # e.g. lateral_expansion_mm, or a compression test's
    dof: tuple = ()                   # ((key, n - 1), ...) of a target given as n specimens'
                                      # values: its se was measured (one value's is taken as known)

    def values(self) -> dict:
        """Every target quantity's value, the splitting test's two first."""
        out = {k: v for k, v in (("peak_load_kN", self.peak_load_kN),
                                 ("peak_displacement_mm", self.peak_displacement_mm))
               if v is not None}
        return {**out, **{k: v for k, v, _ in self.quantities}}

    def errors(self) -> dict:
        out = {k: se for k, v, se in (("peak_load_kN", self.peak_load_kN, self.peak_load_se_kN),
                                      ("peak_displacement_mm", self.peak_displacement_mm,
                                       self.peak_displacement_se_mm)) if v is not None}
        return {**out, **{k: se for k, _, se in self.quantities}}

    def degrees_of_freedom(self) -> dict:
        """Each quantity's se's degrees of freedom: n - 1 for n specimens' values, infinite for
        one value (its sd, if given, is the lab's own and taken as known)."""
        return {k: dict(self.dof).get(k, math.inf) for k in self.values()}


@dataclass(frozen=True)
class Calibration:
    objective: str = key("relative", "relative residuals, or paper: eq. 7 as printed (kN and mm "
                         "mixed)", "", choices=("relative", "paper"))
    r2_threshold: float = key(0.7, "the paper design's rule: slopes with R^2 below it are 0", "-",
                              lo=0, hi=1)
    tolerance_percent: float = key(2.0, "converged within this or the 95 % interval of the "
                                   "ensemble mean, the wider", "%", positive=True)
    iterations: int = key(4, "secant iterations at most", "-", integer=True, lo=0)
    holdout: int = key(0, "fresh packings for the held-out check (0: the ensemble's N)", "-",
                       integer=True, lo=0)
    require_valid: bool = key(False, "exit 1 unless 3 of 4 packings at the estimate are valid "
                              "tests", "", boolean=True)
    verify_packings: int = key(0, "packings the estimate is verified on (0: the ensemble's N)",
                               "-", integer=True, lo=0)
    precision_percent: float = key(0.0, "> 0: verify and hold out in batches of 4 until the 95 % "
                                   "half-width of the mean load is within it", "%",
                                   nonnegative=True, hi=100)
    verify_precision_percent: float = key(0.0, "> precision_percent: the verification may stop "
                                          "at this coarser half-width once every mean is within "
                                          "precision_percent of its target (0: no early stop)",
                                          "%", nonnegative=True, hi=100)
    verdict_percent: float = key(10.0, "a held-out check or prediction whose 95 % interval of "
                                 "the mean is wider than this (% of its target) is not known: "
                                 "it could not tell a miss of that size from a match", "%",
                                 positive=True, hi=100)
    max_packings: int = key(48, "... or this many packings are in (each of the two)", "-",
                            integer=True, lo=2, hi=256)
    design: str = key("paper", "the sweep: paper (X0, +-D, +-2D; the R^2 rule) or cheap (X0, "
                      "+-D; a slope counts at |t| >= 2)", "", choices=DESIGNS)
    local_slopes: bool = key(False, "the intervals from a last sweep round the estimate itself "
                             "(its steps: local_slopes_step)", "", boolean=True)
    local_slopes_step: float = key(0.5, "that sweep's steps over the last sweep's (1: the same; "
                                   "wider steps measure the slopes against the packings' noise "
                                   "more sharply, over more of a curved response)", "-",
                                   positive=True, hi=2)
    compliance: str = key("given", "given: the splitting test's "
                          "loading.machine_compliance_mm_per_kN as written; fit: calibrated, so "
                          "the crosshead's displacement at peak is met (needs target."
                          "displacement: platens and a compression test's youngs_modulus_GPa)",
                          "", choices=COMPLIANCE_MODES)


@dataclass(frozen=True)
class Study:
    path: Path
    name: str
    specimen: Specimen
    loading: Loading
    numerics: Numerics
    initial: Microparameters
    steps: dict = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)
    constraints: tuple = ()
    target: Target | None = None
    calibration: Calibration = Calibration()
    scene: str = "brazilian"          # brazilian | compression | tension | bending
    tests: tuple = ()                 # several tests of one material: ((name, Study), ...),
                                      # each with its own scene, specimen, loading and target;
                                      # empty for a single-test study (this study is the test)
    # tests the calibration never fits, run at its estimate (predict.py): ((name, Study,
    # source), ...), each with its scene, specimen, loading, target and the target's source
    predictions: tuple = ()

    @property
    def folder(self) -> Path:
        return self.path.parent

    def swept(self) -> list[str]:
        """Parameters the one-at-a-time sweep varies: those with a step, except ones fixed at
        their initial value (their coefficient is never used)."""
        x0 = self.initial.as_dict()
        return [p for p in PARAMETERS
                if p in self.steps and not (p in self.fixed and self.fixed[p] == x0[p])]

    def free(self) -> list[str]:
        return [p for p in PARAMETERS if p in self.steps and p not in self.fixed]

    def with_microparameters(self, **values) -> Study:
        return replace(self, initial=replace(self.initial, **values))

    def named_tests(self) -> list[tuple[str | None, Study]]:
        """The tests a calibration runs: (name, study) pairs; one unnamed for a single test."""
        return list(self.tests) if self.tests else [(None, self)]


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


def rules_of(cls) -> dict:
    """A declared section's keys and their validator rules (None: a nested section)."""
    return {f.name: (None if f.name == "strip" else f.metadata["rules"]) for f in fields(cls)}


# every field of these sections is optional (its declared default)
SECTIONS = {"specimen": Specimen, "loading": Loading, "numerics": Numerics,
            "calibration": Calibration}
_SECTION_RULES = {name: (cls, rules_of(cls)) for name, cls in SECTIONS.items()}
_PARAMETER_RULES = rules_of(Microparameters)
_TOP_KEYS = {"name", "scene", "tests", "specimen", "loading", "numerics", "initial", "steps",
             "fixed", "constraints", "target", "calibration", "predict"}


def _mapping(file, key, value) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise StudyError(file, key, f"must be a mapping of keys to values, got "
                                    f"{type(value).__name__}")
    return value


def _section(file, name, raw):
    cls, rules = _SECTION_RULES[name]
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


# the compression scene's loading rate: 160 transit times of the specimen's height (at 40 the
# platens' loads differed by 23 % at the peak on a 40 x 80 mm rectangle, docs/model.md
# "Compression"); the tension scene's the same (docs/model.md "Direct tension")
RECTANGLE_TRANSIT_TIMES = 160.0
# ... and the bending scene's over its span: 80 (small beam, packings 1-4: the mean flexural
# strength 26.30 +- 1.39 MPa at 80, 26.32 +- 1.33 at 160, all valid; docs/model.md)
BENDING_TRANSIT_TIMES = 80.0
# the rectangle scenes load at one speed unless told (benchmarks/protocol.py --test, c35-joint's
# estimate, 8 packings): two speeds (x8 to 0.7) cost a third to a fifth of the steps, but a
# beam rang at the switch (1 of 8 not quasi-static; at 0.5 the ringing tripped the stop rule in
# 4 of 8) and the compression peak moved +5.7 +- 4 %, which 8 packings cannot resolve
RECTANGLE_FAST_FACTOR = 1.0


def _scene_specimen(file, scene, specimen: Specimen, loading: Loading, raw_loading: dict):
    """The scene's own rules for its specimen and loading: a compression test is a rectangle
    between flat platens; the Brazilian test a disc, whose bearings have no platen_friction."""
    if scene == "brazilian":
        for key in ("width_mm", "height_mm"):
            if getattr(specimen, key) is not None:
                raise StudyError(file, f"specimen.{key}", "a Brazilian test is a disc "
                                 "(diameter_mm): give scene: compression for a rectangle")
        if loading.platen_friction is not None:
            raise StudyError(file, "loading.platen_friction", "only the compression scene "
                             "takes it (the Brazilian bearings' friction is mu)")
    if scene != "tension" and loading.grip_length_mm is not None:
        raise StudyError(file, "loading.grip_length_mm", "only the tension scene has grips")
    if scene != "bending" and specimen.depth_mm is not None:
        raise StudyError(file, "specimen.depth_mm", "only the bending scene's beam has a depth")
    if scene == "brazilian":
        return specimen, loading
    if scene == "bending":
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
    if scene in ("tension", "bending") and loading.platen_friction is not None:
        raise StudyError(file, "loading.platen_friction", f"the {scene} scene has no platens "
                         "(only compression takes it)")
    if scene == "tension":
        if loading.grip_length_mm is not None and 4 * loading.grip_length_mm >= \
                specimen.height_mm:
            raise StudyError(file, "loading.grip_length_mm", f"{loading.grip_length_mm:g} mm "
                             "grips leave less than half the height free")
    transit = (loading.transit_times if "transit_times" in raw_loading
               else BENDING_TRANSIT_TIMES if scene == "bending" else RECTANGLE_TRANSIT_TIMES)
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
    rules = rules or _PARAMETER_RULES
    return {k: _number(file, f"{section}.{k}", v, **rules[k]) for k, v in raw.items()}


_TOKEN = re.compile(r"\s*(?:(\d+(?:\.\d*)?(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)|"
                    r"([A-Za-z_][A-Za-z0-9_]*)|(>=|<=|[-+*]))")


def parse_constraint(text: str, file="study", key="constraints") -> Constraint:
    """Parse a linear inequality such as `tau_c - sigma_c >= 100` (no eval: a small tokenizer).

    Terms are `[number *] name` or numbers, joined by + and -, on either side of >= or <=."""
    if not isinstance(text, str):
        raise StudyError(file, key, f"must be text such as 'tau_c - sigma_c >= 100', got {text!r}")
    pos, tokens = 0, []
    while pos < len(text.rstrip()):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise StudyError(file, key, f"cannot read {text!r} at {text[pos:].strip()!r}")
        tokens.append(m.group(1) or m.group(2) or m.group(3))
        pos = m.end()
    ops = [t for t in tokens if t in (">=", "<=")]
    if len(ops) != 1:
        raise StudyError(file, key, f"{text!r} needs exactly one >= or <=")
    split = tokens.index(ops[0])
    coeffs: dict[str, float] = {}
    const = 0.0
    for side, part in ((1.0, tokens[:split]), (-1.0, tokens[split + 1:])):
        if not part:
            raise StudyError(file, key, f"{text!r} has an empty side")
        sign, i = 1.0, 0
        expect_term = True
        while i < len(part):
            t = part[i]
            if t in "+-" and expect_term:
                sign *= -1.0 if t == "-" else 1.0
                i += 1
                continue
            if not expect_term:
                if t not in "+-":
                    raise StudyError(file, key, f"{text!r} is not linear (at {t!r})")
                expect_term, sign = True, (-1.0 if t == "-" else 1.0)
                i += 1
                continue
            number, name = 1.0, None
            if _is_number(t):
                number = float(t)
                i += 1
                if i < len(part) and part[i] == "*":
                    i += 1
                    if i >= len(part) or _is_number(part[i]) or part[i] in "+-*":
                        raise StudyError(file, key, f"{text!r} is not linear")
                    name = part[i]
                    i += 1
            elif t == "*":
                raise StudyError(file, key, f"{text!r} is not linear (at '*')")
            else:
                name = t
                i += 1
                if i < len(part) and part[i] == "*":
                    raise StudyError(file, key, f"{text!r} is not linear (write number * name)")
            if name is not None and name not in PARAMETERS:
                raise StudyError(file, key, f"{text!r} names unknown parameter {name!r}; "
                                            f"known: {', '.join(PARAMETERS)}")
            if name is None:
                const += side * sign * number
            else:
                coeffs[name] = coeffs.get(name, 0.0) + side * sign * number
            expect_term = False
        if expect_term:
            raise StudyError(file, key, f"{text!r} ends in an operator")
    coeffs = {k: v for k, v in coeffs.items() if v != 0.0}
    if not coeffs:
        raise StudyError(file, key, f"{text!r} names no parameter")
    flip = 1.0 if ops[0] == ">=" else -1.0
    return Constraint(text=text, coefficients=tuple((k, flip * v) for k, v in coeffs.items()),
                      rhs=-flip * const)


def _is_number(token: str) -> bool:
    return token[0].isdigit() or token[0] == "."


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


# what a target may name, per scene (each with its lab scatter under unit_key(key, "sd")); the
# Brazilian test needs its two, a compression test any one or more of its four
TARGET_QUANTITIES = {
    "brazilian": ("peak_load_kN", "peak_displacement_mm", "lateral_expansion_mm"),
    "compression": ("peak_stress_MPa", "axial_strain_at_peak", "youngs_modulus_GPa",
                    "poisson_ratio"),
    "tension": ("tensile_strength_MPa", "youngs_modulus_GPa", "poisson_ratio"),
    "bending": ("flexural_strength_MPa",)}
REQUIRED_TARGETS = {"brazilian": ("peak_load_kN", "peak_displacement_mm"), "compression": (),
                    "tension": (), "bending": ()}
# what each target quantity is (its unit is the key's last part); each may be a value or a list
# of specimens' values, with the lab's scatter under unit_key(q, "sd")
TARGET_DOCS = {
    "peak_load_kN": "the splitting load (the maximum load)",
    "peak_displacement_mm": "the displacement at the peak, in target.displacement's reading",
    "lateral_expansion_mm": "the horizontal diameter's change at mid-height, at the peak",
    "peak_stress_MPa": "compression: the UCS",
    "axial_strain_at_peak": "compression: the gauge strain at the peak",
    "youngs_modulus_GPa": "compression or tension: the secant modulus to half the peak",
    "poisson_ratio": "compression or tension: lateral over axial strain to half the peak",
    "tensile_strength_MPa": "tension: the direct tensile strength, peak load over W t",
    "flexural_strength_MPa": "bending: the flexural strength 3 F l / (2 t d^2)"}
CURVE_DOCS = {
    "displacement": "which displacement the lab read: specimen (the disc's own) or platens "
                    "(the crosshead, strips and machine compliance included)",
    "curve": "a CSV of the lab curve (displacement_mm,load_kN), relative to the study file",
    "error_displacements_mm": "displacements at which the report gives the curve's load errors"}
_CURVE_KEYS = ("displacement", "curve", "error_displacements_mm")   # the splitting test's


def unit_key(quantity: str, tag: str) -> str:
    """`tag` put before the unit, which stays last: peak_load_kN -> peak_load_sd_kN,
    initial_slope_kN_per_mm -> initial_slope_se_kN_per_mm, poisson_ratio -> poisson_ratio_sd."""
    for unit in ("_kN_per_mm", "_kN", "_mm", "_MPa", "_GPa"):
        if quantity.endswith(unit):
            return f"{quantity[: -len(unit)]}_{tag}{unit}"
    return f"{quantity}_{tag}"


def target_keys(scene: str) -> tuple:
    """The keys a scene's target section may hold."""
    keys = [k for q in TARGET_QUANTITIES[scene] for k in (q, unit_key(q, "sd"))]
    return (*keys, *(_CURVE_KEYS if scene == "brazilian" else ()))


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
    if scene != "brazilian":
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


# --set NAME=VALUE reaches every scalar field of the study by its dotted path (a bare
# microparameter is initial.NAME); these take text, calibration.require_valid true or false,
# the rest numbers
WORD_FIELDS = {"name", "scene", "loading.platens", "calibration.objective", "calibration.design",
               "target.displacement", "target.curve"}
FLAG_FIELDS = {f"calibration.{f.name}" for f in fields(Calibration)
               if f.metadata["rules"].get("boolean")}
_TARGET_KEYS = tuple(dict.fromkeys(k for scene in TARGET_QUANTITIES for k in target_keys(scene)
                                   if k != "error_displacements_mm"))


def _settable(section: str) -> tuple:
    """The keys `--set SECTION.KEY` may name."""
    if section in _SECTION_RULES:
        return tuple(k for k in _SECTION_RULES[section][1] if k != "strip")
    if section in ("initial", "steps", "fixed"):
        return PARAMETERS
    if section == "target":
        return _TARGET_KEYS
    if section == "calibration":
        return tuple(f.name for f in fields(Calibration))
    if section == "loading.strip":
        return tuple(f.name for f in fields(Strip))
    return ()


def _override_value(name: str, text: str):
    if name in FLAG_FIELDS:
        if text.lower() not in ("true", "false"):
            raise StudyError(f"--set {name}={text}", name, "must be true or false")
        return text.lower() == "true"
    try:
        value = float(text)
    except ValueError:
        if name not in WORD_FIELDS:
            raise StudyError(f"--set {name}={text}", name,
                             f"value must be a number, got {text!r}") from None
        return text                 # validated with the section, like the file's own value
    if not math.isfinite(value):
        raise StudyError(f"--set {name}={text}", name, f"value must be finite, got {text!r}")
    return text if name in WORD_FIELDS else value


def _apply_overrides(raw: dict, overrides: list[str]) -> dict:
    """`--set NAME=VALUE`: a microparameter by bare name, any other scalar field of the study
    by its dotted path (`loading.strip.width_mm=35`, `target.peak_load_kN=20`,
    `calibration.tolerance_percent=5`, `steps.E_c=1`)."""
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in raw.items()}
    for item in overrides:
        if "=" not in item:
            raise StudyError("--set", item, "must be NAME=VALUE")
        name, text = (s.strip() for s in item.split("=", 1))
        name = _override_key(name)
        if name in ("name", "scene"):
            raw[name] = text
            continue
        section, _, key = name.rpartition(".")
        if key not in _settable(section):
            if _settable(section):
                raise StudyError(f"--set {item}", name, unknown(
                    "name", name, [f"{section}.{k}" for k in _settable(section)]))
            near = difflib.get_close_matches(name, PARAMETERS, n=1, cutoff=0.6)
            raise StudyError(f"--set {item}", name, "unknown name; " + (
                f"did you mean {near[0]!r}? " if near else "") + "known: a microparameter ("
                + ", ".join(PARAMETERS) + ") or a dotted field such as "
                "loading.platen_speed_m_s, target.peak_load_kN, calibration.tolerance_percent")
        value = _override_value(name, text)
        node = raw
        for part in section.split("."):          # loading.strip is a mapping in a mapping
            if not isinstance(node.get(part), dict):
                node[part] = {}
            else:
                node[part] = dict(node[part])
            node = node[part]
        node[key] = value
    return raw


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
        if key not in _TOP_KEYS:
            raise StudyError(path, str(key), unknown("key", key, sorted(_TOP_KEYS)))
    file_raw, raw = raw, _apply_overrides(raw, overrides or [])
    try:
        return _validate(path, raw, file_raw)
    except StudyError as exc:       # a fault in a --set value is the command line's, not the file's
        for item in overrides or []:
            key = _override_key(item.split("=", 1)[0].strip())
            # the strip and the target are validated whole: a --set of one field can make
            # another field of the same mapping fail (a strip with no thickness)
            parent = key.rpartition(".")[0]
            whole = parent in ("loading.strip", "target") and exc.key.startswith(parent + ".")
            if exc.key == key or whole:
                raise StudyError(f"--set {item}", exc.key, exc.message) from None
        raise


def _override_key(name: str) -> str:
    """The study key a `--set NAME` writes (a bare microparameter is `initial.NAME`)."""
    return f"initial.{name}" if name in PARAMETERS else name


_TEST_KEYS = ("scene", "specimen", "loading", "target")   # a test's own; the rest is shared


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
    rectangle = scene in RECTANGLE_SCENES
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


def _named_sections(path: Path, section: str, raw, what: str):
    """`tests:` or `predict:`: each (name, its faults' key prefix, its mapping), the name and
    the keys checked (a test and a prediction hold the same keys)."""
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
            if key not in _TEST_KEYS:
                raise StudyError(path, f"{where}.{key}", unknown("key", key, _TEST_KEYS)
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
    """`predict:`: name -> (its scene, specimen, loading and target, the target's source),
    faults keyed predict.NAME.KEY. A prediction is never fitted: its name may not be a fitted
    test's, and its target says where it comes from (`target.source`)."""
    out = {}
    for name, where, test in _named_sections(path, "predict", raw, "prediction"):
        if name in fitted:
            raise StudyError(path, where, "shares its name with a fitted test: a prediction is "
                                          "a test the calibration never sees; rename it")
        target = dict(_mapping(path, f"{where}.target", test.get("target")))
        source = target.pop("source", None)
        if not isinstance(source, str) or not source.strip():
            raise StudyError(path, f"{where}.target.source", "missing: say where the target "
                             "comes from (a code's relation, a lab's report)")
        out[name] = (_keyed(where, {**test, "target": target}, path), source.strip())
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
    own = (next((t for t in tests.values() if t["scene"] == "brazilian"),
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
    return replace(study, tests=tuple((t, replace(study, name=f"{name}.{t}", **parts))
                                      for t, parts in tests.items()),
                   predictions=tuple((t, replace(study, name=f"{name}.{t}", **parts), source)
                                     for t, (parts, source) in predicted.items()))
