# A small biaxial compression test (about 150 discs) that runs to its peak in seconds: for
# tests. decks/small-compression's rectangle, particles and microparameters, its two sides held
# at a lateral stress of 8 MPa (about a quarter of its UCS) while the platens close; the
# platens' friction is the contacts' mu. At loading.lateral_stress_MPa 0 it is the
# compression deck, packing for packing.
name: small-biaxial
scene: biaxial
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
  lateral_stress_MPa: 8
numerics:
  timestep_factor: 0.5
initial:
  E_c: 9.0
  kn_ks: 1.0
  mu: 1.0
  sigma_c: 30.0
  tau_c: 45.0
