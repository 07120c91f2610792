# A small direct tension test (about 160 discs) that runs to its peak in seconds: for tests. The
# small rectangle of decks/small-compression (the same specimen keys give the same packings),
# its discs within 4 mm (a tenth of its height) of each end glued to rigid grips that move
# apart.
name: small-tension
scene: tension
specimen:
  width_mm: 20
  height_mm: 40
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
