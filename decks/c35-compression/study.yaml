# A C35-sized uniaxial compression test: the C35 disc's particles (radii 1.0-2.0 mm, 50 mm
# thick) in a 50 x 100 mm rectangle (height twice the width, the usual slenderness of a
# compression specimen; about 580 discs) between flat rigid platens whose friction is the
# contacts' mu. Initial values: the C35 demo's estimate (docs/tutorial.md "Worked example").
name: c35-compression
scene: compression
specimen:
  width_mm: 50
  height_mm: 100
  thickness_mm: 50
  radius_min_mm: 1.0
  radius_max_mm: 2.0
  porosity: 0.16
  density_kg_m3: 2400
  seed: 1
  ensemble: 4
loading:
  drop_fraction: 0.3
numerics:
  timestep_factor: 0.5
initial:
  E_c: 2.586
  kn_ks: 0.9936
  mu: 1.24
  sigma_c: 9.889
  tau_c: 111.5
