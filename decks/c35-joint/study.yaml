# One consistent C35 in two tests, calibrated jointly (docs/tutorial.md "The C35 example with two
# tests"): the paper's Brazilian splitting test and a uniaxial compression test of the same mix.
#
# Splitting: the paper's 100 x 50 mm disc in ISRM curved jaws, its target load 27.29 kN, and its
# 0.634 mm read as a crosshead's travel (target.displacement: platens). A C35 disc of 31.5 GPa
# shortens by about 0.1 mm at that load; the rest is the strips, the frame and the seating:
# calibration.compliance: fit finds C in d = platens' travel + C F. The packing strips are stiff
# hardboard, 4 mm x 15 mm of 3 GPa (the modulus is an assumption: the strip a C35 disc of
# 31.5 GPa needs): with ASTM plywood (0.27 GPa) the platens travel 1.0-2.1 mm to peaks of
# 20-42 kN (E_c 34-42), more than the crosshead read, and bare jaws made 3 of 8 tests valid
# (docs/limits.md "Codes' values are not one mix's").
#
# Compression (50 x 100 mm between flat platens):
# - modulus 31.5 GPa (GB 50010-2010 Table 4.1.5, E_c of C35) and Poisson's ratio 0.2 (4.1.8);
# - compressive strength 38.5 MPa: the mean that goes with this mean splitting strength by
#   ACI 318 (19.2.4.3: f_ct = 0.56 lambda sqrt(f_cm) in MPa, lambda = 1 for normalweight
#   concrete, both measured averages): f_ct = 2 F / (pi D t) = 3.47 MPa, so
#   f_cm = (3.47 / 0.56)^2 = 38.5 MPa, UCS / splitting strength 11.1. (EN 1992-1-1's Table 3.1
#   gives 41.7 via f_ck: ratio 12.)
#
# The model (docs/model.md "The moment factor"): at beta 1, the paper's bond, UCS over splitting
# strength stays near 6 whatever tau_c does. Read at the split (docs/model.md "Compression"),
# beta 0.25 reaches 9.4-10.8 with tau_c / sigma_c of 10-40, beta 0.1 10.1-13.9 with 7-40: beta
# is fixed at 0.1, and tau_c is free, pinned by the compressive strength. The paper's
# "tau_c - sigma_c >= 100" (its uniqueness device) is dropped. X0 is what a user would guess:
# E_c the gauge modulus, tau_c 10 sigma_c; the jump finds the scale (the load and the modulus).
name: c35-joint
numerics:
  # 0.6 of the stiffest mode's limit, as decks/c35 (benchmarks/cuts.py: -0.02 % on the mean load)
  timestep_factor: 0.6
initial:
  E_c: 31.5
  kn_ks: 1.8
  mu: 1.24
  sigma_c: 6.0
  tau_c: 60.0
  beta: 0.1
steps:                       # large enough to stand 2 se clear of the packings' noise (with
  E_c: 3.0                   # steps of 0.25 and 25, the first try, neither Poisson's ratio nor
  kn_ks: 0.5                 # the UCS showed kn_ks or tau_c at |t| >= 2 on 4 packings)
  sigma_c: 0.6
  tau_c: 40.0
fixed:
  mu: 1.24
  beta: 0.1
calibration:
  compliance: fit            # C from the crosshead's 0.634 mm (the modulus pins E_c)
  design: cheap              # X0 +- D: 9 state points on 8 packings (4 a test)
  verify_packings: 8         # the estimate on 8 packings of each test ...
  holdout: 8                 # ... and 8 fresh ones of each, never used above
  iterations: 1              # each failed one costs a resweep (about 5 minutes)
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
      # twice the library's 40: at beta 0.1 the first try lost 2 of 16 tests to inertia (the
      # demo at beta 1 loses 1 of 32 at 40, at half the wall: docs/measurements.md "Why some
      # of the demo's packings are not valid tests", 30 of 32 valid at 40, 32 of 32 at 80)
      transit_times: 80
      fast_factor: 1         # one speed, as its figures in the docs were measured (the two-speed
                             # default was measured on decks/c35: benchmarks/protocol.py)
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
      ensemble: 8                # its UCS scatters by about 18 % at beta 0.1
    loading:
      drop_fraction: 0.3
    target:
      peak_stress_MPa: 38.5
      youngs_modulus_GPa: 31.5
      poisson_ratio: 0.2
# Predictions: tests the calibration never fits, run at its estimate on their own packings
# (seeds 1001..), each against the mean EN 1992-1-1 relates to the splitting strength this
# study is fitted to (f_ct,sp = 2 F / (pi D t) = 3.47 MPa): docs/tutorial.md, docs/limits.md.
predict:
  direct_tension:
    scene: tension
    specimen:                  # the compression test's rectangle, its ends glued to grips
      width_mm: 50
      height_mm: 100
      thickness_mm: 50
      radius_min_mm: 1.0
      radius_max_mm: 2.0
      porosity: 0.16
      density_kg_m3: 2400
      seed: 1
      ensemble: 8
    loading:
      drop_fraction: 0.3
      fast_factor: 8           # two speeds (x8 to 0.7): at this estimate 8 packings peaked the
      slow_from: 0.7           # same as at one speed, +0.07 +- 0.2 %, in a fifth of the steps
    target:                    # (benchmarks/protocol.py --test direct_tension)
      tensile_strength_MPa: 3.12     # f_ctm = 0.9 f_ct,sp = 0.9 x 3.47
      source: "EN 1992-1-1 3.1.2(8): f_ctm = 0.9 f_ct,sp"
  flexure:
    scene: bending
    specimen:                  # an EN 12390-5 beam of depth 50 mm (200 x 50 mm, span 150)
      depth_mm: 50
      thickness_mm: 50
      radius_min_mm: 1.0
      radius_max_mm: 2.0
      porosity: 0.16
      density_kg_m3: 2400
      seed: 1
      ensemble: 4
    loading:
      drop_fraction: 0.3
    # a beam's peak is its first bond's break and scatters by 16-20 % a packing (docs/model.md
    # "The weakest link"): 4 beams gave a 95 % interval of +-21 %, too wide to judge a 21 % miss.
    # Its ensemble grows by 4 packings until the mean's 95 % half-width is within 10 %
    precision_percent: 10
    target:
      flexural_strength_MPa: 4.84    # max{(1.6 - h / 1000) f_ctm; f_ctm}, h = 50 mm
      source: "EN 1992-1-1 3.1.8 (3.23): (1.6 - 0.05) x 3.12"
  # Biaxial compression: the compression test's rectangle, its two sides held at a lateral
  # stress p while the platens close (scene: biaxial), against Kupfer, Hilsdorf and Ruesch's
  # envelope (1969; as fitted by Kupfer and Gerstle 1973: sigma_1 = f_c (1 + 3.65 a) / (1 + a)^2,
  # a = sigma_2 / sigma_1) at the lab's f_c = 38.5 MPa: docs/model.md "The biaxial scene".
  biaxial_p3.85:
    scene: biaxial
    specimen:                  # the compression test's rectangle and packings' rules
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
      lateral_stress_MPa: 3.85       # 0.1 f_c
    target:
      peak_stress_MPa: 43.03         # a = 0.089 on the envelope
      source: "Kupfer, Hilsdorf and Ruesch (1969), envelope of Kupfer and Gerstle (1973) at f_c 38.5 MPa"
  biaxial_p9.25:
    scene: biaxial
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
      lateral_stress_MPa: 9.25       # 0.24 f_c
    target:
      peak_stress_MPa: 46.25         # a = 0.2 on the envelope (1.20 f_c)
      source: "Kupfer, Hilsdorf and Ruesch (1969), envelope of Kupfer and Gerstle (1973) at f_c 38.5 MPa"
