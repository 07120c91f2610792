# The best compromise of one parameter set for three tests of one C35 (docs/limits.md "One set
# for splitting, compression and direct tension"): decks/c35-joint's splitting and compression
# tests, and the direct tension test it predicts 26 % too strong, fitted together, with the
# moment factor beta free. Not a calibration to use: it measures whether any set of this
# model's microparameters matches all three tests at once, and how close the nearest one comes.
#
# X0 is c35-joint's estimate before the gauge rule (its verified fit on two tests then; the rule
# moved it to E_c 40.41, kn_ks 2.125, sigma_c 8.122); the steps are c35-joint's, beta's
# 0.04 (0.06-0.14, within the range docs/model.md's map measured), and the misfit is the relative
# one over all six target quantities.
name: c35-compromise
numerics:
  timestep_factor: 0.6
initial:
  E_c: 39.2
  kn_ks: 1.744
  mu: 1.24
  sigma_c: 7.545
  tau_c: 56.7
  beta: 0.1
steps:
  E_c: 3.0
  kn_ks: 0.5
  sigma_c: 0.6
  tau_c: 40.0
  beta: 0.04
fixed:
  mu: 1.24
calibration:
  compliance: fit
  design: cheap              # X0 +- D: 11 state points
  verify_packings: 8
  holdout: 8
  iterations: 1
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
  tension:                       # EN 1992-1-1 3.1.2(8): f_ctm = 0.9 f_ct,sp = 0.9 x 3.47
    scene: tension
    specimen:                    # the compression test's rectangle, its ends glued to grips
      width_mm: 50
      height_mm: 100
      thickness_mm: 50
      radius_min_mm: 1.0
      radius_max_mm: 2.0
      porosity: 0.16
      density_kg_m3: 2400
      seed: 1
      ensemble: 4                # its strength scatters by about 6 %
    loading:
      drop_fraction: 0.3
    target:
      tensile_strength_MPa: 3.12
