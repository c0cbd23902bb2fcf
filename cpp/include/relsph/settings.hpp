#pragma once
/// Engine settings: nested structs that mirror the sections of the YAML configuration, with the
/// configuration's names (sph.h here is `sph.h` there). The table that maps every field to its
/// configuration key, unit and meaning is python/relsph/schema.py (docs/engine_api.md is
/// generated from it); tests/unit/test_schema.py checks that the two agree field for field and that
/// every default below equals the configuration's default. Units: fm, fm/c, GeV; slopes in
/// 1/GeV; h_eta dimensionless. Validated by the factory (src/factory.cpp).
#include <string>
#include <vector>

namespace relsph {

/// Artificial viscosity at shocks (docs/physics.md §5.9): a pair pressure
/// Pi_ab = (alpha_ab/2) v_sig |(u_a - u_b).e_ab| (w_a/sigma*_a^2 + w_b/sigma*_b^2)/2 between approaching
/// particles, with the kinetic energy it removes put into the pair's entropy (energy and momentum
/// stay exactly conserved). alpha_a = alpha D_a^2/(D_a^2 + (switch_threshold c_s/h)^2) with the compression
/// rate D_a = max(0, -div v): zero wherever the flow expands (Bjorken, Gubser). The optional
/// artificial conductivity diffuses e/sigma between the particles of a compressed pair.
struct ShockCapturingSettings {
  bool enabled = false;
  double alpha = 1.0;             ///< strength of the pair viscosity
  double beta = 2.0;              ///< v_sig = c_s,a + c_s,b + beta |(v_a - v_b).e_ab|
  double switch_threshold = 0.15;  ///< compression rate (in c_s/h) at which alpha_a = alpha/2; 0 = alpha wherever compressed
  double conductivity = 0.0;      ///< artificial conductivity kappa (times the switch alpha_a/alpha); 0 = off
};

/// Per-particle smoothing lengths (sph.adaptive_h): h_a = s_a h, h_eta,a = s_a h_eta, s_a = 1 at
/// tau0 and d s_a/dtau = -(s_a/D) (d sigma*_a/dtau)/sigma*_a (constant neighbour number), held in
/// [h_min, h_max]; a pair uses s_ab = (s_a + s_b)/2 (docs/physics.md §5.1).
struct AdaptiveHSettings {
  bool enabled = false;
  double h_min = 0.5;  ///< lower bound of s_a (a multiple of the initial h)
  double h_max = 4.0;  ///< upper bound of s_a
  /// volume factor (nu/sigma*)/(nu/sigma*)_0 beyond which h grows (1 = at once)
  double growth_start = 2.0;
};

struct SPHSettings {
  double h = 0.1;      ///< [fm]; Cartesian: every axis
  double h_eta = 0.1;  ///< Milne only
  double skin = 0.05;  ///< fraction of the support radius 2h (docs/performance.md)
  /// Viscous runs: velocity gradients exact for linear flow on any particle arrangement
  /// (G = A L^{-1}, src/simulation_impl.hpp density pass) in the relaxation equations of pi and
  /// Pi; the entropy production keeps the plain difference form, so energy conservation is
  /// unchanged (docs/validation.md).
  bool gradient_correction = false;
  bool gradient_deconvolution = false;  ///< one van Cittert step on G (with gradient_correction)
  /// Morton order of the engine's storage; inputs and outputs keep the user's order.
  bool sort_particles = false;
  ShockCapturingSettings shock_capturing;
  AdaptiveHSettings adaptive_h;
};

struct TimeSettings {
  double dt = 0.0;  ///< fixed step [fm/c]; 0 = adaptive
  double cfl = 0.25;
  double dt_max = 0.1;  ///< [fm/c]
  std::string integrator = "rk2";
  double relaxation_factor = 0.5;   ///< adaptive dt <= factor min(tau_pi, tau_Pi, tau_V)
  double deformation_factor = 0.2;  ///< adaptive viscous dt <= factor / max(|theta|, sqrt(sigma:sigma), sqrt(factor |du/dtau|/l)); 0 = off
};

/// The closed-form uncharged EoS (charged families are objects passed to make_simulation).
struct EoSSettings {
  std::string type = "conformal";  ///< conformal | constant_cs2
  double c = 4.6332309550;
  double cs2 = 1.0 / 3.0;  ///< constant_cs2 only
  double T_ref = 0.15;     ///< [GeV], constant_cs2 only
};

struct ShearCoefficientSettings {  ///< second-order coefficients, in units of tau_pi
  double delta_pipi = 4.0 / 3.0, tau_pipi = 10.0 / 7.0, lambda_piPi = 6.0 / 5.0;
  double phi6 = 0.0, phi7 = 9.0 / 70.0;
  bool vorticity = true;
};

struct ShearSettings {  ///< transport.hpp
  std::string model = "off";  ///< off | constant | piecewise
  double eta_over_s = 0.08, T_kink = 0.154, slope_low = 0.0, slope_high = 0.0;  ///< T [GeV], slopes [1/GeV]
  std::string eta_definition = "entropy";  ///< entropy: eta = (eta/s) s; enthalpy: eta = (eta/s) (e+P)/T
  double tau_pi_coefficient = 5.0;
  ShearCoefficientSettings coefficients;
  bool on() const { return model != "off"; }
};

struct BulkCoefficientSettings {  ///< second-order coefficients, in units of tau_Pi
  double delta_PiPi = 2.0 / 3.0, lambda_Pipi = 8.0 / 5.0, phi1 = 0.0, phi3 = 0.0;
};

struct BulkSettings {  ///< transport.hpp
  std::string model = "off";  ///< off | constant | cs2_dependent | peaked
  double zeta_over_s = 0.0, power = 2.0, T_peak = 0.165, width = 0.01, skew = 0.0;  ///< T_peak, width [GeV]
  double tau_Pi_coefficient = 1.0 / 15.0, tau_Pi_min = 0.0;  ///< tau_Pi_min [fm/c]
  BulkCoefficientSettings coefficients;
  bool on() const { return model != "off"; }
};

/// Charge diffusion (charged runs): V_X relaxes to kappa grad(mu/T) (transport.hpp).
struct DiffusionSettings {
  std::string model = "off";  ///< off | constant | kinetic
  std::vector<double> kappa_over_T2 = std::vector<double>(9, 0.0);  ///< 3 x 3, row-major, order B, S, Q (constant)
  double kinetic_coefficient = 0.4;                                 ///< C of the kinetic model (transport.hpp)
  double tau_coefficient = 1.0;                                     ///< tau_V = C_V / T
  bool on() const { return model != "off"; }
};

struct RegulatorSettings {  ///< 0 = off
  double max_inverse_reynolds = 0.0;       ///< bound on sqrt(pi:pi)/P
  double max_bulk_inverse_reynolds = 0.0;  ///< bound on |Pi|/P
};

struct HydroSettings {
  /// Conserved charges evolved, by name ("B", "S", "Q"; any subset). Empty: no charge work at
  /// all. Charges not listed are zero everywhere.
  std::vector<std::string> charges;
  DiffusionSettings diffusion;
  ShearSettings shear;
  BulkSettings bulk;
  RegulatorSettings regulator;
  /// Navier-Stokes start (hydro.initial navier_stokes): pi and Pi are scaled down together
  /// where (|Pi| + sqrt(2/3) sqrt(pi:pi))/P exceeds this bound, i.e. where a principal pressure
  /// would fall below (1 - bound) P; 0 = unbounded.
  double navier_stokes_bound = 0.5;
  /// Particles whose relaxation time exceeds this many deformation times (Knudsen number
  /// max(tau_pi, tau_Pi) x deformation rate) are evolved as ideal fluid, at their T^{tau mu},
  /// until it falls below half of it (features/knudsen_cut.hpp); 0 = off.
  double max_knudsen = 30.0;
};

struct FreezeoutSettings {
  std::string criterion = "off";  ///< off | temperature | energy_density
  double value = 0.0;             ///< [GeV] or [GeV/fm^3]; 0 when off
  /// Stop evolving particles that have frozen out and have no live particle within reach.
  bool skip_dead = false;
  /// End the run (advance() returns early) once every particle has frozen out.
  bool stop_when_frozen = false;
  /// A particle above the threshold freezes out "isolated" when the other particles in its kernel
  /// weigh less than itself: "live" counts the unfrozen ones only, "all" every one (frozen ones
  /// are still evolved as fluid unless dead).
  std::string isolation = "live";
};

struct Settings {
  int dimension = 2;
  std::string coordinates = "milne";
  int threads = 0;    ///< OpenMP threads; 0 = OpenMP default
  double tau0 = 1.0;  ///< initial time [fm/c] (initial_conditions.tau0)
  SPHSettings sph;
  TimeSettings time;
  EoSSettings eos;
  HydroSettings hydro;
  FreezeoutSettings freezeout;

  bool viscous() const { return hydro.shear.on() || hydro.bulk.on(); }
  bool charged() const { return !hydro.charges.empty(); }
};

}  // namespace relsph
