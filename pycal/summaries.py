"""A calibration's summaries: the tables summary.json and the report print of its verified and
held-out ensembles, from its judge's targets and verdicts."""

from __future__ import annotations

from . import joint, verdict
from .judge import Judge, Step, half_width_percent, measured_count, validity_warning
from .scene import se_key


def tests_table(judge: Judge, best: Step, held: Step, verdicts: dict) -> dict:
    """Per test and quantity: the target, the verified and held-out means with their se,
    their errors (%) and the held-out check's verdict (`holdout_verdicts`)."""
    out = {}
    for name, test in judge.study.named_tests():
        rows = {}
        for q in test.target.values():
            key = joint.prefix(name) + q
            v, h = best.result.get(key), held.result.get(key)
            rows[q] = {
                "target": judge.target[key], "target_se": judge.target_se[key],
                "verified": v, "verified_se": best.result.get(se_key(key)),
                "verified_error_percent": best.errors.get(key),
                "holdout": h, "holdout_se": held.result.get(se_key(key)),
                "holdout_error_percent": held.errors.get(key),
                "holdout_check": verdicts.get(key),
                "verdict": (verdicts.get(key) or {}).get("verdict", verdict.NOT_KNOWN)}
        out[name or judge.study.name] = {"scene": test.scene, "quantities": rows}
    return out


def holdout_summary(judge: Judge, held: Step, verdicts: dict) -> dict:
    r = held.result
    out = {"seeds": r.get("seeds"), "status": r["status"], "members": r.get("members"),
           **{k: r.get(k) for k in ("peak_load_kN", "peak_displacement_mm",
                                    "peak_load_se_kN", "peak_displacement_se_mm",
                                    "valid_fraction")},
           "error_percent": held.error_percent(), "checks": verdicts}
    # every quantity's verdict as one; a one-packing hold-out has no measured scatter, so
    # its verdict is not known
    out["verdict"] = verdict.overall((verdicts.get(k) or {}).get("verdict", verdict.NOT_KNOWN)
                                     for k in judge.responses)
    out["consistent"] = out["verdict"] == verdict.CONSISTENT
    return out


def ensembles_summary(judge: Judge, best: Step, held: Step) -> dict:
    """The verified and held-out ensembles' sizes, their mean loads' 95 % half-widths, and
    the estimate's validity (with the warning when too few of its packings are valid)."""
    verified, held_seeds = best.result.get("seeds") or [], held.result.get("seeds") or []
    fraction = best.result.get("valid_fraction")
    return {"packings": {"sweep": judge.study.specimen.ensemble, "verified": len(verified),
                         "holdout": len(held_seeds),
                         # the valid tests the splitting test's mean load stands on
                         "verified_counted": measured_count(best.result, judge.load_keys[0]),
                         "holdout_counted": measured_count(held.result, judge.load_keys[0])},
            "half_width_percent": {
                "verified": half_width_percent(best.result, judge.load_keys[0]),
                "holdout": half_width_percent(held.result, judge.load_keys[0])},
            "valid": best.result.get("valid"), "valid_fraction": fraction,
            "validity_warning": validity_warning(fraction, len(verified) or 1)}
