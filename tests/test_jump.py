"""The physics jump's rules (pycal/jump.py) on constructed responses whose right answer is known:
the laws themselves (F ~ strength, d ~ strength / E_c), a load that saturates far above the
target strength (the ASTM strip's X0, where the disc fails at the strip edges), and a load with
a cliff (flat on either side). No LAMMPS: these are the rules; tests/test_calibrate.py runs them
on real discs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pycal import jump

TARGET_KN, TARGET_MM = 27.0, 0.6
AIM = (math.log(TARGET_KN), math.log(TARGET_MM))
S_TRUE, E_TRUE = 0.05, 0.3        # the strength and E_c scales the target needs (X0 = 1, 1)


def _law_disp(s: float, e: float) -> float:
    return TARGET_MM * (s / S_TRUE) / (e / E_TRUE)


def linear(s: float, e: float) -> tuple[float, float]:
    """The laws exactly: the target at s = S_TRUE, e = E_TRUE."""
    return TARGET_KN * s / S_TRUE, _law_disp(s, e)


def saturating(s: float, e: float) -> tuple[float, float]:
    """The law up to 3x the target's strength, then a plateau near 80 kN that barely moves
    (the strip-edge failure at the paper's X0: 74 kN at sigma_c 200, 85 at 54, 66 at 107)."""
    load = TARGET_KN * s / S_TRUE
    if s > 3 * S_TRUE:
        load = 80.0 + 5.0 * math.sin(7.0 * math.log(s))
    return load, _law_disp(s, e)


CLIFF_AT = 0.8


def cliff(s: float, e: float) -> tuple[float, float]:
    """30 kN above the cliff and 5 kN below it, flat on either side: no strength gives 27 kN.
    From X0 (30 kN) the law marches s down by 27/30 a run: 0.9, 0.81, then 0.729 (5 kN) below
    the cliff; from there the law's step would be 27/5 = 5.4x up, far past the bracket."""
    return (30.0 if s > CLIFF_AT else 5.0), _law_disp(s, e)


def _search(response, teaches=True):
    """The jump on a constructed response from X0 = (1, 1); every run's (log s, log e)."""
    def probe(log_s, log_e):
        load, disp = response(math.exp(log_s), math.exp(log_e))
        return jump.Probe(log_s, log_e, math.log(load), math.log(disp), teaches=teaches)
    return jump.search(probe, probe(0.0, 0.0), AIM)


def _step_factors(probes) -> list[float]:
    """Each step's largest factor of change (strengths or E_c)."""
    return [math.exp(max(abs(b.log_s - a.log_s), abs(b.log_e - a.log_e)))
            for a, b in zip(probes, probes[1:], strict=False)]


def _errors(probe) -> tuple[float, float]:
    return (abs(math.exp(probe.log_load) / TARGET_KN - 1),
            abs(math.exp(probe.log_second) / TARGET_MM - 1))


def test_on_the_laws_it_lands_in_the_runs_the_step_limit_allows():
    """X0 is 20x too strong: the first step may change a scale 10x, the next 3x, so two steps
    reach s = 0.05 and the third run is on the target exactly (the laws are exact)."""
    probes = _search(linear)
    factors = _step_factors(probes)
    assert len(probes) == 3
    assert factors[0] == pytest.approx(10.0, rel=1e-9)       # cut at the first limit
    assert factors[1] <= 3.0 * (1 + 1e-9)
    assert max(_errors(probes[-1])) < 1e-9
    assert math.exp(probes[-1].log_s) == pytest.approx(S_TRUE, rel=1e-9)
    assert math.exp(probes[-1].log_e) == pytest.approx(E_TRUE, rel=1e-9)


@pytest.mark.parametrize("teaches", [True, False])
def test_a_saturating_load_neither_runs_away_nor_stalls(teaches):
    """On the plateau a learned load slope would be near 0 and its Newton step huge (the old
    jump sent sigma_c to 0 or to 1049 MPa). Here no step exceeds its limit, every scale stays
    positive, and the jump lands within 5 % of both targets inside MAX_RUNS."""
    probes = _search(saturating, teaches)
    factors = _step_factors(probes)
    assert factors[0] <= 10.0 * (1 + 1e-9)
    assert all(f <= 3.0 * (1 + 1e-9) for f in factors[1:])
    k = jump.best(probes, AIM)
    assert max(_errors(probes[k])) < 0.05           # the stop rule: 5 % on both
    assert len(probes) <= 8            # at most 8 runs


def test_a_cliff_is_bracketed_and_bisected_in_log_space():
    """Once runs lie on both sides of the target load (s 0.81 at 30 kN, 0.729 at 5 kN), each
    next strength is the log-midpoint of the bracket (their secant slope, 17, is no law), so the
    bracket's width halves with every run and no run leaves it; the jump ends once the bracket
    is narrower than 5 % (0.105 -> 0.053 -> 0.026 in log s: six runs, not the budget's 8)."""
    probes = _search(cliff, teaches=False)     # the laws as they are: exact numbers below
    assert len(probes) == 6
    assert [math.exp(p.log_s) for p in probes[:4]] == pytest.approx([1, 0.9, 0.81, 0.729],
                                                                     rel=1e-12)
    lo, hi = math.log(0.729), math.log(0.81)
    for p in probes[4:]:
        assert p.log_s == pytest.approx(0.5 * (lo + hi), rel=1e-12)
        if p.log_load < AIM[0]:
            lo = p.log_s
        else:
            hi = p.log_s
    assert lo < math.log(CLIFF_AT) < hi
    assert hi - lo == pytest.approx(math.log(0.81 / 0.729) / 2 ** (6 - 4), rel=1e-9)
    assert hi - lo < math.log(1.05) < 2 * (hi - lo)


def test_runs_that_contradict_the_laws_do_not_overrule_them():
    """Broyden's update from two plateau runs would learn a load slope of 0.05; held within
    SLOPE_BAND of the law it stays at 0.5. And a run that is not a valid quasi-static test
    teaches nothing at all."""
    a = jump.Probe(0.0, 0.0, math.log(80.0), 0.0, teaches=True)
    b = jump.Probe(-1.0, 0.0, math.log(80.0) - 0.05, -1.0, teaches=True)
    learned = jump.update(jump.PHYSICS.copy(), a, b)
    assert learned[0, 0] == pytest.approx(0.5)     # the law 1 less the band 0.5
    assert np.array_equal(jump.update(jump.PHYSICS.copy(), a, jump.Probe(
        -1.0, 0.0, math.log(80.0) - 0.05, -1.0, teaches=False)), jump.PHYSICS)


def test_a_failed_run_is_retried_once_at_half_the_step():
    """A run that fails (None) is retried at the log-midpoint of its step; on the laws that
    midpoint is (log s, log e) halfway from X0 to the first step's point."""
    seen = []

    def probe(log_s, log_e):
        seen.append((log_s, log_e))
        if len(seen) == 2:
            return None                       # the first jump run fails
        load, disp = linear(math.exp(log_s), math.exp(log_e))
        return jump.Probe(log_s, log_e, math.log(load), math.log(disp), teaches=True)

    jump.search(probe, probe(0.0, 0.0), AIM)
    first, retry = seen[1], seen[2]
    assert retry == pytest.approx((first[0] / 2, first[1] / 2), rel=1e-12)



@pytest.mark.parametrize(("d_log_disp", "accepted"), [(-0.6, True), (-0.4, False), (0.0, False)])
def test_an_update_that_leaves_the_laws_nearly_singular_is_refused(d_log_disp, accepted):
    """Runs at (0, 0) and (1, 1) whose load did not move and whose displacement fell by
    `d_log_disp`: Broyden gives rows [0.5, -0.5] and [1 + r/2, -1 + r/2] (r = d_log_disp),
    all inside the band, with determinant r / 2. The guard keeps an update whose |det| is at
    least 0.25 (a quarter of the laws' 1): -0.3 is kept, -0.2 and 0 are refused."""
    a = jump.Probe(0.0, 0.0, 0.0, 0.0, teaches=True)
    b = jump.Probe(1.0, 1.0, 0.0, d_log_disp, teaches=True)
    out = jump.update(jump.PHYSICS.copy(), a, b)
    r = d_log_disp
    assert np.allclose(out, [[0.5, -0.5], [1 + r / 2, -1 + r / 2]]) is accepted
    assert np.array_equal(out, jump.PHYSICS) is not accepted



TARGET_GPA, E_UP = 31.5, 10 / 3     # the modulus target needs E_c 10/3 times X0's


def modulus_response(s: float, e: float) -> tuple[float, float]:
    """The splitting load follows the strengths, a gauge modulus E_c alone: the target at
    s = S_TRUE, e = E_UP."""
    return TARGET_KN * s / S_TRUE, TARGET_GPA * e / E_UP


def test_with_a_gauge_modulus_as_the_second_aim_the_modulus_law_lands_in_three_runs():
    """calibration.compliance: fit aims the load and a compression test's modulus, whose law is
    E ~ E_c (MODULUS_LAW = identity). From X0 = (1, 1): s must fall 20x and e rise 3.33x; the
    first step is cut at 10x (s) and takes e exactly, the second reaches s: three runs. On the
    displacement law (d ~ s / e) the same first run would lower E_c."""
    aim = (math.log(TARGET_KN), math.log(TARGET_GPA))

    def probe(log_s, log_e):
        load, modulus = modulus_response(math.exp(log_s), math.exp(log_e))
        return jump.Probe(log_s, log_e, math.log(load), math.log(modulus), teaches=True)

    probes = jump.search(probe, probe(0.0, 0.0), aim, law=jump.MODULUS_LAW)
    assert len(probes) == 3
    assert math.exp(probes[1].log_e) == pytest.approx(E_UP, rel=1e-9)
    assert math.exp(probes[-1].log_s) == pytest.approx(S_TRUE, rel=1e-9)
    assert math.exp(probes[-1].log_e) == pytest.approx(E_UP, rel=1e-9)
    wrong = jump.search(probe, probe(0.0, 0.0), aim)     # the displacement law, misapplied
    assert math.exp(wrong[1].log_e) < 1.0


def test_a_load_that_never_reaches_the_target_stops_at_the_run_budget():
    """80 kN whatever the strength: no run lies below 27 kN, so no bracket forms and the load
    law marches s down by 27/80 a run (inside the 3x limit) until the budget: the run at X0
    and seven more."""
    probes = _search(lambda s, e: (80.0, _law_disp(s, e)), teaches=False)
    assert len(probes) == 8
    assert math.exp(probes[-1].log_s) == pytest.approx((27 / 80) ** 7, rel=1e-9)
