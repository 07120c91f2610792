"""Re-measure the README's headline figures; print each beside the README's value.

    python benchmarks/readme_figures.py

Takes about two minutes on two cores (stored runs are reused). The tables of the README name
their own scripts; this one covers the figures the text leans on.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from pycal import mapping
from pycal.execution import run_studies
from pycal.run import run_study
from pycal.store import Store
from pycal.study import Microparameters, load_study

ROOT = Path(__file__).resolve().parent.parent
# the estimate of the demo before the precision issue (ISRM jaws with ASTM strips, the paper's
# design on 8 packings): the README's seed-scatter and strip tables are at this point
C35_POINT = {"E_c": 2.586, "kn_ks": 0.9936, "mu": 1.24, "sigma_c": 9.889, "tau_c": 111.5}
# (what, README value); the order is the order of `measure`
README = [
    ("mapping: pulled pair peak force, N", 2998.5),
    ("mapping: pulled pair stiffness k_r, N/m", 3.6e8),
    ("mapping: sheared pair peak force, N", 4497.75),
    ("mapping: sheared pair stiffness k_s, N/m", 3.6e8),
    ("mapping: pressed pair k_n, N/m", 4.5e8),
    ("mapping: disc pressed by a rigid wall, 2 E_c t, N/m", 9.0e8),
    ("mapping: 1 mm disc pressed into an ASTM strip, E_s t 2 r / h, N/m", 8.4375e6),
    ("mapping: 1.5 mm disc pressed into an ASTM strip, N/m", 1.265625e7),
    ("mapping: a row across the strip, E_s w t / h, N/m", 1.0546875e8),
    ("mapping: bent pair peak torque T_bc, N m", 1.0),
    ("mapping: bent pair stiffness k_b, N m/rad", 120.0),
    ("mapping: sheared contact stiffness k_s, N/m", 4.5e8),
    ("mapping: sliding contact force ratio mu", 1.0),
    ("mapping: strip modulus, 10 and 20 columns extrapolated, GPa", 10.447),
    ("mapping: strip Poisson's ratio at 20 columns", 0.3374),
    ("C35 seed 1 at Table 2 (jaws, ASTM strips): peak load, kN", 82.10),
    ("small disc (decks/quick: flat platens, strips), seed 1, initial values: peak load, kN",
     5.762),
    ("small disc E_c x100 over E_c x10: peak load ratio - 1", 2.1e-4),
    ("C35 at the 8-packing demo estimate, seeds 1-16: mean peak, kN", 26.36),
    ("C35 at the 8-packing demo estimate, seeds 1-16: CoV", 0.177),
    ("C35 at the 8-packing demo estimate, seeds 1-16: valid fraction", 13 / 16),
]


def measure() -> list[float]:
    micro = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=30.0, tau_c=45.0)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        pull = mapping.pull_pair(tmp / "pull", micro)
        shear = mapping.shear_pair(tmp / "shear", micro)
        out += [pull[0].measured, pull[1].measured, shear[0].measured, shear[1].measured,
                mapping.press_pair(tmp / "press", micro)[0].measured,
                mapping.press_wall(tmp / "wall", micro)[0].measured]
        strip = mapping.press_strip(tmp / "strip", micro)
        out += [strip[0].measured, strip[1].measured, strip[3].measured]
        out += [c.measured for c in mapping.bend_pair(tmp / "bend", micro)]
        out += [c.measured for c in mapping.slide_pair(tmp / "slide", micro)[1:]]
        narrow = mapping.lattice_strip(tmp / "w10", micro, columns=10)[0].measured
        wide, poisson = mapping.lattice_strip(tmp / "w20", micro, columns=20)
        out += [(20 * wide.measured - 10 * narrow) / 10, poisson.measured]
    store = Store()
    c35 = load_study(ROOT / "decks" / "c35" / "study.yaml")
    c35 = replace(c35, specimen=replace(c35.specimen, ensemble=1))
    out.append(run_study(c35, store)["peak_load_kN"])
    quick = load_study(ROOT / "decks" / "quick" / "study.yaml")       # the README's block
    out.append(run_study(replace(quick, specimen=replace(quick.specimen, ensemble=1)),
                         store)["peak_load_kN"])
    small = load_study(ROOT / "decks" / "small" / "study.yaml")
    stiff, stiffer = (run_study(small.with_microparameters(E_c=e), store)["peak_load_kN"]
                      for e in (90.0, 900.0))
    out.append(stiffer / stiff - 1)
    point = c35.with_microparameters(**C35_POINT)
    runs = run_studies(
        [replace(point, specimen=replace(point.specimen, seed=s)) for s in range(1, 17)],
        store, workers=2, progress=False)
    peaks = [r["peak_load_kN"] for r in runs]
    mean = statistics.mean(peaks)
    out += [mean, statistics.stdev(peaks) / mean,
            sum(r["valid"] is True for r in runs) / len(runs)]
    return out


def main() -> int:
    print("| figure | README | measured | difference |")
    print("|---|---:|---:|---:|")
    for (what, readme), value in zip(README, measure(), strict=True):
        diff = "-" if readme is None else f"{100 * (value - readme) / abs(readme):+.2f} %"
        print(f"| {what} | {'-' if readme is None else format(readme, '.5g')} | "
              f"{value:.5g} | {diff} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
