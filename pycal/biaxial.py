"""The biaxial scene: the compression scene's rectangle, its two sides under a lateral stress.

The room of the biaxial compression test (`scene: biaxial`): the uniaxial test's deck (its
template `templates/in.biaxial.j2` extends `in.compression.j2`), with a lateral stress
`loading.lateral_stress_MPa` on the two sides, held constant while the platens close (the PFC
biaxial test's convention: the confinement is set, then the axial load rises). The stress acts
on the outermost disc at each height of each side (`side_faces`), as a flexible membrane: each
disc carries the side's force p h t (h the platens' gap) in proportion to its radius. It is
ramped up over RAMP_TRANSIT_TIMES with the platens held still, then held for
HOLD_TRANSIT_TIMES; the platens' travel and the curve start there, so the curve's first load is
the platens' reaction to the confinement (nu p W t in an elastic solid held at its ends).

What a lab reads off it, at the maximum load before the specimen splits open (compression's
rules):
- `peak_stress_MPa`: the peak axial stress, load over the section W t;
- `lateral_stress_MPa`: the lateral stress the sides actually held at the peak (the mean of the
  two sides' reaction over h t);
- `axial_strain_at_peak`: the platens' travel from the start of the axial loading over H;
- `failure_mode` and `valid`: compression's (`compression.assess`), and the sides must have
  held the set stress at the peak to within LATERAL_HOLD_SHARE of it.
At a lateral stress of 0 the deck adds no force, and every figure is the compression scene's,
packing for packing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import compression
from .figures import cov_text, mean_text, num
from .render import write_scene_deck
from .specimen import Packing
from .study import Study

DECK_NAME = "in.biaxial"
TEMPLATE = "in.biaxial.j2"
CURVE_COLUMNS = (*compression.CURVE_COLUMNS, "left_MPa", "right_MPa")
RAMP_TRANSIT_TIMES = 20.0     # the lateral stress rises over 20 transit times of the width ...
HOLD_TRANSIT_TIMES = 10.0     # ... and is held for 10 before the platens move (quasi-static:
                              # a stress stepped on at once would ring to twice its value)
FACE_BIN_OVER_RMIN = 1.0      # the sides' outermost discs, one per height bin of r_min
# a valid biaxial test held its lateral stress: the two sides' mean reaction at the peak within
# 5 % of the set stress (a side whose discs spalled off carries the force into the air)
LATERAL_HOLD_SHARE = 0.05


def lateral_MPa(study: Study) -> float:
    p = study.loading.lateral_stress_MPa
    return 0.0 if p is None else p


def side_faces(packing: Packing, bin_m: float | None = None) -> dict:
    """The outermost disc at each height of the left and right sides (0-based indices): the
    outline's height cut into bins of `bin_m` (default FACE_BIN_OVER_RMIN r_min); in each, of
    the discs spanning the bin's centre, the one reaching furthest out."""
    x, y, r = packing.x_m[:, 0], packing.x_m[:, 1], packing.r_m
    bin_m = FACE_BIN_OVER_RMIN * float(r.min()) if bin_m is None else bin_m
    lo, hi = float(np.min(y - r)), float(np.max(y + r))
    centres = lo + bin_m * (np.arange(int(np.ceil((hi - lo) / bin_m))) + 0.5)
    faces = {"left": set(), "right": set()}
    for yc in centres:
        spans = np.flatnonzero(np.abs(y - yc) < r)
        if len(spans):
            faces["left"].add(int(spans[np.argmin(x[spans] - r[spans])]))
            faces["right"].add(int(spans[np.argmax(x[spans] + r[spans])]))
    return {side: np.array(sorted(ids)) for side, ids in faces.items()}


def deck_context(study: Study, packing: Packing) -> dict:
    """The compression deck's context, and the sides' discs and the lateral stress."""
    faces = side_faces(packing)
    return {
        **compression.deck_context(study, packing), "deck_name": DECK_NAME,
        "lateral_MPa": lateral_MPa(study),
        "side_ids": {side: (ids + 1).tolist() for side, ids in faces.items()},
        "left_radii_m": float(packing.r_m[faces["left"]].sum()),
        "right_radii_m": float(packing.r_m[faces["right"]].sum()),
        "ramp_transit_times": RAMP_TRANSIT_TIMES, "hold_transit_times": HOLD_TRANSIT_TIMES,
    }


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.biaxial`, `specimen.data` and `bonds.lmp` into `folder`."""
    return write_scene_deck(study, packing, folder, TEMPLATE, deck_context(study, packing),
                            "biaxial")


def held_MPa(curve: np.ndarray, peak: int) -> float:
    """The lateral stress the sides held at sample `peak`: the two sides' mean."""
    return float(0.5 * (curve[peak, 7] + curve[peak, 8]))


def hold_reason(held: float, set_MPa: float, share: float = LATERAL_HOLD_SHARE) -> str:
    """Why the test is not valid on its lateral stress ('' if the sides held it)."""
    if set_MPa <= 0 or abs(held - set_MPa) <= share * set_MPa:
        return ""
    return (f"the sides held {held:.3g} MPa at the peak, not the {set_MPa:g} MPa set (a valid "
            f"test holds it to {share:.0%})")


def read_result(curve: np.ndarray, cracks: np.ndarray, study: Study, packing: Packing,
                status: str) -> dict:
    """Compression's reading at the peak and its validity, with the lateral stress held there
    (no elastic figures: under confinement the secant from zero is not the modulus)."""
    out, peak = compression.peak_reading(curve, cracks, study, packing, status)
    if peak is None:
        return {**out, "lateral_stress_MPa": None}
    out["lateral_stress_MPa"] = held_MPa(curve, peak)
    reason = hold_reason(out["lateral_stress_MPa"], lateral_MPa(study))
    if reason:
        out["valid"] = False
        out["invalid_reason"] = "; ".join(r for r in (out["invalid_reason"], reason) if r)
    return out


def peak_text(result: dict) -> str:
    """A run's figures at the peak, as `pycal run` prints them."""
    mode = f", failure {result['failure_mode']}" if "failure_mode" in result else ""
    return (f"peak axial stress {num(result['peak_stress_MPa'])} MPa under a lateral "
            f"{num(result['lateral_stress_MPa'])} MPa, at axial strain "
            f"{num(result['axial_strain_at_peak'])}{mode}")


def ensemble_text(result: dict) -> str:
    """An ensemble's mean figures, as `pycal run` prints them."""
    return (f"peak axial stress {mean_text(result, 'peak_stress_MPa', 'MPa')} (se; CoV "
            f"{cov_text(result['peak_load_cov'])}) under a lateral "
            f"{mean_text(result, 'lateral_stress_MPa', 'MPa')}")
