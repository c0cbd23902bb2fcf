// Unit tests of the per-particle passes (include/relsph/particle_update.hpp), each on a few
// particles of a ParticleSet with hand-set fields: the conformal EoS update against its closed
// form (T = (s/4c)^(1/3), e = 3 c T^4) and the pressure force's inputs ((e + P)/sigma = T S at
// mu = 0); the momentum flux at rest ((P + Pi) delta + pi^{ij}) and of a moving ideal particle
// ((P + Pi) delta); the chain rule from grad v to grad u^b against a finite difference, with
// u_b grad u^b = 0; the gathered viscous state (which array feeds which slot, the switches); and
// the viscous update of a particle at rest: dQ/dtau = F (a finite difference of viscous::momentum),
// the position rates, and the longitudinal work nu T^{33}/sigma* in Milne coordinates; the
// momentum system's solution at gamma ~ 1 and ~ 1e15.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "relsph/eos.hpp"
#include "relsph/particle_update.hpp"

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  if (!ok) ++failures;
}

bool close(double a, double b, double rel) { return std::abs(a - b) <= rel * std::max(1.0, std::abs(b)); }

using relsph::Index;
using relsph::ParticleSet;

void test_thermo() {
  ParticleSet P;
  P.resize(2, 3, /*viscous=*/false);
  const double S[3] = {2.0, 5.0, 11.0};
  const double J = 1.3;
  const relsph::ConformalEoS eos;
  bool ok = true;
  for (Index a = 0; a < 3; ++a) {
    P.sigma_star[a] = 0.7 + 0.4 * static_cast<double>(a);
    P.gamma[a] = 1.0 + 0.25 * static_cast<double>(a);
    relsph::update_thermo<false>(eos, P, S, J, a);
    const double sigma = P.sigma_star[a] / (J * P.gamma[a]);
    const double s = S[a] * sigma, T = std::cbrt(s / (4.0 * eos.c));
    ok = ok && close(P.temperature[a], T, 1e-14) && close(P.energy_density[a], 3.0 * eos.c * std::pow(T, 4), 1e-13) &&
         close(P.pressure[a], eos.c * std::pow(T, 4), 1e-13) && close(P.entropy_density[a], s, 1e-14) &&
         close(P.enthalpy_per_sigma[a], T * S[a], 1e-13) &&
         close(P.pressure_over_sigma_star2[a], P.pressure[a] / (P.sigma_star[a] * P.sigma_star[a]), 1e-15);
  }
  check(ok, "conformal EoS update: T = (s/4c)^(1/3), e = 3P = 3cT^4, (e + P)/sigma = T S, P/sigma*^2");
}

void test_momentum_flux() {
  ParticleSet P;
  P.resize(2, 2, /*viscous=*/true);
  const relsph::StateLayout& L = P.layout;
  const int axes[2] = {1, 2};
  double* y = P.state.data();
  const double p5[5] = {0.3, -0.2, 0.0, 0.5, 0.0};  // pi^11, pi^12, pi^13, pi^22, pi^23 at rest
  for (Index a = 0; a < 2; ++a) {
    P.pressure[a] = 2.0;
    P.sigma_star[a] = 1.5;
    L.bulk(y)[a] = -0.1;
  }
  for (int q = 0; q < 5; ++q) L.shear(y, q)[0] = p5[q];
  L.u(y, 0)[1] = 0.8;  // particle 1 moves along x, no shear
  L.u(y, 1)[1] = -0.3;
  relsph::update_momentum_flux<2>(P, y, axes, true, 0);
  relsph::update_momentum_flux<2>(P, y, axes, true, 1);
  const double s2 = 1.5 * 1.5;
  const double rest[2][2] = {{2.0 - 0.1 + 0.3, -0.2}, {-0.2, 2.0 - 0.1 + 0.5}};
  bool at_rest = true, moving = true;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      at_rest = at_rest && close(P.momentum_flux[(j * 2 + i) * 2 + 0], rest[j][i] / s2, 1e-15);
      moving = moving && close(P.momentum_flux[(j * 2 + i) * 2 + 1], (i == j ? 1.9 : 0.0) / s2, 1e-15);
    }
  check(at_rest, "momentum flux at rest: ((P + Pi) delta^{ij} + pi^{ij})/sigma*^2");
  check(moving, "momentum flux of a moving particle without shear: (P + Pi) delta^{ij}/sigma*^2");
}

/// u^b of the coordinate velocity v: (gamma, gamma v).
void four_velocity(const double (&v)[3], double (&u)[4]) {
  const double gamma = 1.0 / std::sqrt(1.0 - v[0] * v[0] - v[1] * v[1] - v[2] * v[2]);
  u[0] = gamma;
  for (int i = 0; i < 3; ++i) u[i + 1] = gamma * v[i];
}

void test_chain_rule() {
  const double v0[3] = {0.4, -0.3, 0.2};
  const double G[3][3] = {{0.3, -0.1, 0.2}, {0.05, 0.4, -0.2}, {-0.15, 0.1, 0.25}};  // G[j][i] = d_j v^i
  double u[4];
  four_velocity(v0, u);
  double g[3][4] = {};
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) g[j][i + 1] = G[j][i];
  relsph::velocity_to_u_gradient(u, g);
  bool ok = true, orthogonal = true;
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    double vp[3], vm[3], up[4], um[4];
    for (int i = 0; i < 3; ++i) {
      vp[i] = v0[i] + h * G[j][i];
      vm[i] = v0[i] - h * G[j][i];
    }
    four_velocity(vp, up);
    four_velocity(vm, um);
    for (int b = 0; b < 4; ++b) ok = ok && close(g[j][b], (up[b] - um[b]) / (2.0 * h), 1e-8);
    const double ub_dub = u[0] * g[j][0] - u[1] * g[j][1] - u[2] * g[j][2] - u[3] * g[j][3];
    orthogonal = orthogonal && std::abs(ub_dub) < 1e-14;
  }
  check(ok, "grad v -> grad u^b (chain rule) equals a finite difference to 1e-8");
  check(orthogonal, "u_b grad u^b = 0 to round-off");
}

void test_viscous_state_and_rates() {
  for (const bool milne : {false, true}) {
    ParticleSet P;
    P.resize(2, 2, /*viscous=*/true, /*charged=*/true, /*charged_eos=*/true);
    const relsph::StateLayout& L = P.layout;
    double* y = P.state.data();
    const int axes[2] = {1, 2};  // (2+1)D: x, y; Milne keeps eta out of the state
    const Index n = 2, a = 1;
    const double G[2][2] = {{0.3, -0.1}, {0.2, 0.4}};  // velocity_gradient[(i D + j) n + a] = d_j v^i
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) P.velocity_gradient[(i * 2 + j) * n + a] = G[i][j];
    P.weight[a] = 0.8;
    P.sigma_star[a] = 1.6;
    P.dsigma_star[a] = 0.0;
    P.energy_density[a] = 3.0;
    P.pressure[a] = 1.0;
    P.entropy_density[a] = 4.0 / 0.3;
    P.temperature[a] = 0.3;
    P.sound_speed_squared[a] = 1.0 / 3.0;
    P.pressure_derivative_e[a] = 0.3;
    P.chemical_potential[1 * n + a] = 0.05;
    P.pressure_derivative_n[2 * n + a] = 0.07;
    L.specific_entropy(y)[a] = 2.5;
    L.bulk(y)[a] = -0.05;
    relsph::TransportSettings transport;
    relsph::ViscousSwitches sw;
    sw.shear = sw.bulk = true;
    sw.milne = milne;
    sw.charged_eos = true;
    const double N[3] = {0.1, -0.2, 0.3};
    const double tau = milne ? 1.7 : 0.0, J = milne ? tau : 1.0;
    const relsph::viscous::ParticleState p =
        relsph::viscous_particle_state<2, true>(P, y, axes, transport, sw, tau, J, N, true, a);
    bool slots = p.u[0] == 1.0 && p.dudx[0][1] == G[0][0] && p.dudx[1][1] == G[0][1] && p.dudx[0][2] == G[1][0] &&
                 p.dudx[1][2] == G[1][1] && p.dudx[2][3] == 0.0 && p.dudx[0][0] == 0.0;
    slots = slots && p.S == 2.5 && p.Pi == -0.05 && p.J == J && p.dp_de == 0.3 && p.mu[1] == 0.05 &&
            p.dp_dn[2] == 0.07 && p.N[2] == 0.3 && p.shear && p.bulk && !p.vorticity && p.milne == milne;
    const relsph::TransportCoefficients tc = relsph::particle_coefficients(transport, P, a);
    slots = slots && p.tc.eta == tc.eta && p.tc.tau_pi == tc.tau_pi;
    const relsph::viscous::ParticleState ideal =
        relsph::viscous_particle_state<2, true>(P, y, axes, transport, sw, tau, J, N, false, a);
    slots = slots && !ideal.shear && !ideal.bulk;
    check(slots, std::string("viscous state gathered from its arrays (") + (milne ? "Milne" : "Cartesian") + ")");

    // at rest, no gradient (theta = 0, so e is constant): dQ/dtau = F
    for (double& g : P.velocity_gradient) g = 0.0;
    const relsph::viscous::ParticleState rest =
        relsph::viscous_particle_state<2, true>(P, y, axes, transport, sw, tau, J, N, true, a);
    std::vector<double> r(P.state.size(), 0.0);
    L.u(r.data(), 0)[a] = -0.4 / J;  // the pair force, stored as -F/J
    L.u(r.data(), 1)[a] = 0.25 / J;
    const double source_dN[3] = {0.01, 0.0, -0.02};
    const double work = relsph::update_viscous_rates<2, true>(P, r.data(), axes, -1, rest, nullptr, source_dN, a);
    const double F[2] = {0.4, -0.25};
    bool newton = true;
    const double h = 1e-7;
    for (int k = 0; k < 2; ++k) {
      relsph::viscous::ParticleState q = rest;
      double Q0[3], Q1[3];
      relsph::viscous::momentum(q, Q0);
      q.u[1] += h * L.u(r.data(), 0)[a];
      q.u[2] += h * L.u(r.data(), 1)[a];
      relsph::viscous::momentum(q, Q1);
      newton = newton && close((Q1[k] - Q0[k]) / h, F[k], 1e-5);
    }
    newton = newton && L.position(r.data(), 0)[a] == 0.0 && L.specific_charge(r.data(), 2)[a] == -0.02 &&
             P.acceleration[0 * n + a] == L.u(r.data(), 0)[a] &&
             close(work, milne ? 0.8 * (1.0 - 0.05) / 1.6 : 0.0, 1e-15);  // nu T^{33}/sigma* (Milne)
    check(newton, std::string("viscous update at rest: dQ/dtau = F, u/gamma, source charge rates, work (") +
                      (milne ? "Milne" : "Cartesian") + ")");
  }
  // (1+1)D Milne: the particle's eta axis; the work nu T^{33}/sigma* = nu (P + Pi)/sigma* at rest
  ParticleSet P;
  P.resize(1, 1, /*viscous=*/true);
  const relsph::StateLayout& L = P.layout;
  double* y = P.state.data();
  const int axes[1] = {3};
  P.weight[0] = 0.8;
  P.sigma_star[0] = 1.6;
  P.energy_density[0] = 3.0;
  P.pressure[0] = 1.0;
  P.entropy_density[0] = 4.0 / 0.3;
  P.temperature[0] = 0.3;
  P.sound_speed_squared[0] = 1.0 / 3.0;
  L.bulk(y)[0] = -0.05;
  L.u(y, 0)[0] = 0.0;
  relsph::TransportSettings transport;
  relsph::ViscousSwitches sw;
  sw.bulk = true;
  sw.milne = true;
  const double N[3] = {0, 0, 0}, source_dN[3] = {0, 0, 0};
  const double tau = 2.0;
  const relsph::viscous::ParticleState p = relsph::viscous_particle_state<1, false>(P, y, axes, transport, sw, tau, tau, N, true, 0);
  std::vector<double> r(P.state.size(), 0.0);
  const double work = relsph::update_viscous_rates<1, false>(P, r.data(), axes, 0, p, nullptr, source_dN, 0);
  check(close(work, 0.8 * (1.0 - 0.05) / 1.6, 1e-15) && L.position(r.data(), 0)[0] == 0.0,
        "Milne (1+1)D at rest: longitudinal work nu (P + Pi)/sigma*");
}

/// viscous::solve for an ordinary particle and for a near-vacuum one pushed to gamma ~ 1e15 (a
/// white-noise cell of e ~ 1e-33 GeV/fm^3 next to fluid): the acceleration is finite and gives
/// dQ/dtau = F through momentum_rate (before the trial acceleration scaled with gamma, the
/// difference of the trials lost every digit there and M was 0).
void test_solve_fast_particle() {
  for (const double u1 : {0.6, 1.8e15}) {
    relsph::viscous::ParticleState p{};
    p.u[1] = u1, p.u[2] = 0.99 * u1, p.u[3] = 0.0;
    p.u[0] = std::sqrt(1.0 + p.u[1] * p.u[1] + p.u[2] * p.u[2]);
    const double G[3][3] = {{0.3, -0.1, 0.0}, {0.05, 0.4, 0.0}, {0.0, 0.0, 0.0}};  // d_j v^i, bounded
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) p.dudx[j][i + 1] = G[j][i];
    relsph::velocity_to_u_gradient(p.u, p.dudx);
    const bool vacuum = u1 > 1e3;
    p.e = vacuum ? 1.1e-33 : 3.0;
    p.P = p.e / 3.0;
    p.T = vacuum ? 3.0e-9 : 0.3;
    p.s = (p.e + p.P) / p.T;
    p.cs2 = p.dp_de = 1.0 / 3.0;
    p.sigma_star = 0.88;
    p.dsigma_star = -2.5;
    p.J = p.tau = 1.02;
    p.milne = true;
    p.S = p.s * p.J * p.u[0] / p.sigma_star;
    p.tc = relsph::TransportCoefficients{};
    const int axes[2] = {1, 2};
    const double force[3] = {6.3, 0.7, 0.0};
    double acc[3];
    relsph::viscous::ParticleRates r;
    relsph::viscous::solve<2>(p, axes, force, acc, r);
    double Q[3], dQ[3];
    relsph::viscous::momentum_rate(p, acc, r, Q, dQ);
    const bool ok = std::isfinite(acc[0]) && std::isfinite(acc[1]) && close(dQ[0], force[0], 1e-9) &&
                    close(dQ[1], force[1], 1e-9);
    check(ok, "viscous::solve at gamma = " + std::to_string(p.u[0]) + ": finite acceleration, dQ/dtau = F (" +
                  std::to_string(dQ[0]) + ", " + std::to_string(dQ[1]) + ")");
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SCRATCH_DIR\n", argv[0]);
    return 2;
  }
  test_thermo();
  test_momentum_flux();
  test_chain_rule();
  test_viscous_state_and_rates();
  test_solve_fast_particle();
  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "OK", failures);
  return failures;
}
