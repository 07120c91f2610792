"""verdict.py, the one rule of every verdict, on constructed input whose answer is known: the
quantiles are Student's t from a printed t table (two-sided 95 %), not from the code's own
scipy call."""

from __future__ import annotations

import math

import pytest

from pycal import verdict

# t_0.975 from the t table: 7, 6 and 99 degrees of freedom
T7, T6, T99 = 2.3646, 2.4469, 1.9842


@pytest.mark.parametrize(("packings", "word"), [(8, verdict.CONSISTENT),
                                                 (100, verdict.NOT_CONSISTENT)])
def test_a_distance_is_judged_on_student_s_t_of_its_own_degrees_of_freedom(packings, word):
    """0.22 off, se 0.1: within t 2.3646 x 0.1 on 8 packings, outside t 1.9842 x 0.1 on 100.
    The normal's 1.96 would call both not consistent."""
    v = verdict.judge(0.22, [(0.1, packings - 1)])
    assert v.word == word
    assert v.half_width == pytest.approx((T7 if packings == 8 else T99) * 0.1, abs=1e-4)


def test_the_parts_combine_on_welch_s_degrees_of_freedom():
    """Two parts of se 0.1 with 3 degrees of freedom each: se 0.1 sqrt 2 on (2 s^2)^2 / (2 s^4 /
    3) = 6 degrees of freedom; a known part (infinite dof) widens the se, not the doubt."""
    se, dof, half = verdict.interval([(0.1, 3), (0.1, 3)])
    assert se == pytest.approx(0.1 * math.sqrt(2), rel=1e-12)
    assert dof == pytest.approx(6, rel=1e-12)
    assert half == pytest.approx(T6 * se, abs=1e-4)
    se, dof, _ = verdict.interval([(0.1, 3), (0.1, 3), (0.2, math.inf)])
    assert se == pytest.approx(math.sqrt(0.06), rel=1e-12)
    assert dof == pytest.approx(0.06**2 / (2 * 0.1**4 / 3), rel=1e-12)


def test_a_wide_interval_is_not_known_and_a_miss_outside_it_is_still_a_miss():
    """Half-width 2.3646 (se 1, 7 dof) against a widest 2: a distance of 1 is not known, one of
    3 is not consistent, and with a widest of 3 a distance of 1 is consistent."""
    assert verdict.judge(1.0, [(1.0, 7)], widest=2.0).word == verdict.NOT_KNOWN
    assert verdict.judge(3.0, [(1.0, 7)], widest=2.0).word == verdict.NOT_CONSISTENT
    assert verdict.judge(1.0, [(1.0, 7)], widest=3.0).word == verdict.CONSISTENT
    assert verdict.judge(2.3, [(1.0, 7)], widest=2.37).word == verdict.CONSISTENT


def test_the_stop_rule_matches_within_the_same_interval_or_the_tolerance():
    """0.22 off, se 0.1 on 8 packings: a match by the interval (2.3646 x 0.1) at a tolerance of
    0.1; on 100 packings only a tolerance of 0.22 or more matches."""
    assert 0.22 <= verdict.match_bound([(0.1, 7)], tolerance=0.1)
    assert not 0.22 <= verdict.match_bound([(0.1, 99)], tolerance=0.1)
    assert 0.22 <= verdict.match_bound([(0.1, 99)], tolerance=0.22)


def test_several_verdicts_make_one():
    c, n, k = verdict.CONSISTENT, verdict.NOT_CONSISTENT, verdict.NOT_KNOWN
    assert verdict.overall([c, c]) == c
    assert verdict.overall([c, k]) == k
    assert verdict.overall([k, n, c]) == n
    assert verdict.overall([]) == k
