# The quick study: the small disc (about 140 discs) between flat platens with packing strips,
# with steps and a target, so that every command (run, sweep, fit, optimize, calibrate, bench
# --quick) runs on it in seconds to a minute. The target is a twin of its own: the small disc's
# packings 9-12 (after the calibration's 1-4 and the held-out 5-8) at a known truth, E_c 8 GPa
# and sigma_c 27 MPa (kn_ks 1, mu 1, tau_c 45), measured with
#   pycal run decks/quick --set specimen.seed=9 --set E_c=8 --set sigma_c=27 --json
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
  ensemble: 4                # packings 1-4 at every state point; 5-8 held out. With 2, Student's
                             # t at 1 degree of freedom (12.7) let no interval stay positive
loading:
  # flat platens through the C35 disc's strip scaled to 30 mm (1 x 7.5 mm, plywood): at the
  # truth 14 of 16 packings split validly (seeds 1-14), where bare jaws split 7 of 16 and jaws
  # with this strip 10 of 16 (docs/measurements.md, "A first calibration that succeeds")
  platens: flat
  strip: {thickness_mm: 1.0, width_mm: 7.5, modulus_GPa: 0.27}
  transit_times: 160         # the coarse small disc needs a slower rate than C35
  fast_factor: 4             # as decks/small: at 8, 2 of 16 packings were not quasi-static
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
  E_c: 2.5                   # X0 - 2 dX = 4: the optimize round X0 reaches the target (at 2.0 it could not)
  sigma_c: 5.0
target:
  peak_load_kN: [8.694, 6.815, 5.764, 7.265]            # packings 9-12 at the truth
  peak_displacement_mm: [0.3229, 0.1612, 0.1367, 0.1659]
calibration:
  design: cheap              # X0 and +- one step: 5 state points, not 9
  iterations: 2
