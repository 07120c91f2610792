# decks/c35-joint with the weakest link: every bond's strengths scatter (initial.strength_scatter,
# 1 / m of a Weibull law of median 1, free), so the splitting test, the compression test and the
# predictions see a material whose bonds are not all alike (docs/model.md "The weakest link").
# The rest is c35-joint's: its tests, targets, fixed beta 0.1 and predictions (read that deck's
# header for the strips, the compliance and the codes' values). A deck of its own, so that
# c35-joint stays the material without scatter to compare with.
#
# The map at c35-joint's estimate (benchmarks/scatter_map.py, 16 packings): at m 4 direct tension
# over splitting strength is 0.92 (none: 1.17) and UCS over splitting 11.3 (none: 9.5), where
# EN 1992-1-1 has 0.9 and concrete 10-12; so the scatter starts at 0.25, a step 0.08 either way.
#
name: c35-weakest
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
  strength_scatter: 0.25     # m 4
steps:                       # large enough to stand 2 se clear of the packings' noise (with
  E_c: 3.0                   # steps of 0.25 and 25, the first try, neither Poisson's ratio nor
  kn_ks: 0.5                 # the UCS showed kn_ks or tau_c at |t| >= 2 on 4 packings)
  sigma_c: 0.6
  tau_c: 40.0
  strength_scatter: 0.08
fixed:
  mu: 1.24
  beta: 0.1
calibration:
  compliance: fit            # C from the crosshead's 0.634 mm (the modulus pins E_c)
  design: cheap              # X0 +- D: 11 state points on 12 packings (4 and 8 a test)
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
      ensemble: 16             # 16, not c35-joint's 8: at this point only 3 of 8 of these
    loading:                   # rectangles broke within the grips' middle half (a valid test)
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
      ensemble: 4              # about 27 s a run: 9 state points x 4 packings
    loading:
      drop_fraction: 0.3
    target:
      flexural_strength_MPa: 4.84    # max{(1.6 - h / 1000) f_ctm; f_ctm}, h = 50 mm
      source: "EN 1992-1-1 3.1.8 (3.23): (1.6 - 0.05) x 3.12"
