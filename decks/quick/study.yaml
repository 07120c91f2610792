# The quick study: the small disc (about 140 discs, rigid ISRM jaws) with steps and a target, so
# that every command (run, sweep, fit, optimize, calibrate, bench --quick) runs on it in seconds
# to a minute. The target is a twin of its own: the small disc's packings 11 and 12 at a known
# truth, E_c 8 GPa and sigma_c 27 MPa (kn_ks 1, mu 1, tau_c 45), measured with
#   pycal run decks/small/study.yaml --set specimen.seed=11 --set specimen.ensemble=2 \
#     --set E_c=8 --set sigma_c=27 --json
# so a calibration should find E_c and sigma_c near 8 and 27. A list of specimens' values makes
# the target their mean, with sd / sqrt(n) as its uncertainty.
name: quick
specimen:
  diameter_mm: 30
  thickness_mm: 15
  radius_min_mm: 0.75
  radius_max_mm: 1.5
  porosity: 0.16
  density_kg_m3: 2400
  seed: 1
  ensemble: 2                # packings 1-2 at every state point; 3-4 held out
loading:
  platens: jaws
  transit_times: 160         # the coarse small disc needs a slower rate than C35
  fast_factor: 1             # one speed: the README's tour is measured so (at x4, as decks/small,
                             # the sweep round X0 could not reach the twin's target by optimize)
  drop_fraction: 0.3
numerics:
  timestep_factor: 0.5
initial:
  E_c: 9.0
  kn_ks: 1.0
  mu: 1.0
  sigma_c: 30.0
  tau_c: 45.0
steps:
  E_c: 2.0
  sigma_c: 5.0
target:
  peak_load_kN: [5.412, 3.754]            # packings 11 and 12 at the truth
  peak_displacement_mm: [0.1483, 0.1236]
calibration:
  iterations: 2
