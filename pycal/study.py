"""The study file: read, validate and freeze it.

A study (`decks/<name>/study.yaml`) holds the specimen, loading, numerics, the initial
microparameters and, for calibration, steps, fixed values, constraints and a target. Every fault
is reported as one line naming the file, the key and what is wrong (`StudyError`), before
anything is written.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import yaml

PARAMETERS = ("E_c", "kn_ks", "mu", "sigma_c", "tau_c")
PARAMETER_UNITS = {"E_c": "GPa", "kn_ks": "-", "mu": "-", "sigma_c": "MPa", "tau_c": "MPa"}
DISPLACEMENTS = ("specimen", "platens")    # target.displacement: what the lab's gauge read
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


class StudyError(ValueError):
    """Bad input: `file: key: what is wrong`. The CLI prints it and exits with code 2."""

    def __init__(self, file: str | Path, key: str, message: str):
        self.file, self.key, self.message = str(file), key, message
        super().__init__(f"{file}: {key}: {message}")


# ---- typed, frozen study -------------------------------------------------------------------

@dataclass(frozen=True)
class Specimen:
    diameter_mm: float = 100.0
    thickness_mm: float = 50.0
    radius_min_mm: float = 1.0
    radius_max_mm: float = 2.0
    porosity: float = 0.16            # target; the packing reports what it reached
    density_kg_m3: float = 2400.0
    seed: int = 1
    bond_gap_ratio: float = 0.1       # bond neighbours closer than this times radius_min
    ensemble: int = 1                 # packings per state point: seeds seed .. seed + N - 1


PLATENS = ("jaws", "flat")


@dataclass(frozen=True)
class Strip:
    """A compliant packing strip (plywood, hardboard) between each bearing and the disc, as
    ASTM C496, EN 12390-6 and GB/T 50081 prescribe. A Winkler layer: a disc of diameter 2 r
    pressed into it by delta carries F = E_s t 2 r delta / h, and only discs within
    |x| <= width / 2 touch it (ASTM C496: 3.2 mm x 25 mm)."""

    thickness_mm: float
    width_mm: float
    modulus_GPa: float


@dataclass(frozen=True)
class Loading:
    platens: str = "jaws"             # ISRM curved jaws, or "flat": the paper's rigid walls
    jaw_radius_ratio: float = 1.5     # jaw radius over disc radius (ISRM: 1.5)
    platen_speed_m_s: float | None = None   # closing speed of the jaw gap (each jaw half of
                                      # it); None: from the scene, see transit_times
    transit_times: float = 40.0       # time to the expected peak, in wave transit times across
                                      # the disc: the quasi-static margin (README "Loading rate")
    drop_fraction: float = 0.3        # stop once the load fell this far below its maximum: the
                                      # split (README "What the peak means": measured)
    max_displacement_mm: float | None = None  # ... or at this jaw displacement; None: ten
                                      # times the expected peak displacement
    strip: Strip | None = None        # packing strips; None: the bearing touches the disc


@dataclass(frozen=True)
class Numerics:
    timestep_factor: float = 0.5      # dt = factor * sqrt(m_min / k_max), k_max the stiffest mode
    local_damping: float = 0.0        # Cundall local damping coefficient (0 = off)
    bond_damping: float = 0.1         # bond damping, fraction of critical
    contact_restitution: float = 0.5  # restitution of unbonded contacts (tsuji damping)
    bond_types: int = 0               # bond_coeff types: 0 = one per bond (exact), N = N geometry
                                      # bins (the bench measures what binning costs)
    output_every: int = 100           # steps between curve samples and halt checks
    wall_limit_s: float = 1800.0      # a run past this wall time ends with status timeout (>= 1 s:
                                      # LAMMPS's timer counts whole seconds)
    max_particles: int = 10000        # refuse specimens larger than this (C35 has 899)


@dataclass(frozen=True)
class Microparameters:
    E_c: float
    kn_ks: float
    mu: float
    sigma_c: float
    tau_c: float

    def as_dict(self) -> dict:
        return {p: getattr(self, p) for p in PARAMETERS}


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
    peak_load_kN: float               # the lab's value, or the mean of several specimens'
    peak_displacement_mm: float
    curve: tuple = ()                 # ((displacement_mm, load_kN), ...), strictly increasing
    error_displacements_mm: tuple = ()
    peak_load_se_kN: float = 0.0      # uncertainty of the target value: the lab's scatter sd
    peak_displacement_se_mm: float = 0.0  # for one specimen, sd / sqrt(n) for n specimens
    displacement: str = "specimen"    # which displacement the lab measured: the disc's own
                                      # (an extensometer; the paper's bare rigid platens) or
                                      # "platens" (the crosshead, strips included)

    def values(self) -> dict:
        return {"peak_load_kN": self.peak_load_kN,
                "peak_displacement_mm": self.peak_displacement_mm}

    def errors(self) -> dict:
        return {"peak_load_kN": self.peak_load_se_kN,
                "peak_displacement_mm": self.peak_displacement_se_mm}


@dataclass(frozen=True)
class Calibration:
    objective: str = "relative"       # or "paper" (eq. 7: kN and mm mixed as printed)
    r2_threshold: float = 0.7
    tolerance_percent: float = 2.0
    iterations: int = 4
    holdout: int = 0                  # fresh packings for the held-out check (0: the ensemble's N)
    require_valid: bool = False       # exit 1 when the estimate is valid on fewer than 3 of 4
                                      # packings (VALID_FRACTION_REQUIRED)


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


# ---- validation ----------------------------------------------------------------------------

def _number(file, key, value, *, positive=False, nonnegative=False, lo=None, hi=None,
            integer=False, open_lo=False, open_hi=False, choices=None):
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


# field -> validator keywords; every field of these sections is optional (dataclass default)
_SECTION_RULES = {
    "specimen": (Specimen, {
        "diameter_mm": dict(positive=True), "thickness_mm": dict(positive=True),
        "radius_min_mm": dict(positive=True), "radius_max_mm": dict(positive=True),
        "porosity": dict(lo=0, hi=1, open_lo=True, open_hi=True),
        "density_kg_m3": dict(positive=True), "seed": dict(integer=True, nonnegative=True),
        "bond_gap_ratio": dict(nonnegative=True, hi=1.0),
        "ensemble": dict(integer=True, lo=1, hi=64)}),
    "loading": (Loading, {
        "platens": dict(choices=PLATENS),
        "jaw_radius_ratio": dict(lo=1, open_lo=True),
        "platen_speed_m_s": dict(positive=True), "transit_times": dict(positive=True),
        "drop_fraction": dict(lo=0, hi=1, open_lo=True, open_hi=True),
        "max_displacement_mm": dict(positive=True), "strip": None}),
    "numerics": (Numerics, {
        "timestep_factor": dict(positive=True), "local_damping": dict(lo=0, hi=1, open_hi=True),
        "bond_damping": dict(nonnegative=True, hi=1.0),
        "contact_restitution": dict(lo=0, hi=1, open_lo=True),
        "bond_types": dict(integer=True, lo=0), "output_every": dict(integer=True, lo=1),
        "wall_limit_s": dict(lo=1.0), "max_particles": dict(integer=True, lo=2)}),
}
_PARAMETER_RULES = {"E_c": dict(positive=True), "kn_ks": dict(positive=True),
                    "mu": dict(nonnegative=True), "sigma_c": dict(positive=True),
                    "tau_c": dict(positive=True)}
_TOP_KEYS = {"name", "specimen", "loading", "numerics", "initial", "steps", "fixed",
             "constraints", "target", "calibration"}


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
            raise StudyError(file, f"{name}.{key}", f"unknown key; known: {', '.join(rules)}")
        if key == "strip":
            values[key] = _strip(file, value)
        else:
            values[key] = _number(file, f"{name}.{key}", value, **rules[key])
    return cls(**values)


def _strip(file, raw) -> Strip | None:
    if raw is None:
        return None
    raw = _mapping(file, "loading.strip", raw)
    known = [f.name for f in fields(Strip)]
    for key in raw:
        if key not in known:
            raise StudyError(file, f"loading.strip.{key}", f"unknown key; known: "
                                                           f"{', '.join(known)}")
    for key in known:
        if key not in raw:
            raise StudyError(file, f"loading.strip.{key}", "missing required key")
    return Strip(**{k: _number(file, f"loading.strip.{k}", raw[k], positive=True)
                    for k in known})


def _parameters(file, section, raw, *, required, rules=None):
    raw = _mapping(file, section, raw)
    for key in raw:
        if key not in PARAMETERS:
            raise StudyError(file, f"{section}.{key}",
                             f"unknown microparameter; known: {', '.join(PARAMETERS)}")
    if required:
        for p in PARAMETERS:
            if p not in raw:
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


def _target(file, raw, folder: Path) -> Target | None:
    if raw is None:
        return None
    raw = _mapping(file, "target", raw)
    known = {*_TARGET_KEYS, "error_displacements_mm"}
    for key in raw:
        if key not in known:
            raise StudyError(file, f"target.{key}", f"unknown key; known: {', '.join(known)}")
    for key in ("peak_load_kN", "peak_displacement_mm"):
        if key not in raw:
            raise StudyError(file, f"target.{key}", "missing required key")
    curve = ()
    if raw.get("curve") is not None:
        if not isinstance(raw["curve"], str):
            raise StudyError(file, "target.curve", "must be a path to a CSV file")
        curve = read_curve_csv((folder / raw["curve"]).resolve(), file, "target.curve")
    errs = raw.get("error_displacements_mm") or []
    if not isinstance(errs, list):
        raise StudyError(file, "target.error_displacements_mm", "must be a list of numbers")
    load, load_se = _target_value(file, "target.peak_load_kN", raw["peak_load_kN"],
                                  raw.get("peak_load_sd_kN"), "target.peak_load_sd_kN")
    disp, disp_se = _target_value(file, "target.peak_displacement_mm",
                                  raw["peak_displacement_mm"], raw.get("peak_displacement_sd_mm"),
                                  "target.peak_displacement_sd_mm")
    displacement = raw.get("displacement", "specimen")
    if displacement not in DISPLACEMENTS:
        raise StudyError(file, "target.displacement", f"must be one of "
                         f"{', '.join(DISPLACEMENTS)}, got {displacement!r}")
    return Target(
        peak_load_kN=load, peak_displacement_mm=disp, curve=curve, displacement=displacement,
        error_displacements_mm=tuple(
            _number(file, f"target.error_displacements_mm[{i}]", v, positive=True)
            for i, v in enumerate(errs)),
        peak_load_se_kN=load_se, peak_displacement_se_mm=disp_se)


def _calibration(file, raw) -> Calibration:
    raw = _mapping(file, "calibration", raw)
    known = {f.name for f in fields(Calibration)}
    out = {}
    for key, value in raw.items():
        if key not in known:
            raise StudyError(file, f"calibration.{key}", f"unknown key; known: {', '.join(known)}")
        if key == "objective":
            if value not in ("relative", "paper"):
                raise StudyError(file, "calibration.objective",
                                 f"must be 'relative' or 'paper', got {value!r}")
            out[key] = value
        elif key in ("iterations", "holdout"):
            out[key] = _number(file, f"calibration.{key}", value, integer=True, lo=0)
        elif key == "require_valid":
            if not isinstance(value, bool):
                raise StudyError(file, "calibration.require_valid",
                                 f"must be true or false, got {value!r}")
            out[key] = value
        elif key == "r2_threshold":
            out[key] = _number(file, "calibration.r2_threshold", value, lo=0, hi=1)
        else:
            out[key] = _number(file, f"calibration.{key}", value, positive=True)
    return Calibration(**out)


# --set NAME=VALUE reaches every scalar field of the study by its dotted path (a bare
# microparameter is initial.NAME); these take text, calibration.require_valid true or false,
# the rest numbers
WORD_FIELDS = {"name", "loading.platens", "calibration.objective", "target.displacement",
               "target.curve"}
FLAG_FIELDS = {"calibration.require_valid"}
_TARGET_KEYS = ("peak_load_kN", "peak_displacement_mm", "peak_load_sd_kN",
                "peak_displacement_sd_mm", "displacement", "curve")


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
        if name == "name":
            raw["name"] = text
            continue
        section, _, key = name.rpartition(".")
        if key not in _settable(section):
            known = ", ".join(f"{section}.{k}" for k in _settable(section)) or (
                "a microparameter (" + ", ".join(PARAMETERS) + ") or a dotted field such as "
                "loading.platen_speed_m_s, target.peak_load_kN, calibration.tolerance_percent")
            raise StudyError(f"--set {item}", name, f"unknown name; known: {known}")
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
            raise StudyError(path, str(key), f"unknown key; known: {', '.join(sorted(_TOP_KEYS))}")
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


def _validate(path: Path, raw: dict, file_raw: dict) -> Study:
    name = raw.get("name", path.resolve().parent.name)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise StudyError(path, "name", "must be 1-64 characters of letters, digits, '_', '.', "
                                       f"'-', got {name!r}")
    specimen = _section(path, "specimen", raw.get("specimen"))
    if specimen.radius_min_mm > specimen.radius_max_mm:
        raise StudyError(path, "specimen.radius_min_mm", "radius range is backwards: "
                         f"radius_min_mm {specimen.radius_min_mm} > radius_max_mm "
                         f"{specimen.radius_max_mm}")
    if specimen.radius_max_mm * 4 > specimen.diameter_mm:
        raise StudyError(path, "specimen.radius_max_mm", "particles too large for the disc "
                         "(need diameter_mm >= 4 radius_max_mm)")
    loading = _section(path, "loading", raw.get("loading"))
    if loading.strip is not None and loading.strip.width_mm > specimen.diameter_mm:
        raise StudyError(path, "loading.strip.width_mm", f"{loading.strip.width_mm:g} mm is "
                         f"wider than the disc ({specimen.diameter_mm:g} mm)")
    numerics = _section(path, "numerics", raw.get("numerics"))
    if "initial" not in raw:
        raise StudyError(path, "initial", "missing required key")
    initial = Microparameters(**_parameters(path, "initial", raw["initial"], required=True))

    steps = _parameters(path, "steps", raw.get("steps"), required=False,
                        rules={p: {} for p in PARAMETERS})
    for p, v in steps.items():
        if v == 0:
            raise StudyError(path, f"steps.{p}", "step must not be zero")
        if v < 0:
            raise StudyError(path, f"steps.{p}", f"step must be positive, got {v}")
    fixed = _parameters(path, "fixed", raw.get("fixed"), required=False)
    # steps and fixed values are judged against the file's own initial values: a --set of
    # an initial value (e.g. mu=1.24 to run at the fixed value) must not make them invalid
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
    raw_constraints = raw.get("constraints") or []
    if not isinstance(raw_constraints, list):
        raise StudyError(path, "constraints", "must be a list of inequalities")
    constraints = tuple(parse_constraint(c, path, f"constraints[{i}]")
                        for i, c in enumerate(raw_constraints))
    return Study(path=path, name=name, specimen=specimen, loading=loading, numerics=numerics,
                 initial=initial, steps=steps, fixed=fixed, constraints=constraints,
                 target=_target(path, raw.get("target"), path.parent),
                 calibration=_calibration(path, raw.get("calibration")))
