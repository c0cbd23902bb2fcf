#pragma once
/// External sources of energy, momentum and charge: nabla_mu T^{mu nu} = J^nu,
/// nabla_mu N_X^mu = rho_X (docs/physics.md §2, §8; docs/sources.md).
///
/// WHAT A SOURCE IS. Every source is point-like: at time tau it sits at x_src(tau) and loses
/// energy, momentum and charge at a known rate. What it loses is deposited on the SPH particles
/// with a kernel of its own width h_src, renormalised on the discrete particle set:
///     w_a = W(x_a - x_src; h_src) V_a / sum_b W(x_b - x_src; h_src) V_b,    V_a = nu_a/sigma*_a,
/// so that sum_a w_a = 1 to round-off and particle a receives w_a times the source's rate: the
/// deposited totals equal what the source lost, whatever the particle distribution. W is the
/// isotropic cubic spline of kernel.hpp in D dimensions (distances in fm; in (3+1)D Milne the
/// eta separation is measured as the proper length tau * delta eta). If no particle lies inside
/// the support (2 h_src) the source deposits nothing AND loses nothing at that instant.
///
/// Two kinds, any number of each:
/// * JetSource (the di-jet model of docs/physics.md §8; a `type: dijet` config entry makes two back-to-back
///   ones). Formed at (x0, y0, eta0|z0) at tau_form, it moves at the speed of light in the
///   transverse plane, x_jet(tau) = x0 + n_hat (tau - tau_form), at fixed eta (z), so
///   dl/dtau = 1. It is ACTIVE while tau >= tau_form, its energy E > 0 and T(x_jet) > T_cut;
///   then dE/dtau = -dE/dl with
///       dE/dl = (s(x_jet)/s0) dE/dl|0,
///   s(x_jet) = sum_b V_b s_b W(x_jet - x_b; h) and T(x_jet) = sum_b V_b T_b W(x_jet - x_b; h)
///   SPH-interpolated with the FLUID's kernel (h, h_eta, the factorised form in (3+1)D Milne).
///   The jet energy E is a global of the state vector, integrated with the fluid. With a
///   freeze-out criterion the medium is the fluid that has not frozen out (SourceInput::frozen):
///   fluid outside the freeze-out surface, even if re-heated, neither slows the jet nor receives
///   its deposit, so deposition stops once the jet leaves the hydrodynamic medium (docs/physics.md §8.2).
/// * FileDeposit: an amount (dE, dp, dn_X) at a fixed point (tau_k, x, y, eta|z), released at
///   the constant rate (dE, dp, dn)/duration over the window [tau_k, tau_k + duration).
///
/// (2+1)D: the particles carry quantities per unit eta_s (Milne) or per unit length in z
/// (Cartesian), and a source is spread over a slab of width slab_width = Delta eta (Milne,
/// default 0.1) or Delta z [fm] (Cartesian, default 1 fm): the source loses dE/dl per unit time,
/// the fluid receives (dE/dl)/slab_width per unit eta (per fm). Both numbers are kept: the jet
/// energy global is what the jet has left (GeV in the interface), the deposited totals are what
/// the fluid received (in the fluid's own units, per unit eta in (2+1)D Milne). In (3+1)D the
/// slab width is 1 and the two coincide.
///
/// DEPOSITION DIRECTION (jets), chosen by name:
///   jet_velocity   (default, docs/physics.md §8.1 (b)): dP^0_a = w_a R, dP^i_a = w_a R n_hat^i. |J^i| = J^0: the
///                  fluid receives exactly the four-momentum the massless jet lost, so energy
///                  AND momentum are conserved (jet + fluid); Mach cone plus diffusion wake.
///   fluid_velocity (docs/physics.md §8.1 (a)): dP^0_a = w_a R, dP^i_a = w_a R u_hat^i_a/gamma_a, i.e. dP^mu_a
///                  parallel to the particle's u^mu: pure energy (R/gamma per unit time) in its
///                  rest frame, no momentum kick (thermalised; energy conserved, the jet's
///                  momentum is not given to the fluid).
/// with R the fluid's energy rate (dE/dl)/slab_width. The computational-frame energy rate is R
/// in both modes (the 1/gamma of docs/physics.md §8.1's J^nu = (dE/dl) (u^nu/u^tau) W/tau).
///
/// RATES, UNITS. rates() writes, per particle a and in internal units (units.hpp):
///   dP[0][a] = d(nu_a J T^{00}_a/sigma*_a)/dtau  from the sources   [1/fm^2 = (1/fm)/(fm/c)]
///   dP[1+k][a] = the same for the tetrad momentum component k of the particle axes (x, y and,
///                in (3+1)D, tau T^{0 eta} (Milne) or T^{0z}), i.e. nu_a J Jhat^k/sigma*_a
///   dN[X][a] = d(nu_a N_X,a)/dtau from the sources, X = B, S, Q            [1/fm]
/// dP[m][a] = nu_a J Jhat^m(x_a)/sigma*_a: the source density integrated over the particle's
/// coordinate volume, times J = sqrt(-g); Jhat = tetrad components of J^nu. rates() OVERWRITES
/// dP and dN (zeroes them first), so the caller needs no zeroed buffers.
///
/// HOW TO PLUG IT INTO THE EQUATIONS OF MOTION (Q^i = (w/sigma) u_hat^i in the ideal case, or
/// viscous::momentum(): Q^i = J T^{0 i-hat}/sigma*, the momentum per unit nu):
///   momentum:  dQ^i_a/dtau += dP[1+i][a]/nu_a          (every axis; in Milne eta this adds to
///              d(Q^eta)/dtau = -Q^eta/tau + ..., because d(tau Q^eta)/dtau gets tau J Jhat^eta/sigma*
///              and Q^eta's own equation divides by tau)
///   entropy:   dS_a/dtau  += (u_mu dP^mu_a - sum_X mu_X,a dN_X,a)/(nu_a T_a),
///              u_mu dP^mu_a = gamma_a dP[0][a] - sum_k u_hat^k_a dP[1+k][a]
///   charges:   dN_X,a/dtau += dN[X][a]/nu_a
///   totals:    E_fluid - E_fluid(tau0) [- longitudinal work] = deposited energy global (same for
///              momentum, charges), and jet energy + slab_width * deposited energy = const.
/// Derivation: u_nu nabla_mu T^{mu nu} = u_nu J^nu with T^{mu nu} ideal gives De + (e+P) theta
/// = u.J; with T Ds = De - sum mu_X Dn_X, Dn_X + n_X theta = rho_X and e + P = Ts + sum mu_X n_X:
///     T nabla_mu(s u^mu) = u_nu J^nu - sum_X mu_X rho_X    (viscous terms unchanged).
/// By docs/physics.md §5.4, dS/dtau = nabla(s u)/(gamma sigma), and sigma* = J gamma sigma gives
/// dS/dtau = J (u.J - mu.rho)/(T sigma*) = (u.dP - mu.dN)/(nu T) with the rates above
/// (dP = nu J Jhat/sigma*, dN = nu J rho/sigma*). Likewise dN_X/dtau = rho_X/(gamma sigma)
/// = dN_X/nu. CAUTION: the ideal velocity system of eom.hpp expands d(w/sigma) assuming
/// dS/dtau = 0 (at mu = 0: d(w/sigma) = (w/sigma)[(1 + c_s^2) dS/S + c_s^2 dsigma/sigma]); with a
/// source the term -(1 + c_s^2) u_hat_i (dS/dtau)_src/S must be added to r_i (it does not depend
/// on du, so M is unchanged); the viscous solve takes the source in its acceleration-free part
/// of dS/dtau in the same way. With charges, d(w/sigma) also picks up the dN_X/dtau sources.
///
/// TIME DISCONTINUITIES. tau_form and the file windows switch rates on/off in time. The time
/// loop should end steps exactly on next_event_time(tau) (set tau to the returned value, not
/// tau + dt). rates() takes step_start, the time at which the current step began (the same for
/// all stages of one step): the time switches are evaluated at (step_start + tau)/2 for
/// tau > step_start and at tau otherwise, i.e. inside the step, so that an RK stage evaluated
/// at the end of a step that lands on tau_form does not see the jet yet. Then the time switches
/// are constant over every step and file deposits integrate exactly (their total rate does not
/// depend on the state). The temperature switch T > T_cut is evaluated on the stage state.
///
/// JET EXHAUSTION. Inside a step (begin_step .. end_step) a jet is active iff its energy E0 at
/// the step's start is > 0, and every stage's loss is capped at E0/dt, dt the step's length
/// (the first stage, evaluated before dt is chosen, assumes the length begin_step was given,
/// the previous step's; jet_step_limit() then bounds the step so that the first stage's loss
/// times dt does not exceed E0). The methods' weights b_i are >= 0 and sum to 1, so the jet ends
/// the step with E0 - dt sum b_i loss_i >= 0, and at exactly 0 (to round-off) once every stage
/// is capped: a jet is spent within one step and never ends below zero. The fluid receives the
/// capped rate, so jet + fluid stays exact. Outside a step (snapshot refreshes) the stage energy
/// E > 0 decides, uncapped.
///
/// MEDIUM ENTROPY (JetSource::medium). local (the seed's model, docs/physics.md §8.2): s and T are
/// interpolated at x_jet, which includes what the jet itself has deposited there; a jet heating
/// its own path raises its own loss. undisturbed: s and T are interpolated at the point
/// x_jet + d n_hat ahead of the jet, d = 2 (h_jet + h): the interpolation kernel there (support
/// 2h) does not overlap the deposition kernel (support 2 h_jet), and no deposit can be ahead of a
/// jet moving at the speed of light, so this is the medium the jet has not yet touched (in a
/// uniform medium exactly the unperturbed one; with gradients it is the medium d ahead). The
/// deposition weights stay those at x_jet.
///
/// Cost: per active source and evaluation, two plain O(N) passes (fused distance/kernel/
/// interpolation pass, then the deposit), OpenMP-parallel above kParallelMin particles; sums by
/// fixed blocks, so results do not depend on the thread count. No allocation after the first
/// call with a given n (record() appends to the history).
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "relsph/error.hpp"
#include "relsph/particles.hpp"

namespace relsph {

enum class Deposition { JetVelocity, FluidVelocity };
/// The entropy density (and temperature) a jet's loss reads: see MEDIUM ENTROPY.
enum class MediumEntropy { Local, Undisturbed };

/// "jet_velocity" | "fluid_velocity"; key names the config key in the error.
Deposition parse_deposition(const std::string& name, const std::string& key);
const char* deposition_name(Deposition d);
/// "local" | "undisturbed"; key names the config key in the error.
MediumEntropy parse_medium_entropy(const std::string& name, const std::string& key);
const char* medium_entropy_name(MediumEntropy m);

/// One jet, in config units (GeV, GeV/fm, fm, fm^-3). key: the config entry, e.g. "sources[1]".
struct JetSource {
  std::string key = "sources[0]";
  double tau_form = 0.6;                  ///< formation time [fm/c]
  double origin[3] = {0.0, 0.0, 0.0};     ///< x, y [fm], eta (Milne) or z [fm]; [2] unused in (2+1)D
  double direction[2] = {1.0, 0.0};       ///< unit vector in the transverse plane
  double energy = 100.0;                  ///< initial energy [GeV]
  double dEdl0 = 30.0;                    ///< dE/dl|0 [GeV/fm]
  double s0 = 200.0;                      ///< reference entropy density [1/fm^3]
  double h_jet = 0.3;                     ///< deposition kernel width [fm]
  double T_cut = 0.15;                    ///< deposition stops below this temperature [GeV]
  double slab_width = 0.1;                ///< (2+1)D only: Delta eta (Milne) or Delta z [fm]
  Deposition deposition = Deposition::JetVelocity;
  /// Multiply dE/dl by u_mu n^mu = gamma (1 - v.n_hat) of the fluid at the jet (kernel-weighted
  /// over the deposition kernel): the loss of a jet crossing a moving medium, 1 at rest; a fluid
  /// swept along with the jet at v -> 1 then stops absorbing. Off by default (docs/physics.md §8.2).
  bool flow_factor = false;
  MediumEntropy medium = MediumEntropy::Local;  ///< medium_entropy: local | undisturbed
};

/// One file deposit, in config units. dp: tetrad components along (x, y, eta|z), the eta one
/// being tau p^eta (GeV); dn: (B, S, Q), dimensionless numbers. Applied over [tau, tau + duration).
struct FileDeposit {
  std::string key = "sources[0]";         ///< e.g. "sources[2] (deposits.txt line 5)"
  double tau = 0.6;                       ///< start of the window [fm/c]
  double position[3] = {0.0, 0.0, 0.0};   ///< x, y [fm], eta or z [fm]; [2] unused in (2+1)D
  double dE = 0.0;                        ///< [GeV]
  double dp[3] = {0.0, 0.0, 0.0};         ///< [GeV]
  double dn[3] = {0.0, 0.0, 0.0};         ///< B, S, Q
  double duration = 0.1;                  ///< [fm/c]
  double h = 0.3;                         ///< deposition kernel width [fm]
  double slab_width = 0.1;                ///< (2+1)D only, as for jets
};

/// The run's geometry. charge_evolved[X]: whether charge X (B, S, Q) is evolved; a deposit of a
/// charge that is not evolved is a configuration error.
struct SourceGeometry {
  int dimension = 3;
  bool milne = true;
  bool charge_evolved[3] = {false, false, false};
};

/// The particle data rates() and record() read, internal units, D arrays along the particle
/// axes ((x, y) or (x, y, eta|z)). All pointers must be valid for n values.
struct SourceInput {
  Index n = 0;
  const double* position[3] = {nullptr, nullptr, nullptr};
  const double* u_hat[3] = {nullptr, nullptr, nullptr};  ///< (u^x, u^y, tau u^eta)
  const double* gamma = nullptr;       ///< u^tau
  const double* weight = nullptr;      ///< nu
  const double* sigma_star = nullptr;  ///< sigma* (J gamma sigma)
  const double* entropy_density = nullptr;  ///< rest frame s [1/fm^3]
  const double* temperature = nullptr;      ///< T [1/fm]
  /// Jets only: particles that have frozen out (1) are no longer part of the medium a jet
  /// couples to: they enter neither s(x_jet), T(x_jet) nor the deposition weights. Null: all
  /// particles are medium (no freeze-out criterion). File deposits ignore it.
  const std::uint8_t* frozen = nullptr;
  double h = 0.1;       ///< fluid smoothing length [fm]
  double h_eta = 0.1;   ///< fluid longitudinal smoothing length (Milne (3+1)D) [1]
  /// sph.adaptive_h: particle a's smoothing lengths are smoothing[a] (h, h_eta); null: fixed.
  const double* smoothing = nullptr;
};

/// One line of a jet's history, internal units.
struct JetRecord {
  int jet = 0;
  double tau = 0.0;
  double position[3] = {0.0, 0.0, 0.0};  ///< x_jet, y_jet, eta|z
  double energy = 0.0;                   ///< [1/fm] (GeV / hbarc)
  double entropy_density = 0.0;          ///< s(x_jet) [1/fm^3]
  double temperature = 0.0;              ///< T(x_jet) [1/fm]
  double rate = 0.0;                     ///< dE/dl lost by the jet [1/fm^2]; 0 when inactive
  bool active = false;
  /// The whole set's cumulative deposited energy [1/fm] and momentum (tetrad) at tau, in the
  /// fluid's normalisation (per unit eta in (2+1)D Milne): the per-step totals.
  double deposited_energy = 0.0;
  double deposited_momentum[3] = {0.0, 0.0, 0.0};
};

/// Uniform transverse angle in [0, 2 pi) from a seed: std::mt19937_64 (standardised), its first
/// output's top 53 bits; identical on every platform.
double sample_transverse_angle(std::uint64_t seed);
/// count angles from one generator seeded with seed (the first equals sample_transverse_angle).
std::vector<double> sample_transverse_angles(std::uint64_t seed, int count);
/// (phi, phi + pi), both wrapped to [0, 2 pi).
std::array<double, 2> back_to_back(double phi);
/// Two jets from one prototype: directions (cos phi, sin phi) and the opposite one.
std::array<JetSource, 2> make_dijet(const JetSource& prototype, double phi);

/// Reads a deposit file (docs/sources.md): '#' comments and blank lines skipped; the first
/// other line is the header "tau x y eta dE dpx dpy dpeta dnB dnS dnQ" (Cartesian: "t" or
/// "tau", "z", "dpz"); then one deposit per line, 11 numbers separated by blanks and/or commas.
/// duration, h, slab_width are the entry's; key (e.g. "sources[2]") prefixes every error.
std::vector<FileDeposit> read_deposit_file(const std::string& path, const SourceGeometry& geometry,
                                           double duration, double h, double slab_width,
                                           const std::string& key);

class SourceSet {
 public:
  SourceSet() = default;
  /// Validates everything (relsph::Error naming the key) and converts to internal units.
  SourceSet(const SourceGeometry& geometry, std::vector<JetSource> jets, std::vector<FileDeposit> deposits);

  /// Throws relsph::Error on the first invalid setting (called by the constructor).
  void validate() const;

  bool empty() const { return jets_.empty() && deposits_.empty(); }
  int jet_count() const { return static_cast<int>(jets_.size()); }
  const std::vector<JetSource>& jets() const { return jets_; }
  const std::vector<FileDeposit>& deposits() const { return deposits_; }
  const SourceGeometry& geometry() const { return geometry_; }

  /// Global slots: [E_jet_0 .. E_jet_{J-1}, deposited energy, deposited momentum (3, tetrad,
  /// particle-axis order, zero-padded in (2+1)D), deposited charge (B, S, Q)], internal units
  /// (1/fm; charges dimensionless); deposited totals in the fluid's units (per unit eta in
  /// (2+1)D Milne, per fm of z in (2+1)D Cartesian).
  int global_count() const { return empty() ? 0 : jet_count() + 7; }
  int jet_energy_slot(int j) const { return j; }
  int deposited_energy_slot() const { return jet_count(); }
  int deposited_momentum_slot(int k) const { return jet_count() + 1 + k; }
  int deposited_charge_slot(int X) const { return jet_count() + 4 + X; }
  /// Jet energies E_j(tau0) = energy/hbarc, deposited totals 0.
  void initial_globals(double* globals) const;

  /// Source rates at (tau, state). globals: this set's global_count() slots of the stage state
  /// (jet energies read from it); dglobals: their rates (overwritten): -dE/dl per active jet,
  /// 0 otherwise; the deposited-total rates. dP: 1 + D arrays (energy, then the D tetrad momentum
  /// components), dN: 3 arrays (B, S, Q), each of in.n values, OVERWRITTEN (see the file
  /// comment for the meaning and units); dN[X] may be null for a charge that is not evolved.
  /// step_start: the time at which the current step began (see TIME DISCONTINUITIES).
  /// Not thread-safe (keeps scratch); deterministic.
  void rates(double tau, double step_start, const SourceInput& in, const double* globals, double* dglobals,
             double* const* dP, double* const* dN);

  /// The step bookkeeping of JET EXHAUSTION: begin_step with the source globals at the step's
  /// start and the length its first stage assumes (<= 0: none, uncapped); set_step_length once
  /// the step's dt is known; end_step after it. jet_step_limit(): after the first stage, the
  /// longest dt for which no active jet's first-stage loss exceeds its energy (+inf if none).
  void begin_step(const double* globals, double first_stage_length);
  void set_step_length(double dt) { step_length_ = dt; }
  void end_step() { in_step_ = false; }
  double jet_step_limit() const;

  /// The smallest tau_form, window start or window end strictly after tau; +inf if none.
  double next_event_time(double tau) const;

  /// Appends one JetRecord per jet for the state (tau, in, globals) (time switches at tau).
  void record(double tau, const SourceInput& in, const double* globals);
  const std::vector<JetRecord>& history() const { return history_; }
  /// What changes during a run (the records; the jet energies are state globals), for
  /// checkpoints (state_archive.hpp): the sources themselves come from the configuration.
  template <class Archive>
  void serialize_history(Archive& a) {
    a.io(history_);
  }
  void clear_history() { history_.clear(); }

  /// Jet position at tau (internal: fm; eta unchanged).
  void jet_position(int j, double tau, double* x) const;

  /// Deposition weights w_a of a source of width h_src at x_src (tau for the Milne eta
  /// distance), written into w (n values); returns sum_b W V_b before normalisation (0: none
  /// in the support, then w = 0). Exposed for tests and diagnostics.
  double deposition_weights(double tau, const double* x_src, double h_src, const SourceInput& in, double* w);

  /// SPH interpolation of s and T at x (the fluid's kernel): {s, T}.
  std::array<double, 2> interpolate(const double* x, const SourceInput& in);

  /// Jet j's state: active?, s, T, dE/dl (internal units) for time-switch time tau_switch.
  JetRecord evaluate_jet(int j, double tau, double tau_switch, const SourceInput& in, const double* globals);

 private:
  struct Internal {   // one source, internal units
    double x0[3];
    double n[3];      // deposition direction (jets); zero for deposits
    double t_on, t_off;  // jet: tau_form, +inf; deposit: window
    double h;
    double slab;      // divisor for the fluid side (1 in (3+1)D)
    // jets
    double E0 = 0.0, dEdl0 = 0.0, inv_s0 = 0.0, T_cut = 0.0;
    Deposition mode = Deposition::JetVelocity;
    MediumEntropy medium = MediumEntropy::Local;
    bool flow_factor = false;
    // deposits: rates lost by the source (per unit time)
    double rE = 0.0, rp[3] = {0, 0, 0}, rn[3] = {0, 0, 0};
  };

  // Fused pass: kernel weights kb_b = V_b W_src(x_b - x_src) into kernel_ (n), and optionally the
  // fluid-kernel interpolation of s and T at x_src. Returns {Z, s, T}.
  std::array<double, 3> probe(double tau, const double* x_src, double h_src, const SourceInput& in, bool interp);
  template <int D, class Coords>
  std::array<double, 3> probe_impl(double tau, const double* x_src, double h_src, const SourceInput& in,
                                   bool interp);
  // Adds the deposit of the weights kernel_/Z: energy rate R, momentum either rate_p (a vector) or
  // (fluid) R u/gamma, charges rate_n; returns the deposited momentum total (fluid mode reduction).
  std::array<double, 3> deposit(const SourceInput& in, double Z, double R, const double* rate_p, bool fluid,
                                const double* rate_n, double* const* dP, double* const* dN);
  void ensure_scratch(Index n);
  // The medium's {s, T} for jet j at x_jet (MEDIUM ENTROPY); leaves kernel_ holding the
  // deposition weights at x_jet; returns {Z, s, T}.
  std::array<double, 3> jet_medium(int j, double tau, const double* x_jet, const SourceInput& in);
  // Whether jet j with stage energy E is active by energy, and its loss capped (JET EXHAUSTION).
  bool has_energy(int j, double E) const;
  double capped_loss(int j, double loss) const;
  double flow_factor(const Internal& s, double Z, const SourceInput& in) const;

  SourceGeometry geometry_;
  std::vector<JetSource> jets_;
  std::vector<FileDeposit> deposits_;
  std::vector<Internal> jet_int_, dep_int_;
  std::vector<JetRecord> history_;
  std::vector<double> kernel_;    // n
  std::vector<double> partial_;   // per-block partial sums
  bool in_step_ = false;
  double step_length_ = 0.0;              // the cap's dt (<= 0: no cap)
  std::vector<double> step_energy_;       // E0 of each jet at the step's start
  std::vector<double> first_stage_loss_;  // the first stage's (capped) loss of each jet, 0 if inactive
};

}  // namespace relsph
