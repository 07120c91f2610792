"""The direct tension scene: the compression scene's rectangle, its ends glued to rigid grips.

The room of the direct tension test (`scene: tension`): its deck (from
`templates/in.tension.j2`), the reading of its curve and its validity rule. The specimen is the
rectangle of the compression scene (the same specimen keys give the same packing); the discs
whose centres lie within `loading.grip_length_mm` of either end (default H / 10) move with a rigid
grip, and the grips move apart at constant speed (the DEM convention for a direct tension test
with glued end plates). The load is the pull of the specimen on a grip's discs.

What a lab reads off it:
- `tensile_strength_MPa`: the peak load over the section W t;
- `peak_displacement_mm`: the grips' separation at the peak;
- `youngs_modulus_GPa` and `poisson_ratio`: the secant modulus and the lateral contraction over
  the axial extension at half the peak, on the specimen's own gauges away from the grips (two
  bands of discs at y = +- H / 4, as in the compression scene);
- `crack_y_mm`: where the crack crossed: the median height of the bonds that broke after the
  peak (the failure), about the specimen's centre;
- `valid` (see `assess`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .compression import elastic_figures, gauge_context, outline_m
from .curve import steadiness
from .figures import cov_text, mean_text, num
from .render import scene_context, write_scene_deck
from .specimen import Packing
from .study import Study
from .validity import EARLY_SAMPLES, loading_reasons

DECK_NAME = "in.tension"
TEMPLATE = "in.tension.j2"
CURVE_COLUMNS = ("displacement_mm", "load_kN", "top_kN", "bottom_kN", "kinetic_J",
                 "axial_strain", "lateral_strain")
# the grips' separation at the peak is about STRAIN_LAW * sigma_c / E_c of the height (sigma_c
# and E_c in MPa; measured on decks/small-tension, docs/model.md "Direct tension"): it sets the
# loading rate and the run's length
STRAIN_LAW = 0.7
MAX_DISPLACEMENT_OVER_EXPECTED = 10.0
MAX_DISPLACEMENT_OVER_HEIGHT = 0.05     # past 5 % of the height a tension specimen is in pieces
GRIP_OVER_HEIGHT = 0.1        # the default grip length: H / 10 at each end
# the gauges and the box are the compression scene's (compression.gauge_context)
# validity: a valid test breaks in the middle half of the free length between the grips (the
# gauge length a lab's extensometer spans), away from the grips' stress concentration
CRACK_BAND_RATIO = 0.25       # |crack_y| <= 0.25 of the free length: its middle half


def grip_length_mm(study: Study) -> float:
    g = study.loading.grip_length_mm
    return GRIP_OVER_HEIGHT * study.specimen.height_mm if g is None else g


def expected_peak_mm(study: Study) -> float:
    """The expected grip separation at the peak (the deck's `expected_mm`)."""
    m = study.initial
    return STRAIN_LAW * m.sigma_c / (m.E_c * 1e3) * study.specimen.height_mm


def deck_context(study: Study, packing: Packing) -> dict:
    """Everything the tension deck and its data file need, as numbers: the compression
    scene's gauges and box, and the grips."""
    grip = grip_length_mm(study) * 1e-3
    return {
        **scene_context(study, packing, DECK_NAME), **gauge_context(packing),
        "grip_m": grip, "grip_top_m": packing.platen_top_m - grip,
        "grip_bot_m": packing.platen_bottom_m + grip, "strain_law": STRAIN_LAW,
        "max_over_expected": MAX_DISPLACEMENT_OVER_EXPECTED,
        "max_over_height": MAX_DISPLACEMENT_OVER_HEIGHT,
    }


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.tension`, `specimen.data` and `bonds.lmp` into `folder`."""
    return write_scene_deck(study, packing, folder, TEMPLATE, deck_context(study, packing),
                            "tension")


def crack_y_mm(cracks: np.ndarray, peak_mm: float) -> float | None:
    """Where the crack crossed: the median y of the bonds broken after the peak (the failure;
    all broken bonds when none broke after it), about the centre. None without a broken bond.
    `cracks` rows: x_mm, y_mm, displacement_mm, mode."""
    if not len(cracks):
        return None
    after = cracks[cracks[:, 2] > peak_mm]
    return float(np.median((after if len(after) else cracks)[:, 1]))


def assess(curve: np.ndarray, crack_mm: float | None, free_length_mm: float, status: str,
           quasi_static: bool | None, band_ratio: float = CRACK_BAND_RATIO,
           early_samples: int = EARLY_SAMPLES) -> dict:
    """A valid direct tension test: a maximum after the first samples, quasi-static loading,
    and a crack that crossed the middle half of the free length (|crack_y| <= band_ratio x
    the free length between the grips)."""
    out = {"valid": False, "invalid_reason": ""}
    if len(curve) < 2 or not np.all(np.isfinite(curve[:, :2])):
        out["invalid_reason"] = "no load curve"
        return out
    reasons = []
    if status != "ok":
        reasons.append(f"the run ended {status}: no tensile failure")
    if crack_mm is None:
        if status == "ok":
            reasons.append("the load fell with no bond broken (a slip, not a crack)")
    elif abs(crack_mm) > band_ratio * free_length_mm:
        reasons.append(f"the crack crossed at y = {crack_mm:.3g} mm, outside the middle half of "
                       f"the {free_length_mm:.3g} mm between the grips (a valid test breaks "
                       f"within {band_ratio * free_length_mm:.3g} mm of the centre, away from "
                       "the grips)")
    reasons += loading_reasons(curve, quasi_static, early_samples, "specimen", "grips",
                               "raise loading.transit_times")
    out["valid"] = not reasons
    out["invalid_reason"] = "; ".join(reasons)
    return out


def read_result(curve: np.ndarray, cracks: np.ndarray, study: Study, packing: Packing,
                status: str) -> dict:
    """What a lab reads off the curve and the crack map (cracks' y about the centre)."""
    width, height_m = outline_m(packing)
    section_m2 = width * packing.thickness_m
    free_mm = height_m * 1e3 - 2 * grip_length_mm(study)
    empty = {"peak_load_kN": None, "peak_displacement_mm": None, "tensile_strength_MPa": None,
             "youngs_modulus_GPa": None, "poisson_ratio": None, "crack_y_mm": None}
    if len(curve) == 0 or not np.all(np.isfinite(curve[:, :2])):
        return {**empty, **assess(curve, None, free_mm, status, None)}
    peak = int(np.argmax(curve[:, 1]))
    steady = steadiness(curve, peak)
    crack = crack_y_mm(cracks, float(curve[peak, 0]))
    return {
        "peak_load_kN": float(curve[peak, 1]), "peak_displacement_mm": float(curve[peak, 0]),
        "tensile_strength_MPa": float(curve[peak, 1] * 1e3 / section_m2 / 1e6),
        **elastic_figures(curve, section_m2, peak=peak), **steady, "crack_y_mm": crack,
        "free_length_mm": free_mm, "specimen_width_mm": width * 1e3,
        "specimen_height_mm": height_m * 1e3,
        **assess(curve, crack, free_mm, status, steady["quasi_static"]),
    }


def peak_text(result: dict) -> str:
    """A run's (or an ensemble member's) figures at the peak, as `pycal run` prints them."""
    return (f"tensile strength {num(result['tensile_strength_MPa'])} MPa at "
            f"{num(result['peak_displacement_mm'])} mm, E "
            f"{num(result['youngs_modulus_GPa'])} GPa, crack at y = "
            f"{num(result['crack_y_mm'])} mm")


def ensemble_text(result: dict) -> str:
    """An ensemble's mean figures, as `pycal run` prints them."""
    return (f"tensile strength {mean_text(result, 'tensile_strength_MPa', 'MPa')} (se; CoV "
            f"{cov_text(result['peak_load_cov'])}), E "
            f"{mean_text(result, 'youngs_modulus_GPa', 'GPa')}")
