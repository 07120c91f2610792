"""The calibrated material, handed to the user's own model: `pycal export` and `pycal specimen`.

- `export` writes `material.lmp` (the microparameters as variables, the contact and bond
  styles, the mapping's derived coefficients and the time-step rule, rendered from the very
  templates every pycal deck includes, so not one line of the engine's input is copied by
  hand) and a README.md of what the set was calibrated at.
- `specimen` builds a bonded packing of the user's outline at the calibration's radii,
  porosity and bonding rule, and writes `specimen.data` (atoms and bonds), `bonds.lmp` (each
  bond's coefficients, by the same formulas as pycal's decks), `groups.lmp` (the boundary discs
  of each side) and the material at this specimen's thickness.

A calibration folder names its study (summary.json `study`, `overrides`); one whose study has
changed since (another calibration key) is refused, and so is one that did not converge unless
`force`, which the files then say.
"""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from . import __version__
from .render import BONDS_NAME, DATA_NAME, data_tables, environment, scatter_seed
from .scene import scene_of
from .specimen import Packing, bond_coeff_rows, bond_types, build_packing, specimen_hash
from .study import Study, StudyError, load_study

MATERIAL_NAME = "material.lmp"
USER_DECK = "in.yours"       # the user's deck, as material.lmp's comments name it
GROUPS_NAME = "groups.lmp"
MATERIAL_TEMPLATE = "export/material.lmp.j2"
BOX_MARGIN = 0.3           # the data file's box beyond the outline, a fraction of its size


def calibration_summary(folder: Path) -> dict:
    """A finished calibration's summary.json, refused (exit 2) when the folder is none."""
    path = folder / "summary.json"
    if not path.is_file():
        raise StudyError(str(folder), "summary.json", "not a finished calibration's folder "
                         "(pycal calibrate writes it under runs/calibrations/)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        raise StudyError(str(path), "summary.json", "is not JSON") from None


def calibrated(folder: Path, force: bool) -> tuple[dict, Study]:
    """The summary and the study (at its estimate) of a calibration folder that still matches
    its study, and converged (or `force`)."""
    from .calibrate import calibration_key

    summary = calibration_summary(folder)
    where = str(folder / "summary.json")
    if not summary.get("study"):
        raise StudyError(where, "study", "missing: a calibration from before pycal export; "
                                         "calibrate again")
    study = load_study(summary["study"], summary.get("overrides") or [])
    if summary.get("calibration_key") != calibration_key(study):
        raise StudyError(where, "calibration_key", f"{summary['study']} has changed since "
                         "this calibration (another specimen, loading, target, steps or "
                         "calibration section): calibrate it again")
    if not summary.get("converged") and not force:
        raise StudyError(where, "converged", "false: this calibration did not meet its "
                         "targets (--force exports it anyway, and the files say so)")
    return summary, study.with_microparameters(**summary["estimate"])


def splitting_or_first(study: Study) -> Study:
    """The test whose specimen and numerics the material is read at: the splitting test."""
    tests = study.named_tests()
    return next((t for _, t in tests if scene_of(t).splitting), tests[0][1])


def material_text(summary: dict, study: Study, folder: Path, thickness_m: float,
                  radius_min_m: float) -> str:
    """material.lmp: the provenance of every microparameter, then the microparameters and the
    interactions exactly as pycal's decks include them (and, for a calibration that did not
    converge, exported with --force, that it did not)."""
    test = splitting_or_first(study)
    interval = summary.get("interval") or {}
    rows = [{"name": p, "value": v, "interval": interval.get(p),
             "free": p in interval, "fixed": p in study.fixed}
            for p, v in study.initial.as_dict().items()]
    ctx = {**study.initial.as_dict(), **asdict(test.numerics),
           "density_kg_m3": test.specimen.density_kg_m3, "thickness_m": thickness_m,
           "radius_min_m": radius_min_m, "deck_name": USER_DECK, "bond_file": BONDS_NAME,
           "pycal_version": __version__, "calibration": folder.name,
           "calibration_key": summary["calibration_key"], "study_name": study.name,
           "forced": not summary.get("converged"), "rows": rows}
    return environment().get_template(MATERIAL_TEMPLATE).render(ctx)


def readme_text(summary: dict, study: Study, folder: Path) -> str:
    """README.md: what the set was calibrated at, and where it holds."""
    lines = [f"# The calibrated material of {study.name}", "",
             f"From pycal {__version__}, calibration `{folder.name}` (key "
             f"`{summary['calibration_key']}`), study `{summary['study']}`"
             + (f" with {', '.join(summary['overrides'])}" if summary.get("overrides") else "")
             + ".", ""]
    if not summary.get("converged"):
        lines += ["**This calibration did not converge** (exported with --force): its "
                  "estimate does not meet every target.", ""]
    lines += ["It was calibrated on these tests, and holds at their particle sizes and packing "
              "rules (a finer packing at the same microparameters is weaker: "
              "docs/limits.md):", ""]
    for name, test in study.named_tests():
        s = test.specimen
        shape = (f"{s.width_mm:g} x {s.height_mm:g} mm rectangle" if s.width_mm is not None
                 else f"{s.diameter_mm:g} mm disc")
        target = ", ".join(f"{k} {v:.4g}" for k, v in test.target.values().items())
        lines.append(f"- {name or study.name}: {test.scene}, a {shape}, {s.thickness_mm:g} mm "
                     f"thick; radii uniform in {s.radius_min_mm:g}-{s.radius_max_mm:g} mm, "
                     f"porosity {s.porosity:g}, bonds between discs closer than "
                     f"{s.bond_gap_ratio:g} x radius_min; target {target}")
    lines += ["", "`material.lmp` holds the microparameters (each with its estimate and 95 % "
              "interval), the contact and bond styles and the time-step rule. Include it after "
              "`read_data`; it includes `bonds.lmp`, which `pycal specimen` writes for your "
              "outline with the same formulas. Its `variable t` and the time step are this "
              "calibration's specimen's: `pycal specimen` writes a material.lmp at your "
              "specimen's thickness and smallest radius.", ""]
    return "\n".join(lines)


def export(folder: Path, out: Path, force: bool) -> list[Path]:
    """`pycal export`: material.lmp and README.md of a calibration, into `out`."""
    summary, study = calibrated(folder, force)
    test = splitting_or_first(study)
    texts = {MATERIAL_NAME: material_text(summary, study, folder,
                                          test.specimen.thickness_mm * 1e-3,
                                          test.specimen.radius_min_mm * 1e-3),
             "README.md": readme_text(summary, study, folder)}
    return _write(out, texts)


def _write(out: Path, texts: dict) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in texts.items():
        (out / name).write_text(text)
        paths.append(out / name)
    return paths


# ---- pycal specimen --------------------------------------------------------------------------

def kept(packing: Packing, keep: np.ndarray) -> Packing:
    """The packing with only the discs `keep` and the bonds between them; a disc left with no
    bond is removed too (it would lie loose)."""
    bonded = keep[packing.bonds[:, 0]] & keep[packing.bonds[:, 1]]
    keep = keep & (np.bincount(packing.bonds[bonded].ravel(), minlength=len(keep)) > 0)
    bonds = packing.bonds[keep[packing.bonds[:, 0]] & keep[packing.bonds[:, 1]]]
    index = np.cumsum(keep) - 1
    return replace(packing, x_m=packing.x_m[keep], r_m=packing.r_m[keep], bonds=index[bonds])


def notched(packing: Packing, depth_m: float, width_m: float) -> Packing:
    """The packing with a notch sawn into its bottom edge at mid-span: every disc that
    reaches into the slot |x| < width / 2, y < bottom + depth is removed, with its bonds (a
    lab saws a notch after casting, through whatever lies there)."""
    x, r = packing.x_m, packing.r_m
    bottom = float(np.min(x[:, 1] - r))
    cut = (np.abs(x[:, 0]) - r < 0.5 * width_m) & (x[:, 1] - r < bottom + depth_m)
    return kept(packing, ~cut)


def read_polygon(path: Path) -> np.ndarray:
    """A polygon's vertices (n, 2), mm, from a file of "x y" lines ('#' starts a comment);
    refused (exit 2) unless it holds 3 or more vertices enclosing an area."""
    if not path.is_file():
        raise StudyError(path, "file", "missing: give a file of 'x y' vertex lines, mm")
    rows = []
    for k, line in enumerate(path.read_text().splitlines(), 1):
        text = line.split("#")[0].split()
        if not text:
            continue
        try:
            x, y = (float(v) for v in text)
        except ValueError:
            raise StudyError(path, f"line {k}", f"{line.strip()!r}: a vertex is two numbers, "
                                                "x y in mm") from None
        if not (np.isfinite(x) and np.isfinite(y)):
            raise StudyError(path, f"line {k}", "a vertex must be finite")
        rows.append((x, y))
    xy = np.array(rows)
    area = 0.5 * abs(np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
                     ) if len(rows) >= 3 else 0.0
    if area <= 0:
        raise StudyError(path, "vertices", f"{len(rows)} vertices enclosing no area: a polygon "
                                           "needs 3 or more")
    return xy


def inside_polygon(packing: Packing, vertices_m: np.ndarray) -> np.ndarray:
    """Which discs lie wholly inside the polygon: the centre inside (even-odd rule) and at
    least a radius from every edge."""
    from matplotlib.path import Path as Outline

    x, r = packing.x_m, packing.r_m
    inside = Outline(vertices_m).contains_points(x)
    a, b = vertices_m, np.roll(vertices_m, -1, axis=0)
    ab = b - a
    t = np.clip(((x[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    gap = np.linalg.norm(x[:, None, :] - (a + t[..., None] * ab), axis=-1).min(axis=1)
    return inside & (gap >= r)


def side_groups(packing: Packing) -> dict:
    """The boundary discs of each side (1-based ids): those within one largest radius of the
    outline's left, right, bottom and top extreme."""
    x, r = packing.x_m, packing.r_m
    reach = float(r.max())
    left, right = np.min(x[:, 0] - r), np.max(x[:, 0] + r)
    bottom, top = np.min(x[:, 1] - r), np.max(x[:, 1] + r)
    masks = {"left": x[:, 0] - r <= left + reach, "right": x[:, 0] + r >= right - reach,
             "bottom": x[:, 1] - r <= bottom + reach, "top": x[:, 1] + r >= top - reach}
    return {side: (np.flatnonzero(m) + 1).tolist() for side, m in masks.items()}


def groups_text(groups: dict) -> str:
    lines = ["# pycal specimen: the boundary discs of each side (within one largest radius)"]
    for side, ids in groups.items():
        for k in range(0, len(ids), 20):
            lines.append(f"group           {side} id {' '.join(map(str, ids[k:k + 20]))}")
    return "\n".join(lines) + "\n"


def specimen_files(summary: dict, study: Study, folder: Path, outline: dict, seed: int
                   ) -> dict:
    """The files of `pycal specimen` for `outline` ({"disc": D}, {"rectangle": (W, H),
    "notch": (depth, width) or None} or {"polygon": vertices (n, 2)}, with "thickness": T;
    mm), as texts. A polygon's discs are centred on its bounding box's centre."""
    test = splitting_or_first(study)
    spec = replace(test.specimen, seed=seed, ensemble=1,
                   thickness_mm=outline.get("thickness") or test.specimen.thickness_mm)
    if outline.get("radii"):
        spec = replace(spec, radius_min_mm=outline["radii"][0], radius_max_mm=outline["radii"][1])
    polygon = outline.get("polygon")
    if "disc" in outline:
        spec = replace(spec, diameter_mm=outline["disc"], width_mm=None, height_mm=None)
    elif polygon is not None:
        # cut from a rectangle packed round it, as a core is cut from a cast block
        lo, hi = polygon.min(axis=0), polygon.max(axis=0)
        spec = replace(spec, width_mm=float(hi[0] - lo[0]), height_mm=float(hi[1] - lo[1]))
    else:
        width, height = outline["rectangle"]
        spec = replace(spec, width_mm=width, height_mm=height)
    packing = build_packing(spec)
    if polygon is not None:
        centred = (polygon - 0.5 * (polygon.min(axis=0) + polygon.max(axis=0))) * 1e-3
        packing = kept(packing, inside_polygon(packing, centred))
    if outline.get("notch"):
        packing = notched(packing, outline["notch"][0] * 1e-3, outline["notch"][1] * 1e-3)
    type_of, types = bond_types(packing, test.numerics.bond_types)
    scatter = scatter_seed(replace(study, specimen=spec))
    half_x = 0.5 * (packing.width_m or 2 * packing.disc_radius_m)
    half_y = 0.5 * (packing.height_m or 2 * packing.disc_radius_m)
    size = max(half_x, half_y)
    ctx = {"specimen_hash": specimen_hash(spec), "particles": packing.particles,
           "bonds": int(len(packing.bonds)), "pycal_version": __version__,
           "bond_coeffs": bond_coeff_rows(types, type_of, scatter),
           "strength_scatter": study.initial.strength_scatter,
           "box_lo_m": -(half_x + BOX_MARGIN * size), "box_hi_m": half_x + BOX_MARGIN * size,
           "box_y_lo_m": -(half_y + BOX_MARGIN * size),
           "box_y_hi_m": half_y + BOX_MARGIN * size, "box_z_m": float(packing.r_m.max()),
           "deck_name": MATERIAL_NAME, **data_tables(packing, type_of)}
    env = environment()
    return {DATA_NAME: env.get_template("specimen.data.j2").render(ctx),
            BONDS_NAME: env.get_template("bond_coeffs.lmp.j2").render(ctx),
            GROUPS_NAME: groups_text(side_groups(packing)),
            MATERIAL_NAME: material_text(summary, study, folder, packing.thickness_m,
                                         float(packing.r_m.min()))}


def radii_warning(study: Study, radii: tuple | None) -> str:
    """'' at the calibrated radii; else why the set may not hold at `radii` (mm)."""
    s = splitting_or_first(study).specimen
    if radii is None or (radii[0] == s.radius_min_mm and radii[1] == s.radius_max_mm):
        return ""
    return (f"radii {radii[0]:g}-{radii[1]:g} mm are not the calibrated {s.radius_min_mm:g}-"
            f"{s.radius_max_mm:g} mm: a set holds at its radii (at c35-joint's estimate a "
            "packing 2 times finer is 16 % weaker in splitting, 20 % in compression; "
            "docs/limits.md)")


def write_specimen(folder: Path, out: Path, outline: dict, seed: int, force: bool
                   ) -> tuple[list[Path], str]:
    """`pycal specimen`: the user's outline, bonded at the calibration's rules, into `out`;
    and the warning its radii call for ('' at the calibrated radii)."""
    summary, study = calibrated(folder, force)
    radii = outline.get("radii")
    if radii is not None and radii[0] > radii[1]:
        raise StudyError("--radii", "radii", f"{radii[0]:g} {radii[1]:g}: the smaller first")
    return _write(out, specimen_files(summary, study, folder, outline, seed)), radii_warning(
        study, radii)
