"""Was the simulated test a valid Brazilian test? The question a lab asks of its specimen.

A Brazilian test measures tensile strength only when the disc splits along the loaded
diameter from a crack that starts near the centre (ISRM 1978 suggested method; ASTM D3967,
C496). A crack that starts at a jaw and grows inward, or a crush under a platen, gives a load
that is not the splitting load; Navidtehrani et al. (2022, "Griffith-based analysis of crack
initiation location in a Brazilian test") show that initiation moves off centre more often than
the standards assume, so pycal locates it in every run instead of assuming it:

1. The splitting failure: the maximum load. The first FIRST_EVENT_BONDS bonds to break from the
   sample before the maximum on (in the order they broke) are where the crack that split the
   disc started; their median position is the initiation point. Damage before it (a crush
   under a jaw that the disc survived, reported as the first 5 % drop) does not decide it.
   (The median of every bond broken in the drop was tried first: a split runs 20-30 mm in one
   sample, so it pointed where the crack went; the first 5 % drop was tried next: it took an
   early local crush, which the disc outlived by 2-6 times the load, for the failure.)
2. Near the centre: the initiation point lies within the centre band along the loaded
   diameter. Through packing strips the load is spread over a known arc (half-angle
   asin(w / D)), and the band is where the elastic field of that arc (Hondros 1959) still
   puts the disc in tension across the diameter: a crack that starts there opens under the
   splitting tension; past it the contact compresses the disc both ways. For the ASTM
   strip on the C35 disc (25 mm on 100 mm) that is 0.70 R, for a 15 mm strip 0.78 R. Over
   64 packings of the demo (docs/measurements.md), the peak load did not depend on where
   the crack started (correlation -0.02 between load and start), so the R / 2 used before
   rejected tests of the same load as the valid ones.
   Without strips the contact arc is not known before the run, and the band is R / 2
   (CENTRE_BAND_RATIO): with flat platens every first failure was at a platen; with jaws
   most started inside R / 2 (docs/model.md "Validity", 12 C35 packings).
3. Along the diameter: by the end of the run, broken bonds in the band |x| < R / 4 around the
   loaded diameter fill at least SPLIT_COVERAGE of ten equal slices of its height (a through
   split, not a crack that wandered off to one side).
A run that is not quasi-static, or whose maximum comes in the first samples, is no test.

A disc that split through (broken bonds fill SPLIT_COVERAGE of the band's slices) and whose
halves, wedged in curved jaws, then carried HALVES_RELOAD_RATIO times the load it split at is
read up to its split (`splitting_window`), as a lab stops at the split: the halves' maximum is
no splitting load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .optimize import Z95

FIRST_DROP = 0.05          # the first failure: load 5 % below its running maximum
FIRST_EVENT_BONDS = 5      # at least this many bonds locate the first failure
CENTRE_BAND_RATIO = 0.5    # without strips: initiation within R / 2 of the centre
DIAMETER_BAND_RATIO = 0.25  # the loaded-diameter band: |x| < R / 4
SPLIT_SLICES = 10
SPLIT_COVERAGE = 0.8       # slices of the band that must hold broken bonds
EARLY_SAMPLES = 10         # a maximum this early means the jaws never loaded the disc
# the halves of a disc that split through carried this many times its load before the split:
# the test is read up to the split. Over 486 stored Brazilian runs (two demos, c35-joint on 16
# packings, the battery) the maximum over the load before the through-split was 1.00-1.14 in
# valid tests (the band cracks just before the final split) and 1.20-1.22 in two invalid ones;
# once it was 4.34 (c35-joint's held-out seed 32 at beta 0.1: 114.5 kN after a split at 26.6 kN)
HALVES_RELOAD_RATIO = 1.5


@dataclass(frozen=True)
class Rules:
    """The validity rule's numbers. A run's verdict takes the module's constants with its own
    centre band (`centre_band_ratio` of its strips, brazilian.validity_rules); other values
    serve the sensitivity table (benchmarks/validity_sensitivity.py) only."""

    first_event_bonds: int = FIRST_EVENT_BONDS
    centre_band_ratio: float = CENTRE_BAND_RATIO
    diameter_band_ratio: float = DIAMETER_BAND_RATIO
    split_slices: int = SPLIT_SLICES
    split_coverage: float = SPLIT_COVERAGE
    early_samples: int = EARLY_SAMPLES


RULES = Rules()


def hondros_tension(rho: float, half_angle_rad: float) -> float:
    """Hondros's (1959) stress across the loaded diameter at rho = |y| / R of a disc pressed by a
    uniform pressure p over two opposite arcs of half-angle alpha, in units of 2 p / pi
    (tension positive)."""
    a, r2 = half_angle_rad, rho * rho
    return ((1 - r2) * math.sin(2 * a) / (1 - 2 * r2 * math.cos(2 * a) + r2 * r2)
            - math.atan((1 + r2) / (1 - r2) * math.tan(a)))


def centre_band_ratio(strip_width_mm: float | None, diameter_mm: float) -> float:
    """How far from the centre (in R) along the loaded diameter a valid splitting crack may
    start: with strips, to where Hondros's field of their arc stops being tension across the
    diameter; without strips, CENTRE_BAND_RATIO."""
    if strip_width_mm is None:
        return CENTRE_BAND_RATIO
    alpha = math.asin(min(strip_width_mm / diameter_mm, 1.0))
    if hondros_tension(0.0, alpha) <= 0:   # strips over about 0.81 D: no tension at the centre
        return 0.0
    from scipy.optimize import brentq

    return brentq(hondros_tension, 0.0, 1 - 1e-9, args=(alpha,))


def first_failure(curve: np.ndarray) -> dict:
    """The first 5 % drop (the first failure the curve shows): index of the maximum before it
    and of the drop sample (None, None when the load never fell 5 %)."""
    running = np.maximum.accumulate(curve[:, 1])
    drops = np.flatnonzero(curve[:, 1] < (1 - FIRST_DROP) * running)
    if not len(drops):
        return {"top": None, "drop": None}
    drop = int(drops[0])
    return {"top": int(np.argmax(curve[: drop + 1, 1])), "drop": drop}


def _diameter_slices(cracks: np.ndarray, disc_radius_mm: float, rules: Rules
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The broken bonds in the loaded diameter's band (|x| < diameter_band_ratio R), in their
    order, and the slice of the diameter's height each lies in."""
    band = cracks[np.abs(cracks[:, 0]) < rules.diameter_band_ratio * disc_radius_mm]
    slices = np.clip(((band[:, 1] + disc_radius_mm) / (2 * disc_radius_mm)
                      * rules.split_slices).astype(int), 0, rules.split_slices - 1)
    return band, slices


def split_through_mm(cracks: np.ndarray, disc_radius_mm: float, rules: Rules = RULES
                     ) -> float | None:
    """The displacement at which the broken bonds in the loaded diameter's band (|x| <
    diameter_band_ratio R) first fill split_coverage of its slices, the same count as the
    split rule of `assess`; None if they never do."""
    band, slices = _diameter_slices(cracks, disc_radius_mm, rules)
    order = np.argsort(band[:, 2], kind="stable")        # in the order they broke
    seen: set = set()
    for s, d in zip(slices[order], band[order, 2], strict=True):
        seen.add(int(s))
        if len(seen) / rules.split_slices >= rules.split_coverage:
            return float(d)
    return None


def splitting_window(curve: np.ndarray, cracks: np.ndarray, disc_radius_mm: float,
                     rules: Rules = RULES) -> int | None:
    """The last sample of the splitting test when the halves carried the load again: the
    first sample at or after the through-split where the load is FIRST_DROP below its running
    maximum, if the curve's maximum is over HALVES_RELOAD_RATIO times the maximum up to there;
    None when the whole curve is the test."""
    if not len(cracks) or len(curve) < 2:
        return None
    split = split_through_mm(cracks, disc_radius_mm, rules)
    if split is None:
        return None
    running = np.maximum.accumulate(curve[:, 1])
    drops = np.flatnonzero((curve[:, 0] >= split) & (curve[:, 1] < (1 - FIRST_DROP) * running))
    if not len(drops):
        return None
    end = int(drops[0])
    return end if curve[:, 1].max() > HALVES_RELOAD_RATIO * running[end] else None


def assess(curve: np.ndarray, cracks: np.ndarray, disc_radius_mm: float, status: str,
           quasi_static: bool | None, rules: Rules = RULES) -> dict:
    """Validity and the figures behind it. `cracks` rows: x_mm, y_mm, displacement_mm, mode."""
    out = {"valid": False, "invalid_reason": "", "first_break_load_kN": None,
           "first_break_displacement_mm": None, "first_drop_load_kN": None,
           "first_drop_displacement_mm": None, "initiation_x_mm": None,
           "initiation_y_mm": None, "initiation_offset_ratio": None,
           "centre_band_ratio": rules.centre_band_ratio, "split_coverage": None}
    if len(curve) < 2 or not np.all(np.isfinite(curve[:, :2])):
        out["invalid_reason"] = "no load curve"
        return out
    order = np.argsort(cracks[:, 2], kind="stable") if len(cracks) else []
    cracks = cracks[order] if len(cracks) else np.empty((0, 4))
    if len(cracks):
        d = float(cracks[0, 2])
        out["first_break_displacement_mm"] = d
        out["first_break_load_kN"] = float(np.interp(d, curve[:, 0], curve[:, 1]))
    first = first_failure(curve)
    reasons = []
    if status != "ok":
        reasons.append(f"the run ended {status}: no splitting failure")
    if first["top"] is not None:
        out["first_drop_load_kN"] = float(curve[first["top"], 1])
        out["first_drop_displacement_mm"] = float(curve[first["top"], 0])
        peak = int(np.argmax(curve[:, 1]))
        spacing = float(curve[1, 0] - curve[0, 0])
        event = cracks[cracks[:, 2] > curve[peak, 0] - spacing][:rules.first_event_bonds]
        if len(event):
            x, y = float(np.median(event[:, 0])), float(np.median(event[:, 1]))
            offset = abs(y) / disc_radius_mm
            out.update(initiation_x_mm=x, initiation_y_mm=y, initiation_offset_ratio=offset)
            if offset > rules.centre_band_ratio:
                where = "top jaw" if y > 0 else "bottom jaw"
                reasons.append(f"the splitting crack started near the {where} (y = {y:.3g} mm, "
                               f"{offset:.2f} R from the centre; a valid test starts within "
                               f"{rules.centre_band_ratio:.3g} R)")
        else:
            reasons.append("the load dropped with no bond broken (a slip, not a crack)")
    _, slices = _diameter_slices(cracks, disc_radius_mm, rules)
    coverage = len(np.unique(slices)) / rules.split_slices
    out["split_coverage"] = coverage
    if status == "ok" and coverage < rules.split_coverage:
        reasons.append(f"no split along the loaded diameter: broken bonds fill {coverage:.0%} "
                       f"of its height (a valid split fills {rules.split_coverage:.0%})")
    reasons += loading_reasons(curve, quasi_static, rules.early_samples, "disc", "jaws",
                               "lower loading.platen_speed_m_s")
    out["valid"] = not reasons
    out["invalid_reason"] = "; ".join(reasons)
    return out


def loading_reasons(curve: np.ndarray, quasi_static: bool | None, early_samples: int,
                    specimen: str, bearings: str, remedy: str) -> list[str]:
    """What makes any scene's run no test: a maximum in the first samples, or loading that was
    not quasi-static (`specimen`, `bearings` and `remedy` in the scene's words)."""
    reasons = []
    if int(np.argmax(curve[:, 1])) < early_samples:
        reasons.append(f"the maximum load came in the first samples: the {specimen} failed "
                       f"before the {bearings} loaded it (strengths too low for this loading "
                       "rate)")
    if quasi_static is False:
        reasons.append(f"not quasi-static: the two {bearings}' loads or the kinetic energy show "
                       f"inertia ({remedy})")
    return reasons


def fraction_interval(valid: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of an ensemble's valid fraction, `valid` of `n` packings.
    Wilson's, not the normal approximation p +- 1.96 sqrt(p (1 - p) / n): at 8 of 8 that
    would claim a certain 1, and at small n its ends leave [0, 1]."""
    p, z2 = valid / n, Z95**2
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)
