# The paper's C35 disc (Li, Wang & Wang 2018): 100 mm diameter, 50 mm thick, radii uniform in
# 1.0-2.0 mm, loaded by ISRM curved jaws (radius 1.5 R) through packing strips (ASTM C496's
# 3.2 mm x 25 mm, plywood of 0.27 GPa; docs/model.md "Packing strips": how they were chosen). Initial
# values are the paper's Table 2; the target is eqs. 8-9 at Table 4 with mu = 1.24 (the paper
# does not print its observed values; tests/data/paper.yaml holds its printed numbers), its
# displacement the disc's own (target.displacement: specimen).
name: c35
specimen:
  diameter_mm: 100
  thickness_mm: 50
  radius_min_mm: 1.0
  radius_max_mm: 2.0
  porosity: 0.16
  density_kg_m3: 2400
  seed: 1
  ensemble: 4                # packings per state point of the sweep (seeds 1-4)
loading:
  platens: jaws
  jaw_radius_ratio: 1.5
  drop_fraction: 0.3
  strip: {thickness_mm: 3.2, width_mm: 25, modulus_GPa: 0.27}
numerics:
  # 0.6 of the stiffest mode's limit, not the library's 0.5: 19 % less time a run, and the
  # 8-packing mean load moved -0.02 % (displacement +0.05 %; benchmarks/cuts.py)
  timestep_factor: 0.6
initial:
  E_c: 9.0
  kn_ks: 1.0
  mu: 1.0
  sigma_c: 200.0
  tau_c: 300.0
steps:
  E_c: 2.0
  kn_ks: 0.1
  mu: 0.1
  sigma_c: 20.0
  tau_c: 50.0
fixed:
  mu: 1.24
constraints:
  - "tau_c - sigma_c >= 100"
target:
  peak_load_kN: 27.29
  peak_displacement_mm: 0.634
  displacement: specimen
calibration:
  # chosen by benchmarks/precision.py (docs/calibration.md "Precision per minute"): the cheap sweep on 4
  # packings, then the estimate verified and held out in batches of 4 until the 95 % half-width
  # of each mean load is within its precision (at most 48 packings each; hold-out seeds from 49):
  # 5 % for the held-out check, the figure a user trusts; 7 % (5 x sqrt 2: about half the
  # packings) for the verification once every mean is within 5 % of its target. That early
  # stop is provisional: when the held-out check is not consistent with the target, the
  # calibration runs again with every verification to 5 % (docs/calibration.md, "An early stop")
  design: cheap
  verify_packings: 8
  holdout: 8
  precision_percent: 5
  verify_precision_percent: 7
  max_packings: 48
