# A realistic Pb+Pb event: one 0-5 % event of the built-in TRENTo-model generator, free-streamed
# from tau = 0+ to 0.6 fm/c, viscous (eta/s = 0.2), lattice EoS, run until every particle has
# frozen out at T = 0.15 GeV. Make the event first (not in the repository; *.h5 is ignored):
#   relsph generate --events 1 --seed 7 --centrality 0-5 --calibration 60 --generator grid_step=0.3 --out input/trento_event.h5
# (event 24 of seed 7: b = 2.33 fm, npart = 385, mult = 160.1; 60 calibration events fix the 0-5 %
# cut; 300 select the same event) then: relsph run input/trento_event.yaml
# normalisation 24.36 GeV/fm^2 per unit of T_R makes the initial dS/deta = 11795 = 15215 / 1.29
# (docs/initial_conditions.md, "Calibration": dN_ch/deta = 1943 with S/N_ch = 7.83 and the 29 %
# viscous entropy production measured below; relsph.analysis.calibration.energy_normalisation).
# Measured at 24.36 (benchmarks/adaptive_h.py --realistic, one thread, 2026-12-24; docs/performance.md,
# "Adaptive smoothing lengths"): 2670 particles, status ok, every particle frozen out;
#   as below (the defaults for a state read from a file: sph.adaptive_h on, freezeout.isolation all): 616 steps to tau = 12.53 fm/c, CPU 30 s,
#   energy + longitudinal work +5.6e-4, entropy +29.6 %, surface 2109 elements, none isolated,
#   hottest 0.1500 GeV (with isolation live: 117 (5.5 %) isolated, hottest 0.1525 GeV);
#   with a fixed h (sph.adaptive_h.enabled false): 367 steps to 10.67 fm/c, CPU 15 s, +7.6e-5,
#   1273 (60 %) isolated, hottest 0.207 GeV (49 % of the elements > 3 % above the threshold).
# (The earlier normalisation 29.8, initial dS/deta 13790, gave dS/deta 17785 at the end, +29.0 %:
# dN_ch/deta ~ 17785 / 7.83 = 2271, hence the calibrated 24.36.)
dimension: 2
coordinates: milne
initial_conditions:
  type: trento
  path: trento_event.h5
  grid_spacing: 0.3              # fm (the generator's grid_step)
  normalisation: 24.36           # dE/deta d^2x at tau = 0+ = 24.36 * T_R  [GeV/fm^2]
  interpretation: energy_density
  energy_cutoff: 0.001           # GeV/fm^3, on the free-streamed energy density
  free_streaming: {tau_fs: 0.6}  # fm/c; the hydro starts from the Landau-matched e, u, pi, Pi
eos:
  type: lattice
hydro:
  shear:
    model: constant
    eta_over_s: 0.2
  initial: auto                  # = analytic: pi from free streaming (navier_stokes runs too)
freezeout:
  temperature: 0.15              # GeV
  stop_when_frozen: true
time:
  tau_end: 30.0                  # fm/c; the run ends earlier, once every particle froze out
output:
  times: [2.0, 5.0]
  file: trento_event_output.h5
