# Li Shouju, Wang Song, Wang Zhiyun (2018), "Microparameter estimation method of concrete
# micro-constitutive model based on Brazilian test", J. Shandong Univ. Sci. Technol. 37(4):49-57.
# Numbers printed in the source paper (its Tables 2-5 and eqs. 7-9). Units: E_c GPa, strengths MPa,
# loads kN, displacements mm.
specimen:
  diameter_mm: 100
  thickness_mm: 50
  particles: 1078          # not attainable with these radii (their area is 1.006 times the disc's)
  radius_mm: [1.0, 2.0]    # uniform distribution
initial:                   # Table 2
  E_c: 9.0
  kn_ks: 1.0
  mu: 1.0
  sigma_c: 200.0
  tau_c: 300.0
regression:                # Table 3 and eqs. 8-9
  F_max:
    coef: {E_c: -0.778, kn_ks: 0.0, mu: 6.276, sigma_c: 0.105, tau_c: 0.0164}
    intercept: 3.41
  d_max:
    coef: {E_c: -0.065, kn_ks: 0.08, mu: 0.0, sigma_c: 0.0016, tau_c: 0.0}
    intercept: 0.657
r2_threshold: 0.7
fixed:
  mu: 1.24                 # from direct shear tests (internal friction angle 51.2 deg)
constraints:
  - "tau_c - sigma_c >= 100"
estimate:                  # Table 4 (mu printed as 1.0; the text uses 1.24)
  E_c: 5.75
  kn_ks: 1.17
  mu: 1.24
  sigma_c: 160.74
  tau_c: 225.42
derived_targets:           # eqs. 8-9 evaluated at the estimate; the observed values are not printed
  F_max: 27.29
  d_max: 0.634
verification:
  curve_r2: {initial: 0.767, estimate: 0.978}
  relative_error_percent:  # Table 5
    displacement_mm: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    initial: [92.44, 110.08, 91.40, 67.02, 33.73, 12.36]
    estimate: [28.23, 34.87, 23.00, 12.57, 4.39, 1.14]
