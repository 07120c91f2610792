"""The specimen: a quasi-2D bonded packing, a disc (the Brazilian test) or a rectangle
(`specimen.width_mm` and `height_mm`: uniaxial compression).

Packing is by radius expansion: particles (radii uniform in the study's range, drawn until
their area fills the outline to the target porosity) start at random places at 60 % size and
grow to full size while overlaps are relaxed geometrically (a Jacobi projection, inside the
circular or rectangular boundary). A polydisperse 2D packing jams near porosity 0.18; past that
the overlaps that remain are trimmed from the radii, so the porosity reached is reported, not
assumed.
Every pair closer than `bond_gap_ratio * radius_min` is bonded; a particle with fewer than two
bonds (a floater) is bonded to its nearest neighbours, and one that has none within reach is
removed. The packing is stress free by construction (bonds take the packed state as their
reference and no unbonded pair overlaps). Packings are cached by the hash of their fields.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .study import Specimen

PACKING_VERSION = 1          # bump when the algorithm changes: it is part of the cache key
GROWTH_ITERATIONS = 3000
FLOATER_REACH = 0.5          # floaters bond to neighbours within this gap / radius_min


@dataclass(frozen=True)
class Packing:
    """Particle centres x_m (n, 2), radii r_m (n,) and bonded pairs (m, 2), SI units."""

    x_m: np.ndarray
    r_m: np.ndarray
    bonds: np.ndarray
    disc_radius_m: float
    thickness_m: float
    porosity_target: float
    removed_floaters: int
    width_m: float = 0.0          # a rectangle's outline (0: the packing is a disc)
    height_m: float = 0.0

    @property
    def particles(self) -> int:
        return len(self.r_m)

    @property
    def is_rectangle(self) -> bool:
        return self.width_m > 0

    @property
    def area_m2(self) -> float:
        return self.width_m * self.height_m if self.is_rectangle else np.pi * self.disc_radius_m**2

    @property
    def porosity(self) -> float:
        return 1.0 - float(np.sum(np.pi * self.r_m**2)) / self.area_m2

    @property
    def coordination(self) -> float:
        return 2.0 * len(self.bonds) / self.particles

    @property
    def platen_top_m(self) -> float:
        return float(np.max(self.x_m[:, 1] + self.r_m))

    @property
    def platen_bottom_m(self) -> float:
        return float(np.min(self.x_m[:, 1] - self.r_m))

    def jaw_centres_m(self, jaw_radius_m: float, which=None) -> tuple[float, float]:
        """Centres (y) of the top and bottom jaw circles of radius `jaw_radius_m` that touch
        the discs `which` (a mask; default all) without overlapping any of them: disc i lies
        inside a jaw centred at (0, yc) when x_i^2 + (y_i - yc)^2 <= (R_j - r_i)^2, so the top
        jaw sits at yc = max_i (y_i - sqrt((R_j - r_i)^2 - x_i^2)), the bottom one mirrored."""
        which = slice(None) if which is None else which
        x, r = self.x_m[which], self.r_m[which]
        reach = np.sqrt((jaw_radius_m - r) ** 2 - x[:, 0] ** 2)
        return (float(np.max(x[:, 1] - reach)), float(np.min(x[:, 1] + reach)))


def _tree(x: np.ndarray):
    """A k-d tree of the centres (scipy.spatial imported here: only a new packing needs it,
    and it took 0.4 s of every `pycal` start)."""
    from scipy.spatial import cKDTree

    return cKDTree(x)


def specimen_hash(spec: Specimen) -> str:
    """One packing's key: the ensemble size is not part of it (members are cached by seed),
    nor are the rectangle's fields of a disc (None), so a disc's key is what it always was."""
    fields = {k: v for k, v in asdict(spec).items() if k != "ensemble" and v is not None}
    state = {"specimen": fields, "packing_version": PACKING_VERSION}
    return hashlib.sha256(json.dumps(state, sort_keys=True).encode()).hexdigest()[:16]


def estimated_particles(spec: Specimen) -> int:
    """Particle count the packing will draw (before trimming), for a size check up front."""
    mean_area = np.pi * (spec.radius_min_mm**2 + spec.radius_min_mm * spec.radius_max_mm
                         + spec.radius_max_mm**2) / 3.0
    return int(_solid_area_mm2(spec) / mean_area) + 1


def _solid_area_mm2(spec: Specimen) -> float:
    """The particles' area the outline holds at the target porosity (the disc's in the order
    of operations it always had: a last-bit change moves the random stream, so every disc)."""
    if spec.width_mm is not None:
        return (1.0 - spec.porosity) * spec.width_mm * spec.height_mm
    return (1.0 - spec.porosity) * np.pi * (spec.diameter_mm / 2) ** 2


def _draw_radii(rng, spec: Specimen) -> np.ndarray:
    target_area = _solid_area_mm2(spec)
    n_guess = estimated_particles(spec) + 16
    r = rng.uniform(spec.radius_min_mm, spec.radius_max_mm, size=2 * n_guess)
    n = int(np.searchsorted(np.cumsum(np.pi * r**2), target_area)) + 1
    return r[:n]


def _inside(x, y, rs, outline):
    """Particles moved back inside the outline: ("disc", R) or ("rectangle", W / 2, H / 2).
    A disc's are moved in place: the relaxation hands over this pass's new coordinates."""
    if outline[0] == "rectangle":
        half_w, half_h = outline[1], outline[2]
        return np.clip(x, -(half_w - rs), half_w - rs), np.clip(y, -(half_h - rs), half_h - rs)
    rad = np.sqrt(x * x + y * y)
    out = rad + rs > outline[1]
    pull = (outline[1] - rs[out]) / rad[out]
    x[out] *= pull
    y[out] *= pull
    return x, y


def _relax(x, r, outline):
    """Grow from 60 % size to full size while projecting overlapping pairs apart.

    The coordinates go column by column (x, y), not as (n, 2) rows: the same arithmetic in the
    same order, so every packing is the same to the last bit, at two thirds of the time (a C35
    disc 2.3 -> 1.7 s; sqrt(dx^2 + dy^2) is what the norm over a row of two computed)."""
    n = len(r)
    reach = 2.0 * r.max()
    xy = np.ascontiguousarray(x)
    for it in range(GROWTH_ITERATIONS):
        scale = min(1.0, 0.6 + 0.8 * it / GROWTH_ITERATIONS)
        rs = r * scale
        pairs = _tree(xy).query_pairs(reach * scale, output_type="ndarray")
        px, py = xy[:, 0], xy[:, 1]
        i, j = pairs[:, 0], pairs[:, 1]
        dx, dy = px[j] - px[i], py[j] - py[i]
        dist = np.maximum(np.sqrt(dx * dx + dy * dy), 1e-12)
        ri, rj = rs[i], rs[j]
        overlap = ri + rj - dist
        hit = np.flatnonzero(overlap > 0)
        i, j, dx, dy, dist, overlap, ri, rj = (
            a[hit] for a in (i, j, dx, dy, dist, overlap, ri, rj))
        half = 0.5 * overlap
        push_x, push_y = (dx / dist) * half, (dy / dist) * half
        w = rj**2 / (ri**2 + rj**2)        # the smaller disc moves more
        # half the overlap a pass: under-relaxed, stable. One bincount over i then j adds each
        # disc's pushes in the order two np.add.at calls did, bit for bit, at half their cost
        ends = np.concatenate([i, j])
        move_x = np.bincount(ends, np.concatenate([-push_x * w, push_x * (1 - w)]), n)
        move_y = np.bincount(ends, np.concatenate([-push_y * w, push_y * (1 - w)]), n)
        xy = np.stack(_inside(px + move_x, py + move_y, rs, outline), axis=1)
        if scale == 1.0 and (not len(overlap) or overlap.max() < 1e-4 * r.min()):
            break
    return xy


def _trim_overlaps(x, r):
    """Shrink radii until no pair overlaps (the jammed packing keeps small overlaps)."""
    r = r.copy()
    for _ in range(100):
        pairs = _tree(x).query_pairs(2 * r.max(), output_type="ndarray")
        dist = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
        overlap = r[pairs[:, 0]] + r[pairs[:, 1]] - dist
        hit = overlap > 0
        if not hit.any():
            break
        shrink = np.zeros_like(r)
        np.maximum.at(shrink, pairs[hit, 0], overlap[hit] / 2)
        np.maximum.at(shrink, pairs[hit, 1], overlap[hit] / 2)
        r -= shrink * (1 + 1e-9)
    return r


def _bond(x, r, gap_max, floater_gap):
    tree = _tree(x)
    pairs = tree.query_pairs(2 * r.max() + floater_gap, output_type="ndarray")
    gap = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - r[pairs[:, 0]] - r[pairs[:, 1]]
    bonded = gap <= gap_max
    counts = np.bincount(pairs[bonded].ravel(), minlength=len(r))
    # floaters: add their nearest neighbours (by gap) until they hold two bonds
    for p in np.flatnonzero(counts < 2):
        cand = np.flatnonzero(((pairs[:, 0] == p) | (pairs[:, 1] == p)) & ~bonded
                              & (gap <= floater_gap))
        for k in cand[np.argsort(gap[cand])][: 2 - counts[p]]:
            bonded[k] = True
            counts[pairs[k]] += 1
    return pairs[bonded], counts


def build_packing(spec: Specimen) -> Packing:
    rng = np.random.default_rng(spec.seed)
    disc_r = spec.diameter_mm / 2.0
    r = _draw_radii(rng, spec)
    if spec.width_mm is not None:
        half = np.array([spec.width_mm, spec.height_mm]) / 2.0
        outline = ("rectangle", *half)
        x = rng.uniform(-1, 1, (len(r), 2)) * (half - r[:, None])
    else:
        outline = ("disc", disc_r)
        rho = np.sqrt(rng.uniform(0, 1, len(r))) * (disc_r - r)
        theta = rng.uniform(0, 2 * np.pi, len(r))
        x = np.c_[rho * np.cos(theta), rho * np.sin(theta)]
    x = _relax(x, r, outline)
    r = _trim_overlaps(x, r)
    gap_max = spec.bond_gap_ratio * spec.radius_min_mm
    bonds, counts = _bond(x, r, gap_max, FLOATER_REACH * spec.radius_min_mm)
    keep = counts > 0
    removed = int((~keep).sum())
    if removed:
        index = np.cumsum(keep) - 1
        x, r = x[keep], r[keep]
        bonds = index[bonds]
    order = np.lexsort((bonds[:, 1], bonds[:, 0]))
    return Packing(x_m=x * 1e-3, r_m=r * 1e-3, bonds=bonds[order].astype(np.int64),
                   disc_radius_m=disc_r * 1e-3, thickness_m=spec.thickness_mm * 1e-3,
                   porosity_target=spec.porosity, removed_floaters=removed,
                   width_m=(spec.width_mm or 0.0) * 1e-3, height_m=(spec.height_mm or 0.0) * 1e-3)


def packing_path(spec: Specimen, store_root: Path) -> Path:
    """Where a packing is kept: <its hash>.npz under the folder PYCAL_PACKINGS names, else under
    the store's specimens/. A packing does not depend on the microparameters or the loading,
    so stores can share one folder of them (the test suite's do: a small disc takes 0.5 s)."""
    shared = os.environ.get("PYCAL_PACKINGS")
    folder = Path(shared) if shared else Path(store_root) / "specimens"
    return folder / f"{specimen_hash(spec)}.npz"


def load_packing(spec: Specimen, store_root: Path) -> Packing:
    """The packing for `spec`, from its cache (`packing_path`) or built now."""
    path = packing_path(spec, store_root)
    folder = path.parent
    if path.exists():
        z = np.load(path)
        return Packing(x_m=z["x_m"], r_m=z["r_m"], bonds=z["bonds"],
                       disc_radius_m=float(z["disc_radius_m"]),
                       thickness_m=float(z["thickness_m"]),
                       porosity_target=float(z["porosity_target"]),
                       removed_floaters=int(z["removed_floaters"]),
                       width_m=float(z["width_m"]) if "width_m" in z else 0.0,
                       height_m=float(z["height_m"]) if "height_m" in z else 0.0)
    packing = build_packing(spec)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".{path.stem}.{os.getpid()}.npz"
    np.savez(tmp, x_m=packing.x_m, r_m=packing.r_m, bonds=packing.bonds,
             disc_radius_m=packing.disc_radius_m, thickness_m=packing.thickness_m,
             porosity_target=packing.porosity_target, removed_floaters=packing.removed_floaters,
             width_m=packing.width_m, height_m=packing.height_m)
    os.replace(tmp, path)    # atomic: a reader never sees half a file
    return packing


@dataclass(frozen=True)
class BondType:
    """One bond_coeff type: mean geometry of the bonds binned into it (SI units).

    area_m2 = 2 Rb t, inertia_m4 = (2 Rb)^3 t / 12, length_m = initial centre distance;
    meff_area_m2 and ieff_m4 give the pair's effective mass and inertia per unit rho*t."""

    count: int
    rb_m: float
    length_m: float
    area_m2: float
    inertia_m4: float
    meff_area_m2: float
    ieff_m4: float


def bond_types(packing: Packing, n_types: int) -> tuple[np.ndarray, list[BondType]]:
    """Bin bonds into `n_types` types by Rb = min(R1, R2) (equal-count bins, each with its
    bonds' mean geometry); n_types = 0 (or >= bonds) gives every bond its own exact type."""
    i, j = packing.bonds[:, 0], packing.bonds[:, 1]
    if len(i) == 0:      # no bonds (a contact-only check): one unused type, LAMMPS wants one
        i, j = np.array([0]), np.array([min(1, packing.particles - 1)])
    r1, r2 = packing.r_m[i], packing.r_m[j]
    rb = np.minimum(r1, r2)
    length = np.linalg.norm(packing.x_m[i] - packing.x_m[j], axis=1)
    t = packing.thickness_m
    a1, a2 = np.pi * r1**2, np.pi * r2**2
    meff = a1 * a2 / (a1 + a2)
    in1, in2 = 0.5 * a1 * r1**2, 0.5 * a2 * r2**2
    ieff = in1 * in2 / (in1 + in2)
    n_types = len(rb) if n_types <= 0 else min(n_types, len(rb))
    order = np.argsort(rb, kind="stable")
    type_of = np.empty(len(packing.bonds), dtype=np.int64)
    if n_types == len(rb) == len(type_of):
        # a type per bond (the default): each bin holds one bond, whose mean is itself; the
        # same numbers as the loop below without its 8,000 one-element means (0.1 s a C35
        # deck, twice a run: its deck and its crack map)
        type_of[order] = np.arange(1, len(order) + 1)
        bins = zip([1] * len(order), rb[order].tolist(), length[order].tolist(),
                   meff[order].tolist(), ieff[order].tolist(), strict=True)
    else:
        bins = []     # (count, mean Rb, length, meff, ieff) of each equal-count bin
        for k, members in enumerate(np.array_split(order, n_types)):
            type_of[members[members < len(type_of)]] = k + 1
            bins.append((len(members), *(float(a[members].mean())
                                         for a in (rb, length, meff, ieff))))
    return type_of, [BondType(count=count, rb_m=rb_k, length_m=length_k, area_m2=2 * rb_k * t,
                              inertia_m4=(2 * rb_k) ** 3 * t / 12.0, meff_area_m2=meff_k,
                              ieff_m4=ieff_k)
                     for count, rb_k, length_k, meff_k, ieff_k in bins]


# the bonds' own uniform numbers u (strength_scatter) come from this stream and the packing's
# seed: the same u for a bond at every scatter (common random numbers), so a response is
# smooth in the scatter and a sweep can fit it
STRENGTH_STREAM = 48


def strength_weights(n_bonds: int, seed: int) -> np.ndarray:
    """Each bond's Weibull weight w = -ln(1 - u) / ln 2, in the packing's bond order: its
    strength factor is w^strength_scatter (the deck raises it, so `lmp -var strength_scatter`
    reaches every bond), a Weibull law of modulus m = 1 / strength_scatter and median 1."""
    u = np.random.default_rng([STRENGTH_STREAM, seed]).random(n_bonds)
    return -np.log1p(-u) / np.log(2.0)


def bond_coeff_rows(types: list[BondType], type_of: np.ndarray, seed: int | None) -> list[dict]:
    """The bond types as the bond_coeff template reads them; with a `seed` (a strength scatter:
    one type per bond) each type also holds its bond's Weibull weight."""
    rows = [dict(vars(t)) for t in types]      # asdict: 0.03 s of deep copies on C35
    if seed is not None and len(type_of):
        if len(types) != len(type_of):
            raise ValueError("a strength scatter needs one bond type per bond")
        for bond, w in enumerate(strength_weights(len(type_of), seed).tolist()):
            rows[type_of[bond] - 1]["weight"] = w
    return rows
