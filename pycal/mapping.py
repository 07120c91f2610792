"""Few-particle decks that prove the microparameter mapping before a calibration leans on it.

Each check renders `templates/in.mapping.j2` with the same interaction block as the Brazilian
deck, runs it through LAMMPS in a worker, and returns what it measured beside the analytic
value of DESIGN.md's mapping:
- pull:  a bonded pair pulled apart breaks at F_rc = sigma_c A (A = 2 Rb t), slope k_r = E_c A / L;
- shear: a bonded pair sheared (disc 2 on a circle round disc 1, no stretch, no rotation)
         breaks at F_sc = tau_c A;
- bend:  a bonded pair bent (each disc turned about its centre, in opposite senses) breaks at
         T_bc = sigma_c I / (beta Rb) (I = (2 Rb)^3 t / 12), slope k_b = E_c I / L;
- pull + bend: a bonded pair pulled apart while bent breaks where PFC's parallel-bond stress
         F/A + beta M Rb / I reaches sigma_c (beta: the moment-contribution factor);
- press: an unbonded pair pressed together has k_n = E_c t;
- slide: an unbonded pair set at an overlap, then sheared at that overlap, has a tangential
         slope k_s = k_n / kn_ks until it slides at Ft = mu Fn;
- wall:  a disc pressed by a rigid flat wall (the jaws' contact law) has k = 2 E_c t;
- bearing strip: discs pressed into a packing strip carry k = E_s t 2 r / h each, and a row
         across the strip's width its load per travel E_s w t / h;
- strip: a bonded triangular-lattice strip with the bond shear stiffness off has
         E = 2 k_r / (sqrt(3) t) = 2 E_c / sqrt(3) and Poisson's ratio 1/3;
- compression lattice: the compression scene's own deck and reader on a triangular-lattice
         rectangle between lubricated platens, shear springs on: the lattice's
         E = 2 sqrt(3) k_n (k_n + k_s) / (t (3 k_n + k_s)) and nu = (k_n - k_s) / (3 k_n + k_s)
         with k_n = k_r = E_c t and k_s = k_n / kn_ks (affine strain of the lattice; the discs
         do not turn, since the shear springs' moments on each disc cancel by symmetry);
- tension chains: two bonded chains in the tension scene, their end discs glued to its grips,
         carry k = 2 E_c t / (discs - 1) and peak at 2 sigma_c A;
- tension lattice: the compression lattice in the tension scene at kn_ks 1 (nu = 0): E =
         sqrt(3) E_c, the compression scene's;
- bending lattice: a 4 d x d lattice beam in the bending scene at kn_ks 1: its mid-span
         stiffness against beam theory with shear (Timoshenko) at E = sqrt(3) E_c, nu = 0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from . import __version__, bending, biaxial, compression, tension
from .brazilian import strip_bins
from .curve import read_curve
from .render import BONDS_NAME, MAPPING_TEMPLATE, data_tables, write_deck
from .run import execute
from .specimen import Packing, bond_coeff_rows, bond_types, strength_weights
from .study import Loading, Microparameters, Numerics, Specimen, Strip, Study

THICKNESS_M = 0.05
SCATTER_SEED = Specimen.seed      # the few-particle decks' bond weights: a study's first seed


@dataclass(frozen=True)
class Check:
    name: str
    measured: float
    expected: float
    unit: str

    @property
    def error(self) -> float:
        """Relative error; absolute where the expected value is 0."""
        return abs(self.measured - self.expected) / (abs(self.expected) or 1.0)


def _run(folder: Path, scenario: str, packing: Packing, micro: Microparameters,
         numerics: Numerics, **extra) -> np.ndarray:
    type_of, types = bond_types(packing, numerics.bond_types)
    ctx = {"pycal_version": __version__, "scenario": scenario, "deck_name": "in.mapping",
           "data_file": "pair.data", "bond_file": BONDS_NAME, "particles": packing.particles,
           "bonds": int(len(packing.bonds)),
           "bond_coeffs": bond_coeff_rows(types, type_of, SCATTER_SEED if micro.strength_scatter
                                          else None),
           "thickness_m": packing.thickness_m, "radius_min_m": float(packing.r_m.min()),
           "skin_m": 0.3 * float(packing.r_m.min()), "specimen_hash": scenario,
           "box_lo_m": -0.2, "box_hi_m": 0.2, "box_y_lo_m": -0.2, "box_y_hi_m": 0.2,
           "box_z_m": float(packing.r_m.max()),
           "density_kg_m3": 2400.0, **micro.as_dict(), **asdict(numerics), **extra}
    ctx.update(data_tables(packing, type_of))     # every check has at least one bond
    write_deck(folder, MAPPING_TEMPLATE, ctx)
    outcome, message = execute(folder, 600.0, deck="in.mapping")
    if outcome != "done":
        raise RuntimeError(f"mapping check {scenario} failed: {message}")
    return np.loadtxt(folder / "probe.txt", comments="#", ndmin=2)


def _pair(r1: float, r2: float, gap: float, bonded: bool) -> Packing:
    """Discs 1 and 2 on the x axis; an unbonded pair gets a bonded pair far away (discs 3, 4,
    never integrated), since bond_style bpm/rotational refuses a system with no bonds."""
    x = np.array([[0.0, 0.0], [r1 + r2 + gap, 0.0]])
    r = np.array([r1, r2])
    bonds = np.array([[0, 1]])
    if not bonded:
        x = np.vstack([x, [[0.0, 0.1], [r1 + r2, 0.1]]])
        r = np.r_[r, r1, r2]
        bonds = np.array([[2, 3]])
    return Packing(x_m=x, r_m=r, bonds=bonds, disc_radius_m=0.1,
                   thickness_m=THICKNESS_M, porosity_target=0.0, removed_floaters=0)


def _dt(micro: Microparameters, packing: Packing) -> float:
    m = 2400.0 * THICKNESS_M * math.pi * packing.r_m.min() ** 2
    return 0.1 * math.sqrt(m / (micro.E_c * 1e9 * THICKNESS_M))


NUMERICS = replace(Numerics(), bond_damping=0.0, contact_restitution=1.0, output_every=1)


def pull_pair(folder: Path, micro: Microparameters, r1=1.0e-3, r2=1.5e-3) -> list[Check]:
    packing = _pair(r1, r2, 0.0, True)
    area = 2 * min(r1, r2) * THICKNESS_M
    length = r1 + r2
    f_rc = micro.sigma_c * 1e6 * area
    k_r = micro.E_c * 1e9 * area / length
    dt = _dt(micro, packing)
    stretch_at_break = f_rc / k_r
    speed = stretch_at_break / (2000 * dt)          # ~2000 steps to break: 0.05 % per step
    probe = _run(folder, "pull", packing, micro, NUMERICS, timestep_s=dt, vx_m_s=speed,
                 steps=3000)
    force = probe[:, 2]                             # the bond pulls disc 1 toward +x
    intact = probe[:, 4] > 0
    stretch = probe[:, 1] - length
    sel = intact & (force > 0.1 * f_rc) & (force < 0.9 * f_rc)
    slope = np.polyfit(stretch[sel], force[sel], 1)[0]
    peak = float(force[intact].max()) if probe[-1, 4] == 0 else math.nan   # it must break
    return [Check("pull: peak bond force = F_rc", peak, f_rc, "N"),
            Check("pull: stiffness = k_r", float(slope), k_r, "N/m")]


def shear_pair(folder: Path, micro: Microparameters, r1=1.0e-3, r2=1.5e-3) -> list[Check]:
    packing = _pair(r1, r2, 0.0, True)
    area = 2 * min(r1, r2) * THICKNESS_M
    length = r1 + r2
    f_sc = micro.tau_c * 1e6 * area
    k_s = micro.E_c * 1e9 * area / length / micro.kn_ks
    dt = _dt(micro, packing)
    omega = (f_sc / k_s / length) / (2000 * dt)     # ~2000 steps to break
    probe = _run(folder, "shear", packing, micro, NUMERICS, timestep_s=dt, omega_rad_s=omega,
                 length_m=length, steps=3000)
    force = np.hypot(probe[:, 2], probe[:, 3])
    intact = probe[:, 4] > 0
    peak = float(force[intact].max()) if probe[-1, 4] == 0 else math.nan   # it must break
    # the shear displacement is the arc L * omega * t (no stretch on the circle)
    arc = length * omega * probe[:, 0]
    sel = intact & (force > 0.1 * f_sc) & (force < 0.9 * f_sc)
    slope = np.polyfit(arc[sel], force[sel], 1)[0]
    return [Check("shear: peak bond force = F_sc", peak, f_sc, "N"),
            Check("shear: stiffness = k_s = k_r / kn_ks", float(slope), k_s, "N/m")]


def _bend_probe(probe: np.ndarray):
    """A bent pair's relative rotation (rad), torque on disc 1 (N m) and whether the bond is
    intact, per sample: the rotation of each disc from its quaternion (w, k) = (cos(a/2),
    sin(a/2)) about z; the bond resists disc 1's turn."""
    turned = 2 * np.arctan2(probe[:, 7], probe[:, 6]) - 2 * np.arctan2(probe[:, 9], probe[:, 8])
    return turned, -probe[:, 5], probe[:, 4] > 0


def bend_pair(folder: Path, micro: Microparameters, r1=1.0e-3, r2=1.5e-3) -> list[Check]:
    """A bonded pair bent: each disc turned about its own centre in opposite senses. It breaks
    at T_bc = sigma_c I / (beta Rb)."""
    packing = _pair(r1, r2, 0.0, True)
    rb = min(r1, r2)
    inertia = (2 * rb) ** 3 * THICKNESS_M / 12
    length = r1 + r2
    t_bc = micro.sigma_c * 1e6 * inertia / (micro.beta * rb)
    k_b = micro.E_c * 1e9 * inertia / length
    dt = _dt(micro, packing)
    omega = 0.5 * (t_bc / k_b) / (2000 * dt)      # relative rotation 2 omega t: ~2000 steps
    probe = _run(folder, "bend", packing, micro, NUMERICS, timestep_s=dt,
                 period_s=2 * math.pi / omega, length_m=length, steps=3000)
    turned, torque, intact = _bend_probe(probe)
    sel = intact & (torque > 0.1 * t_bc) & (torque < 0.9 * t_bc)
    slope = np.polyfit(turned[sel], torque[sel], 1)[0]
    peak = float(torque[intact].max()) if probe[-1, 4] == 0 else math.nan   # it must break
    return [Check(f"bend: peak bond torque = T_bc = sigma_c I / (beta Rb), beta {micro.beta:g}",
                  peak, t_bc, "N m"),
            Check("bend: bending stiffness = k_b = E_c I / L", float(slope), k_b, "N m/rad")]


def pull_bend_pair(folder: Path, micro: Microparameters, r1=1.0e-3, r2=1.5e-3,
                   tension_share=0.5) -> list[Check]:
    """A bonded pair pulled apart while bent (tau_c far above the tensile stresses, so the shear
    share stays nil): it breaks where PFC's parallel-bond stress F/A + beta M Rb / I reaches
    sigma_c. Both shares grow in proportion; `tension_share` is F/A's part of sigma_c at the
    break. Measured: that stress at the last intact sample, from the probe's force and torque
    on disc 1 (its relative rise per step, about 1/2000, bounds how far it can overshoot)."""
    packing = _pair(r1, r2, 0.0, True)
    rb = min(r1, r2)
    area, inertia = 2 * rb * THICKNESS_M, (2 * rb) ** 3 * THICKNESS_M / 12
    length = r1 + r2
    sigma = micro.sigma_c * 1e6
    k_r = micro.E_c * 1e9 * area / length
    k_b = micro.E_c * 1e9 * inertia / length
    dt = _dt(micro, packing)
    steps_to_break = 2000
    # the tension share alone: F = tension_share sigma A at the break step
    speed = tension_share * sigma * area / k_r / (steps_to_break * dt)
    # the bending share: beta M Rb / I = (1 - tension_share) sigma at the break step
    moment = (1 - tension_share) * sigma * inertia / (micro.beta * rb)
    omega = 0.5 * (moment / k_b) / (steps_to_break * dt)
    probe = _run(folder, "pullbend", packing, micro, NUMERICS, timestep_s=dt, vx_m_s=speed,
                 period_s=2 * math.pi / omega, length_m=length, steps=3000)
    _, torque, intact = _bend_probe(probe)
    force = probe[:, 2]                             # the bond pulls disc 1 toward +x
    stress = force / area + micro.beta * np.abs(torque) * rb / inertia
    last = int(np.flatnonzero(intact)[-1]) if probe[-1, 4] == 0 else None   # it must break
    at_break = math.nan if last is None else float(stress[last])
    shares = "" if last is None else (f" (tension {force[last] / area / sigma:.2f} of it, "
                                      "bending the rest)")
    return [Check(f"tension + bending: F/A + beta M Rb / I at the break = sigma_c, beta "
                  f"{micro.beta:g}{shares}", at_break / 1e6, micro.sigma_c, "MPa")]


def slide_pair(folder: Path, micro: Microparameters, r1=1.5e-3, r2=1.5e-3,
               overlap=1e-5) -> list[Check]:
    """An unbonded pair placed at `overlap` (Fn = k_n overlap from the first step), then sheared
    at that overlap (disc 2 on a circle round disc 1, rotations frozen) until it slides: slope
    k_s = k_n / kn_ks, then Ft = mu Fn."""
    packing = _pair(r1, r2, -overlap, False)
    length = r1 + r2 - overlap
    k_n = micro.E_c * 1e9 * THICKNESS_M
    k_s = k_n / micro.kn_ks
    slip = micro.mu * k_n * overlap / k_s            # tangential displacement at sliding
    dt = _dt(micro, packing)
    omega = (slip / length) / (2000 * dt)            # ~2000 steps to slide, then 1000 sliding
    probe = _run(folder, "slide", packing, micro, NUMERICS, timestep_s=dt, omega_rad_s=omega,
                 length_m=length, steps=3000)
    angle = omega * probe[:, 0]
    normal = np.c_[np.cos(angle), np.sin(angle)]     # from disc 1 to disc 2
    force = probe[:, 2:4]                            # the contact pushes disc 1 away from 2
    f_n = -np.einsum("ij,ij->i", force, normal)
    f_t = np.abs(force[:, 0] * -normal[:, 1] + force[:, 1] * normal[:, 0])
    arc = length * angle
    sel = (f_t > 0.1 * micro.mu * f_n) & (f_t < 0.9 * micro.mu * f_n)
    slope = np.polyfit(arc[sel], f_t[sel], 1)[0]
    sliding = arc > 1.1 * slip
    return [Check("slide: normal force = k_n overlap", float(f_n.mean()), k_n * overlap, "N"),
            Check("slide: contact shear stiffness = k_s = k_n / kn_ks", float(slope), k_s,
                  "N/m"),
            Check("slide: sliding force / normal force = mu",
                  float(np.median(f_t[sliding] / f_n[sliding])), micro.mu, "-")]


def press_pair(folder: Path, micro: Microparameters, r1=1.5e-3, r2=1.5e-3) -> list[Check]:
    packing = _pair(r1, r2, 1e-6, False)
    dt = _dt(micro, packing)
    speed = -1e-5 / (2000 * dt)                     # 10 um of overlap in ~2000 steps
    probe = _run(folder, "press", packing, micro, NUMERICS, timestep_s=dt, vx_m_s=speed,
                 steps=2100)
    overlap = r1 + r2 - probe[:, 1]
    force = -probe[:, 2]                            # disc 1 is pushed toward -x
    sel = overlap > 1e-6
    slope = np.polyfit(overlap[sel], force[sel], 1)[0]
    return [Check("press: contact stiffness = k_n = E_c t", float(slope),
                  micro.E_c * 1e9 * THICKNESS_M, "N/m")]


def press_wall(folder: Path, micro: Microparameters, r=1.5e-3) -> list[Check]:
    """A held disc under a rigid flat wall moving onto it: the jaws' contact, k = 2 E_c t."""
    packing = _pair(r, r, 1e-3, False)               # disc 1 meets the wall; 2-4 never do
    dt = _dt(micro, packing)
    gap0, speed = 1e-6, 1e-5 / (2000 * dt)          # 10 um of overlap in ~2000 steps
    probe = _run(folder, "wall", packing, micro, NUMERICS, timestep_s=dt, speed_m_s=speed,
                 wall_y0_m=r + gap0, steps=2100)
    overlap = speed * probe[:, 0] - gap0
    force = np.abs(probe[:, 1])
    sel = overlap > 1e-6
    slope = np.polyfit(overlap[sel], force[sel], 1)[0]
    return [Check("wall: jaw contact stiffness = 2 E_c t", float(slope),
                  2 * micro.E_c * 1e9 * THICKNESS_M, "N/m")]


STRIP = Strip(thickness_mm=3.2, width_mm=25.0, modulus_GPa=0.27)   # ASTM C496's, plywood


def _press_strip(folder: Path, micro: Microparameters, radii, x_m, strip: Strip) -> tuple:
    """Discs of `radii` at `x_m`, tops level at y = 0, under a flat bearing with `strip`
    moving down onto them: (travel m, each radius bin's load N, the bins)."""
    radii, x_m = np.asarray(radii, float), np.asarray(x_m, float)
    far = np.array([[0.0, -0.1], [2 * radii[0], -0.1]])    # bpm needs a bond: a far pair
    packing = Packing(x_m=np.vstack([np.c_[x_m, -radii], far]),
                      r_m=np.r_[radii, radii[0], radii[0]],
                      bonds=np.array([[len(radii), len(radii) + 1]]), disc_radius_m=0.1,
                      thickness_m=THICKNESS_M, porosity_target=0.0, removed_floaters=0)
    bins = strip_bins(packing, np.r_[np.ones(len(radii), bool), False, False])
    dt = _dt(micro, packing)
    gap0, speed = 1e-6, 1e-5 / (2000 * dt)          # 10 um into the strip in ~2000 steps
    probe = _run(folder, "bearing_strip", packing, micro, NUMERICS, timestep_s=dt,
                 speed_m_s=speed, wall_y0_m=gap0, steps=2100, strip=asdict(strip),
                 strip_bins=bins, near_top_m=-0.05, near_bot_m=-1.0)
    return speed * probe[:, 0] - gap0, np.abs(probe[:, 1:]), bins


def press_strip(folder: Path, micro: Microparameters, strip: Strip = STRIP) -> list[Check]:
    """A disc of 1 mm and one of 1.5 mm pressed into a packing strip: each carries the Winkler
    layer's k = E_s t (2 r) / h; a row of equal discs tiling the strip's width carries its
    load per travel E_s (w t) / h."""
    e_s, h = strip.modulus_GPa * 1e9, strip.thickness_mm * 1e-3
    out = []
    # a 2 mm disc just outside the strip's half-width (centre at 13.5 mm) shares the others'
    # height: it must carry nothing
    half = strip.width_mm * 0.5e-3
    travel, loads, bins = _press_strip(folder / "discs", micro, [1.0e-3, 1.5e-3, 2.0e-3],
                                       [-5e-3, 5e-3, half + 1e-3], strip)
    sel = travel > 1e-6
    for k, b in enumerate(bins[:2]):
        slope = np.polyfit(travel[sel], loads[sel, k], 1)[0]
        out.append(Check(f"strip: disc of r = {b['radius_m'] * 1e3:g} mm pressed in, "
                         "k = E_s t 2 r / h", float(slope),
                         e_s * THICKNESS_M * 2 * b["radius_m"] / h, "N/m"))
    out.append(Check("strip: a disc beyond |x| = w / 2 carries no load", float(loads[:, 2].max()),
                     0.0, "N"))
    r = 1.25e-3
    n = int(round(strip.width_mm * 1e-3 / (2 * r)))         # 10 discs of 2.5 mm tile 25 mm
    centres = (np.arange(n) - (n - 1) / 2) * 2 * r
    travel, loads, _ = _press_strip(folder / "row", micro, [r] * n, centres, strip)
    sel = travel > 1e-6
    slope = np.polyfit(travel[sel], loads[sel].sum(axis=1), 1)[0]
    out.append(Check("strip: a row across its width, load per travel = E_s w t / h",
                     float(slope), e_s * strip.width_mm * 1e-3 * THICKNESS_M / h, "N/m"))
    return out


def lattice_strip(folder: Path, micro: Microparameters, columns=20, rows=21,
                  radius=1.0e-3, strain=2e-4) -> list[Check]:
    """Triangular lattice of equal discs, bond shear stiffness off (kn_ks = 1e6)."""
    micro = replace(micro, kn_ks=1e6, sigma_c=1e6, tau_c=1e6)   # central springs, no breaking
    pts = []
    for j in range(rows):
        for i in range(columns):
            pts.append(((2 * i + (j % 2)) * radius, j * math.sqrt(3) * radius))
    x = np.array(pts)
    n = len(x)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    ii, jj = np.nonzero(np.triu(np.abs(d - 2 * radius) < 1e-9 * radius, 1))
    packing = Packing(x_m=x, r_m=np.full(n, radius), bonds=np.c_[ii, jj], disc_radius_m=0.1,
                      thickness_m=THICKNESS_M, porosity_target=0.0, removed_floaters=0)
    dt = _dt(micro, packing)
    height = (rows - 1) * math.sqrt(3) * radius
    steps = 20000
    probe = _run(folder, "strip", packing, micro, replace(NUMERICS, output_every=100),
                 timestep_s=dt, speed_m_s=strain * height / (steps * dt),
                 row_bottom_m=0.5 * radius, row_top_m=height - 0.5 * radius,
                 row_mid_lo_m=(rows // 2) * math.sqrt(3) * radius - 0.5 * radius,
                 row_mid_hi_m=(rows // 2) * math.sqrt(3) * radius + 0.5 * radius,
                 pin_id=1, steps=steps, hold_steps=10000)
    h0, w0 = probe[0, 1], probe[0, 2]
    eps_y = probe[-1, 1] / h0 - 1
    eps_x = probe[-1, 2] / w0 - 1
    width = columns * 2 * radius                    # each row holds `columns` discs of 2R
    stress = probe[-1, 3] / (width * THICKNESS_M)
    e_c = micro.E_c * 1e9
    return [Check("strip: Young's modulus = 2 E_c / sqrt(3)", stress / eps_y / 1e9,
                  2 * e_c / math.sqrt(3) / 1e9, "GPa"),
            Check("strip: Poisson's ratio = 1/3", -eps_x / eps_y, 1 / 3, "-")]


def lattice_elastic(kn_ks: float) -> tuple[float, float]:
    """The triangular lattice's E / E_c and Poisson's ratio for k_n = E_c t, k_s = k_n / kn_ks."""
    ks = 1.0 / kn_ks
    return 2 * math.sqrt(3) * (1 + ks) / (3 + ks), (1 - ks) / (3 + ks)


def _lattice_packing(columns: int, rows: int, radius: float) -> Packing:
    """A triangular-lattice rectangle about the origin: rows of `columns` equal discs, alternate
    rows offset by a radius, every touching pair bonded."""
    pts = [((2 * i + (j % 2)) * radius, j * math.sqrt(3) * radius)
           for j in range(rows) for i in range(columns)]
    x = np.array(pts)
    x -= x.mean(axis=0)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    ii, jj = np.nonzero(np.triu(np.abs(d - 2 * radius) < 1e-9 * radius, 1))
    width, height = (2 * columns + 1) * radius, (rows - 1) * math.sqrt(3) * radius + 2 * radius
    return Packing(x_m=x, r_m=np.full(len(x), radius), bonds=np.c_[ii, jj],
                   disc_radius_m=0.1, thickness_m=THICKNESS_M, porosity_target=0.0,
                   removed_floaters=0, width_m=width, height_m=height)


def _rectangle_study(scene: str, packing: Packing, micro: Microparameters, speed_m_s: float,
                     max_mm: float, local_damping: float = 0.7, **loading) -> Study:
    """A rectangle scene's study for a hand-made packing, at one set bearing speed."""
    return Study(
        path=Path("mapping"), name=f"{scene}-check", scene=scene,
        specimen=Specimen(width_mm=packing.width_m * 1e3, height_mm=packing.height_m * 1e3,
                          thickness_mm=THICKNESS_M * 1e3,
                          radius_min_mm=float(packing.r_m.min()) * 1e3,
                          radius_max_mm=float(packing.r_m.max()) * 1e3),
        loading=Loading(platens="flat", platen_speed_m_s=speed_m_s, fast_factor=1.0,
                        max_displacement_mm=max_mm, **loading),
        numerics=replace(Numerics(), local_damping=local_damping, output_every=200),
        initial=micro)


def _run_scene(folder: Path, study: Study, packing: Packing, module) -> np.ndarray:
    """`module`'s deck (compression or tension) for `packing`, run; its curve."""
    module.render_deck(study, packing, folder)
    outcome, message = execute(folder, 600.0, deck=module.DECK_NAME)
    if outcome != "done":
        raise RuntimeError(f"mapping check {study.name} failed: {message}")
    return read_curve(folder, len(module.CURVE_COLUMNS))


def _lattice_dt(micro: Microparameters, radius: float) -> float:
    return 0.5 * math.sqrt(2400.0 * THICKNESS_M * math.pi * radius**2
                           / (2 * micro.E_c * 1e9 * THICKNESS_M * max(1.0, 3.0 / micro.kn_ks)))


def compression_lattice(folder: Path, micro: Microparameters, columns=16, rows=33,
                        radius=1.0e-3, strain=2e-4) -> list[Check]:
    """A triangular-lattice rectangle (rows of `columns` equal discs, alternate rows offset by
    a radius) in the compression scene, lubricated platens, unbreakable bonds: the secant
    modulus and Poisson's ratio its reader gives, against the lattice's (kn_ks as given)."""
    micro = replace(micro, sigma_c=1e6, tau_c=1e6)
    packing = _lattice_packing(columns, rows, radius)
    steps, height = 40000, packing.height_m
    dt = _lattice_dt(micro, radius)
    study = _rectangle_study("compression", packing, micro, strain * height / (steps * dt),
                             strain * height * 1e3, platen_friction=0.0)
    curve = _run_scene(folder, study, packing, compression)
    # the section: an infinite lattice has 2 bonds across a horizontal cut per 2 R of width;
    # rows of `columns` discs, alternately offset, have 2 columns - 1 of them, so the section
    # is (2 columns - 1) R t (the outline's (2 columns + 1) R holds two half-empty edges)
    figures = compression.elastic_figures(curve, (2 * columns - 1) * radius * THICKNESS_M)
    e_ratio, nu = lattice_elastic(micro.kn_ks)
    return [Check(f"compression lattice, kn_ks {micro.kn_ks:g}: E = 2 sqrt(3) E_c (1 + 1/k) / "
                  "(3 + 1/k)", figures["youngs_modulus_GPa"], e_ratio * micro.E_c, "GPa"),
            Check(f"compression lattice, kn_ks {micro.kn_ks:g}: nu = (1 - 1/k) / (3 + 1/k)",
                  figures["poisson_ratio"], nu, "-")]


def tension_lattice(folder: Path, micro: Microparameters, columns=16, rows=33,
                    radius=1.0e-3, strain=2e-4) -> list[Check]:
    """The same lattice rectangle in the tension scene, its end rows glued to the grips,
    unbreakable bonds, at kn_ks 1 (nu = 0: the grips' sideways clamp then constrains nothing):
    the secant modulus and Poisson's ratio its reader gives, against the lattice's sqrt(3) E_c
    and 0 (the compression scene reads the same lattice's, `compression_lattice`)."""
    micro = replace(micro, kn_ks=1.0, sigma_c=1e6, tau_c=1e6)
    packing = _lattice_packing(columns, rows, radius)
    steps, height = 40000, packing.height_m
    dt = _lattice_dt(micro, radius)
    # grips of three rows at each end (centres within 3 row spacings of the outline's end)
    grip_mm = (1.0 + 2.5 * math.sqrt(3)) * radius * 1e3
    study = _rectangle_study("tension", packing, micro, strain * height / (steps * dt),
                             strain * height * 1e3, grip_length_mm=grip_mm)
    curve = _run_scene(folder, study, packing, tension)
    figures = compression.elastic_figures(curve, (2 * columns - 1) * radius * THICKNESS_M)
    e_ratio, nu = lattice_elastic(1.0)
    return [Check("tension lattice, kn_ks 1: E = sqrt(3) E_c", figures["youngs_modulus_GPa"],
                  e_ratio * micro.E_c, "GPa"),
            Check("tension lattice, kn_ks 1: nu = 0", figures["poisson_ratio"], nu, "-")]


def biaxial_lattice(folder: Path, micro: Microparameters, columns=16, rows=33,
                    radius=1.0e-3, lateral_MPa=5.0, strain=2e-5) -> list[Check]:
    """The compression lattice in the biaxial scene under a lateral stress p, lubricated
    platens, unbreakable bonds, against plane-stress elasticity with the E and nu the
    compression scene reads off the same lattice: held at its ends by the platens (axial strain
    about 0), the lattice carries an axial stress nu p + E eps_axial on the platens and shortens
    sideways by (p - nu sigma_axial) / E (the curve extrapolated to the platens' start), and the
    sides hold p."""
    micro = replace(micro, sigma_c=1e6, tau_c=1e6)
    packing = _lattice_packing(columns, rows, radius)
    steps, height = 40000, packing.height_m
    dt = _lattice_dt(micro, radius)
    speed = strain * height / (steps * dt)
    # no local damping in either scene: Cundall's, at the other lattice checks' 0.7, set a
    # perfect lattice ringing until it flew apart (at kn_ks 2.5 in the compression scene, and
    # under the side forces at kn_ks 1, 800 steps into the ramp); the bonds' own damping is
    # left, and the ringing averages out of the lines fitted below
    uniaxial = _run_scene(folder / "compression", _rectangle_study(
        "compression", packing, micro, 10 * speed, 10 * strain * height * 1e3,
        local_damping=0.0, platen_friction=0.0), packing, compression)
    section_m2 = (2 * columns - 1) * radius * THICKNESS_M   # as compression_lattice's
    figures = compression.elastic_figures(uniaxial, section_m2)
    e_pa, nu = figures["youngs_modulus_GPa"] * 1e9, figures["poisson_ratio"]
    curve = _run_scene(folder / "biaxial", _rectangle_study(
        "biaxial", packing, micro, speed, strain * height * 1e3, local_damping=0.0,
        platen_friction=0.0, lateral_stress_MPa=lateral_MPa), packing, biaxial)
    # the axial stress and the lateral strain at the platens' start: lines through the curve
    # (the platens close by 2e-5 of the height), read at 0
    start = [np.polyval(np.polyfit(curve[:, 0], curve[:, k], 1), 0.0) for k in (1, 5, 6)]
    axial_pa, axial, lateral = start[0] * 1e3 / section_m2, start[1], start[2]
    p = lateral_MPa * 1e6
    # plane stress, compressive stresses and shortening positive: the platens' contacts let
    # the lattice lengthen a little (axial < 0), which relieves the axial stress by E axial
    return [Check("biaxial lattice: axial stress nu p + E axial strain", float(axial_pa),
                  nu * p + e_pa * axial, "Pa"),
            Check("biaxial lattice: lateral strain -(p - nu axial stress) / E", float(lateral),
                  -(p - nu * axial_pa) / e_pa, "-"),
            Check("biaxial lattice: the sides hold p", float(np.mean(0.5 * (
                curve[:, 7] + curve[:, 8]))), lateral_MPa, "MPa")]


def beam_midspan_stiffness(e_pa: float, nu: float, depth_m: float, span_m: float,
                           thickness_m: float, load_points: int = 1) -> float:
    """A bending test's mid-span stiffness F / delta by beam theory with shear (Timoshenko),
    F the whole load: I = t d^3 / 12, A = t d, G = E / (2 (1 + nu)), kappa = 10 (1 + nu) /
    (12 + 11 nu) (a rectangle's).
    - centre-point: 1 / (l^3 / (48 E I) + l / (4 kappa G A));
    - two-point (F / 2 at l / 3 from each support): the mid-span deflection of two loads P at a,
      P a (3 l^2 - 4 a^2) / (24 E I), plus the shear's P a / (kappa G A): 1 / (23 l^3 /
      (1296 E I) + l / (6 kappa G A))."""
    inertia, area = thickness_m * depth_m**3 / 12, thickness_m * depth_m
    shear, kappa = e_pa / (2 * (1 + nu)), 10 * (1 + nu) / (12 + 11 * nu)
    if load_points == 2:
        return 1 / (23 * span_m**3 / (1296 * e_pa * inertia) + span_m / (6 * kappa * shear * area))
    return 1 / (span_m**3 / (48 * e_pa * inertia) + span_m / (4 * kappa * shear * area))


def bending_lattice(folder: Path, micro: Microparameters, columns=39, rows=11,
                    radius=1.0e-3, strain=1e-4, load_points: int = 1) -> list[Check]:
    """A triangular-lattice beam (4 d x d) in the bending scene, unbreakable bonds, at kn_ks 1
    (the lattice's E = sqrt(3) E_c, nu = 0), loaded at `load_points` (1: mid-span, 2: the
    span's thirds): the mid-span stiffness its reader gives (load over the bottom face's
    deflection), against beam theory with shear at that E and nu."""
    micro = replace(micro, kn_ks=1.0, sigma_c=1e6, tau_c=1e6)
    packing = _lattice_packing(columns, rows, radius)
    steps, depth = 40000, packing.height_m
    span = bending.SPAN_OVER_DEPTH * depth
    dt = _lattice_dt(micro, radius)
    travel = strain * span
    # Cundall damping 0.3, not the other lattices' 0.7: at 0.7 this beam blew up within 700
    # steps (its discs turn as it bends)
    study = replace(_rectangle_study("bending", packing, micro, travel / (steps * dt),
                                     travel * 1e3),
                    numerics=replace(Numerics(), local_damping=0.3, output_every=200))
    study = replace(study, loading=replace(study.loading, load_points=load_points))
    curve = _run_scene(folder, study, packing, bending)
    measured = bending.midspan_stiffness_kN_per_mm(curve, len(curve) - 1)
    e_ratio, nu = lattice_elastic(1.0)
    expected = beam_midspan_stiffness(e_ratio * micro.E_c * 1e9, nu, depth, span, THICKNESS_M,
                                      load_points)
    return [Check(f"bending lattice, kn_ks 1, {load_points}-point loading: mid-span stiffness, "
                  "beam theory with shear", measured, expected * 1e-6, "kN/mm")]


def tension_chains(folder: Path, micro: Microparameters, discs=8, radius=1.0e-3) -> list[Check]:
    """Two parallel chains of `discs` bonded discs (a gap of one radius between them, so they
    never touch), their end discs glued to the tension scene's grips: pulled apart, the grips
    carry k = 2 E_c t / (discs - 1) (each chain's discs - 1 bonds of k_r = E_c A / 2r = E_c t
    in series) until the bonds break at F_rc = sigma_c A each (A = 2 r t): a peak of
    2 sigma_c A. (Two chains, not one: the lateral gauge needs two sides.)

    With a strength_scatter a chain breaks at its weakest bond: the grips carry both chains
    until the weakest bond of all breaks, at 2 f sigma_c A (f the smallest of the bonds'
    factors w^strength_scatter), and the scene's run stops on that drop."""
    ys = (np.arange(discs) - (discs - 1) / 2) * 2 * radius
    x = np.vstack([np.c_[np.full(discs, sign * 1.5 * radius), ys] for sign in (-1, 1)])
    bonds = np.array([(c * discs + k, c * discs + k + 1) for c in (0, 1)
                      for k in range(discs - 1)])
    packing = Packing(x_m=x, r_m=np.full(len(x), radius), bonds=bonds, disc_radius_m=0.1,
                      thickness_m=THICKNESS_M, porosity_target=0.0, removed_floaters=0,
                      width_m=5 * radius, height_m=discs * 2 * radius)
    k_chain = micro.E_c * 1e9 * THICKNESS_M / (discs - 1)
    area = 2 * radius * THICKNESS_M
    weakest = float(np.min(strength_weights(len(bonds), SCATTER_SEED)
                           ** micro.strength_scatter))
    break_m = weakest * micro.sigma_c * 1e6 * area / k_chain
    steps = 40000
    dt = _lattice_dt(micro, radius)
    study = _rectangle_study("tension", packing, micro, break_m / (steps * dt),
                             2 * break_m * 1e3, grip_length_mm=1.5 * radius * 1e3)
    curve = _run_scene(folder, study, packing, tension)
    peak = int(np.argmax(curve[:, 1]))
    rising = (curve[:, 0] > 0.1 * break_m * 1e3) & (curve[:, 0] < 0.6 * break_m * 1e3)
    slope = np.polyfit(curve[rising, 0] * 1e-3, curve[rising, 1] * 1e3, 1)[0]
    law = "2 f sigma_c A, f the weakest bond's factor" if micro.strength_scatter else "2 sigma_c A"
    return [Check("tension chains: stiffness 2 E_c t / (discs - 1)", float(slope), 2 * k_chain,
                  "N/m"),
            Check(f"tension chains: peak {law}", float(curve[peak, 1] * 1e3),
                  2 * weakest * micro.sigma_c * 1e6 * area, "N")]


# every check, in the order of docs/model.md's table (benchmarks/mapping_checks.py prints them all)
ALL_CHECKS = (pull_pair, shear_pair, bend_pair, pull_bend_pair, press_pair, slide_pair,
              press_wall, press_strip, lattice_strip, tension_chains, tension_lattice,
              bending_lattice, biaxial_lattice)
