"""The Brazilian scene: a bonded disc split between ISRM jaws or flat platens.

The room of the splitting test: its deck (`templates/in.brazilian.j2`: the strips, the jaws and
the loading-rate laws), the reading of its curve, and its displacement as the lab read it; its
validity rule is `validity.py`'s. `run.py` drives it through `scene.py`.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from . import __version__
from .curve import steadiness
from .figures import cov_text, mean_text
from .render import (
    BONDS_NAME,
    DATA_NAME,
    SNAPSHOTS_PER_OUTPUT,
    SWITCH_BROKEN_FRACTION,
    data_tables,
    packing_digest,
    scatter_seed,
    template_hash,
    write_deck,
)
from .specimen import Packing, bond_coeff_rows, bond_types, specimen_hash
from .study import Study
from .validity import RULES, Rules, assess, centre_band_ratio, splitting_window

DECK_NAME = "in.brazilian"
TEMPLATE = "in.brazilian.j2"
CURVE_COLUMNS = ("displacement_mm", "load_kN", "top_kN", "bottom_kN", "kinetic_J",
                 "specimen_mm", "lateral_mm")
# curve.csv's column of each displacement a lab may read (`target.displacement`): the platens'
# travel (strips included, what a crosshead reads) and the disc's own shortening
DISPLACEMENT_COLUMN = {"platens": 0, "specimen": 5}
DISPLACEMENT_LABEL = {"platens": "platen displacement (mm)",
                      "specimen": "specimen displacement (mm)"}


# the displacement at the splitting load is about PEAK_LAW * D * sigma_c / E_c (measured on C35
# and the small disc, docs/measurements.md "Loading rate"): it sets the loading rate and the
# run's length
PEAK_LAW = 2.1
# ... and the splitting load about LOAD_LAW * sigma_c * D * t (C35 at the demo's estimate, 16
# packings: 0.42 under rigid jaws, 0.54 with ASTM strips; the small disc: 0.52): with packing
# strips it sets their expected indentation, which the bearing travels on top of the disc's own
LOAD_LAW = 0.5
# a moment factor beta below 1 raises the splitting load and its displacement about as
# beta^-BETA_EXPONENT (small disc, sigma_c 10, tau_c 110, seeds 1-2: x 1.24, 1.57, 1.76 at beta
# 0.5, 0.25, 0.1; docs/model.md "The moment factor"), so the loading rate follows it; 1 at beta 1
BETA_EXPONENT = 0.25
MAX_DISPLACEMENT_OVER_EXPECTED = 10.0
MAX_DISPLACEMENT_OVER_DIAMETER = 0.2    # past 20 % of the diameter a disc is no longer tested
STRIP_BINS = 8          # radius bins of the discs under a strip: one contact stiffness each
END_DEPTH_OVER_RMAX = 2.0   # lateral gauge discs: centres within 2 r_max of the outline ...
END_HALF_WIDTH_RATIO = 0.25  # ... and within R / 4 of the horizontal diameter


def strip_indentation_mm(load_kN: float, study: Study) -> float:
    """How far one strip is pressed in under `load_kN`: the disc's arc (curvature relative to
    the bearing's, radius R_eff) indenting a Winkler layer of k = (1 - porosity) E_s t / h per
    unit width. While the contact (half-width sqrt(2 R_eff delta)) lies within the strip,
    F = 4/3 k sqrt(2 R_eff) delta^1.5; once it fills the strip (delta > w^2 / (8 R_eff)),
    delta = F / (k w) + w^2 / (24 R_eff), the tangent of the first law there (so above it
    everywhere: the branch is chosen by the contact's width, not by the larger value). The
    deck's `strip_mm` is the same formula."""
    strip, spec = study.loading.strip, study.specimen
    k = ((1 - spec.porosity) * strip.modulus_GPa * 1e9 * spec.thickness_mm * 1e-3
         / (strip.thickness_mm * 1e-3))
    r_eff = bearing_curvature_radius_m(study)
    force, w = load_kN * 1e3, strip.width_mm * 1e-3
    within = (3 * force / (4 * k * math.sqrt(2 * r_eff))) ** (2 / 3)
    filled = force / (k * w) + w**2 / (24 * r_eff)
    return 1e3 * (within if within <= w**2 / (8 * r_eff) else filled)


def bearing_curvature_radius_m(study: Study) -> float:
    """The disc's radius relative to its bearing's: R Rj / (Rj - R) in a jaw, R on a flat."""
    r = study.specimen.diameter_mm * 0.5e-3
    if study.loading.platens == "flat":
        return r
    rj = study.loading.jaw_radius_ratio * r
    return r * rj / (rj - r)


def peak_strength_MPa(study: Study) -> float:
    """The strength that sets the expected peak: sigma_c, times beta^-BETA_EXPONENT (the
    deck's `peak_strength`)."""
    m = study.initial
    return m.sigma_c * m.beta ** -BETA_EXPONENT


def expected_load_kN(study: Study) -> float:
    spec = study.specimen
    return LOAD_LAW * peak_strength_MPa(study) * spec.diameter_mm * spec.thickness_mm * 1e-3


def expected_peak_mm(study: Study) -> float:
    """The expected bearing travel at the peak: the disc's own, plus both strips' indentation
    under the expected load (the deck's `expected_mm`)."""
    m, d_mm = study.initial, study.specimen.diameter_mm
    disc = PEAK_LAW * d_mm * peak_strength_MPa(study) / (m.E_c * 1e3)
    if study.loading.strip is None:
        return disc
    return disc + 2.0 * strip_indentation_mm(expected_load_kN(study), study)


def max_displacement_mm(study: Study) -> float:
    """The run's displacement limit: the study's, or ten times the expected peak's."""
    if study.loading.max_displacement_mm is not None:
        return study.loading.max_displacement_mm
    return min(MAX_DISPLACEMENT_OVER_EXPECTED * expected_peak_mm(study),
               MAX_DISPLACEMENT_OVER_DIAMETER * study.specimen.diameter_mm)


def strip_bins(packing: Packing, under_strip: np.ndarray) -> list[dict]:
    """Radius bins of the discs under a strip (equal counts, at most STRIP_BINS): each bin's
    edges (lo_m inclusive, hi_m exclusive) and mean radius."""
    radii = np.sort(packing.r_m[under_strip])
    if not len(radii):
        return []
    bins = []
    for members in np.array_split(radii, min(STRIP_BINS, len(radii))):
        bins.append({"lo_m": float(members[0]), "radius_m": float(members.mean())})
    for b, after in zip(bins, bins[1:] + [None], strict=True):
        b["hi_m"] = after["lo_m"] if after else float(radii[-1]) * 1.001
    return bins


def deck_context(study: Study, packing: Packing) -> dict:
    """Everything the Brazilian deck and its data file need, as numbers."""
    type_of, types = bond_types(packing, study.numerics.bond_types)
    disc_r = packing.disc_radius_m
    r_max = float(packing.r_m.max())
    reach = max(0.15 * 2 * disc_r, max_displacement_mm(study) * 1e-3 + 4 * r_max)
    near_top, near_bot = packing.platen_top_m - reach, packing.platen_bottom_m + reach
    strip = study.loading.strip
    x, y = packing.x_m[:, 0], packing.x_m[:, 1]
    # discs that touch a strip; the bearing (jaw circle or flat wall) is placed against the
    # outermost of them, so a strip is loaded from the first step
    touching = (np.ones(packing.particles, bool) if strip is None else
                (np.abs(x) <= 0.5e-3 * strip.width_mm) & ((y >= near_top) | (y <= near_bot)))
    jaw_radius_m = study.loading.jaw_radius_ratio * disc_r
    jaw_top, jaw_bottom = packing.jaw_centres_m(jaw_radius_m, touching)
    end_depth = END_DEPTH_OVER_RMAX * r_max
    band = END_HALF_WIDTH_RATIO * disc_r
    ctx = {
        "pycal_version": __version__, "name": study.name, "deck_name": DECK_NAME,
        "data_file": DATA_NAME, "bond_file": BONDS_NAME, "particles": packing.particles,
        "bonds": int(len(packing.bonds)), "jaw_radius_m": jaw_radius_m,
        "jaw_top_centre_m": jaw_top, "jaw_bottom_centre_m": jaw_bottom,
        "bond_coeffs": bond_coeff_rows(types, type_of, scatter_seed(study)),
        "thickness_m": packing.thickness_m,
        "radius_min_m": float(packing.r_m.min()),
        "platen_top_m": float(np.max(y[touching] + packing.r_m[touching])),
        "platen_bottom_m": float(np.min(y[touching] - packing.r_m[touching])),
        "near_top_m": near_top, "near_bot_m": near_bot,
        "strip_bins": strip_bins(packing, touching) if strip else [],
        "side_half_height_m": band,
        "left_end_m": float(np.min(x - packing.r_m)) + end_depth,
        "right_end_m": float(np.max(x + packing.r_m)) - end_depth,
        "skin_m": 0.3 * float(packing.r_m.min()),
        "snapshot_every": study.numerics.output_every * SNAPSHOTS_PER_OUTPUT,
        "specimen_hash": specimen_hash(study.specimen),
        "box_lo_m": -1.6 * disc_r, "box_hi_m": 1.6 * disc_r, "box_z_m": r_max,
        "box_y_lo_m": -1.6 * disc_r, "box_y_hi_m": 1.6 * disc_r,
        **study.initial.as_dict(), **asdict(study.loading), **asdict(study.numerics),
        "density_kg_m3": study.specimen.density_kg_m3, "peak_law": PEAK_LAW,
        "beta_exponent": BETA_EXPONENT,
        "load_law": LOAD_LAW, "porosity": study.specimen.porosity,
        "bearing_radius_m": bearing_curvature_radius_m(study),
        "max_over_expected": MAX_DISPLACEMENT_OVER_EXPECTED,
        "max_over_diameter": MAX_DISPLACEMENT_OVER_DIAMETER,
        "switch_broken_fraction": SWITCH_BROKEN_FRACTION,
        "diameter_m": 2 * disc_r,
    }
    ctx["bond_type_of"] = type_of      # the data file's tables are made only when rendered
    return ctx


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.brazilian`, `specimen.data` and `bonds.lmp` into `folder`; return the
    context used."""
    ctx = deck_context(study, packing)
    key = (packing_digest(packing), study.numerics.bond_types, ctx["specimen_hash"],
           template_hash(), __version__, scatter_seed(study))
    write_deck(folder, TEMPLATE, ctx, static_key=key,
               tables=lambda: data_tables(packing, ctx["bond_type_of"]))
    return ctx


def displacement_of(study: Study) -> str:
    """Which displacement the study's lab measured: `target.displacement` (default specimen)."""
    return study.target.displacement if study.target is not None else "specimen"


def reading(study: Study) -> tuple[str, float]:
    """How a splitting test's lab read its displacement: which one, and the machine's
    compliance (mm per kN) a crosshead reading adds."""
    return displacement_of(study), study.loading.machine_compliance_mm_per_kN


def load_displacement(curve: np.ndarray, which: str,
                      compliance_mm_per_kN: float = 0.0) -> np.ndarray:
    """The curve as rows (displacement mm, load kN) in the displacement `which` names: every
    plot and comparison of a splitting curve reads it through here, so its peak lies on it.
    The platens' travel a crosshead reads adds the machine's compliance C F at every sample."""
    if len(curve) == 0:
        return np.empty((0, 2))
    out = curve[:, [DISPLACEMENT_COLUMN[which], 1]].copy()
    if which == "platens":
        out[:, 0] += compliance_mm_per_kN * out[:, 1]
    return out


def initial_slope_kN_per_mm(curve: np.ndarray) -> float | None:
    """The rise's slope between 10 % and 50 % of the peak load (columns displacement_mm,
    load_kN): mostly before bonds break, so it scales with E_c (C35: 0.8 of K / E_c per GPa,
    the early breaks in the window make it depend a little on the strengths too)."""
    peak = int(np.argmax(curve[:, 1]))
    rise = curve[: peak + 1]
    sel = (rise[:, 1] >= 0.1 * curve[peak, 1]) & (rise[:, 1] <= 0.5 * curve[peak, 1])
    return float(np.polyfit(rise[sel, 0], rise[sel, 1], 1)[0]) if sel.sum() >= 2 else None


def summary(curve: np.ndarray) -> dict:
    """The peak, the three displacements there and the steadiness of the loading."""
    if len(curve) == 0 or not np.all(np.isfinite(curve[:, :2])):
        return {"peak_load_kN": None, "peak_displacement_mm": None,
                "platen_displacement_mm": None, "specimen_displacement_mm": None,
                "lateral_expansion_mm": None}
    peak = int(np.argmax(curve[:, 1]))
    return {"peak_load_kN": float(curve[peak, 1]), "peak_displacement_mm": float(curve[peak, 5]),
            "platen_displacement_mm": float(curve[peak, 0]),
            "specimen_displacement_mm": float(curve[peak, 5]),
            "lateral_expansion_mm": float(curve[peak, 6]), **steadiness(curve, peak),
            "initial_slope_kN_per_mm": initial_slope_kN_per_mm(
                load_displacement(curve, "specimen")),
            "platen_initial_slope_kN_per_mm": initial_slope_kN_per_mm(
                load_displacement(curve, "platens"))}


def validity_rules(study: Study) -> Rules:
    """The validity rule for this study's disc: its centre band follows the strips' arc."""
    strip = study.loading.strip
    return replace(RULES, centre_band_ratio=centre_band_ratio(
        strip.width_mm if strip is not None else None, study.specimen.diameter_mm))


def splitting_curve(curve: np.ndarray, cracks: np.ndarray, disc_radius_mm: float,
                    rules: Rules = RULES) -> np.ndarray:
    """The part of the curve that is the splitting test: all of it, or up to the split when
    the halves carried the load again (validity.splitting_window)."""
    end = splitting_window(curve, cracks, disc_radius_mm, rules)
    return curve if end is None else curve[: end + 1]


def judge_again(run_dir: str | Path, disc_radius_mm: float, rules: Rules) -> dict:
    """A stored run's validity judged again with other `rules`, from its own curve.csv and
    cracks.csv (for the benchmarks that weigh the rule; a run's own verdict is read_result's)."""
    folder = Path(run_dir)
    result = json.loads((folder / "result.json").read_text())
    curve = np.loadtxt(folder / "curve.csv", delimiter=",", skiprows=1, ndmin=2)
    cracks = np.loadtxt(folder / "cracks.csv", delimiter=",", skiprows=1, ndmin=2).reshape(-1, 4)
    return assess(splitting_curve(curve, cracks, disc_radius_mm, rules), cracks, disc_radius_mm,
                  result["status"], result.get("quasi_static"), rules)


def read_result(curve: np.ndarray, cracks: np.ndarray, study: Study, packing: Packing,
                status: str) -> dict:
    """What a lab reads off a splitting test: the splitting load and strength 2 F / (pi D t),
    the displacements at the peak, and whether it was a valid test; a disc whose halves carried
    the load again after it split through is read up to the split (`halves_peak_kN`: their
    maximum, None otherwise)."""
    rules = validity_rules(study)
    test = splitting_curve(curve, cracks, packing.disc_radius_m * 1e3, rules)
    out = summary(test)
    peak_n = (out["peak_load_kN"] or 0.0) * 1e3
    diameter_m, thickness_m = 2 * packing.disc_radius_m, packing.thickness_m
    return {**out,
            "splitting_strength_MPa": 2 * peak_n / (np.pi * diameter_m * thickness_m) / 1e6,
            **assess(test, cracks, packing.disc_radius_m * 1e3, status,
                     out.get("quasi_static"), rules),
            "halves_peak_kN": float(curve[:, 1].max()) if len(test) < len(curve) else None,
            "platens": study.loading.platens}


def with_displacement(result: dict, study: Study) -> dict:
    """`peak_displacement_mm` and `initial_slope_kN_per_mm` are in the displacement the lab
    measured (`target.displacement`): the disc's own shortening (stored default) or the
    platens' travel, strips included, with the machine's compliance C: the crosshead reads
    C F more at the peak, and its initial stiffness is the run's in series with 1 / C."""
    which, c = reading(study)
    if c and result.get("platen_displacement_mm") is not None:
        slope = result.get("platen_initial_slope_kN_per_mm")
        result = {**result,
                  "platen_displacement_mm": result["platen_displacement_mm"]
                  + c * result["peak_load_kN"],
                  "platen_initial_slope_kN_per_mm": None if not slope else
                  1.0 / (1.0 / slope + c)}
    if which == "platens":
        return {**result, "peak_displacement_mm": result.get("platen_displacement_mm"),
                "initial_slope_kN_per_mm": result.get("platen_initial_slope_kN_per_mm")}
    return result


def peak_text(result: dict) -> str:
    """A run's (or an ensemble member's) figures at the peak, as `pycal run` prints them."""
    return f"peak {result['peak_load_kN']:.4g} kN at {result['peak_displacement_mm']:.4g} mm"


def ensemble_text(result: dict) -> str:
    """An ensemble's mean figures, as `pycal run` prints them."""
    return (f"peak {mean_text(result, 'peak_load_kN', 'kN')} "
            f"(se; CoV {cov_text(result['peak_load_cov'])}) at "
            f"{mean_text(result, 'peak_displacement_mm', 'mm')}")
