"""Render LAMMPS decks from the Jinja2 templates in `templates/`.

Only numbers formatted here reach a deck: the sandboxed environment is strict (a missing value
is an error, not an empty string), and its `finalize` refuses any value that is not a number
formatted by `num` or a name from the safe character set. Rendering is deterministic.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from dataclasses import asdict
from pathlib import Path

import jinja2
from jinja2.sandbox import SandboxedEnvironment

from . import __version__
from .specimen import Packing, bond_types, specimen_hash
from .study import Study

SHIPPED_TEMPLATES = Path(__file__).resolve().parent.parent / "templates"
DECK_NAME = "in.brazilian"
DATA_NAME = "specimen.data"
BONDS_NAME = "bonds.lmp"        # bond_coeff lines, included by the deck
SAFE_TEXT = re.compile(r"^[A-Za-z0-9_.-]*$")
SNAPSHOTS_PER_OUTPUT = 10     # bond-state snapshots (crack classification) every 10 samples
# the displacement at the splitting load is about PEAK_LAW * D * sigma_c / E_c (measured on C35
# and the small disc, README "Loading rate"): it sets the loading rate and the run's length
PEAK_LAW = 2.1
MAX_DISPLACEMENT_OVER_EXPECTED = 10.0
MAX_DISPLACEMENT_OVER_DIAMETER = 0.2    # past 20 % of the diameter a disc is no longer tested


def expected_peak_mm(study: Study) -> float:
    m = study.initial
    return PEAK_LAW * study.specimen.diameter_mm * m.sigma_c / (m.E_c * 1e3)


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
    env = SandboxedEnvironment(loader=jinja2.FileSystemLoader(str(folder or templates_dir())),
                               undefined=jinja2.StrictUndefined, autoescape=False,
                               keep_trailing_newline=True, finalize=_finalize)
    env.filters["num"] = num
    return env


# the few-particle mapping checks' own deck: no Brazilian run renders it, so a new check does
# not make stored runs stale
MAPPING_TEMPLATE = "in.mapping.j2"


def template_hash(folder: Path | None = None) -> str:
    """Hash of the templates a Brazilian deck is rendered from (part of every run key)."""
    h = hashlib.sha256()
    for path in sorted((folder or templates_dir()).glob("*.j2")):
        if path.name != MAPPING_TEMPLATE:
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


def deck_context(study: Study, packing: Packing) -> dict:
    """Everything the Brazilian deck and its data file need, as numbers."""
    type_of, types = bond_types(packing, study.numerics.bond_types)
    disc_r = packing.disc_radius_m
    r_max = float(packing.r_m.max())
    reach = max(0.15 * 2 * disc_r, max_displacement_mm(study) * 1e-3 + 4 * r_max)
    jaw_radius_m = study.loading.jaw_radius_ratio * disc_r
    jaw_top, jaw_bottom = packing.jaw_centres_m(jaw_radius_m)
    ctx = {
        "pycal_version": __version__, "name": study.name, "deck_name": DECK_NAME,
        "data_file": DATA_NAME, "bond_file": BONDS_NAME, "particles": packing.particles,
        "bonds": int(len(packing.bonds)), "jaw_radius_m": jaw_radius_m,
        "jaw_top_centre_m": jaw_top, "jaw_bottom_centre_m": jaw_bottom,
        "bond_coeffs": [asdict(t) for t in types], "thickness_m": packing.thickness_m,
        "radius_min_m": float(packing.r_m.min()), "platen_top_m": packing.platen_top_m,
        "platen_bottom_m": packing.platen_bottom_m,
        "near_top_m": packing.platen_top_m - reach, "near_bot_m": packing.platen_bottom_m + reach,
        "skin_m": 0.3 * float(packing.r_m.min()),
        "snapshot_every": study.numerics.output_every * SNAPSHOTS_PER_OUTPUT,
        "specimen_hash": specimen_hash(study.specimen),
        "box_lo_m": -1.6 * disc_r, "box_hi_m": 1.6 * disc_r, "box_z_m": r_max,
        **study.initial.as_dict(), **asdict(study.loading), **asdict(study.numerics),
        "density_kg_m3": study.specimen.density_kg_m3, "peak_law": PEAK_LAW,
        "max_over_expected": MAX_DISPLACEMENT_OVER_EXPECTED,
        "max_over_diameter": MAX_DISPLACEMENT_OVER_DIAMETER,
        "diameter_m": 2 * disc_r,
    }
    ctx.update(data_tables(packing, type_of))
    return ctx


def write_deck(folder: Path, deck_template: str, ctx: dict) -> None:
    """The deck, its data file and its bond-coefficient file, rendered from `ctx`."""
    env = environment()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ctx["deck_name"]).write_text(env.get_template(deck_template).render(ctx))
    (folder / ctx["data_file"]).write_text(env.get_template("specimen.data.j2").render(ctx))
    (folder / ctx["bond_file"]).write_text(env.get_template("bond_coeffs.lmp.j2").render(ctx))


def render_deck(study: Study, packing: Packing, folder: Path) -> dict:
    """Write `in.brazilian`, `specimen.data` and `bonds.lmp` into `folder`; return the
    context used."""
    ctx = deck_context(study, packing)
    write_deck(folder, "in.brazilian.j2", ctx)
    return ctx
