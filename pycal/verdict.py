"""The one rule every verdict of pycal takes: the stop rule's match, the held-out check, each
prediction, and the words the CLI and the report print.

A distance (a mean's from its target) carries independent standard errors, each with its
degrees of freedom: an ensemble's own (n - 1), the target's (the lab's), the estimate's
(its covariance carried through the slopes), a fitted compliance's. Its 95 % interval is
+- t q95 sqrt(sum se^2), Student's t on the Welch-Satterthwaite degrees of freedom of those
parts (optimize.q95, optimize.welch_dof). The verdict is one of three:
- not consistent: the distance lies outside the interval;
- not known: it lies inside, but the interval is wider than the precision the verdict is asked
  for (a miss of that size would pass as well);
- consistent: inside an interval no wider than that precision.
The stop rule's match is the same interval, or the study's tolerance where that is wider.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .optimize import q95, welch_dof

CONSISTENT, NOT_CONSISTENT, NOT_KNOWN = "consistent", "not consistent", "not known"


@dataclass(frozen=True)
class Verdict:
    word: str
    distance: float        # mean - target
    se: float              # of the distance, every part combined
    dof: float             # Welch's
    half_width: float      # the 95 % interval's: q95(dof) se

    @property
    def consistent(self) -> bool:
        return self.word == CONSISTENT


def interval(parts) -> tuple[float, float, float]:
    """(se, degrees of freedom, 95 % half-width) of a sum of independent parts (se, dof)."""
    parts = [(float(se), dof) for se, dof in parts if se]
    se = math.sqrt(sum(s * s for s, _ in parts))
    dof = welch_dof(parts)
    return se, dof, q95(dof) * se


def judge(distance: float, parts, widest: float | None = None) -> Verdict:
    """The verdict on `distance` with its parts [(se, dof), ...]; `widest`: the widest
    half-width (same units) that can still call it consistent (None: any)."""
    se, dof, half = interval(parts)
    if abs(distance) > half:
        word = NOT_CONSISTENT
    elif widest is not None and half > widest:
        word = NOT_KNOWN
    else:
        word = CONSISTENT
    return Verdict(word, distance, se, dof, half)


def match_bound(parts, tolerance: float) -> float:
    """The stop rule's bound: the interval of `judge`, or `tolerance` (same units), the wider."""
    return max(tolerance, interval(parts)[2])


def part_ses(parts: dict) -> dict:
    """Each named group of parts' combined se, those that carry any (for printing)."""
    return {k: se for k, ps in parts.items() if (se := interval(ps)[0]) > 0}


def overall(words) -> str:
    """Several quantities' verdicts as one: a miss anywhere is a miss, then not known."""
    words = list(words)
    if NOT_CONSISTENT in words:
        return NOT_CONSISTENT
    return NOT_KNOWN if NOT_KNOWN in words or not words else CONSISTENT
