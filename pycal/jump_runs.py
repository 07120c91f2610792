"""The physics jump on the lab (calibration phase 1; its rules are jump.py's): the run at X0
on the first packing whose gauges read what the jump aims, the jump's rescaled runs, and the
sweep's centre and steps that follow from its best point."""

from __future__ import annotations

import math

import numpy as np

from . import jump as jump_rules
from .judge import Step
from .lab import CalibrationStopped, Lab
from .study import PARAMETERS, Study, StudyError

# the jump tries at most this many of the ensemble's packings for one that reads what it aims
JUMP_PACKINGS = 4



def _project(x: dict, study: Study, keep: tuple[str, ...]) -> dict:
    """The nearest point (relative change, positive values) that satisfies the constraints;
    fixed values are held, and the parameters in `keep` move only as a last resort (weight
    100), so a constraint such as tau_c - sigma_c >= 100 raises tau_c rather than undoing the
    strength scaling that aims at the target load."""
    from scipy.optimize import minimize

    from .optimize import PHYSICAL_LOWER

    if all(c.value(x) >= 0 for c in study.constraints):
        return x
    # only what a constraint names can help meet it: the rest stay exactly where they are (an
    # optimiser over all of them left beta at 1.0000000255 on the demo)
    named = {p for c in study.constraints for p, v in c.coefficients if v}
    movable = [p for p in PARAMETERS if p not in study.fixed and p in named]
    ref = np.array([abs(x[p]) or 1.0 for p in movable])
    weight = np.array([100.0 if p in keep else 1.0 for p in movable])
    x_m = np.array([x[p] for p in movable])

    def full(z):
        y = dict(x)
        y.update(zip(movable, (x_m + ref * z).tolist(), strict=True))
        return y

    cons = [{"type": "ineq", "fun": (lambda z, c=c: c.value(full(z)))} for c in study.constraints]
    bounds = [((PHYSICAL_LOWER[p] - x[p]) / r, None) for p, r in zip(movable, ref, strict=True)]
    out = minimize(lambda z: float(np.sum(weight * z * z)), np.zeros(len(movable)),
                   constraints=cons, bounds=bounds, method="SLSQP")
    if not out.success or any(c.value(full(out.x)) < -1e-6 for c in study.constraints):
        raise StudyError(study.path, "constraints", "no point near the rescaled values "
                         f"satisfies {', '.join(c.text for c in study.constraints)}")
    return full(out.x)


def jump_point(study: Study, x0: dict, log_s: float, log_e: float) -> dict:
    """X0 with the strengths scaled by s and E_c by e, projected onto the constraints. Only a
    free parameter moves: one without a step, or fixed, is what the study holds (a tau_c
    without a step once left the quick study's jump 24 % above its value)."""
    new = dict(x0)
    free = study.free()
    for p, log_factor in (("sigma_c", log_s), ("tau_c", log_s), ("E_c", log_e)):
        if p in free:
            new[p] *= math.exp(log_factor)
    new.update(study.fixed)
    return _project(new, study, keep=("sigma_c", "E_c"))



def first_run(study: Study, lab: Lab, notes: list) -> Step:
    """The run at X0 on the splitting test's first packing, or on the next of the ensemble's
    (up to JUMP_PACKINGS) while a compression gauge that cracked before half the peak reads
    no modulus the jump aims."""
    x0 = study.initial.as_dict()
    tries = min(JUMP_PACKINGS, *(t.specimen.ensemble for _, t in study.named_tests()))
    for packing in range(tries):
        lab.jump_packing = packing
        current = lab.run("initial", x0, plan=lab.plan("first"), jump_only=bool(study.tests))
        missing = [k for k in lab.judge.jump_keys if current.result.get(k) is None]
        # a run with no peak before the displacement limit still bounds the peak from
        # below: the jump can start from it
        if (not missing or current.result["status"] not in ("ok", "no_peak")
                or packing + 1 == tries):
            break
        notes.append(f"the run at X0 on packing {packing + 1} read no "
                     f"{' or '.join(missing)}: the jump runs on the next one")
    if current.result["status"] not in ("ok", "no_peak"):
        raise CalibrationStopped(f"{study.name}: the run at the initial values ended "
                                 f"{current.result['status']}: "
                                 f"{current.result.get('reason', '')}")
    if missing:
        raise CalibrationStopped(
            f"{study.name}: the run at the initial values read no "
            f"{' or '.join(missing)} on packings 1-{lab.jump_packing + 1}, which "
            "the jump aims (a compression test's modulus is read only where its gauge "
            "length kept its bonds to half the peak): start from other initial values, "
            "or give the splitting test a machine compliance instead of "
            "calibration.compliance: fit")
    return current


def jump(study: Study, lab: Lab, current: Step, notes: list) -> Step:
    """Rescaling runs from X0 (`current`) by the rules of jump.py; the best of them."""
    x0, keys = current.x, lab.judge.jump_keys
    aim = tuple(math.log(lab.judge.target[k]) for k in keys)
    steps = [current]

    def evaluate(log_s: float, log_e: float) -> jump_rules.Probe | None:
        nxt = lab.run("jump", jump_point(study, x0, log_s, log_e),
                      plan=lab.plan("first"), jump_only=bool(study.tests))
        if nxt.result["status"] not in ("ok", "no_peak"):
            notes.append(f"a jump run ended {nxt.result['status']} "
                         f"({nxt.result.get('reason', '')})")
            return None
        if any(nxt.result.get(k) is None for k in keys):
            notes.append(f"a jump run read no {' or '.join(keys)}")
            return None
        steps.append(nxt)
        return jump_rules.probe(nxt.result, keys, log_s, log_e)

    law = jump_rules.MODULUS_LAW if lab.judge.fit_compliance else jump_rules.PHYSICS
    probes = jump_rules.search(evaluate, jump_rules.probe(current.result, keys, 0.0, 0.0),
                               aim, law)
    return steps[jump_rules.best(probes, aim)]


def sweep_centre(study: Study, current: Step) -> tuple[dict, dict]:
    """The sweep's centre (the jump's best point) and its steps: the rescaled parameters'
    steps scaled with them (relative steps kept)."""
    x0 = study.initial.as_dict()
    steps = {p: abs(v) for p, v in study.steps.items()}
    centre = dict(current.x)
    for p in ("E_c", "sigma_c", "tau_c"):
        if p in steps:
            steps[p] = steps[p] * centre[p] / x0[p]
    return centre, steps
