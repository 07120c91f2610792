# The paper's C35 with two tests of the same mix, calibrated jointly (docs/index.md "Joint
# calibration"): the Brazilian splitting test of decks/c35 (ASTM strips, ISRM jaws; the paper's
# target) and a uniaxial compression test of decks/c35-compression (50 x 100 mm between flat
# platens). The compression targets are GB 50010-2010's values for C35: the characteristic
# axial compressive strength f_ck = 23.4 MPa (Table 4.1.3), the elastic modulus
# E_c = 3.15e4 N/mm^2 (Table 4.1.5) and Poisson's ratio 0.2 (clause 4.1.8). A code's values,
# not one mix's measurements: no scatter is given, so the targets carry none.
# tau_c starts at 3 sigma_c, where it matters in compression; the paper's
# "tau_c - sigma_c >= 100" (its uniqueness device) is dropped: the compression test pins it.
name: c35-joint
numerics:
  timestep_factor: 0.5
initial:
  E_c: 2.6
  kn_ks: 1.5
  mu: 1.24
  sigma_c: 10.0
  tau_c: 30.0
steps:
  E_c: 0.5
  kn_ks: 0.4
  sigma_c: 1.0
  tau_c: 7.0
calibration:
  holdout: 4
  design: cheap              # X0 +- D: 9 state points on 8 packings (4 a test)
  iterations: 0              # GB 50010's modulus is out of this model's reach (README), so no
                             # iteration converges; each costs a resweep (5 min): inside 15 min
tests:
  splitting:
    scene: brazilian
    specimen:
      diameter_mm: 100
      thickness_mm: 50
      radius_min_mm: 1.0
      radius_max_mm: 2.0
      porosity: 0.16
      density_kg_m3: 2400
      seed: 1
      ensemble: 4
    loading:
      platens: jaws
      jaw_radius_ratio: 1.5
      drop_fraction: 0.3
      strip: {thickness_mm: 3.2, width_mm: 25, modulus_GPa: 0.27}
    target:
      peak_load_kN: 27.29
      peak_displacement_mm: 0.634
      displacement: specimen
  compression:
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
    target:
      peak_stress_MPa: 23.4
      youngs_modulus_GPa: 31.5
      poisson_ratio: 0.2
