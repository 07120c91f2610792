"""The microparameter mapping, proven on few-particle decks with the real LAMMPS."""

from __future__ import annotations

import pytest

from pycal.mapping import lattice_strip, press_pair, pull_pair, shear_pair
from pycal.study import Microparameters

MICRO = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=30.0, tau_c=45.0)


def _check(checks, tolerance):
    for c in checks:
        assert c.error <= tolerance, f"{c.name}: {c.measured} vs {c.expected} {c.unit}"


def test_bonded_pair_pulled_apart_breaks_at_f_rc(tmp_path):
    # The pair is loaded in ~2000 equal steps to its breaking force, so the last intact sample
    # is within one step (0.05 %) of F_rc; 0.2 % leaves room for that step and round-off.
    _check(pull_pair(tmp_path, MICRO), 0.002)


def test_bonded_pair_sheared_breaks_at_f_sc(tmp_path):
    # as above: ~2000 steps to the break, so within 0.2 %
    _check(shear_pair(tmp_path, MICRO), 0.002)


def test_unequal_discs_use_the_smaller_radius(tmp_path):
    # A = 2 min(R1, R2) t: swapping the radii must not change the breaking force (0.2 % as above)
    _check(pull_pair(tmp_path, MICRO, r1=1.5e-3, r2=1.0e-3), 0.002)


def test_pressed_contact_has_k_n(tmp_path):
    # a linear spring fitted over 2000 samples: exact to round-off, 0.1 % is generous
    _check(press_pair(tmp_path, MICRO), 0.001)


def test_triangular_lattice_strip_modulus_and_poisson(tmp_path):
    # The strip has free edges, which soften it in proportion to 1/width: measured 6.2 % low
    # at 10 columns and 2.9 % at 20 (this test), with Poisson's ratio 1.2 % off. 4 % and 3 %
    # bound the edge effect at 20 columns; a wrong mapping (e.g. k_r = 2 E_c A / L) is off by 50 %+.
    modulus, poisson = lattice_strip(tmp_path, MICRO)
    assert modulus.error <= 0.04, f"{modulus.measured} vs {modulus.expected} GPa"
    assert poisson.error <= 0.03, f"{poisson.measured} vs 1/3"


@pytest.mark.parametrize("sigma_c", [10.0, 90.0])
def test_breaking_force_scales_with_sigma_c(tmp_path, sigma_c):
    micro = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=sigma_c, tau_c=45.0)
    _check(pull_pair(tmp_path, micro)[:1], 0.002)
