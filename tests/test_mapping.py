"""The microparameter mapping, proven on few-particle decks with the real LAMMPS: each figure
against its analytic value from DESIGN.md's mapping (E_c = 9 GPa, t = 50 mm)."""

from __future__ import annotations

import numpy as np
import pytest

from pycal import mapping
from pycal.study import Microparameters

MICRO = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=30.0, tau_c=45.0)
# Springs are linear: a fitted stiffness comes out exact to round-off (measured 1e-10 to
# 1e-13), so 1e-6 catches any factor in the mapping while leaving room for the fit.
STIFFNESS = 1e-6
# A pair is loaded in 2000 equal steps to its breaking force (or torque), so the last intact
# sample is at most one step, 0.05 %, below it (measured 0.0500 % pulled or sheared, 5e-12
# bent, where step 2000 lands on T_bc): 0.06 % allows that step and round-off only.
BREAK = 0.0006


def _by_name(checks):
    return {c.name.split(":")[1].split("=")[0].strip(): c for c in checks}


def test_bonded_pair_pulled_apart_breaks_at_f_rc_with_stiffness_k_r(tmp_path):
    checks = _by_name(mapping.pull_pair(tmp_path, MICRO))
    assert checks["peak bond force"].error <= BREAK, checks["peak bond force"]
    assert checks["stiffness"].error <= STIFFNESS, checks["stiffness"]


@pytest.mark.parametrize("kn_ks", [1.0, 2.5])
def test_bonded_pair_sheared_breaks_at_f_sc_with_stiffness_k_s(tmp_path, kn_ks):
    micro = Microparameters(E_c=9.0, kn_ks=kn_ks, mu=1.0, sigma_c=30.0, tau_c=45.0)
    checks = _by_name(mapping.shear_pair(tmp_path, micro))
    assert checks["peak bond force"].error <= BREAK, checks["peak bond force"]
    # k_s = k_r / kn_ks: a kn_ks that did not reach the bond is off by 150 % at 2.5
    assert checks["stiffness"].error <= STIFFNESS, checks["stiffness"]


def test_bonded_pair_bent_breaks_at_t_bc_with_stiffness_k_b(tmp_path):
    # discs of 1 and 1.5 mm: I = (2 Rb)^3 t / 12 with Rb = 1 mm, so using the larger radius
    # would be 3.4x off in k_b and 2.25x in T_bc
    checks = _by_name(mapping.bend_pair(tmp_path, MICRO))
    assert checks["peak bond torque"].error <= BREAK, checks["peak bond torque"]
    assert checks["bending stiffness"].error <= STIFFNESS, checks["bending stiffness"]


@pytest.mark.parametrize("beta", [1.0, 0.3, 0.1])
def test_the_moment_factor_scales_the_bending_limit_and_sums_with_tension_as_pfc(tmp_path,
                                                                               beta):
    """beta, PFC's moment-contribution factor: pure bending breaks at M = sigma_c I / (beta
    Rb), and tension plus bending (half of sigma_c each at the break) where F/A + beta M Rb / I
    reaches sigma_c. Without beta in the bond coefficients the bent pair would break at beta
    times the torque (70 % or 90 % off) and the combined stress would read 0.5 + 0.5 beta of
    sigma_c; the last intact sample is within one of 2000 load steps of the limit."""
    micro = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=30.0, tau_c=45.0, beta=beta)
    bend = _by_name(mapping.bend_pair(tmp_path / "bend", micro))
    assert bend["peak bond torque"].error <= BREAK, bend["peak bond torque"]
    assert bend["bending stiffness"].error <= STIFFNESS, bend["bending stiffness"]
    both = _by_name(mapping.pull_bend_pair(tmp_path / "both", micro))
    check = both["F/A + beta M Rb / I at the break"]
    assert check.error <= BREAK, check


@pytest.mark.parametrize(("kn_ks", "mu"), [(1.0, 1.0), (2.5, 0.5)])
def test_unbonded_contact_sheared_has_k_s_then_slides_at_mu(tmp_path, kn_ks, mu):
    micro = Microparameters(E_c=9.0, kn_ks=kn_ks, mu=mu, sigma_c=30.0, tau_c=45.0)
    checks = _by_name(mapping.slide_pair(tmp_path, micro))
    assert checks["normal force"].error <= STIFFNESS, checks["normal force"]
    stiffness, sliding = checks["contact shear stiffness"], checks["sliding force / normal force"]
    assert stiffness.error <= STIFFNESS, stiffness
    # Coulomb's cap is applied exactly (measured 1e-14): 1e-6 catches a friction that is
    # missing, scaled, or capped on anything but the normal force
    assert sliding.error <= STIFFNESS, sliding


def test_unequal_discs_use_the_smaller_radius(tmp_path):
    # A = 2 min(R1, R2) t: swapping the radii must not change the breaking force
    checks = _by_name(mapping.pull_pair(tmp_path, MICRO, r1=1.5e-3, r2=1.0e-3))
    assert checks["peak bond force"].error <= BREAK


def test_pressed_contact_has_k_n(tmp_path):
    (check,) = mapping.press_pair(tmp_path, MICRO)
    assert check.error <= STIFFNESS, check


def test_disc_pressed_by_a_rigid_wall_has_the_jaw_stiffness(tmp_path):
    # the jaws and platens use the contact law with k = 2 E_c t (a disc against a rigid body)
    (check,) = mapping.press_wall(tmp_path, MICRO)
    assert check.error <= STIFFNESS, check


@pytest.mark.slow
def test_triangular_lattice_modulus_extrapolated_to_infinite_width(tmp_path):
    """Free edges soften a strip in proportion to 1 / width (6.2 % at 10 columns, 2.9 % at
    20): E(w) = E_inf (1 - c / w), so two widths give E_inf = (20 E_20 - 10 E_10) / 10, which
    must be 2 E_c / sqrt(3) (measured 0.53 % high; 1 % bounds it, while a 1 % error in k_r
    would show as 1 % more). Poisson's ratio 1/3 at 20 columns: measured 1.2 % off, 1.5 %."""
    narrow, _ = mapping.lattice_strip(tmp_path / "w10", MICRO, columns=10)
    wide, poisson = mapping.lattice_strip(tmp_path / "w20", MICRO, columns=20)
    infinite = (20 * wide.measured - 10 * narrow.measured) / 10
    assert abs(infinite / wide.expected - 1) <= 0.01, (narrow.measured, wide.measured)
    assert poisson.error <= 0.015, poisson.measured


@pytest.mark.parametrize("sigma_c", [10.0, 90.0])
def test_breaking_force_scales_with_sigma_c(tmp_path, sigma_c):
    micro = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=sigma_c, tau_c=45.0)
    assert _by_name(mapping.pull_pair(tmp_path, micro))["peak bond force"].error <= BREAK


def test_broken_bonds_are_classified_by_how_they_were_loaded(tmp_path):
    """A pulled pair's bond breaks in tension, a sheared pair's in shear and a bent pair's in
    tension (bending is the PFC normal-stress term): the classification the crack maps use, on
    the same snapshots the Brazilian deck writes."""
    from pycal.run import classify_breaks
    from pycal.study import load_study

    from .conftest import SMALL

    study = load_study(SMALL).with_microparameters(**MICRO.as_dict())
    for scenario, mode in (("pull", 0), ("shear", 1), ("bend", 0)):
        folder = tmp_path / scenario
        getattr(mapping, f"{scenario}_pair")(folder, MICRO)
        packing = mapping._pair(1.0e-3, 1.5e-3, 0.0, True)
        assert packing.thickness_m == mapping.THICKNESS_M
        cracks = classify_breaks(folder, study, packing, {"timestep_s": mapping._dt(MICRO, packing),
                                                          "platen_speed_m_s": 1.0})
        assert len(cracks) == 1 and cracks[0, 3] == mode, (scenario, cracks)


def test_a_dump_block_reads_the_doubles_float_reads(tmp_path):
    """The snapshots the crack maps classify from: every field the double Python's float()
    makes of it, to the bit (17 significant digits, a subnormal, a signed zero), in rows of the
    block's width, and an empty block as no rows."""
    from pycal.run import _read_dump_blocks

    header = ("ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{n}\nITEM: BOX BOUNDS ff ff pp\n"
              "-8e-02 8e-02\n-8e-02 8e-02\n-2e-03 2e-03\nITEM: ENTRIES c_a[1] c_a[2] c_b[1]\n")
    rows = [["677", "806", "0.10000000000000000555"], ["1", "2", "-3.4e-310"],
            ["3", "4", "-0"], ["5", "6", "1.2345678901234567e+08"]]
    text = header.format(step=0, n=4) + "".join(" ".join(r) + " \n" for r in rows)
    text += header.format(step=300, n=0)
    path = tmp_path / "bonds.dump"
    path.write_text(text)
    blocks = list(_read_dump_blocks(path))
    assert [step for step, _ in blocks] == [0, 300]
    expected = np.array([[float(v) for v in r] for r in rows])
    assert blocks[0][1].shape == (4, 3)
    assert blocks[0][1].tobytes() == expected.tobytes()
    assert blocks[1][1].size == 0


def test_discs_pressed_into_a_packing_strip_carry_the_winkler_stiffness(tmp_path):
    # ASTM C496's strip (3.2 mm x 25 mm) of 0.27 GPa: a disc of 1 mm and one of 1.5 mm each
    # carry E_s t 2 r / h (their own bins), and ten 2.5 mm discs tiling the 25 mm width carry
    # the strip's E_s w t / h; linear springs, so exact to round-off (measured 7e-14, 4e-13).
    # A disc whose centre lies 1 mm beyond the strip's edge carries exactly nothing.
    checks = mapping.press_strip(tmp_path, MICRO)
    assert len(checks) == 4
    for check in checks:
        assert check.error <= STIFFNESS, check
    outside = checks[2]
    assert outside.expected == 0.0 and outside.measured == 0.0, outside
