"""The compression scene: a quasi-2D rectangle of bonded discs between flat rigid platens.

The room of the uniaxial compression test (`scene: compression`): its deck (from
`templates/in.compression.j2`), the reading of its curve and its validity rule. It shares the
particles, the bond and contact mapping, the numerics, the store and the ensembles with the
Brazilian test (`run.py` drives both through `scene.py`).

What a lab reads off it, at the maximum load before the specimen splits open (`peak_index`):
- `peak_stress_MPa`: the unconfined compressive strength, load over the specimen's section W t;
- `axial_strain_at_peak`: the platens' travel over the specimen's height (a lab's LVDT across
  the platens; the gauges below are taken apart by the failure at the peak itself: on the
  small rectangle they read -0.005 to 0.012 there);
- `youngs_modulus_GPa`: the secant modulus at half the peak stress (ASTM C469 takes the chord to
  40 %; a bonded model has no seating to skip), stress over the specimen's own axial strain
  there, from a gauge between two bands of discs at y = +- GAUGE_AT H (away from the platens,
  as an extensometer on the middle of a cylinder); void (with `poisson_ratio`) when more than
  GAUGE_DAMAGE_SHARE of the gauge length's bonds broke before that point
  (`gauge_damage_share`): then cracking, not elasticity, sets the reading;
- `poisson_ratio`: the lateral gauge's strain (the sides of the middle third of the height) over
  the axial one at that same point;
- `failure_mode` and `valid` (see `assess`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .curve import steadiness
from .figures import cov_text, mean_text, num
from .render import scene_context, write_scene_deck
from .specimen import Packing
from .study import Study
from .validity import EARLY_SAMPLES, loading_reasons

DECK_NAME = "in.compression"
TEMPLATE = "in.compression.j2"
CURVE_COLUMNS = ("displacement_mm", "load_kN", "top_kN", "bottom_kN", "kinetic_J",
                 "axial_strain", "lateral_strain")
# the axial strain at the peak is about STRAIN_LAW * sigma_c / E_c (sigma_c in MPa, E_c in MPa;
# measured on decks/small-compression and the C35 rectangle, docs/model.md "Compression"): it
# sets the loading rate and the run's length
STRAIN_LAW = 1.9
# a moment factor beta below 1 lets the bonds bend further before they break: the strain at the
# peak grows about as beta^-BETA_EXPONENT (small rectangle, sigma_c 10, tau_c 110, seeds 1-2:
# x 2.0, 3.9, 5.4 at beta 0.5, 0.25, 0.1), at most to SHEAR_CAP tau_c / sigma_c, where shear
# takes over (docs/model.md "The moment factor"); never below the law at beta 1
BETA_EXPONENT = 0.75
SHEAR_CAP = 0.8
MAX_DISPLACEMENT_OVER_EXPECTED = 10.0
MAX_DISPLACEMENT_OVER_HEIGHT = 0.1      # past 10 % of the height a specimen is rubble
# the load's drop ends a run only past a quarter of the expected peak's travel: before, the flat
# platens bear on a few discs, whose first breaks can shed 30 % of a small load (seen: a 0.6 MPa
# "peak" of a 40 MPa specimen)
STOP_AFTER_EXPECTED = 0.25
GAUGE_AT = 0.25               # axial gauge bands at y = +- H / 4: a gauge length of H / 2
GAUGE_HALF_BAND_OVER_RMAX = 1.5   # each band holds the discs within 1.5 r_max of its line
SIDE_DEPTH_OVER_RMAX = 2.0    # lateral gauge: discs within 2 r_max of a side ...
SIDE_HALF_HEIGHT_RATIO = 1 / 6  # ... in the middle third of the height
BOX_MARGIN_OVER_HEIGHT = 1.0  # the box reaches H beyond the sides and the platens: fragments fly
MODULUS_AT = 0.5              # the secant modulus and Poisson's ratio at half the peak stress
# a gauge length (the axial bands and what lies between them) that lost more than this share
# of its bonds before half the peak stress reads no elastic figures: E and nu of that packing
# are void (its strength still counts). On 90 C35 rectangles of c35-joint's store, nu read at
# half the peak rose over nu at a quarter by +0.002 up to 0.5 % of the gauge length's bonds
# broken, +0.027 at 1-2 %, +0.067 at 2-4 % and +0.22 beyond (E fell 0.1, 1.2, 2.6 and 4.5 %):
# past 2 % the reading drifts by more than a packing's own scatter of nu (about 0.02-0.03),
# since cracking, not elasticity, sets it (docs/measurements.md "The compression gauge")
GAUGE_DAMAGE_SHARE = 0.02
# once the lateral gauge reads more than SPLIT_POISSON times the axial one (an intact solid stays
# below 0.5) the middle of the specimen has split open; what carries load after that is columns
# between the platens, which in 2D can load on far past the split: 19 of 47 runs of the moment
# map did, to 1.04-2.3 times the load at the split (a C35 rectangle at beta 0.25: split at
# 90 kN, then 253 kN). The ratio jumps from below 0.3 to above 1 within a few samples, so the
# exact bound between 0.5 and 1 hardly matters. The peak is the maximum before that sample, and
# the deck ends the run there (it cost 2-5 times the steps to load the columns on).
SPLIT_POISSON = 1.0

# validity: a valid test fails through the specimen, not by crushing at a platen end
END_ZONE_RATIO = 0.1          # the end zones: within 0.1 H of either platen (0.2 H of 1.0 H)
END_CRUSH_SHARE = 0.5         # ... holding more than half of the broken bonds is an end crush
                              # (damage spread evenly would put 20 % there)


@dataclass(frozen=True)
class Rules:
    """The validity rule's numbers (the module's constants by default)."""

    end_zone_ratio: float = END_ZONE_RATIO
    end_crush_share: float = END_CRUSH_SHARE
    early_samples: int = EARLY_SAMPLES


RULES = Rules()


def beta_gain(m) -> float:
    """How far a moment factor below 1 raises the expected peak (the deck's `beta_gain`):
    beta^-BETA_EXPONENT, at most SHEAR_CAP tau_c / sigma_c, at least 1 (exactly 1 at beta 1)."""
    return max(1.0, min(m.beta ** -BETA_EXPONENT, SHEAR_CAP * m.tau_c / m.sigma_c))


def expected_peak_mm(study: Study) -> float:
    """The expected platen travel at the peak (the deck's `expected_mm`)."""
    m = study.initial
    return STRAIN_LAW * m.sigma_c * beta_gain(m) / (m.E_c * 1e3) * study.specimen.height_mm


def outline_m(packing: Packing) -> tuple[float, float]:
    """The packed rectangle's width and height: its discs' extent (the platens touch its top
    and bottom discs)."""
    x, r = packing.x_m[:, 0], packing.r_m
    return float(np.max(x + r) - np.min(x - r)), packing.platen_top_m - packing.platen_bottom_m


def platen_mu(study: Study) -> float:
    f = study.loading.platen_friction
    return study.initial.mu if f is None else f


def gauge_context(packing: Packing) -> dict:
    """The rectangle's outline, its own gauges (the axial bands at y = +- GAUGE_AT H, the sides
    of the middle third of the height) and the box round it, as the deck needs them (the
    tension scene reads the same gauges)."""
    x, r = packing.x_m[:, 0], packing.r_m
    r_max = float(r.max())
    width, height = outline_m(packing)
    centre = 0.5 * (packing.platen_top_m + packing.platen_bottom_m)
    band = GAUGE_HALF_BAND_OVER_RMAX * r_max
    gauge = GAUGE_AT * height
    half_w = 0.5 * width + BOX_MARGIN_OVER_HEIGHT * height
    half_h = (0.5 + BOX_MARGIN_OVER_HEIGHT) * height
    return {
        "width_m": width, "height_m": height, "gauge_at": GAUGE_AT,
        "gauge_top_lo_m": centre + gauge - band, "gauge_top_hi_m": centre + gauge + band,
        "gauge_bot_lo_m": centre - gauge - band, "gauge_bot_hi_m": centre - gauge + band,
        "side_half_height_m": SIDE_HALF_HEIGHT_RATIO * height,
        "left_side_m": float(np.min(x - r)) + SIDE_DEPTH_OVER_RMAX * r_max,
        "right_side_m": float(np.max(x + r)) - SIDE_DEPTH_OVER_RMAX * r_max,
        "outline_half_width_m": 0.5 * width + SIDE_DEPTH_OVER_RMAX * r_max,
        "box_lo_m": -half_w, "box_hi_m": half_w, "box_y_lo_m": -half_h, "box_y_hi_m": half_h}


def deck_context(study: Study, packing: Packing) -> dict:
    """Everything the compression deck and its data file need, as numbers."""
    r_max = float(packing.r_m.max())
    top, bottom = packing.platen_top_m, packing.platen_bottom_m
    height = outline_m(packing)[1]
    max_mm = study.loading.max_displacement_mm or min(
        MAX_DISPLACEMENT_OVER_EXPECTED * expected_peak_mm(study),
        MAX_DISPLACEMENT_OVER_HEIGHT * study.specimen.height_mm)
    reach = max(0.1 * height, max_mm * 1e-3 + 4 * r_max)
    return {
        **scene_context(study, packing, DECK_NAME), **gauge_context(packing),
        "platen_top_m": top, "platen_bottom_m": bottom,
        "near_top_m": top - reach, "near_bot_m": bottom + reach,
        "platen_mu": platen_mu(study), "strain_law": STRAIN_LAW,
        "stop_after": STOP_AFTER_EXPECTED, "split_poisson": SPLIT_POISSON,
        "beta_exponent": BETA_EXPONENT, "shear_cap": SHEAR_CAP,
        "max_over_expected": MAX_DISPLACEMENT_OVER_EXPECTED,
        "max_over_height": MAX_DISPLACEMENT_OVER_HEIGHT,
    }


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.compression`, `specimen.data` and `bonds.lmp` into `folder`."""
    return write_scene_deck(study, packing, folder, TEMPLATE, deck_context(study, packing),
                            "compression")


def split_index(curve: np.ndarray, from_mm: float = 0.0) -> int | None:
    """The first sample where the lateral gauge's strain exceeds SPLIT_POISSON times the axial
    one (None if none does). Only samples past `from_mm` of platen travel count (a quarter of
    the expected peak's, as for the drop: before, the platens bear on a few discs and the gauges
    read noise about zero; seen: a 0.6 MPa "peak" of a 52 MPa specimen), and never the first
    EARLY_SAMPLES."""
    k = np.arange(len(curve))
    opened = np.flatnonzero((curve[:, 6] > SPLIT_POISSON * curve[:, 5]) & (k >= EARLY_SAMPLES)
                            & (curve[:, 0] >= from_mm))
    return int(opened[0]) if len(opened) else None


def split_from_mm(study: Study) -> float:
    """The platen travel from which a split counts: a quarter of the expected peak's."""
    return STOP_AFTER_EXPECTED * expected_peak_mm(study)


def split_open(curve: np.ndarray, study: Study) -> bool:
    """Whether the specimen split open (its failure: the deck ends the run there)."""
    return split_index(curve, split_from_mm(study)) is not None


def peak_index(curve: np.ndarray, from_mm: float = 0.0) -> int:
    """The sample of the compressive strength: the maximum load up to the split
    (`split_index`), or of the whole curve if it never splits."""
    end = split_index(curve, from_mm)
    return int(np.argmax(curve[: (len(curve) - 1 if end is None else end) + 1, 1]))


def first_reaching(curve: np.ndarray, at: float, peak: int) -> int | None:
    """The first sample whose load reaches `at` of the load at sample `peak` (None if none
    before it)."""
    above = np.flatnonzero(curve[: peak + 1, 1] >= at * curve[peak, 1])
    return int(above[0]) if len(above) else None


def elastic_figures(curve: np.ndarray, section_m2: float, at: float = MODULUS_AT,
                    peak: int | None = None) -> dict:
    """The secant modulus (GPa) and Poisson's ratio where the rising curve first reaches `at`
    of its peak load (sample `peak`, default the curve's maximum), interpolated between samples
    (curve columns as CURVE_COLUMNS)."""
    peak = int(np.argmax(curve[:, 1])) if peak is None else peak
    level = at * curve[peak, 1]
    k = first_reaching(curve, at, peak)
    if not k:           # never there, or already at the first sample: nothing to interpolate
        return {"youngs_modulus_GPa": None, "poisson_ratio": None}
    f0, f1 = curve[k - 1, 1], curve[k, 1]
    w = (level - f0) / (f1 - f0) if f1 > f0 else 1.0
    axial = curve[k - 1, 5] + w * (curve[k, 5] - curve[k - 1, 5])
    lateral = curve[k - 1, 6] + w * (curve[k, 6] - curve[k - 1, 6])
    if axial <= 0:
        return {"youngs_modulus_GPa": None, "poisson_ratio": None}
    stress = level * 1e3 / section_m2
    return {"youngs_modulus_GPa": float(stress / axial / 1e9),
            "poisson_ratio": float(lateral / axial)}


def gauge_damage_share(curve: np.ndarray, cracks: np.ndarray, packing: Packing,
                       at: float = MODULUS_AT, peak: int | None = None) -> float | None:
    """The share of the gauge length's bonds (midpoints between the outer edges of the two
    axial bands) broken before the curve first reaches `at` of its peak load (cracks' y about
    the specimen's centre, their displacement the platens'). None when the curve never gets
    there."""
    peak = int(np.argmax(curve[:, 1])) if peak is None else peak
    k = first_reaching(curve, at, peak)
    if k is None:
        return None
    context = gauge_context(packing)
    centre = 0.5 * (packing.platen_top_m + packing.platen_bottom_m)
    lo_mm = (context["gauge_bot_lo_m"] - centre) * 1e3
    hi_mm = (context["gauge_top_hi_m"] - centre) * 1e3
    y = packing.x_m[:, 1]
    mid_mm = (0.5 * (y[packing.bonds[:, 0]] + y[packing.bonds[:, 1]]) - centre) * 1e3
    in_gauge = int(np.sum((mid_mm >= lo_mm) & (mid_mm <= hi_mm)))
    if not in_gauge:
        return None
    broken = 0
    if len(cracks):
        early = cracks[:, 2] <= curve[k, 0]
        broken = int(np.sum(early & (cracks[:, 1] >= lo_mm) & (cracks[:, 1] <= hi_mm)))
    return broken / in_gauge


def assess(curve: np.ndarray, cracks: np.ndarray, height_mm: float, status: str,
           quasi_static: bool | None, rules: Rules = RULES) -> dict:
    """A valid compression test: a maximum after the first samples, quasi-static loading, and
    a failure through the specimen: at most `end_crush_share` of the bonds broken by the end of
    the run lie in the end zones (within `end_zone_ratio` H of a platen). `cracks` rows:
    x_mm, y_mm, displacement_mm, mode; y about the specimen's centre."""
    out = {"valid": False, "invalid_reason": "", "failure_mode": "none", "end_share": None}
    if len(curve) < 2 or not np.all(np.isfinite(curve[:, :2])):
        out["invalid_reason"] = "no load curve"
        return out
    reasons = []
    if status != "ok":
        reasons.append(f"the run ended {status}: no compressive failure")
    if len(cracks):
        ends = np.abs(cracks[:, 1]) >= (0.5 - rules.end_zone_ratio) * height_mm
        share = float(ends.mean())
        out["end_share"] = share
        out["failure_mode"] = "end_crush" if share > rules.end_crush_share else "through"
        if share > rules.end_crush_share:
            reasons.append(f"crushed at a platen end: {share:.0%} of the broken bonds lie within "
                           f"{rules.end_zone_ratio:g} H of a platen (a valid test fails through "
                           f"the specimen: at most {rules.end_crush_share:.0%})")
    elif status == "ok":
        reasons.append("the load fell with no bond broken (a slip, not a failure)")
    reasons += loading_reasons(curve, quasi_static, rules.early_samples, "specimen", "platens",
                               "raise loading.transit_times")
    out["valid"] = not reasons
    out["invalid_reason"] = "; ".join(reasons)
    return out


def peak_reading(curve: np.ndarray, cracks: np.ndarray, study: Study, packing: Packing,
                 status: str) -> tuple[dict, int | None]:
    """What a lab reads at the peak (the strength, the travel, the steadiness, the validity:
    every scene that loads this rectangle between platens), and the peak's sample (None: no
    curve)."""
    width, height_m = outline_m(packing)
    section_m2 = width * packing.thickness_m
    empty = {"peak_load_kN": None, "peak_displacement_mm": None, "peak_stress_MPa": None,
             "axial_strain_at_peak": None}
    if len(curve) == 0 or not np.all(np.isfinite(curve[:, :2])):
        return {**empty, **assess(curve, cracks, height_m * 1e3, status, None)}, None
    peak = peak_index(curve, split_from_mm(study))
    steady = steadiness(curve, peak)
    return {
        "peak_load_kN": float(curve[peak, 1]), "peak_displacement_mm": float(curve[peak, 0]),
        "peak_stress_MPa": float(curve[peak, 1] * 1e3 / section_m2 / 1e6),
        "axial_strain_at_peak": float(curve[peak, 0] * 1e-3 / height_m), **steady,
        "specimen_width_mm": width * 1e3, "specimen_height_mm": height_m * 1e3,
        **assess(curve, cracks, height_m * 1e3, status, steady["quasi_static"]),
    }, peak


def read_result(curve: np.ndarray, cracks: np.ndarray, study: Study, packing: Packing,
                status: str) -> dict:
    """What a lab reads off the curve and the crack map (cracks' y about the centre): the
    peak's figures and the elastic ones below it."""
    out, peak = peak_reading(curve, cracks, study, packing, status)
    if peak is None:
        return {**out, "youngs_modulus_GPa": None, "poisson_ratio": None}
    width, _ = outline_m(packing)
    elastic = elastic_figures(curve, width * packing.thickness_m, peak=peak)
    damage = gauge_damage_share(curve, cracks, packing, peak=peak)
    if damage is not None and damage > GAUGE_DAMAGE_SHARE:
        elastic = {"youngs_modulus_GPa": None, "poisson_ratio": None}
    return {**out, **elastic, "gauge_damage_share": damage}


def peak_text(result: dict) -> str:
    """A run's (or an ensemble member's) figures at the peak, as `pycal run` prints them."""
    damage = result.get("gauge_damage_share")
    cracked = (f" (its gauge length had lost {damage:.1%} of its bonds by half the peak: no "
               "elastic reading)" if result.get("youngs_modulus_GPa") is None
               and damage is not None else "")
    return (f"UCS {num(result['peak_stress_MPa'])} MPa at axial strain "
            f"{num(result['axial_strain_at_peak'])}, E {num(result['youngs_modulus_GPa'])}"
            f" GPa, Poisson's ratio {num(result['poisson_ratio'])}{cracked}")


def ensemble_text(result: dict) -> str:
    """An ensemble's mean figures, as `pycal run` prints them."""
    return (f"UCS {mean_text(result, 'peak_stress_MPa', 'MPa')} (se; CoV "
            f"{cov_text(result['peak_load_cov'])}), E "
            f"{mean_text(result, 'youngs_modulus_GPa', 'GPa')}, Poisson's ratio "
            f"{mean_text(result, 'poisson_ratio')}")
