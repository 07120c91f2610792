"""The study's declarations: every key of a study file (its type, default, unit, one line of
text and its validator's rules), the frozen sections they make, the fault a bad value raises,
and what each scene's target may name. Below every other study module: the validation
(study.py), the constraints and the `--set` overrides read these, and `pycal schema` and the
reference page are read off them.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

PARAMETERS = ("E_c", "kn_ks", "mu", "sigma_c", "tau_c", "beta", "strength_scatter")
# microparameters a study may leave out, with the value that keeps the paper's model: beta is
# the moment-contribution factor of PFC's parallel bond (PFC 5 and later; the paper's PFC2D 3.1
# has none, which is beta = 1); strength_scatter 0 gives every bond the same strengths
PARAMETER_DEFAULTS = {"beta": 1.0, "strength_scatter": 0.0}
# ... and those shown (printed, tabled) only where they are not at that default, so a study
# without a scatter prints what it printed before the scatter existed
QUIET_PARAMETERS = ("strength_scatter",)
DISPLACEMENTS = ("specimen", "platens")    # target.displacement: what the lab's gauge read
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


def unknown(what: str, key: str, known, known_text: str | None = None) -> str:
    """The refusal of an unknown `key`: its nearest known key, when one is close, then the
    known ones ("unknown key; did you mean 'ensemble'? known: ..."), or `known_text` in their
    place."""
    known = [str(k) for k in known]
    near = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
    return f"unknown {what}; " + (f"did you mean {near[0]!r}? " if near else "") + (
        f"known: {known_text or ', '.join(known)}")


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
    platen_friction: float | None = key(None, "compression, biaxial: the platens' friction "
                                        "coefficient (0: lubricated ends); none: the "
                                        "contacts' mu", "-", nonnegative=True)
    machine_compliance_mm_per_kN: float = key(0.0, "the frame and seating a crosshead reads: "
                                              "the platens' displacement is the bearings' "
                                              "travel plus C F (read off, not run)", "mm/kN",
                                              nonnegative=True)
    grip_length_mm: float | None = key(None, "tension: the length of each end glued to a rigid "
                                       "grip; none: a tenth of the height", "mm",
                                       positive=True)
    lateral_stress_MPa: float | None = key(None, "biaxial: the lateral stress held on the "
                                           "rectangle's two sides while the platens close; "
                                           "none: 0 (the compression test)", "MPa",
                                           nonnegative=True)
    load_points: int | None = key(None, "bending: 1, centre-point loading (a roller at "
                                  "mid-span), or 2, two-point loading (EN 12390-5's reference "
                                  "method: rollers at the span's thirds); none: 1", "-",
                                  integer=True, lo=1, hi=2)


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
    prediction_precision_percent: float = key(0.0, "> 0: each prediction's ensemble at the "
                                              "estimate grows in batches of 4 until every "
                                              "target quantity's 95 % half-width is within it "
                                              "(predict.NAME.precision_percent sets one "
                                              "prediction's; 0: precision_percent's; both 0: "
                                              "its specimen.ensemble)", "%", nonnegative=True,
                                              hi=100)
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


# a prediction's own precision_percent: calibration.prediction_precision_percent's rules
PREDICTION_PRECISION_RULES = next(f for f in fields(Calibration)
                                  if f.name == "prediction_precision_percent").metadata["rules"]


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
    scene: str = "brazilian"          # brazilian | compression | tension | bending | biaxial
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


def rules_of(cls) -> dict:
    """A declared section's keys and their validator rules (None: a nested section)."""
    return {f.name: (None if f.name == "strip" else f.metadata["rules"]) for f in fields(cls)}


# every field of these sections is optional (its declared default)
SECTIONS = {"specimen": Specimen, "loading": Loading, "numerics": Numerics,
            "calibration": Calibration}
SECTION_RULES = {name: (cls, rules_of(cls)) for name, cls in SECTIONS.items()}
PARAMETER_RULES = rules_of(Microparameters)
TOP_KEYS = {"name", "scene", "tests", "specimen", "loading", "numerics", "initial", "steps",
            "fixed", "constraints", "target", "calibration", "predict"}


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


@dataclass(frozen=True)
class SceneKeys:
    """A scene's declarations: what a study of it may say (scene.py's Scene holds what the scene
    does). study.py and `pycal schema` read these, and branch on no scene's name."""
    name: str
    targets: tuple                # what its target may name (each with its lab scatter under
                                  # unit_key(q, "sd"))
    required: tuple = ()          # ... and must
    splitting: bool = False       # a disc between jaws or platens, strips allowed, its target
                                  # the lab's displacement reading and curve (the Brazilian test)
    grips: bool = False           # loading.grip_length_mm (the tension scene's grips)
    beam: bool = False            # a beam of EN 12390-5's proportions from specimen.depth_mm
    platen_friction: bool = False  # loading.platen_friction: flat platens press it
    lateral: bool = False          # loading.lateral_stress_MPa: its sides are pressed
    transit_times: float = RECTANGLE_TRANSIT_TIMES   # its loading rate unless told


SCENE_KEYS = {k.name: k for k in (
    SceneKeys("brazilian", ("peak_load_kN", "peak_displacement_mm", "lateral_expansion_mm"),
              required=("peak_load_kN", "peak_displacement_mm"), splitting=True),
    SceneKeys("compression", ("peak_stress_MPa", "axial_strain_at_peak", "youngs_modulus_GPa",
                              "poisson_ratio"), platen_friction=True),
    SceneKeys("tension", ("tensile_strength_MPa", "youngs_modulus_GPa", "poisson_ratio"),
              grips=True),
    SceneKeys("bending", ("flexural_strength_MPa",), beam=True,
              transit_times=BENDING_TRANSIT_TIMES),
    SceneKeys("biaxial", ("peak_stress_MPa",), platen_friction=True, lateral=True))}
SCENES = tuple(SCENE_KEYS)        # the lab tests (scene.py)
# what a target may name and must, per scene: the Brazilian test needs its two, a compression
# test any one or more of its four
TARGET_QUANTITIES = {name: k.targets for name, k in SCENE_KEYS.items()}
REQUIRED_TARGETS = {name: k.required for name, k in SCENE_KEYS.items()}
# what each target quantity is (its unit is the key's last part); each may be a value or a list
# of specimens' values, with the lab's scatter under unit_key(q, "sd")
TARGET_DOCS = {
    "peak_load_kN": "the splitting load (the maximum load)",
    "peak_displacement_mm": "the displacement at the peak, in target.displacement's reading",
    "lateral_expansion_mm": "the horizontal diameter's change at mid-height, at the peak",
    "peak_stress_MPa": "compression: the UCS; biaxial: the peak axial stress",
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
CURVE_KEYS = ("displacement", "curve", "error_displacements_mm")   # the splitting test's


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
    return (*keys, *(CURVE_KEYS if SCENE_KEYS[scene].splitting else ()))
