#pragma once
/// The per-particle passes of an evaluation, as free functions over the particle arrays
/// (particles.hpp) and the state vector: no simulation object, no neighbour, no feature. The
/// simulation runs them in its parallel loops and decides which particles they skip (dead
/// particles, docs/physics.md §6) and which switches hold (the Knudsen cut, §4.5).
///   - thermodynamics: the rest-frame entropy density s = S sigma*/(J gamma) through a
///     closed-form uncharged EoS (eos.hpp), docs/physics.md §2;
///   - the ideal pressure force's inputs (e + P)/sigma and P/sigma*^2 (eom.hpp);
///   - the viscous momentum flux Sigma^{ji}/sigma*^2 the stress divergence pairs use;
///   - the state viscous::rates needs (viscous.hpp), with the velocity gradient turned into
///     grad u^b by the chain rule.
#include <cmath>

#include "relsph/eos.hpp"
#include "relsph/particles.hpp"
#include "relsph/transport.hpp"
#include "relsph/viscous.hpp"

namespace relsph {

/// Tetrad four-velocity (u^0, u^1, u^2, u^3) of particle a; axes[k] is the tetrad axis of the
/// state's spatial component k.
template <int D>
inline void tetrad_velocity(const StateLayout& L, const double* y, const int (&axes)[D], Index a, double (&u)[4]) {
  u[1] = u[2] = u[3] = 0.0;
  for (int k = 0; k < D; ++k) u[axes[k]] = L.u(y, k)[a];
  u[0] = std::sqrt(1.0 + u[1] * u[1] + u[2] * u[2] + u[3] * u[3]);
}

/// The ideal pressure force's inputs of particle a (rest-frame sigma = sigma*/(J gamma)).
inline void update_pressure_force_inputs(ParticleSet& P, double sigma, Index a) {
  P.enthalpy_per_sigma[a] = (P.energy_density[a] + P.pressure[a]) / sigma;
  P.pressure_over_sigma_star2[a] = P.pressure[a] / (P.sigma_star[a] * P.sigma_star[a]);
}

/// The thermodynamics of particle a through a closed-form uncharged EoS, from its specific
/// entropy S (the state's) and the density and u^tau of this evaluation; ideal runs also the
/// pressure force's inputs.
template <bool Viscous, class Eos>
inline void update_thermo(const Eos& eos, ParticleSet& P, const double* S, double J, Index a) {
  const double sigma = P.sigma_star[a] / (J * P.gamma[a]);
  const Thermo th = eos.from_entropy_density(S[a] * sigma);
  P.energy_density[a] = th.energy_density;
  P.pressure[a] = th.pressure;
  P.entropy_density[a] = th.entropy_density;
  P.temperature[a] = th.temperature;
  P.sound_speed_squared[a] = th.sound_speed_squared;
  if constexpr (!Viscous) update_pressure_force_inputs(P, sigma, a);
}

/// The transport coefficients of particle a at its thermodynamics (transport.hpp).
inline TransportCoefficients particle_coefficients(const TransportSettings& t, const ParticleSet& P, Index a) {
  return transport_coefficients(t, P.energy_density[a], P.pressure[a], P.entropy_density[a], P.temperature[a],
                                P.sound_speed_squared[a]);
}

/// Viscous runs: the momentum flux of particle a, Sigma^{ji}/sigma*^2 with
/// Sigma^{ji} = (P + Pi) delta^{ji} + pi^{ji} - pi^{0i} u^j/u^0 (tetrad axes j, i of the state's
/// components), into P.momentum_flux[(j D + i) n + a]; shear: whether pi is evolved.
template <int D>
inline void update_momentum_flux(ParticleSet& P, const double* y, const int (&axes)[D], bool shear, Index a) {
  const StateLayout& L = P.layout;
  const Index n = P.size();
  double u[4], p5[StateLayout::kShearComponents], pi[4][4] = {};
  tetrad_velocity(L, y, axes, a, u);
  for (int q = 0; q < StateLayout::kShearComponents; ++q) p5[q] = L.shear(y, q)[a];
  if (shear) viscous::reconstruct_shear<double>(u, p5, pi);
  const double Pi = L.bulk(y)[a];
  const double inv_s2 = 1.0 / (P.sigma_star[a] * P.sigma_star[a]);
  for (int j = 0; j < D; ++j)
    for (int i = 0; i < D; ++i) {
      const int tj = axes[j], ti = axes[i];
      const double flux = (i == j ? P.pressure[a] + Pi : 0.0) + pi[tj][ti] - pi[0][ti] * u[tj] / u[0];
      P.momentum_flux[(j * D + i) * n + a] = flux * inv_s2;
    }
}

/// The SPH sums give G^i_j = grad_hat_j v^i of the velocity v = u_hat/gamma (the velocity
/// that moves the particles and enters dsigma*/dtau); g[j][i] holds it on entry. Replaced
/// in place by grad_hat_j u^b through the chain rule, u^i = gamma v^i with
/// grad gamma = gamma^3 v.grad v. With this gradient pi:sigma and Pi theta in the entropy
/// production are exactly the adjoint of the stress divergence's work on v, so that the
/// semi-discrete equations conserve energy; the difference form of u_hat itself differs from
/// it at second order in the velocity difference, which next to fluid at gamma >> 1 made the
/// viscous runs gain energy (docs/sources.md, "Violent jets"). u_b grad u^b = 0 exactly.
inline void velocity_to_u_gradient(const double (&u)[4], double (&g)[3][4]) {
  const double gamma = u[0], g3 = gamma * gamma * gamma;
  const double v[4] = {1.0, u[1] / gamma, u[2] / gamma, u[3] / gamma};
  for (int j = 0; j < 3; ++j) {
    const double dgamma = g3 * (v[1] * g[j][1] + v[2] * g[j][2] + v[3] * g[j][3]);
    for (int i = 1; i < 4; ++i) g[j][i] = gamma * g[j][i] + v[i] * dgamma;
    g[j][0] = dgamma;
  }
}

/// What a viscous particle's state takes besides its arrays: this run's switches.
struct ViscousSwitches {
  bool shear = false, bulk = false;  ///< hydro.shear / hydro.bulk on
  bool vorticity = false;            ///< the vorticity term of the shear equation
  bool corrected = false;            ///< sph.gradient_correction: the linear-exact gradient
  bool milne = false;
  bool charged_eos = false;          ///< dP/de and dP/dn from the charged EoS (else dP/de = c_s^2)
};

/// Everything viscous::rates needs for particle a after the density and thermodynamics passes.
/// N: its rest-frame specific charges (zero without charges); stress_evolved: false for a
/// particle the Knudsen cut keeps ideal (no stress to evolve). The source rates are zero.
template <int D, bool Charged>
inline viscous::ParticleState viscous_particle_state(const ParticleSet& P, const double* y, const int (&axes)[D],
                                                     const TransportSettings& transport, const ViscousSwitches& sw,
                                                     double tau, double J, const double (&N)[3], bool stress_evolved,
                                                     Index a) {
  const StateLayout& L = P.layout;
  const Index n = P.size();
  viscous::ParticleState p{};  // value-initialised: every gradient, charge and source term 0
  tetrad_velocity(L, y, axes, a, p.u);
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) p.dudx[axes[j] - 1][axes[i]] = P.velocity_gradient[(i * D + j) * n + a];
  velocity_to_u_gradient(p.u, p.dudx);
  p.corrected = sw.corrected;
  if (p.corrected) {
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) p.dudx_corrected[axes[j] - 1][axes[i]] = P.gradient_correction[(i * D + j) * n + a];
    for (int j = 0; j < 3; ++j)  // grad gamma = u^k grad u^k / gamma: keeps u_b grad u^b = 0 exactly
      p.dudx_corrected[j][0] = (p.u[1] * p.dudx_corrected[j][1] + p.u[2] * p.dudx_corrected[j][2] +
                                p.u[3] * p.dudx_corrected[j][3]) / p.u[0];
  }
  p.tau = tau;
  p.milne = sw.milne;
  p.S = L.specific_entropy(y)[a];
  p.Pi = L.bulk(y)[a];
  for (int q = 0; q < StateLayout::kShearComponents; ++q) p.p5[q] = L.shear(y, q)[a];
  p.sigma_star = P.sigma_star[a];
  p.dsigma_star = P.dsigma_star[a];
  p.J = J;
  p.e = P.energy_density[a];
  p.P = P.pressure[a];
  p.s = P.entropy_density[a];
  p.T = P.temperature[a];
  p.cs2 = P.sound_speed_squared[a];
  p.dp_de = sw.charged_eos ? P.pressure_derivative_e[a] : p.cs2;
  if constexpr (Charged)
    for (int X = 0; X < 3; ++X) {
      p.mu[X] = P.chemical_potential[X * n + a];
      p.N[X] = N[X];
      p.dp_dn[X] = P.pressure_derivative_n[X * n + a];
    }
  p.tc = particle_coefficients(transport, P, a);
  p.shear = sw.shear && stress_evolved;
  p.bulk = sw.bulk && stress_evolved;
  p.vorticity = sw.vorticity;
  return p;
}

/// The viscous update of particle a from its state p: the D x D system M a = F of viscous.hpp
/// for the acceleration, with F the pair passes' force (dydt's u rows on entry, -F/J), in Milne
/// coordinates the geometric -T^{03}/sigma* on the eta axis, and external[k] (state component k;
/// a source's momentum per weight, or null); then every rate into dydt (u, position, S, the
/// charges' source rates, Pi, the shear components) and the kinematic scalars into P.
/// eta_axis: the state component along eta (-1 in Cartesian runs). Returns the particle's
/// longitudinal work rate nu T^{33}/sigma* (Milne; 0 otherwise).
template <int D, bool Charged>
inline double update_viscous_rates(ParticleSet& P, double* dydt, const int (&axes)[D], int eta_axis,
                                   const viscous::ParticleState& p, const double* external,
                                   const double (&source_dN)[3], Index a) {
  const StateLayout& L = P.layout;
  const Index n = P.size();
  double Q[3], force[3] = {0, 0, 0};
  viscous::momentum(p, Q);
  for (int k = 0; k < D; ++k) {
    const int t = axes[k];
    force[t - 1] = -p.J * L.u(dydt, k)[a];  // the force pass's result (overwritten below)
    if (p.milne && t == 3) force[2] -= Q[2] / p.tau;  // -T^{03}/sigma* (geometry)
    if (external) force[t - 1] += external[k];
  }
  double acc[3];
  viscous::ParticleRates r;
  viscous::solve<D>(p, axes, force, acc, r);
  for (int k = 0; k < D; ++k) {
    const double uk = p.u[axes[k]];
    L.u(dydt, k)[a] = acc[axes[k] - 1];
    L.position(dydt, k)[a] = k == eta_axis ? uk / (p.u[0] * p.tau) : uk / p.u[0];
    P.acceleration[k * n + a] = acc[axes[k] - 1];
  }
  L.specific_entropy(dydt)[a] = r.dS;
  if constexpr (Charged)
    for (int X = 0; X < 3; ++X) L.specific_charge(dydt, X)[a] = source_dN[X];  // diffusion adds its own later
  L.bulk(dydt)[a] = r.dPi;
  for (int q = 0; q < StateLayout::kShearComponents; ++q) L.shear(dydt, q)[a] = r.dp5[q];
  P.expansion_rate[a] = r.theta;
  P.shear_rate_squared[a] = r.sigma_sq;
  if (!p.milne) return 0.0;
  // d(energy)/dtau = -sum nu T^{33}/sigma*, T^{33} = (e+P+Pi)(u^3)^2 + P + Pi + pi^{33}
  double pi[4][4] = {};
  if (p.shear) viscous::reconstruct_shear<double>(p.u, p.p5, pi);
  const double t33 = (p.e + p.P + p.Pi) * p.u[3] * p.u[3] + p.P + p.Pi + pi[3][3];
  return P.weight[a] * t33 / p.sigma_star;
}

}  // namespace relsph
