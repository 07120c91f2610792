"""The physics jump's rules: small pure functions on log scales, which calibrate.py calls.

A jump moves the bond strengths (sigma_c and tau_c together, by a factor s) and E_c (by a
factor e) from X0 toward the splitting test's target load F and displacement d, by the laws of
a bonded disc: F ~ strength, d ~ strength / E_c. In log space, with u = (log s, log e) and
w = (log F, log d), the laws are w = w0 + J u with J = PHYSICS.

Far from the target the laws can fail: at the paper's X0 the strip-loaded C35 disc fails at the
strip edges and its peak hardly follows the strengths (74 kN at sigma_c 200, 85 at 54, 66 at
107). A quasi-Newton step that learned that flat response once sent sigma_c to 0 and once to
1049 MPa. So:
- every step is limited: s and e change by at most FIRST_STEP_FACTOR on the first step and
  LATER_STEP_FACTOR after it (a factor, so no value can reach zero or change sign);
- the runs teach the Jacobian (Broyden) only where they are valid, quasi-static tests, and every
  entry stays within SLOPE_BAND of the physics law: a run that contradicts the law more than
  that does not overrule it;
- once one run lies below the target load and another above it, the strength scale is
  bracketed: the next s is the secant between the bracket's ends when their slope obeys the
  law's band, and the log-midpoint (bisection) when it does not, so a flat response cannot
  send the step away;
- E_c then follows from the displacement law at the new strength scale;
- once the bracket is narrower than 5 % in strength the jump ends: the sweep takes over.

When the machine's compliance is calibrated (`calibration.compliance: fit`), a crosshead's
displacement says nothing of E_c (C F takes up what the specimen does not), so the jump's second
aim is a compression test's gauge modulus instead, on MODULUS_LAW: E ~ E_c.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# d(log F, log d) / d(log s, log e): F ~ strength, d ~ strength / E_c
PHYSICS = np.array([[1.0, 0.0], [1.0, -1.0]])
# d(log F, log E) / d(log s, log e) with a gauge modulus E as the second aim: every stiffness of
# the model is E_c times its geometry, so E ~ E_c and does not see the strengths
MODULUS_LAW = np.array([[1.0, 0.0], [0.0, 1.0]])
# a learned entry stays within +- SLOPE_BAND of the law's: the laws hold to within about 0.3
# on bonded discs (benchmarks/jump_laws.py); past 0.5 a run speaks of another failure mode
SLOPE_BAND = 0.5
FIRST_STEP_FACTOR = 10.0   # the paper's X0 is about ten times off (Table 2 against Table 4)
LATER_STEP_FACTOR = 3.0    # after it, the runs have shown the scale
GOOD_ENOUGH = 0.05         # stop once both errors are below 5 %
MAX_RUNS = 8               # the run at X0 and at most seven rescaled runs (C35: 5-7 needed)


@dataclass(frozen=True)
class Probe:
    """One jump run on log scales against X0: u = (log s, log e), w = (log F, log q), q the
    second aim (the displacement at peak, or a gauge modulus)."""
    log_s: float
    log_e: float
    log_load: float
    log_second: float
    teaches: bool          # a valid, quasi-static test: it may correct the laws
    censored: bool = False  # no peak before the displacement limit: its load is a lower bound

    @property
    def u(self) -> np.ndarray:
        return np.array([self.log_s, self.log_e])

    @property
    def w(self) -> np.ndarray:
        return np.array([self.log_load, self.log_second])


def clamp_to_physics(jacobian: np.ndarray, law: np.ndarray = PHYSICS) -> np.ndarray:
    """Each entry within SLOPE_BAND of the physics law's."""
    return np.clip(jacobian, law - SLOPE_BAND, law + SLOPE_BAND)


def update(jacobian: np.ndarray, before: Probe, after: Probe, law: np.ndarray = PHYSICS
           ) -> np.ndarray:
    """Broyden's update from two runs, taught only by a run that is a valid quasi-static test
    (and from one), then held within the physics band."""
    if not (before.teaches and after.teaches):
        return jacobian
    du, dw = after.u - before.u, after.w - before.w
    if du @ du <= 1e-12:
        return jacobian
    updated = clamp_to_physics(jacobian + np.outer(dw - jacobian @ du, du) / (du @ du), law)
    # the band admits a nearly singular corner (load and displacement slopes alike): the laws'
    # determinant is -1 (MODULUS_LAW's 1); below a quarter of it a step would be ill-posed
    return updated if abs(np.linalg.det(updated)) >= 0.25 else jacobian


def bracket(probes: list[Probe], log_load_target: float) -> tuple[Probe, Probe] | None:
    """The two runs that bracket the target load in strength: the strongest run below the
    target and the weakest above it, when the first is weaker than the second (None until
    the runs lie on both sides)."""
    # a censored run's load is only a lower bound: above the target it is above, below it
    # says nothing
    below = [p for p in probes if p.log_load < log_load_target and not p.censored]
    above = [p for p in probes if p.log_load >= log_load_target]
    if not below or not above:
        return None
    lo = max(below, key=lambda p: p.log_s)
    hi = min(above, key=lambda p: p.log_s)
    if lo.log_s >= hi.log_s:      # not monotone there: the pair nearest in strength
        lo, hi = min(((a, b) for a in below for b in above),
                     key=lambda ab: abs(ab[0].log_s - ab[1].log_s))
        lo, hi = sorted((lo, hi), key=lambda p: p.log_s)
        if lo.log_s == hi.log_s:
            return None
    return lo, hi


def strength_in_bracket(lo: Probe, hi: Probe, log_load_target: float) -> float:
    """log s inside the bracket: the secant when the bracket's slope obeys the load law's band,
    else the log-midpoint."""
    slope = (hi.log_load - lo.log_load) / (hi.log_s - lo.log_s)
    if abs(slope - PHYSICS[0, 0]) <= SLOPE_BAND:
        return lo.log_s + (log_load_target - lo.log_load) / slope
    return 0.5 * (lo.log_s + hi.log_s)


def limit(delta: float, factor: float) -> float:
    """A log step cut to at most a factor `factor` either way."""
    bound = math.log(factor)
    return max(-bound, min(bound, delta))


def next_step(probes: list[Probe], jacobian: np.ndarray, target: tuple[float, float]
              ) -> tuple[float, float]:
    """(log s, log e) of the next jump run from the runs so far (the last is the current one)
    toward the target (log F, log d)."""
    current = probes[-1]
    factor = FIRST_STEP_FACTOR if len(probes) == 1 else LATER_STEP_FACTOR
    pair = bracket(probes, target[0])
    if pair is not None:
        log_s = strength_in_bracket(*pair, target[0])
    else:
        # a Newton step on both laws: in a flat stretch the load law's slope (at least
        # 1 - SLOPE_BAND) marches s on until a run lands on the other side of the target
        miss = np.asarray(target) - current.w
        log_s = current.log_s + float(np.linalg.solve(jacobian, miss)[0])
    log_s = current.log_s + limit(log_s - current.log_s, factor)
    # E_c from the second law at that strength, from the current run
    ds = log_s - current.log_s
    de = (target[1] - current.log_second - jacobian[1, 0] * ds) / jacobian[1, 1]
    return log_s, current.log_e + limit(de, factor)


def best(probes: list[Probe], target: tuple[float, float]) -> int:
    """The index of the run nearest the target (its worse log error)."""
    return min(range(len(probes)),
               key=lambda k: max(abs(probes[k].log_load - target[0]),
                                 abs(probes[k].log_second - target[1])))


def search(evaluate: Callable[[float, float], Probe | None], start: Probe,
           target: tuple[float, float], law: np.ndarray = PHYSICS) -> list[Probe]:
    """The jump: from the run at X0 (`start`), runs `evaluate(log s, log e)` (a Probe, or None
    when the run failed) until the best run's errors are both below GOOD_ENOUGH, the strength
    bracket is narrower than GOOD_ENOUGH, or MAX_RUNS are run. A failed run (C35 at sigma_c
    67, E_c 3.4 lost a disc after its peak) is retried once at the log-midpoint of the step; a
    second failure in a row ends the jump. Returns every run that gave a probe, in order
    (`best` picks the centre). `law`: PHYSICS, or MODULUS_LAW when the second aim is a gauge
    modulus."""
    probes = [start]
    jacobian = law.copy()
    good = math.log1p(GOOD_ENOUGH)
    runs, failed = 1, None
    while runs < MAX_RUNS:
        k = best(probes, target)
        if max(abs(probes[k].log_load - target[0]), abs(probes[k].log_second - target[1])) < good:
            break
        if failed is None:
            u = next_step(probes, jacobian, target)
        else:
            u = tuple(0.5 * (a + b) for a, b in zip(probes[-1].u, failed, strict=True))
        probe = evaluate(*u)
        runs += 1
        if probe is None:
            if failed is not None:
                break
            failed = u
            continue
        failed = None
        probes.append(probe)
        jacobian = update(jacobian, probes[-2], probes[-1], law)
        pair = bracket(probes, target[0])
        if pair is not None and pair[1].log_s - pair[0].log_s < good:
            # the strength is settled to the stop rule's 5 %: runs inside a narrower bracket
            # chase a packing's scatter (the small disc's load moved 19 % with E_c alone at
            # one strength) or a cliff, not the strength
            break
    return probes


def probe(result: dict, keys: tuple[str, str], log_s: float, log_e: float) -> Probe:
    """A jump run's result on the jump's log scales: its two `keys` (the load and the
    displacement, or a gauge modulus), which teach the search only from a valid,
    quasi-static test."""
    load, second = keys
    return Probe(log_s, log_e, math.log(result[load]), math.log(result[second]),
                 teaches=(result["status"] == "ok" and result.get("valid") is True
                          and result.get("quasi_static") is not False),
                 censored=result["status"] == "no_peak")
