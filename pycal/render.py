"""Render LAMMPS decks from the Jinja2 templates in `templates/`.

Only numbers formatted here reach a deck: the sandboxed environment is strict (a missing value
is an error, not an empty string), and its `finalize` refuses any value that is not a number
formatted by `num` or a name from the safe character set. Rendering is deterministic.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import re
from dataclasses import asdict
from pathlib import Path

import jinja2
import numpy as np
from jinja2.sandbox import SandboxedEnvironment

from . import __version__
from .specimen import Packing, bond_coeff_rows, bond_types, specimen_hash
from .study import Study

SHIPPED_TEMPLATES = Path(__file__).resolve().parent.parent / "templates"
DECK_NAME = "in.brazilian"
DATA_NAME = "specimen.data"
BONDS_NAME = "bonds.lmp"        # bond_coeff lines, included by the deck
SAFE_TEXT = re.compile(r"^[A-Za-z0-9_.-]*$")
SNAPSHOTS_PER_OUTPUT = 10     # bond-state snapshots (crack classification) every 10 samples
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
# the loading protocol's switch to the quasi-static speed comes, at the latest, once this share
# of the bonds has broken (templates/run.lmp.j2): on decks/c35 a lone bond under a strip broke at
# 0.27 of the peak's travel, and the damage before the peak began past 0.8 of it (0.2 % is 4 of
# C35's 1,916 bonds)
SWITCH_BROKEN_FRACTION = 0.002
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


class Number(str):
    """A number already formatted for a deck."""


def num(value) -> Number:
    if isinstance(value, jinja2.Undefined):
        str(value)              # StrictUndefined raises UndefinedError naming the value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"deck values must be numbers, got {type(value).__name__}: {value!r}")
    if isinstance(value, int):
        return Number(str(value))
    if not math.isfinite(value):
        raise ValueError(f"deck values must be finite, got {value}")
    return Number(format(value, ".12g"))


def _finalize(value):
    if isinstance(value, Number):
        return value
    if isinstance(value, str) and SAFE_TEXT.match(value):
        return value
    raise TypeError(f"refusing to write {value!r} into a deck: only formatted numbers and "
                    "safe names may appear")


def templates_dir() -> Path:
    """The template folder: `templates/` of this checkout, or $PYCAL_TEMPLATES (its hash is
    part of every run key, so runs from other templates never mix)."""
    return Path(os.environ.get("PYCAL_TEMPLATES", SHIPPED_TEMPLATES))


def environment(folder: Path | None = None) -> SandboxedEnvironment:
    """The templates' Jinja2 environment, one per folder and process: it keeps the compiled
    templates (a template changed on disk is compiled again), where a new one compiled every
    template at every run, 0.1 s of a small disc's run."""
    return _environment(str(folder or templates_dir()))


@functools.lru_cache(maxsize=8)
def _environment(folder: str) -> SandboxedEnvironment:
    env = SandboxedEnvironment(loader=jinja2.FileSystemLoader(folder),
                               undefined=jinja2.StrictUndefined, autoescape=False,
                               keep_trailing_newline=True, finalize=_finalize)
    env.filters["num"] = num
    return env


# the few-particle mapping checks' own deck: no Brazilian run renders it, so a new check does
# not make stored runs stale
MAPPING_TEMPLATE = "in.mapping.j2"


def template_hash(folder: Path | None = None, names: tuple | None = None) -> str:
    """Hash of the templates a deck is rendered from (part of every run key): `names`, or
    every template but the mapping checks'."""
    h = hashlib.sha256()
    for path in sorted((folder or templates_dir()).glob("*.j2")):
        if (path.name in names) if names else path.name != MAPPING_TEMPLATE:
            h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def _number_table(rows) -> Number:
    """Rows of numbers (data-file sections), each formatted by `num`."""
    return Number("\n".join(" ".join(num(v) for v in row) for row in rows))


def data_tables(packing: Packing, type_of) -> dict:
    """The data file's Atoms rows (id mol type diameter density x y z; the density is reset by
    `set density/disc` in the deck) and Bonds rows (id type atom1 atom2)."""
    return {
        "atom_lines": _number_table(
            (k + 1, 1, 1, 2 * float(packing.r_m[k]), 1.0, float(packing.x_m[k, 0]),
             float(packing.x_m[k, 1]), 0.0) for k in range(packing.particles)),
        "bond_lines": _number_table(
            (k + 1, int(type_of[k]), int(i) + 1, int(j) + 1)
            for k, (i, j) in enumerate(packing.bonds))}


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


def scatter_seed(study: Study) -> int | None:
    """The seed of the bonds' Weibull weights (the packing's), or None without a strength
    scatter: then bonds.lmp is the one a study without the scatter renders, byte for byte."""
    return study.specimen.seed if study.initial.strength_scatter > 0 else None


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


def write_deck(folder: Path, deck_template: str, ctx: dict, static_key=None,
               tables=None) -> None:
    """The deck, its data file and its bond-coefficient file, rendered from `ctx` (plus
    `tables()`, the data file's rows, when those are rendered). The last two depend on the
    packing alone: with a `static_key` (see render_deck) they are rendered once per process
    and reused at every other state point of that packing."""
    env = environment()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ctx["deck_name"]).write_text(env.get_template(deck_template).render(ctx))
    static = _STATIC.get(static_key) if static_key else None
    if static is None:
        full = {**ctx, **(tables() if tables else {})}
        static = tuple(env.get_template(name).render(full)
                       for name in ("specimen.data.j2", "bond_coeffs.lmp.j2"))
        if static_key:
            if len(_STATIC) >= STATIC_CACHE_SIZE:
                _STATIC.pop(next(iter(_STATIC)))          # the oldest packing goes
            _STATIC[static_key] = static
    (folder / ctx["data_file"]).write_text(static[0])
    (folder / ctx["bond_file"]).write_text(static[1])


# a packing's data and bond files, rendered: (packing digest, context that reaches them) -> text
_STATIC: dict = {}
STATIC_CACHE_SIZE = 64          # packings (about 0.7 MB each on C35)


def packing_digest(packing: Packing) -> str:
    """The packing's own content (a mirrored or hand-made packing is another one)."""
    h = hashlib.sha256()
    for a in (packing.x_m, packing.r_m, packing.bonds):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def scene_context(study: Study, packing: Packing, deck_name: str) -> dict:
    """The keys every rectangle scene's deck and data file share (compression, tension,
    bending): the packing's counts and bond types, the study's sections, the snapshots."""
    type_of, types = bond_types(packing, study.numerics.bond_types)
    return {
        "pycal_version": __version__, "name": study.name, "deck_name": deck_name,
        "data_file": DATA_NAME, "bond_file": BONDS_NAME, "particles": packing.particles,
        "bonds": int(len(packing.bonds)),
        "bond_coeffs": bond_coeff_rows(types, type_of, scatter_seed(study)),
        "thickness_m": packing.thickness_m, "radius_min_m": float(packing.r_m.min()),
        "skin_m": 0.3 * float(packing.r_m.min()),
        "snapshot_every": study.numerics.output_every * SNAPSHOTS_PER_OUTPUT,
        "specimen_hash": specimen_hash(study.specimen), "box_z_m": float(packing.r_m.max()),
        **study.initial.as_dict(), **asdict(study.loading), **asdict(study.numerics),
        "density_kg_m3": study.specimen.density_kg_m3, "bond_type_of": type_of,
        "switch_broken_fraction": SWITCH_BROKEN_FRACTION}


def write_scene_deck(study: Study, packing: Packing, folder: Path, template: str, ctx: dict,
                     scene: str) -> dict:
    """Write a rectangle scene's deck (`template`), `specimen.data` and `bonds.lmp` into
    `folder`; the last two are rendered once per packing and process (`write_deck`)."""
    key = (packing_digest(packing), study.numerics.bond_types, ctx["specimen_hash"],
           template_hash(), __version__, scene, scatter_seed(study))
    write_deck(folder, template, ctx, static_key=key,
               tables=lambda: data_tables(packing, ctx["bond_type_of"]))
    return ctx


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.brazilian`, `specimen.data` and `bonds.lmp` into `folder`; return the
    context used."""
    ctx = deck_context(study, packing)
    key = (packing_digest(packing), study.numerics.bond_types, ctx["specimen_hash"],
           template_hash(), __version__, scatter_seed(study))
    write_deck(folder, "in.brazilian.j2", ctx, static_key=key,
               tables=lambda: data_tables(packing, ctx["bond_type_of"]))
    return ctx
