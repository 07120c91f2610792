"""Scenes: the lab tests pycal simulates, each a room behind one small interface.

A scene holds its deck's name and template, the function that renders its deck for a study and
a packing, its curve's columns, and the function that reads a finished run's curve and crack
map into what a lab reports (with its validity verdict). `run.py` calls these and nothing else
of a scene; ensembles, sweeps and calibrations see only results.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import bending, biaxial, brazilian, compression, tension
from .declarations import SCENE_KEYS
from .study import Study, unit_key


@dataclass(frozen=True)
class Scene:
    name: str
    deck_name: str                 # the rendered deck, run by `lmp -in DECK_NAME`
    template: str                  # its template in templates/
    render: Callable               # (study, packing, folder) -> context
    curve_columns: tuple           # curve.csv's columns
    read_result: Callable          # (curve, cracks, study, packing, status) -> result keys
    quantities: tuple              # result keys an ensemble averages (and a target may name)
    constants: dict                # the module constants that shape its deck or its reading
                                   # (in the run key)
    templates: tuple               # the templates its deck is rendered from (in the run key)
    # (curve, study) -> True when the run ended at a failure other than the load's drop (a
    # compression specimen that split open); None: the drop is the only one
    failed_early: Callable | None = None
    # its words: a run's figures at the peak, and an ensemble's (`pycal run`)
    peak_text: Callable = brazilian.peak_text
    ensemble_text: Callable = brazilian.ensemble_text
    # a prediction's curve: the load against the reading its strength stands on
    abscissa: tuple = ("displacement_mm", "platens' travel (mm)")
    # (study) -> the displacement a run's curve plot reads and the compliance it adds
    reading: Callable = lambda study: ("platens", 0.0)
    # (result, study) -> the result in the displacement the lab read (a stored run's too)
    as_read: Callable = lambda result, study: result

    @property
    def splitting(self) -> bool:
        """The splitting test (its declarations' word): the one the physics jump aims, the
        report's curves and the material an export reads its numerics from."""
        return SCENE_KEYS[self.name].splitting


# included by every scene's deck (tests/test_render.py checks each deck's includes are here)
SHARED_TEMPLATES = ("microparameters.lmp.j2", "interactions.lmp.j2", "specimen.data.j2",
                    "bond_coeffs.lmp.j2", "travel.lmp.j2", "run.lmp.j2")
BRAZILIAN = Scene(
    name="brazilian", deck_name=brazilian.DECK_NAME, template=brazilian.TEMPLATE,
    render=brazilian.render_deck, curve_columns=brazilian.CURVE_COLUMNS,
    read_result=brazilian.read_result,
    quantities=("peak_load_kN", "peak_displacement_mm", "splitting_strength_MPa",
                "platen_displacement_mm", "specimen_displacement_mm", "lateral_expansion_mm",
                "initial_slope_kN_per_mm", "coordination"),
    constants={k: getattr(brazilian, k) for k in (
        "PEAK_LAW", "LOAD_LAW", "BETA_EXPONENT", "MAX_DISPLACEMENT_OVER_EXPECTED",
        "MAX_DISPLACEMENT_OVER_DIAMETER", "STRIP_BINS", "END_DEPTH_OVER_RMAX",
        "END_HALF_WIDTH_RATIO", "SNAPSHOTS_PER_OUTPUT")},
    templates=(brazilian.TEMPLATE, "strip.lmp.j2", *SHARED_TEMPLATES),
    reading=brazilian.reading, as_read=brazilian.with_displacement)
COMPRESSION = Scene(
    name="compression", deck_name=compression.DECK_NAME, template=compression.TEMPLATE,
    render=compression.render_deck, curve_columns=compression.CURVE_COLUMNS,
    read_result=compression.read_result,
    quantities=("peak_load_kN", "peak_displacement_mm", "peak_stress_MPa",
                "axial_strain_at_peak", "youngs_modulus_GPa", "poisson_ratio", "coordination"),
    constants={k: getattr(compression, k) for k in (
        "STRAIN_LAW", "BETA_EXPONENT", "SHEAR_CAP", "STOP_AFTER_EXPECTED",
        "MAX_DISPLACEMENT_OVER_EXPECTED",
        "MAX_DISPLACEMENT_OVER_HEIGHT",
        "GAUGE_AT", "GAUGE_HALF_BAND_OVER_RMAX", "SIDE_DEPTH_OVER_RMAX", "SPLIT_POISSON",
        "SIDE_HALF_HEIGHT_RATIO", "BOX_MARGIN_OVER_HEIGHT", "GAUGE_DAMAGE_SHARE")},
    templates=(compression.TEMPLATE, "platen_travel.lmp.j2", *SHARED_TEMPLATES),
    failed_early=compression.split_open, peak_text=compression.peak_text,
    ensemble_text=compression.ensemble_text)
TENSION = Scene(
    name="tension", deck_name=tension.DECK_NAME, template=tension.TEMPLATE,
    render=tension.render_deck, curve_columns=tension.CURVE_COLUMNS,
    read_result=tension.read_result,
    quantities=("peak_load_kN", "peak_displacement_mm", "tensile_strength_MPa",
                "youngs_modulus_GPa", "poisson_ratio", "crack_y_mm", "coordination"),
    constants={**{k: getattr(tension, k) for k in (
        "STRAIN_LAW", "MAX_DISPLACEMENT_OVER_EXPECTED", "MAX_DISPLACEMENT_OVER_HEIGHT",
        "GRIP_OVER_HEIGHT")},
        **{k: getattr(compression, k) for k in (       # its gauges are compression's
            "GAUGE_AT", "GAUGE_HALF_BAND_OVER_RMAX", "SIDE_DEPTH_OVER_RMAX",
            "SIDE_HALF_HEIGHT_RATIO", "BOX_MARGIN_OVER_HEIGHT")}},
    templates=(tension.TEMPLATE, *SHARED_TEMPLATES), peak_text=tension.peak_text,
    ensemble_text=tension.ensemble_text,
    abscissa=("displacement_mm", "grips' opening (mm)"))
BENDING = Scene(
    name="bending", deck_name=bending.DECK_NAME, template=bending.TEMPLATE,
    render=bending.render_deck, curve_columns=bending.CURVE_COLUMNS,
    read_result=bending.read_result,
    quantities=("peak_load_kN", "peak_displacement_mm", "flexural_strength_MPa",
                "deflection_at_peak_mm", "midspan_stiffness_kN_per_mm", "coordination"),
    constants={k: getattr(bending, k) for k in (
        "SPAN_OVER_DEPTH", "ROLLER_OVER_DEPTH", "LOAD_X_OVER_SPAN", "FLEXURE_FACTOR",
        "TWO_POINT_DROP_AFTER_EXPECTED",
        "DEFLECTION_LAW", "MAX_DISPLACEMENT_OVER_EXPECTED", "MAX_DISPLACEMENT_OVER_DEPTH",
        "GAUGE_HALF_WIDTH_OVER_RMAX", "FACE_DEPTH_OVER_RMAX")},
    templates=(bending.TEMPLATE, *SHARED_TEMPLATES), peak_text=bending.peak_text,
    ensemble_text=bending.ensemble_text,
    abscissa=("deflection_mm", "mid-span deflection (mm)"))
BIAXIAL = Scene(
    name="biaxial", deck_name=biaxial.DECK_NAME, template=biaxial.TEMPLATE,
    render=biaxial.render_deck, curve_columns=biaxial.CURVE_COLUMNS,
    read_result=biaxial.read_result,
    quantities=("peak_load_kN", "peak_displacement_mm", "peak_stress_MPa",
                "axial_strain_at_peak", "lateral_stress_MPa", "coordination"),
    constants={**COMPRESSION.constants, **{k: getattr(biaxial, k) for k in (
        "RAMP_TRANSIT_TIMES", "HOLD_TRANSIT_TIMES", "FACE_BIN_OVER_RMIN", "LATERAL_HOLD_SHARE")}},
    templates=(biaxial.TEMPLATE, *COMPRESSION.templates),
    failed_early=compression.split_open, peak_text=biaxial.peak_text,
    ensemble_text=biaxial.ensemble_text)
SCENES = {s.name: s for s in (BRAZILIAN, COMPRESSION, TENSION, BENDING, BIAXIAL)}


def scene_of(study: Study) -> Scene:
    return SCENES[study.scene]


def se_key(quantity: str) -> str:
    """A quantity's standard-error key (peak_load_kN -> peak_load_se_kN, poisson_ratio ->
    poisson_ratio_se; a joint calibration's test.quantity keeps its prefix)."""
    return unit_key(quantity, "se")
