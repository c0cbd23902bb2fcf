#pragma once
/// Per-particle algebra of second-order viscous hydrodynamics (docs/physics.md §3, §4, §5.4, §5.5).
///
/// Tensors are handled in the orthonormal tetrad (e_tau, e_x, e_y, e_eta/tau) of Milne
/// coordinates, or the Cartesian basis: metric g = diag(1, -1, -1, -1), indices 0..3, and
/// tetrad components are what the output calls "with tau factors" (u^3 = tau u^eta,
/// pi^{i3} = tau pi^{i eta}, pi^{33} = tau^2 pi^{eta eta}). In Milne the only connection
/// coefficients of this tetrad are along e_3: Omega_3^0_3 = Omega_3^3_0 = 1/tau, so that
///   grad_hat_3 V^0 = (1/tau) d_eta V^0 + V^3/tau,   grad_hat_3 V^3 = (1/tau) d_eta V^3 + V^0/tau.
/// (Derived from Gamma^tau_{eta eta} = tau, Gamma^eta_{tau eta} = 1/tau.)
///
/// Evolved shear components: pi^{11}, pi^{12}, pi^{13}, pi^{22}, pi^{23}; pi^{33} follows from
/// tracelessness and pi^{0a} from transversality, so both constraints hold exactly.
///
/// The rates of S, Pi and pi depend linearly on the acceleration a = du_hat/dtau (through
/// theta, sigma, omega and D u); the momentum equation d Q^i/dtau = F^i, with
/// Q^i = J T^{0i}/sigma* = (e + P + Pi) u^i/sigma + pi^{0i}/(gamma sigma), is therefore a D x D
/// linear system M a = F (docs/physics.md §5.5). M and F are obtained exactly by evaluating the rates at
/// a = 0 and a = e_k and differentiating Q along them with dual numbers (forward-mode
/// differentiation), which keeps one source of truth for every term.
#include <Eigen/Dense>
#include <cmath>

#include "relsph/transport.hpp"

namespace relsph::viscous {

inline constexpr double metric[4] = {1.0, -1.0, -1.0, -1.0};

/// A number with one derivative: value + eps d, eps^2 = 0.
struct Dual {
  double v = 0.0, d = 0.0;
  Dual() = default;
  Dual(double value, double derivative = 0.0) : v(value), d(derivative) {}
};
inline Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
inline Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
inline Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.v * b.d + a.d * b.v}; }
inline Dual operator/(Dual a, Dual b) { return {a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)}; }
inline Dual sqrt(Dual a) {
  const double r = std::sqrt(a.v);
  return {r, a.d / (2.0 * r)};
}
inline double value_of(double x) { return x; }
inline double value_of(Dual x) { return x.v; }

/// Full symmetric pi^{ab} (tetrad) from the five evolved components and u^a = (gamma, u^1..3).
template <class Real>
void reconstruct_shear(const Real* u, const Real* p5, Real (&pi)[4][4]) {
  pi[1][1] = p5[0];
  pi[1][2] = pi[2][1] = p5[1];
  pi[1][3] = pi[3][1] = p5[2];
  pi[2][2] = p5[3];
  pi[2][3] = pi[3][2] = p5[4];
  const Real g2 = u[0] * u[0];
  // Tracelessness pi^00 = sum_i pi^ii with pi^00 = u_j u_k pi^jk / gamma^2 (transversality).
  Real known = u[1] * u[1] * pi[1][1] + u[2] * u[2] * pi[2][2] +
               Real(2.0) * (u[1] * u[2] * pi[1][2] + u[1] * u[3] * pi[1][3] + u[2] * u[3] * pi[2][3]);
  pi[3][3] = (known / g2 - pi[1][1] - pi[2][2]) / (Real(1.0) - u[3] * u[3] / g2);
  for (int i = 1; i < 4; ++i) {
    Real s = Real(0.0);
    for (int j = 1; j < 4; ++j) s = s + u[j] * pi[j][i];
    pi[0][i] = pi[i][0] = s / u[0];
  }
  Real s = Real(0.0);
  for (int j = 1; j < 4; ++j) s = s + u[j] * pi[j][0];
  pi[0][0] = s / u[0];
}

/// A^{ab} B_{ab} for tetrad tensors.
inline double contract(const double (&A)[4][4], const double (&B)[4][4]) {
  double s = 0.0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) s += metric[a] * metric[b] * A[a][b] * B[a][b];
  return s;
}

/// What the rates of one particle depend on (internal units).
struct ParticleState {
  double u[4];          ///< (gamma, u^1, u^2, u^3), tetrad
  double dudx[3][4];    ///< grad_hat_j u^b, j = 1..3 (rows), b = 0..3 (b = 0: grad gamma)
  /// sph.gradient_correction: the linear-exact gradient, used in the relaxation equations
  /// only (the entropy production keeps dudx, paired with the stress divergence).
  bool corrected = false;
  double dudx_corrected[3][4];
  double tau;
  bool milne;
  double S, Pi, p5[5];  ///< specific entropy, bulk pressure, evolved shear components
  double sigma_star, dsigma_star, J;
  double e, P, s, T, cs2;
  /// Charges (zero when off): mu_X, specific charges N_X = n_X/sigma, and the EoS derivatives
  /// dP/de at fixed n and dP/dn_X at fixed e (dp_de = c_s^2 without charges).
  double mu[3], N[3], dp_de, dp_dn[3];
  /// Source terms (sources.hpp): their specific entropy and charge rates (0 without sources).
  double source_dS, source_dN[3];
  TransportCoefficients tc;
  bool shear, bulk, vorticity;
};

/// Rates along the particle's path (d/dtau) and the kinematic scalars, for a given a.
struct ParticleRates {
  double dS = 0, dPi = 0, dp5[5] = {0, 0, 0, 0, 0};
  double theta = 0, sigma_sq = 0, pi_sigma = 0;  ///< theta, sigma^{ab}sigma_{ab}, pi^{ab}sigma_{ab}
};

/// Symmetric, transverse, traceless projection X^{<ab>} with Delta^{ab} = g^{ab} - u^a u^b.
inline void project(const double (&Delta)[4][4], const double (&X)[4][4], double (&out)[4][4]) {
  double Dm[4][4];  // Delta^a_c = Delta^{ad} g_dc
  for (int a = 0; a < 4; ++a)
    for (int c = 0; c < 4; ++c) Dm[a][c] = Delta[a][c] * metric[c];
  // Y = Dm X Dm^T as two matrix products (128 multiplications instead of 256)
  double XD[4][4];  // (X Dm^T)^{cb}
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b) {
      double s = 0.0;
      for (int d = 0; d < 4; ++d) s += X[c][d] * Dm[b][d];
      XD[c][b] = s;
    }
  double Y[4][4];
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      double s = 0.0;
      for (int c = 0; c < 4; ++c) s += Dm[a][c] * XD[c][b];
      Y[a][b] = s;
    }
  double trace = 0.0;
  for (int a = 0; a < 4; ++a) trace += metric[a] * Y[a][a];
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) out[a][b] = 0.5 * (Y[a][b] + Y[b][a]) - trace * Delta[a][b] / 3.0;
}

/// (A g B)^{ab} = A^{ac} g_cc B^{cb}
inline void product(const double (&A)[4][4], const double (&B)[4][4], double (&out)[4][4]) {
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      double s = 0.0;
      for (int c = 0; c < 4; ++c) s += A[a][c] * metric[c] * B[c][b];
      out[a][b] = s;
    }
}

/// Kinematics: theta, sigma^{ab}, omega^{ab}, D u^b for the acceleration a (tetrad 1..3).
struct Kinematics {
  double theta;
  double sigma[4][4], omega[4][4], Du[4], Delta[4][4];
};

inline void kinematics(const ParticleState& p, const double* acc, Kinematics& k,
                       const double (&dudx)[3][4]) {
  const double* u = p.u;
  double grad[4][4];  // grad_hat_a u^b
  for (int j = 1; j < 4; ++j)
    for (int b = 0; b < 4; ++b) grad[j][b] = dudx[j - 1][b];
  if (p.milne) {
    grad[3][0] += u[3] / p.tau;
    grad[3][3] += u[0] / p.tau;
  }
  // Eulerian time derivative = Lagrangian rate - advection.
  double udota = 0.0;
  for (int i = 1; i < 4; ++i) udota += u[i] * acc[i - 1];
  for (int b = 0; b < 4; ++b) {
    double adv = 0.0;
    for (int j = 1; j < 4; ++j) adv += (u[j] / u[0]) * dudx[j - 1][b];
    grad[0][b] = (b == 0 ? udota / u[0] : acc[b - 1]) - adv;
  }
  k.theta = grad[0][0] + grad[1][1] + grad[2][2] + grad[3][3];
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) k.Delta[a][b] = (a == b ? metric[a] : 0.0) - u[a] * u[b];
  double nab[4][4];  // nabla^a u^b = Delta^{ac} grad_c u^b
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      double s = 0.0;
      for (int c = 0; c < 4; ++c) s += k.Delta[a][c] * grad[c][b];
      nab[a][b] = s;
    }
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      k.sigma[a][b] = 0.5 * (nab[a][b] + nab[b][a]) - k.Delta[a][b] * k.theta / 3.0;
      k.omega[a][b] = 0.5 * (nab[a][b] - nab[b][a]);
    }
  for (int b = 0; b < 4; ++b) {
    double s = 0.0;
    for (int a = 0; a < 4; ++a) s += u[a] * grad[a][b];
    k.Du[b] = s;
  }
}

/// Rates of S, Pi and the evolved shear components for the acceleration acc (docs/physics.md §4.1, §5.4):
///   tau_Pi D Pi + Pi = -zeta theta - delta_PiPi Pi theta + lambda_Pipi pi:sigma + phi1 Pi^2 + phi3 pi:pi
///   tau_pi (D pi^{ab} + (u^a pi^{bc} + u^b pi^{ac}) D u_c) + pi^{ab} = 2 eta sigma^{ab} - delta_pipi pi^{ab} theta
///       - tau_pipi pi^{<a}_c sigma^{b>c} + phi7 pi^{<a}_c pi^{b>c} + lambda_piPi Pi sigma^{ab}
///       + phi6 Pi pi^{ab} + 2 tau_pi pi_c^{<a} omega^{b>c}
///   dS/dtau = (pi:sigma - Pi theta)/(gamma sigma T),  d/dtau = D/gamma along the particle,
/// with D pi^{ab} = gamma d pi^{ab}/dtau + (u^3/tau)(K pi + pi K^T)^{ab} in Milne (K^0_3 = K^3_0 = 1).
inline void kinematics(const ParticleState& p, const double* acc, Kinematics& k) { kinematics(p, acc, k, p.dudx); }

/// rates_from takes the kinematics and the full pi (reconstruct_shear) already computed: k from
/// the plain gradient (entropy production), kr the one that drives the relaxation equations
/// (the corrected gradient with sph.gradient_correction, else k itself).
inline void rates_from(const ParticleState& p, const double (&pi)[4][4], const Kinematics& k, const Kinematics& kr,
                       ParticleRates& r) {
  const TransportCoefficients& c = p.tc;
  const double gamma = p.u[0];
  const double sigma_rest = p.sigma_star / (p.J * gamma);
  r.theta = kr.theta;  // diagnostics: the more accurate gradient
  r.sigma_sq = contract(kr.sigma, kr.sigma);
  r.pi_sigma = p.shear ? contract(pi, k.sigma) : 0.0;
  if (p.shear) {
    double R[4][4], tmp[4][4], proj[4][4];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        R[a][b] = 2.0 * c.eta * kr.sigma[a][b] - c.delta_pipi * pi[a][b] * kr.theta +
                  c.lambda_piPi * p.Pi * kr.sigma[a][b] + c.phi6 * p.Pi * pi[a][b];
    // The projection is linear: one projection of the sum of the three products
    //   -tau_pipi pi sigma + phi7 pi pi + 2 tau_pi pi omega^T.
    double sum[4][4] = {};
    bool any = false;
    if (c.tau_pipi != 0.0) {
      product(pi, kr.sigma, tmp);
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) sum[a][b] -= c.tau_pipi * tmp[a][b];
      any = true;
    }
    if (c.phi7 != 0.0) {
      product(pi, pi, tmp);
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) sum[a][b] += c.phi7 * tmp[a][b];
      any = true;
    }
    if (p.vorticity) {
      double omegaT[4][4];
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) omegaT[a][b] = kr.omega[b][a];
      product(pi, omegaT, tmp);
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) sum[a][b] += 2.0 * c.tau_pi * tmp[a][b];
      any = true;
    }
    if (any) {
      project(k.Delta, sum, proj);
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) R[a][b] += proj[a][b];
    }
    double piDu[4];  // pi^{ac} D u_c
    for (int a = 0; a < 4; ++a) {
      double s = 0.0;
      for (int cc = 0; cc < 4; ++cc) s += pi[a][cc] * metric[cc] * kr.Du[cc];
      piDu[a] = s;
    }
    static constexpr int ia[5] = {1, 1, 1, 2, 2}, ib[5] = {1, 2, 3, 2, 3};
    const double conn = p.milne ? p.u[3] / p.tau : 0.0;
    for (int q = 0; q < 5; ++q) {
      const int a = ia[q], b = ib[q];
      double Dpi = (R[a][b] - pi[a][b]) / c.tau_pi - (p.u[a] * piDu[b] + p.u[b] * piDu[a]);
      // (K pi + pi K^T)^{ab}: K maps index 3 -> 0 and 0 -> 3.
      const double Kpi = (a == 3 ? pi[0][b] : (a == 0 ? pi[3][b] : 0.0)) +
                         (b == 3 ? pi[a][0] : (b == 0 ? pi[a][3] : 0.0));
      Dpi -= conn * Kpi;
      r.dp5[q] = Dpi / gamma;
    }
  }
  if (p.bulk) {
    const double pipi = p.shear ? contract(pi, pi) : 0.0;
    const double DPi = (-c.zeta * kr.theta - c.delta_PiPi * p.Pi * kr.theta + c.lambda_Pipi * (p.corrected ? contract(pi, kr.sigma) : r.pi_sigma) +
                        c.phi1 * p.Pi * p.Pi + c.phi3 * pipi - p.Pi) /
                       c.tau_Pi;
    r.dPi = DPi / gamma;
  }
  r.dS = (r.pi_sigma - p.Pi * k.theta) / (gamma * sigma_rest * p.T) + p.source_dS;
}

inline void rates(const ParticleState& p, const double* acc, ParticleRates& r) {
  Kinematics k, kc;
  kinematics(p, acc, k);
  if (p.corrected) kinematics(p, acc, kc, p.dudx_corrected);
  double pi[4][4] = {};
  if (p.shear) reconstruct_shear<double>(p.u, p.p5, pi);
  rates_from(p, pi, k, p.corrected ? kc : k, r);
}

/// The kinematics at acceleration a + lambda e_axis from those at a: they are affine in a, and
/// an acceleration lambda along tetrad axis t changes only the time row of grad_hat_a u^b, by
/// dg^b = lambda (u^t/gamma, delta^b_t), so nabla^a u^b changes by Delta^{a0} dg^b.
inline void shift_kinematics(const ParticleState& p, const Kinematics& k, int axis, double lambda, Kinematics& out) {
  out = k;
  double dg[4] = {lambda * p.u[axis] / p.u[0], 0.0, 0.0, 0.0};
  dg[axis] = lambda;
  out.theta += dg[0];
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      const double nab_ab = k.Delta[a][0] * dg[b], nab_ba = k.Delta[b][0] * dg[a];
      out.sigma[a][b] += 0.5 * (nab_ab + nab_ba) - k.Delta[a][b] * dg[0] / 3.0;
      out.omega[a][b] += 0.5 * (nab_ab - nab_ba);
    }
  for (int b = 0; b < 4; ++b) out.Du[b] += p.u[0] * dg[b];
}

/// Q^i = J T^{0i}/sigma* and its rate along the state's rates (dual numbers).
inline void momentum_rate(const ParticleState& p, const double* acc, const ParticleRates& r, double* Q,
                          double* dQ) {
  Dual u[4];
  Dual u2(0.0);
  for (int i = 1; i < 4; ++i) {
    u[i] = Dual(p.u[i], acc[i - 1]);
    u2 = u2 + u[i] * u[i];
  }
  u[0] = sqrt(Dual(1.0) + u2);
  const Dual J = p.milne ? Dual(p.tau, 1.0) : Dual(1.0);
  const Dual sigma = Dual(p.sigma_star, p.dsigma_star) / (J * u[0]);
  const Dual s = Dual(p.S, r.dS) * sigma;
  // de = T ds + sum_X mu_X dn_X and dP = (dP/de)_n de + sum_X (dP/dn_X)_e dn_X, with
  // dn_X = N_X dsigma (N_X constant without diffusion); at mu = 0: dP = c_s^2 T ds.
  double de = p.T * s.d, dP_charges = 0.0;
  for (int X = 0; X < 3; ++X) {
    const double dn = p.N[X] * sigma.d + p.source_dN[X] * sigma.v;  // n = N sigma
    de += p.mu[X] * dn;
    dP_charges += p.dp_dn[X] * dn;
  }
  const Dual enthalpy(p.e + p.P + p.Pi, de + p.dp_de * de + dP_charges + r.dPi);
  Dual pi[4][4];
  if (p.shear) {
    Dual p5[5];
    for (int q = 0; q < 5; ++q) p5[q] = Dual(p.p5[q], r.dp5[q]);
    reconstruct_shear<Dual>(u, p5, pi);
  }
  for (int i = 1; i < 4; ++i) {
    Dual q = enthalpy * u[i] / sigma;
    if (p.shear) q = q + pi[0][i] / (u[0] * sigma);
    Q[i - 1] = q.v;
    dQ[i - 1] = q.d;
  }
}

/// Solves the momentum system for the acceleration (tetrad components on the D active axes
/// listed in axes[]); force[i] is the target dQ^i/dtau. Fills acc and the final rates.
template <int D>
inline void solve(const ParticleState& p, const int (&axes)[D], const double* force, double* acc, ParticleRates& r) {
  // Every rate is affine in the acceleration: evaluate at a = 0 and a = lambda e_k (D + 1
  // times), read off M and F, and combine the same evaluations for the rates at the solution.
  // The kinematics and pi are computed once; the trial accelerations shift the kinematics.
  // lambda = gamma for a fast particle: dQ/dtau at a = 0 grows like u times the inertia
  // M ~ (e + P) gamma/sigma*, so with a unit trial the difference dQ(e_k) - dQ(0) would lose
  // the digits of u (at gamma ~ 1e15, a near-vacuum particle pushed by its neighbours, all of
  // them, and M = 0); lambda = 1 up to gamma = 2 (the bits of every ordinary flow).
  const double lambda = p.u[0] > 2.0 ? p.u[0] : 1.0;
  double a0[3] = {0, 0, 0};
  double pi[4][4] = {};
  if (p.shear) reconstruct_shear<double>(p.u, p.p5, pi);
  Kinematics k0, kk[D], kc0, kkc[D];
  kinematics(p, a0, k0);
  if (p.corrected) kinematics(p, a0, kc0, p.dudx_corrected);
  const Kinematics& kr0 = p.corrected ? kc0 : k0;
  const Kinematics* kkr = p.corrected ? kkc : kk;
  ParticleRates r0, rk[D];
  rates_from(p, pi, k0, kr0, r0);
  double Q[3], dQ0[3];
  momentum_rate(p, a0, r0, Q, dQ0);
  Eigen::Matrix<double, D, D> M;
  Eigen::Matrix<double, D, 1> F;
  for (int col = 0; col < D; ++col) {
    double ak[3] = {0, 0, 0};
    ak[axes[col] - 1] = lambda;
    shift_kinematics(p, k0, axes[col], lambda, kk[col]);
    if (p.corrected) shift_kinematics(p, kc0, axes[col], lambda, kkc[col]);
    rates_from(p, pi, kk[col], kkr[col], rk[col]);
    double dQk[3];
    momentum_rate(p, ak, rk[col], Q, dQk);
    for (int row = 0; row < D; ++row) M(row, col) = (dQk[axes[row] - 1] - dQ0[axes[row] - 1]) / lambda;
  }
  for (int row = 0; row < D; ++row) F(row) = force[axes[row] - 1] - dQ0[axes[row] - 1];
  Eigen::Matrix<double, D, 1> x;
  if constexpr (D == 1) x(0) = F(0) / M(0, 0);
  else x = M.partialPivLu().solve(F);
  for (int i = 0; i < 3; ++i) acc[i] = 0.0;
  for (int row = 0; row < D; ++row) acc[axes[row] - 1] = x(row);
  double per_trial[D];  // the solution in units of the trial accelerations
  for (int col = 0; col < D; ++col) per_trial[col] = x(col) / lambda;
  r = r0;
  for (int col = 0; col < D; ++col) {
    const double c = per_trial[col];
    r.dS += c * (rk[col].dS - r0.dS);
    r.dPi += c * (rk[col].dPi - r0.dPi);
    for (int q = 0; q < 5; ++q) r.dp5[q] += c * (rk[col].dp5[q] - r0.dp5[q]);
    r.theta += c * (rk[col].theta - r0.theta);
    r.pi_sigma += c * (rk[col].pi_sigma - r0.pi_sigma);
  }
  // sigma:sigma is quadratic in a: from sigma at the solution (affine in a), of the
  // relaxation's kinematics.
  double sigma[4][4];
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      double v = kr0.sigma[a][b];
      for (int col = 0; col < D; ++col) v += per_trial[col] * (kkr[col].sigma[a][b] - kr0.sigma[a][b]);
      sigma[a][b] = v;
    }
  r.sigma_sq = contract(sigma, sigma);
}

/// Current Q^i (no rates needed).
inline void momentum(const ParticleState& p, double* Q) {
  const double gamma = p.u[0];
  const double sigma = p.sigma_star / (p.J * gamma);
  double pi[4][4] = {};
  if (p.shear) reconstruct_shear<double>(p.u, p.p5, pi);
  for (int i = 1; i < 4; ++i) Q[i - 1] = (p.e + p.P + p.Pi) * p.u[i] / sigma + pi[0][i] / (gamma * sigma);
}

/// Eigenvalues (ascending) of the spatial shear tensor in the local rest frame.
inline void rest_frame_eigenvalues(const double* u, const double (&pi)[4][4], double (&lambda)[3]) {
  // Boost L with L u = (1, 0, 0, 0): L^0_0 = gamma, L^0_i = L^i_0 = -u^i, L^i_j = delta + u^i u^j/(1+gamma).
  double L[4][4];
  const double g = u[0];
  L[0][0] = g;
  for (int i = 1; i < 4; ++i) {
    L[0][i] = L[i][0] = -u[i];
    for (int j = 1; j < 4; ++j) L[i][j] = (i == j ? 1.0 : 0.0) + u[i] * u[j] / (1.0 + g);
  }
  Eigen::Matrix3d m;
  for (int i = 1; i < 4; ++i)
    for (int j = 1; j < 4; ++j) {
      double s = 0.0;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) s += L[i][a] * pi[a][b] * L[j][b];
      m(i - 1, j - 1) = s;
    }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m, Eigen::EigenvaluesOnly);
  for (int i = 0; i < 3; ++i) lambda[i] = es.eigenvalues()(i);
}

}  // namespace relsph::viscous
