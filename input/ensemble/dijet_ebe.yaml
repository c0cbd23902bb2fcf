# The seed's event-by-event di-jet study (docs/ensembles.md): 0-5 % Pb+Pb at sqrt(s_NN) = 5.02 TeV
# from the built-in generator (relsph.ic.glauber, TRENTo model, sigma_NN = 7.0 fm^2), viscous
# (2+1)D hydro with eta/s = 0.2 and the lattice EoS, a di-jet formed at (0, 0) at tau0 = 0.6 fm/c
# along +-x (dE/dl|0 = 30 GeV/fm, s0 = 200 fm^-3, h_jet = 0.3 fm, Delta eta = 0.1).
# A template for `relsph ensemble`: initial_conditions.path / event are set per event.
#   relsph ensemble input/ensemble/dijet_ebe.yaml --events generate:300 --centrality 0-5 \
#     --generator grid_max=9 --out ebe_on
#   relsph ensemble input/ensemble/dijet_ebe.yaml --set 'sources=[]' --events ebe_on/initial_states.h5 \
#     --out ebe_off
#   relsph ensemble-average ebe_on --field temperature --tau 2.0 --out T_on.png
dimension: 2
coordinates: milne
initial_conditions:
  type: trento
  grid_spacing: 0.4      # fm (coarse: ~1500 particles per 0-5 % event; 0.2 for production)
  grid_max: 9.0          # fm
  # s(tau0) = normalisation * T_R [1/fm^3], calibrated (docs/initial_conditions.md, "Calibration")
  # on the 20 events of docs/gallery.md: at 135 the source-off runs gave dS/deta 13409 at tau0 and
  # +19.8 % by tau = 3 fm/c, i.e. dN_ch/deta = 16060/7.83 = 2051; 135 * 1943/2051 = 128 gives the
  # ALICE 0-5 % value 1943 (PRL 116 (2016) 222302), +-11 % from S/N_ch
  normalisation: 128.0
  interpretation: entropy_density
  tau0: 0.6              # fm/c
  energy_cutoff: 0.01    # 1/fm^3
sph:
  h: 0.8                 # fm: twice the grid step
time:
  tau_end: 3.0           # fm/c
eos:
  type: lattice
hydro:
  shear:
    model: constant
    eta_over_s: 0.2
  regulator:
    max_inverse_reynolds: 1.0   # sqrt(pi:pi) <= P at the edges and behind the jets
sources:
  - type: dijet
    x: 0.0
    y: 0.0
    phi: 0.0             # first jet along +x, second along -x
    energy: 100.0        # GeV per jet
    dEdl0: 30.0          # GeV/fm at s = s0
    s0: 200.0            # 1/fm^3
    h_jet: 0.3           # fm
    T_cut: 0.15          # GeV
    slab_width: 0.1      # Delta eta
freezeout:
  temperature: 0.15      # GeV
output:
  times: [1.0, 2.0, 3.0] # fm/c
