# The paper's C35 disc (Li, Wang & Wang 2018): 100 mm diameter, 50 mm thick, radii uniform in
# 1.0-2.0 mm, loaded by the paper's rigid flat platens (not a valid Brazilian test: the
# disc fails first under a platen, see docs/model.md "Validity"). Initial values are the paper's Table 2;
# the target is eqs. 8-9 at Table 4 with mu = 1.24 (the paper does not print its observed
# values; tests/data/paper.yaml holds its printed numbers).
name: c35-flat
specimen:
  diameter_mm: 100
  thickness_mm: 50
  radius_min_mm: 1.0
  radius_max_mm: 2.0
  porosity: 0.16
  density_kg_m3: 2400
  seed: 1
loading:
  platens: flat
  drop_fraction: 0.3
  transit_times: 40          # one speed at the rate before two speeds, as its figures in the
  fast_factor: 1             # docs were measured (two speeds: benchmarks/protocol.py, decks/c35)
numerics:
  timestep_factor: 0.5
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
