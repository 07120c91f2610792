"""The loading rate against the moment factor: peak displacement over the expected one (the
loading-rate law's), steps and wall per run at beta 1, 0.5, 0.25, 0.1 (sigma_c 10, tau_c 110,
E_c 3), small disc and small rectangle, seeds 1-2 (README "Moment factor").

    PYCAL_RUNS=/tmp/rate .venv/bin/python benchmarks/moment_rate.py [WORKERS]
"""
import sys

from pycal import compression, render
from pycal.execution import run_studies
from pycal.store import Store
from pycal.study import load_study

store = Store()
rows = []
studies = []
for deck in ("decks/small/study.yaml", "decks/small-compression/study.yaml"):
    for beta in (1.0, 0.5, 0.25, 0.1):
        for seed in (1, 2):
            st = load_study(deck, [f"specimen.seed={seed}"]).with_microparameters(sigma_c=10.0, tau_c=110.0, E_c=3.0, beta=beta)
            studies.append((deck, beta, seed, st))
res = run_studies([s[3] for s in studies], store, workers=int(sys.argv[1]) if len(sys.argv) > 1 else 1, progress=False)
for (deck, beta, seed, st), r in zip(studies, res):
    exp = render.expected_peak_mm(st) if st.scene == "brazilian" else compression.expected_peak_mm(st)
    peak = r.get("platen_displacement_mm") if st.scene == "brazilian" else r.get("peak_displacement_mm")
    print(deck.split("/")[1], beta, seed, r["status"], round(r["peak_load_kN"] or 0, 3), "strength", round(r.get("splitting_strength_MPa") or r.get("peak_stress_MPa") or 0, 3), "peak mm", round(peak or 0, 4), "expected", round(exp, 4), "ratio", round((peak or 0) / exp, 2), "steps", r.get("steps"), "wall", r.get("wall_s"))
for (deck, beta, seed, st), r in zip(studies, res):
    print(deck.split("/")[1], beta, seed, "qs", r.get("quasi_static"), r.get("imbalance_at_peak"), r.get("kinetic_to_work_at_peak"), "valid", r.get("valid"), (r.get("invalid_reason") or "")[:80])
