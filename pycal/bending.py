"""The bending scene: a bonded beam on two rigid supports, loaded at mid-span or at two points.

The room of the flexural test (`scene: bending`): its deck (from `templates/in.bending.j2`),
the reading of its curve and its validity rule. The beam has EN 12390-5's proportions: depth d
(`specimen.depth_mm`, default 50 mm), span l = 3 d, length 4 d, packed as a rectangle of 4 d x d
with the study's particles. It rests on two rigid cylinders at x = +- l / 2 and is loaded by
rollers moving down (radius d / 5 each; the contacts are the jaws' rigid-wall law): one at
mid-span (`loading.load_points` 1, EN 12390-5's centre-point loading, the default) or two at
x = +- l / 6 (2, its two-point loading, the standard's reference method: a constant moment over
the middle third).

What a lab reads off it:
- `flexural_strength_MPa`: f_cf = 3 F l / (2 t d^2) at the peak load F (centre-point), or
  F l / (t d^2) (two-point; F the rollers' sum);
- `peak_displacement_mm`: the rollers' travel at the peak;
- `deflection_at_peak_mm`: the mid-span deflection on the beam's own bottom face (the discs
  there against those over the supports: the supports' and the roller's indentation left out);
- `midspan_stiffness_kN_per_mm`: load over that deflection, fitted from 10 to 50 % of the peak;
- `crack_start_x_mm`, `crack_start_y_mm`: where the first bonds broke (the median of the first
  FIRST_BONDS), about the beam's centre;
- `valid` (see `assess`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .compression import outline_m
from .curve import steadiness
from .figures import cov_text, mean_text, num
from .render import scene_context, write_scene_deck
from .specimen import Packing
from .study import Study
from .validity import EARLY_SAMPLES, loading_reasons

DECK_NAME = "in.bending"
TEMPLATE = "in.bending.j2"
CURVE_COLUMNS = ("displacement_mm", "load_kN", "top_kN", "bottom_kN", "kinetic_J",
                 "deflection_mm")
SPAN_OVER_DEPTH = 3.0         # EN 12390-5: span 3 d (of a beam 4 d long, declarations.py)
ROLLER_OVER_DEPTH = 0.2       # every cylinder's radius: d / 5 (10 mm on a 50 mm beam)
# per loading.load_points: the loading rollers' x over the span, and f_cf = FLEXURE_FACTOR F l /
# (t d^2) (beam theory's extreme-fibre stress at mid-span)
LOAD_X_OVER_SPAN = {1: (0.0,), 2: (-1 / 6, 1 / 6)}
FLEXURE_FACTOR = {1: 1.5, 2: 1.0}
# at two points the stop rule's drop counts only past this share of the expected travel: on
# the C35 beam's third packing the two rollers' first touch rang the beam (the rollers lost
# contact at samples 5-7) and its load fell 30 % below that touch's peak at 8 % of the
# expected travel, which stopped the run as a blow-up; its peak comes at 0.7-1.1 of it
TWO_POINT_DROP_AFTER_EXPECTED = 0.25
# the roller's travel at the peak is about DEFLECTION_LAW * sigma_c / E_c * l^2 / d (beam
# theory: f l^2 / (6 E d) at the flexural strength f; measured on decks/small-bending,
# docs/model.md "Three-point bending"): it sets the loading rate and the run's length. Two-point
# loading keeps it: its rollers travel 10 / 9 as far at one f (5 f l^2 / (27 E d)), but its f
# came 17 % lower on the C35 beam, within the law's measured spread (0.71-1.07)
DEFLECTION_LAW = 0.22
MAX_DISPLACEMENT_OVER_EXPECTED = 10.0
MAX_DISPLACEMENT_OVER_DEPTH = 0.1
GAUGE_HALF_WIDTH_OVER_RMAX = 2.0   # the deflection gauge's discs: within 2 r_max of x ...
FACE_DEPTH_OVER_RMAX = 2.0         # ... and of the bottom face
STIFFNESS_WINDOW = (0.1, 0.5)      # the mid-span stiffness: load over deflection in 10-50 %
# validity: the flexural crack starts on the tension face in the middle third of the span
FIRST_BONDS = 5               # the first five broken bonds locate the start
TENSION_FACE_RATIO = 0.0      # ... below the neutral axis (y < 0: the tension half)
MIDDLE_THIRD_RATIO = 1 / 6    # ... within l / 6 of mid-span


def depth_mm(study: Study) -> float:
    return study.specimen.height_mm


def load_points(study: Study) -> int:
    return study.loading.load_points or 1


def span_m(packing: Packing) -> float:
    """The support span: 3 d of the packed beam's depth."""
    return SPAN_OVER_DEPTH * outline_m(packing)[1]


def expected_peak_mm(study: Study) -> float:
    """The expected roller travel at the peak (the deck's `expected_mm`)."""
    m, d = study.initial, depth_mm(study)
    return DEFLECTION_LAW * m.sigma_c / (m.E_c * 1e3) * (SPAN_OVER_DEPTH * d) ** 2 / d


def _cylinder_touching(packing: Packing, x_c: float, radius: float, side: int) -> float:
    """The centre height of a cylinder of `radius` at x = x_c that touches the discs from above
    (side 1) or below (side -1) without overlapping any: disc i is outside it when its centre
    lies at least radius + r_i from the cylinder's."""
    dx, r = packing.x_m[:, 0] - x_c, packing.r_m
    near = np.abs(dx) < radius + r
    heights = packing.x_m[near, 1] + side * np.sqrt((radius + r[near]) ** 2 - dx[near] ** 2)
    return float(np.max(heights) if side > 0 else np.min(heights))


def deck_context(study: Study, packing: Packing) -> dict:
    """Everything the bending deck and its data file need, as numbers."""
    r_max = float(packing.r_m.max())
    width, depth = outline_m(packing)
    top, bottom = packing.platen_top_m, packing.platen_bottom_m
    span = span_m(packing)
    radius = ROLLER_OVER_DEPTH * depth
    max_mm = study.loading.max_displacement_mm or min(
        MAX_DISPLACEMENT_OVER_EXPECTED * expected_peak_mm(study),
        MAX_DISPLACEMENT_OVER_DEPTH * depth_mm(study))
    reach = max(0.1 * depth, max_mm * 1e-3 + 4 * r_max)
    margin = depth + 2 * radius
    # the loading rollers, each a region, a wall fix and a force of its own (union regions of
    # moving cylinders did not load the beam)
    rollers = [{"name": "roller" + (str(k + 1) if k else ""), "x_m": f * span,
                "y_m": _cylinder_touching(packing, f * span, radius, 1)}
               for k, f in enumerate(LOAD_X_OVER_SPAN[load_points(study)])]
    return {
        **scene_context(study, packing, DECK_NAME),
        "width_m": width, "height_m": depth, "span_m": span, "half_span_m": 0.5 * span,
        "roller_radius_m": radius, "rollers": rollers,
        "support_left_y_m": _cylinder_touching(packing, -0.5 * span, radius, -1),
        "support_right_y_m": _cylinder_touching(packing, 0.5 * span, radius, -1),
        "reach_half_width_m": radius + 4 * r_max,
        "near_top_m": top - reach, "near_bot_m": bottom + reach,
        "gauge_half_width_m": GAUGE_HALF_WIDTH_OVER_RMAX * r_max,
        "bottom_face_m": bottom + FACE_DEPTH_OVER_RMAX * r_max,
        "outline_half_width_m": 0.5 * width + 2 * r_max,
        "box_lo_m": -(0.5 * width + margin), "box_hi_m": 0.5 * width + margin,
        "box_y_lo_m": -(0.5 * depth + margin), "box_y_hi_m": 0.5 * depth + margin,
        "deflection_law": DEFLECTION_LAW, "max_over_expected": MAX_DISPLACEMENT_OVER_EXPECTED,
        "drop_after_expected": TWO_POINT_DROP_AFTER_EXPECTED,
        "max_over_depth": MAX_DISPLACEMENT_OVER_DEPTH,
    }


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.bending`, `specimen.data` and `bonds.lmp` into `folder`."""
    return write_scene_deck(study, packing, folder, TEMPLATE, deck_context(study, packing),
                            "bending")


def crack_start_mm(cracks: np.ndarray, first: int = FIRST_BONDS) -> tuple[float, float] | None:
    """Where the first `first` broken bonds lie (median x and y), or None without a broken
    bond. `cracks` rows: x_mm, y_mm, displacement_mm, mode."""
    if not len(cracks):
        return None
    earliest = cracks[np.argsort(cracks[:, 2], kind="stable")[:first]]
    return float(np.median(earliest[:, 0])), float(np.median(earliest[:, 1]))


def midspan_stiffness_kN_per_mm(curve: np.ndarray, peak: int) -> float | None:
    """Load over the bottom face's mid-span deflection, the slope of a line fitted to the rising
    curve between STIFFNESS_WINDOW of the peak load."""
    lo, hi = (f * curve[peak, 1] for f in STIFFNESS_WINDOW)
    rising = curve[: peak + 1]
    sel = (rising[:, 1] >= lo) & (rising[:, 1] <= hi)
    if sel.sum() < 3:
        return None
    return float(np.polyfit(rising[sel, 5], rising[sel, 1], 1)[0])


def assess(curve: np.ndarray, start: tuple[float, float] | None, depth: float, span: float,
           status: str, quasi_static: bool | None, early_samples: int = EARLY_SAMPLES) -> dict:
    """A valid bending test: a maximum after the first samples, quasi-static loading, and a
    crack that started on the tension face (in the bottom TENSION_FACE_RATIO of the depth) in
    the middle third of the span (at two-point loading, between the rollers). Lengths in mm,
    about the beam's centre."""
    out = {"valid": False, "invalid_reason": ""}
    if len(curve) < 2 or not np.all(np.isfinite(curve[:, :2])):
        out["invalid_reason"] = "no load curve"
        return out
    reasons = []
    if status != "ok":
        reasons.append(f"the run ended {status}: no flexural failure")
    if start is None:
        if status == "ok":
            reasons.append("the load fell with no bond broken (a slip, not a crack)")
    else:
        x, y = start
        if y > -TENSION_FACE_RATIO * depth:
            reasons.append(f"the first bonds broke at y = {y:.3g} mm, not on the tension face "
                           f"(a valid test starts below y = {-TENSION_FACE_RATIO * depth:.3g} mm)")
        if abs(x) > MIDDLE_THIRD_RATIO * span:
            reasons.append(f"the first bonds broke at x = {x:.3g} mm, outside the middle third "
                           f"of the span (within {MIDDLE_THIRD_RATIO * span:.3g} mm of mid-span)")
    reasons += loading_reasons(curve, quasi_static, early_samples, "beam", "roller and supports",
                               "raise loading.transit_times")
    out["valid"] = not reasons
    out["invalid_reason"] = "; ".join(reasons)
    return out


def read_result(curve: np.ndarray, cracks: np.ndarray, study: Study, packing: Packing,
                status: str) -> dict:
    """What a lab reads off the curve and the crack map (cracks' x, y about the centre)."""
    _, depth_m = outline_m(packing)
    span = span_m(packing)
    empty = {"peak_load_kN": None, "peak_displacement_mm": None, "flexural_strength_MPa": None,
             "deflection_at_peak_mm": None, "midspan_stiffness_kN_per_mm": None,
             "crack_start_x_mm": None, "crack_start_y_mm": None}
    if len(curve) == 0 or not np.all(np.isfinite(curve[:, :2])):
        return {**empty, **assess(curve, None, depth_m * 1e3, span * 1e3, status, None)}
    peak = int(np.argmax(curve[:, 1]))
    steady = steadiness(curve, peak)
    start = crack_start_mm(cracks)
    force_n = curve[peak, 1] * 1e3
    return {
        "peak_load_kN": float(curve[peak, 1]), "peak_displacement_mm": float(curve[peak, 0]),
        "flexural_strength_MPa": float(FLEXURE_FACTOR[load_points(study)] * force_n * span
                                       / (packing.thickness_m * depth_m**2) / 1e6),
        "deflection_at_peak_mm": float(curve[peak, 5]),
        "midspan_stiffness_kN_per_mm": midspan_stiffness_kN_per_mm(curve, peak), **steady,
        "crack_start_x_mm": None if start is None else start[0],
        "crack_start_y_mm": None if start is None else start[1],
        "span_mm": span * 1e3, "depth_mm": depth_m * 1e3,
        **assess(curve, start, depth_m * 1e3, span * 1e3, status, steady["quasi_static"]),
    }


def peak_text(result: dict) -> str:
    """A run's (or an ensemble member's) figures at the peak, as `pycal run` prints them."""
    return (f"flexural strength {num(result['flexural_strength_MPa'])} MPa at "
            f"{num(result['peak_displacement_mm'])} mm, mid-span deflection "
            f"{num(result['deflection_at_peak_mm'])} mm")


def ensemble_text(result: dict) -> str:
    """An ensemble's mean figures, as `pycal run` prints them."""
    return (f"flexural strength {mean_text(result, 'flexural_strength_MPa', 'MPa')} (se; CoV "
            f"{cov_text(result['peak_load_cov'])})")
