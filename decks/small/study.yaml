# A small disc (about 140 particles) that runs to its peak in a few seconds: for tests.
name: small
specimen:
  diameter_mm: 30
  thickness_mm: 15
  radius_min_mm: 0.75
  radius_max_mm: 1.5
  porosity: 0.16
  density_kg_m3: 2400
  seed: 1
loading:
  platens: jaws
  transit_times: 160       # its coarse 143-disc packing needs a slower rate than C35 (benchmarks/loading_rate.py)
  fast_factor: 4           # and a gentler fast phase: at 8, 2 of 16 packings were not quasi-static (benchmarks/protocol.py)
  drop_fraction: 0.3
numerics:
  timestep_factor: 0.5
initial:
  E_c: 9.0
  kn_ks: 1.0
  mu: 1.0
  sigma_c: 30.0
  tau_c: 45.0
