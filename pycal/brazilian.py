"""The Brazilian scene: a bonded disc split between ISRM jaws or flat platens.

The room of the splitting test: its deck is rendered by `render.py` (the strips, the jaws and
the loading-rate laws live there, beside `templates/in.brazilian.j2`), its validity rule is
`validity.py`, and this module reads its curve. `run.py` drives it through `scene.py`.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from .curve import steadiness
from .figures import cov_text, mean_text
from .render import DECK_NAME, render_deck  # noqa: F401 - the scene's deck, for scene.py
from .specimen import Packing
from .study import Study
from .validity import RULES, Rules, assess, centre_band_ratio, splitting_window

TEMPLATE = "in.brazilian.j2"
CURVE_COLUMNS = ("displacement_mm", "load_kN", "top_kN", "bottom_kN", "kinetic_J",
                 "specimen_mm", "lateral_mm")
# curve.csv's column of each displacement a lab may read (`target.displacement`): the platens'
# travel (strips included, what a crosshead reads) and the disc's own shortening
DISPLACEMENT_COLUMN = {"platens": 0, "specimen": 5}
DISPLACEMENT_LABEL = {"platens": "platen displacement (mm)",
                      "specimen": "specimen displacement (mm)"}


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
