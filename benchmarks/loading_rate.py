"""Loading rate from the scene: the peak against the number of wave transit times to the peak.

    python benchmarks/loading_rate.py converge [small|c35]   # peak against transit_times
    python benchmarks/loading_rate.py span                   # small disc, E_c x0.1-x100 and
                                                             # strengths x0.01-x10
The platen speed is derived per run, v = d_expected / (N D / c) with d_expected =
2.1 D sigma_c / E_c and c = sqrt(E_c / rho) (templates/in.brazilian.j2), so N (transit_times)
is the quasi-static margin for every material. `span` compares, at each point, N = 40 (the
default), today's fixed 0.1 m/s and a reference at N = 640, and prints errors and wall times.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

ROOT = Path(__file__).resolve().parent.parent
STUDIES = {"small": ROOT / "decks" / "small" / "study.yaml",
           "c35": ROOT / "decks" / "c35" / "study.yaml"}
C35_POINT = {"E_c": 4.206, "kn_ks": 1.008, "mu": 1.24, "sigma_c": 11.63, "tau_c": 112.7}
TRANSITS = [10, 20, 40, 80, 160, 320, 640]
DEFAULT, REFERENCE = 40.0, 640.0


def _loading(study, **changes):
    study = replace(study, specimen=replace(study.specimen, ensemble=1))
    return replace(study, loading=replace(study.loading, **changes))


def _err(r, ref, key="peak_load_kN"):
    if r.get(key) is None or ref.get(key) is None or r["status"] != "ok":
        return "-"
    return f"{100 * (r[key] - ref[key]) / ref[key]:+.2f}"


def converge(name: str) -> None:
    study = load_study(STUDIES[name])
    if name == "c35":
        study = study.with_microparameters(**C35_POINT)
    runs = [_loading(study, platen_speed_m_s=None, max_displacement_mm=None, transit_times=n)
            for n in TRANSITS]
    res = run_studies(runs, Store(), workers=2, progress=False)
    ref = res[-1]
    print(f"{name}: reference N = {TRANSITS[-1]}: {ref['peak_load_kN']:.4g} kN at "
          f"{ref['peak_displacement_mm']:.4g} mm\n")
    print("| transit times N | platen speed (m/s) | peak (kN) | load error % | disp. error % | "
          "steps | wall (s) | valid | quasi-static |")
    print("|---:|---:|---:|---:|---:|---:|---:|---|---|")
    for n, r in zip(TRANSITS, res, strict=True):
        print(f"| {n} | {r['platen_speed_m_s']:.3g} | {r['peak_load_kN']:.4g} | {_err(r, ref)} | "
              f"{_err(r, ref, 'peak_displacement_mm')} | {r['steps']} | {r['wall_s']:.1f} | "
              f"{r['valid']} | {r['quasi_static']} |")


SPAN = [("E_c x0.1", {"E_c": 0.9}), ("E_c x1", {}), ("E_c x10", {"E_c": 90.0}),
        ("E_c x100", {"E_c": 900.0}), ("strengths x0.01", {"sigma_c": 0.3, "tau_c": 0.45}),
        ("strengths x0.1", {"sigma_c": 3.0, "tau_c": 4.5}),
        ("strengths x10", {"sigma_c": 300.0, "tau_c": 450.0})]


def span() -> None:
    study = load_study(STUDIES["small"])
    jobs = []
    for _, micro in SPAN:
        s = study.with_microparameters(**micro)
        jobs += [_loading(s, transit_times=DEFAULT),
                 _loading(s, platen_speed_m_s=0.1, max_displacement_mm=2.0),
                 _loading(s, transit_times=REFERENCE)]
    res = run_studies(jobs, Store(), workers=2, progress=False)
    print("| point | reference peak (kN) | N = 40: speed (m/s) | error % | wall (s) | "
          "quasi-static | fixed 0.1 m/s: status | error % | wall (s) | quasi-static |")
    print("|---|---:|---:|---:|---:|---|---|---:|---:|---|")
    for k, (label, _) in enumerate(SPAN):
        auto, fixed, ref = res[3 * k: 3 * k + 3]
        print(f"| {label} | {ref['peak_load_kN']:.4g} | {auto['platen_speed_m_s']:.3g} | "
              f"{_err(auto, ref)} | {auto['wall_s']:.1f} | {auto['quasi_static']} | "
              f"{fixed['status']} | {_err(fixed, ref)} | {fixed['wall_s']:.1f} | "
              f"{fixed.get('quasi_static')} |")


if __name__ == "__main__":
    if sys.argv[1:2] == ["span"]:
        span()
    else:
        converge(sys.argv[2] if len(sys.argv) > 2 else "small")
