#pragma once
/// Structure-of-arrays particle storage.
///
/// Primary fields (advanced by the integrator) live in one flat state vector, field after
/// field, each field one contiguous array of n values (a D-vector field is D such arrays):
///     [ position (D n) | u_hat (D n) | specific_entropy (n) | [specific charges (3 n)]
///       | [bulk (n) | shear (5 n)] | [smoothing factor (n)] | globals ]
/// so that the integrator sees a single vector and NumPy can view any field without a copy.
/// Constant fields (the SPH weight nu) and derived fields (recomputed from the state by every
/// evaluation of the equations of motion) are separate arrays of n values.
#include <cstdint>
#include <vector>

namespace relsph {

using Index = std::int64_t;

/// Loops over fewer particles than this run on one thread: below it, starting a parallel
/// region costs more than the loop (a (1+1)D run has a few hundred particles).
inline constexpr Index kParallelMin = 2048;

/// Global (not per-particle) primary quantities integrated with the particles.
enum GlobalSlot : int {
  kLongitudinalWork = 0,  ///< integral of the Milne pdV work, so energy + work is conserved
  kNumGlobals = 1
};

/// Offsets of the primary fields inside a state vector. Charged runs add the specific charges
/// N_X = n_X/sigma (X = B, S, Q; dimensionless per unit weight); viscous runs the bulk pressure
/// Pi and the five evolved shear components (tetrad pi^{11}, pi^{12}, pi^{13}, pi^{22},
/// pi^{23}, see viscous.hpp), all in internal units (1/fm^4).
struct StateLayout {
  int D = 0;
  Index n = 0;
  bool viscous = false;
  bool charged = false;
  int source_globals = 0;  ///< global slots of the source terms (sources.hpp), after kNumGlobals
  bool diffusion = false;  ///< charged runs: the diffusion currents V_X (D tetrad components each)
  bool adaptive_h = false;  ///< sph.adaptive_h: the smoothing-length factor s_a = h_a/h (n), last field
  static constexpr int kShearComponents = 5;
  static constexpr int kCharges = 3;

  /// Specific charges and (diffusion) the currents: [N_B, N_S, N_Q, V_B^1..D, V_S^1..D, V_Q^1..D]
  int charge_fields() const { return charged ? kCharges * (diffusion ? 1 + D : 1) : 0; }
  int fields() const { return 2 * D + 1 + charge_fields() + (viscous ? 1 + kShearComponents : 0) + (adaptive_h ? 1 : 0); }
  std::size_t size() const { return static_cast<std::size_t>(fields() * n + kNumGlobals + source_globals); }
  double* position(double* y, int k) const { return y + k * n; }
  const double* position(const double* y, int k) const { return y + k * n; }
  double* u(double* y, int k) const { return y + (D + k) * n; }
  const double* u(const double* y, int k) const { return y + (D + k) * n; }
  double* specific_entropy(double* y) const { return y + 2 * D * n; }
  const double* specific_entropy(const double* y) const { return y + 2 * D * n; }
  double* specific_charge(double* y, int X) const { return y + (2 * D + 1 + X) * n; }
  const double* specific_charge(const double* y, int X) const { return y + (2 * D + 1 + X) * n; }
  /// Diffusion current V_X, tetrad spatial component k (particle axis order) [1/fm^3].
  double* diffusion_current(double* y, int X, int k) const { return y + (2 * D + 1 + kCharges + X * D + k) * n; }
  const double* diffusion_current(const double* y, int X, int k) const {
    return y + (2 * D + 1 + kCharges + X * D + k) * n;
  }
  double* bulk(double* y) const { return y + (2 * D + 1 + charge_fields()) * n; }
  const double* bulk(const double* y) const { return y + (2 * D + 1 + charge_fields()) * n; }
  double* shear(double* y, int q) const { return y + (2 * D + 2 + charge_fields() + q) * n; }
  const double* shear(const double* y, int q) const { return y + (2 * D + 2 + charge_fields() + q) * n; }
  /// sph.adaptive_h: s_a = h_a/h, after every other per-particle field.
  double* smoothing(double* y) const { return y + (fields() - 1) * n; }
  const double* smoothing(const double* y) const { return y + (fields() - 1) * n; }
  double* globals(double* y) const { return y + fields() * n; }
  const double* globals(const double* y) const { return y + fields() * n; }
};

/// Everything the engine knows about the particles. One instance per simulation: the
/// engine's state is here and in the simulation's clock, nowhere else.
struct ParticleSet {
  StateLayout layout;
  std::vector<double> state;  ///< primary fields, see StateLayout

  std::vector<double> weight;  ///< nu_a: constant SPH weight (reference quantity per particle)

  // Derived, in internal units (units.hpp); valid for the state last evaluated.
  std::vector<double> sigma_star;        ///< sigma*_a = sum_b nu_b W_ab, computational frame
  std::vector<double> dsigma_star;       ///< d sigma*_a / d tau from the same sum
  std::vector<double> gamma;             ///< u^tau
  std::vector<double> energy_density;    ///< e (rest frame)
  std::vector<double> pressure;          ///< P
  std::vector<double> entropy_density;   ///< s (rest frame)
  std::vector<double> temperature;       ///< T
  std::vector<double> sound_speed_squared;
  // Ideal runs only (viscous runs use momentum_flux and the full state instead).
  std::vector<double> enthalpy_per_sigma;  ///< (e + P)/sigma = T S at mu = 0
  std::vector<double> pressure_over_sigma_star2;  ///< P / sigma*^2 (pair-symmetric gradient)

  // Derived, runs with charges or a charged EoS family only (3 n: [X n + a], order B, S, Q).
  std::vector<double> chemical_potential;  ///< mu_X [1/fm]; also the warm start of the inversion
  std::vector<double> charge_density;      ///< n_X (rest frame) [1/fm^3]
  std::vector<double> pressure_derivative_e;  ///< (dP/de) at fixed n (n values)
  std::vector<double> pressure_derivative_n;  ///< (dP/dn_X) at fixed e [1/fm] (3 n)
  std::vector<std::uint8_t> eos_rung;         ///< ladder rung per particle (0 = main EoS)
  std::vector<std::uint8_t> eos_status;       ///< InversionStatus of the last evaluation
  // Derived, runs with charge diffusion only.
  std::vector<double> alpha_gradient;   ///< 3 D n: grad_hat_k (mu_X/T), [(X D + k) n + a] [1/fm]
  std::vector<double> relative_current;  ///< 3 D n: W_X^k/sigma*^2, W = V - V^0 u/gamma, [(X D + k) n + a]
  std::vector<double> current_divergence;  ///< 3 n: (div V_X)_a / sigma*_a, pair sums [1/fm^4 per weight]
  std::vector<double> diffusion_rate;   ///< 3 n: dN_X/dtau from diffusion [1/fm]

  // Derived, viscous runs only.
  std::vector<double> velocity_gradient;  ///< D*D n: grad_hat_j v^i, v = u_hat/gamma (difference form), [(i D + j) n + a]
  std::vector<double> momentum_flux;      ///< D*D n: Sigma^{ji}/sigma*^2, [(j D + i) n + a]
  std::vector<double> gradient_correction;  ///< D*D n: L^i_j = sum_b nu_b (x_b - x_a)^i grad_j W_ab
  std::vector<double> tau_pi, tau_Pi;     ///< relaxation times [fm]
  std::vector<double> expansion_rate;     ///< theta [1/fm]
  std::vector<double> shear_rate_squared; ///< sigma^{ab} sigma_{ab} [1/fm^2]
  std::vector<double> acceleration;       ///< D n: du_hat/dtau of the last evaluation

  /// The whole set, for checkpoints (state_archive.hpp).
  template <class Archive>
  void serialize(Archive& a) {
    a.io(layout);
    a.io(state);
    a.io(weight);
    a.io(sigma_star);
    a.io(dsigma_star);
    a.io(gamma);
    a.io(energy_density);
    a.io(pressure);
    a.io(entropy_density);
    a.io(temperature);
    a.io(sound_speed_squared);
    a.io(enthalpy_per_sigma);
    a.io(pressure_over_sigma_star2);
    a.io(chemical_potential);
    a.io(charge_density);
    a.io(pressure_derivative_e);
    a.io(pressure_derivative_n);
    a.io(eos_rung);
    a.io(eos_status);
    a.io(alpha_gradient);
    a.io(relative_current);
    a.io(current_divergence);
    a.io(diffusion_rate);
    a.io(velocity_gradient);
    a.io(momentum_flux);
    a.io(gradient_correction);
    a.io(tau_pi);
    a.io(tau_Pi);
    a.io(expansion_rate);
    a.io(shear_rate_squared);
    a.io(acceleration);
  }

  Index size() const { return layout.n; }

  void resize(int D, Index n, bool viscous, bool charged = false, bool charged_eos = false, int source_globals = 0,
              bool diffusion = false, bool adaptive_h = false) {
    layout = StateLayout{D, n, viscous, charged, source_globals, diffusion, adaptive_h};
    state.assign(layout.size(), 0.0);
    for (auto* f : {&weight, &sigma_star, &dsigma_star, &gamma, &energy_density, &pressure,
                    &entropy_density, &temperature, &sound_speed_squared})
      f->assign(n, 0.0);
    for (auto* f : {&enthalpy_per_sigma, &pressure_over_sigma_star2}) f->assign(viscous ? 0 : n, 0.0);
    const Index nv = viscous ? n : 0;
    velocity_gradient.assign(static_cast<std::size_t>(D * D) * nv, 0.0);
    momentum_flux.assign(static_cast<std::size_t>(D * D) * nv, 0.0);
    gradient_correction.clear();  // allocated by the density pass when sph.gradient_correction is on
    acceleration.assign(static_cast<std::size_t>(D) * nv, 0.0);
    for (auto* f : {&tau_pi, &tau_Pi, &expansion_rate, &shear_rate_squared}) f->assign(nv, 0.0);
    const Index nc = charged_eos ? n : 0;
    chemical_potential.assign(static_cast<std::size_t>(3) * nc, 0.0);
    charge_density.assign(static_cast<std::size_t>(3) * nc, 0.0);
    pressure_derivative_e.assign(nc, 0.0);
    pressure_derivative_n.assign(static_cast<std::size_t>(3) * nc, 0.0);
    eos_rung.assign(nc, 0);
    eos_status.assign(nc, 0);
    const Index nd = diffusion ? n : 0;
    alpha_gradient.assign(static_cast<std::size_t>(3 * D) * nd, 0.0);
    current_divergence.assign(static_cast<std::size_t>(3) * nd, 0.0);
    relative_current.assign(static_cast<std::size_t>(3 * D) * nd, 0.0);
    diffusion_rate.assign(static_cast<std::size_t>(3) * nd, 0.0);
  }
};

}  // namespace relsph
