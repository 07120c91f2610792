# A small three-point bending test (about 270 discs) that runs to its peak in seconds: for tests.
# The small disc's particles and microparameters in an EN 12390-5 beam of depth 20 mm (80 mm
# long, on two rigid supports 60 mm apart, loaded at mid-span by a rigid roller).
name: small-bending
scene: bending
specimen:
  depth_mm: 20
  thickness_mm: 15
  radius_min_mm: 0.75
  radius_max_mm: 1.5
  porosity: 0.16
  density_kg_m3: 2400
  seed: 1
loading:
  drop_fraction: 0.3
numerics:
  timestep_factor: 0.5
initial:
  E_c: 9.0
  kn_ks: 1.0
  mu: 1.0
  sigma_c: 30.0
  tau_c: 45.0
