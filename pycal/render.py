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
DATA_NAME = "specimen.data"
BONDS_NAME = "bonds.lmp"        # bond_coeff lines, included by the deck
SAFE_TEXT = re.compile(r"^[A-Za-z0-9_.-]*$")
SNAPSHOTS_PER_OUTPUT = 10     # bond-state snapshots (crack classification) every 10 samples
# the loading protocol's switch to the quasi-static speed comes, at the latest, once this share
# of the bonds has broken (templates/run.lmp.j2): on decks/c35 a lone bond under a strip broke at
# 0.27 of the peak's travel, and the damage before the peak began past 0.8 of it (0.2 % is 4 of
# C35's 1,916 bonds)
SWITCH_BROKEN_FRACTION = 0.002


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


def scatter_seed(study: Study) -> int | None:
    """The seed of the bonds' Weibull weights (the packing's), or None without a strength
    scatter: then bonds.lmp is the one a study without the scatter renders, byte for byte."""
    return study.specimen.seed if study.initial.strength_scatter > 0 else None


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
