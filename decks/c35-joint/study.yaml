# One consistent C35 in two tests, calibrated jointly (docs/tutorial.md "The C35 example with two
# tests"): the paper's Brazilian splitting test and a uniaxial compression test of the same mix.
#
# Splitting: the paper's 100 x 50 mm disc, its target load 27.29 kN, and its 0.634 mm read as a
# crosshead's travel (target.displacement: platens). A C35 disc of 31.5 GPa shortens by about
# 0.1 mm at that load; the rest is the frame and seating, which calibration.compliance: fit
# finds as C in d = platens' travel + C F. ISRM curved jaws without packing strips: ASTM
# plywood strips alone take up 0.9-1.9 mm of travel at that load (their 0.27 GPa against
# 31.5), more than the crosshead read, so no compliance could be positive.
#
# Compression (50 x 100 mm between flat platens):
# - modulus 31.5 GPa (GB 50010-2010 Table 4.1.5, E_c of C35) and Poisson's ratio 0.2 (4.1.8);
# - compressive strength 41.7 MPa, the mean that goes with this splitting strength by
#   EN 1992-1-1 (Table 3.1 and 3.1.2(8)): f_ct,sp = 2 F / (pi D t) = 3.47 MPa, f_ctm = 0.9 f_ct,sp
#   = 3.13 MPa = 0.30 f_ck^(2/3), so f_ck = 33.7 MPa and f_cm = f_ck + 8 = 41.7 MPa. A mean,
#   since the splitting load is one; UCS / splitting strength = 12.
#
# The model (docs/model.md "The moment factor"): at beta 1, the paper's bond, UCS over splitting
# strength stays at 5-6 whatever tau_c does; concrete's 8-12 lives at beta 0.25 and below with
# tau_c / sigma_c of 5 and more, so beta is fixed at 0.25 (the map's highest concrete-like value:
# the UCS scatters less there than at 0.1) and tau_c is free, pinned by the compressive strength.
# The paper's "tau_c - sigma_c >= 100" (its uniqueness device) is dropped: the UCS pins tau_c.
# X0 is what a user would guess: E_c the gauge modulus, tau_c 7 sigma_c, sigma_c twice the
# splitting strength; the jump finds the scale (the load and the modulus).
name: c35-joint
numerics:
  # 0.6 of the stiffest mode's limit, as decks/c35 (benchmarks/cuts.py: -0.02 % on the mean load)
  timestep_factor: 0.6
initial:
  E_c: 31.5
  kn_ks: 2.0
  mu: 1.24
  sigma_c: 7.0
  tau_c: 49.0
  beta: 0.25
steps:
  E_c: 3.0
  kn_ks: 0.3
  sigma_c: 0.7
  tau_c: 5.0
fixed:
  mu: 1.24
  beta: 0.25
calibration:
  compliance: fit            # C from the crosshead's 0.634 mm (the modulus pins E_c)
  design: cheap              # X0 +- D: 9 state points on 8 packings (4 a test)
  verify_packings: 8         # the estimate on 8 packings of each test ...
  holdout: 8                 # ... and 8 fresh ones of each, never used above
  iterations: 2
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
      strip: {thickness_mm: 4, width_mm: 15, modulus_GPa: 3.0}
    target:
      peak_load_kN: 27.29
      peak_displacement_mm: 0.634
      displacement: platens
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
      peak_stress_MPa: 41.7
      youngs_modulus_GPa: 31.5
      poisson_ratio: 0.2
