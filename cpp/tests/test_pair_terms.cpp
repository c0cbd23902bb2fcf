// Unit tests of the pair physics (include/relsph/pair_terms/*.hpp). For a random particle set in
// 1, 2 and 3 D each pair function is summed over every pair by brute force, each pair once and
// both rows from it, as the engine's symmetric pass composes them, and compared with a direct
// evaluation of the term's formula: a double loop over the ordered pairs (a, b), b != a, with a
// kernel gradient of its own (from CubicSpline's f') and the formula written out (1e-12 of the
// sum of the terms' magnitudes). Then the properties exact conservation rests on: the force
// terms' pair sums conserve momentum and charge to round-off, the pressure work equals the
// pressure-weighted d sigma*/dtau (ideal energy), the stress work equals minus the stress-weighted
// velocity gradient (viscous energy), the current divergence is the adjoint of grad(mu/T); and
// d sigma*/dtau is the time derivative of sigma* (a finite difference), the difference gradient
// vanishes for a uniform field and the corrected gradient A L^{-1} is exact for a linear one. The
// kernel's scale derivative W' is the s-derivative of sigma* (a finite difference); the smoothing
// residual and first moment are the direct sums, sum to zero with the weights V, and R = M m1 for
// a linear field; the shock pair viscosity is the formula of docs/physics.md §5.9, symmetric in the
// pair, zero for receding pairs, its heating Pi vg >= 0 and the conducted heat antisymmetric.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "relsph/coordinates.hpp"
#include "relsph/kernel.hpp"
#include "relsph/pair_terms/density_terms.hpp"
#include "relsph/pair_terms/difference_gradient.hpp"
#include "relsph/pair_terms/diffusion_flux.hpp"
#include "relsph/pair_terms/kernel_scale_derivative.hpp"
#include "relsph/pair_terms/pressure_force.hpp"
#include "relsph/pair_terms/shock_viscosity.hpp"
#include "relsph/pair_terms/smoothing_residual.hpp"
#include "relsph/pair_terms/stress_divergence.hpp"

namespace pt = relsph::pair_terms;

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  if (!ok) ++failures;
}

std::string num(double x) {
  char s[32];
  std::snprintf(s, sizeof s, "%.3g", x);
  return s;
}

constexpr int kCharges = 3;
constexpr double kTolerance = 1e-12;

/// A random particle set in the unit box: weights, coordinate velocities v (|v| < 0.6), u_hat,
/// pressures, the momentum flux over sigma*^2 Z (D x D, not symmetric), per charge mu/T and the
/// relative current over sigma*^2.
template <int D>
struct ParticleSet {
  int n = 0;
  double h = 0.0;
  std::vector<double> x, v, u, nu, P, Z, alpha, w;  // x[a * D + k], Z[a * D * D + j * D + i], w[(a * kCharges + X) * D + k]
  const double* xa(int a) const { return x.data() + a * D; }
  const double* va(int a) const { return v.data() + a * D; }
};

template <int D>
ParticleSet<D> make_set(int n, double h, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  ParticleSet<D> s;
  s.n = n, s.h = h;
  s.x.resize(n * D), s.v.resize(n * D), s.u.resize(n * D), s.nu.resize(n), s.P.resize(n), s.Z.resize(n * D * D);
  s.alpha.resize(n * kCharges), s.w.resize(n * kCharges * D);
  for (auto& c : s.x) c = unit(rng);
  for (auto& c : s.v) c = 0.6 / std::sqrt(double(D)) * sym(rng);
  for (auto& c : s.u) c = 2.0 * sym(rng);
  for (auto& c : s.nu) c = 0.5 + unit(rng);
  for (auto& c : s.P) c = 0.2 + unit(rng);
  for (auto& c : s.Z) c = sym(rng);
  for (auto& c : s.alpha) c = sym(rng);
  for (auto& c : s.w) c = sym(rng);
  return s;
}

/// W_ab and grad_a W_ab for dx = x_a - x_b written out from the cubic spline (docs/physics.md
/// §5.1): W = C_D f(q)/h^D, grad_a W = C_D f'(q)/h^(D+1) dx/r, independent of KernelEvaluator.
template <int D>
double direct_kernel(const double* dx, double h, double* grad) {
  double r2 = 0.0;
  for (int k = 0; k < D; ++k) r2 += dx[k] * dx[k];
  const double r = std::sqrt(r2), q = r / h, C = relsph::CubicSpline::norm<D>() / std::pow(h, D);
  const double slope = r > 0.0 ? C * relsph::CubicSpline::df(q) / h / r : 0.0;
  for (int k = 0; k < D; ++k) grad[k] = slope * dx[k];
  return C * relsph::CubicSpline::f(q);
}

/// Per-particle sums of every term, D-dimensional fields flattened per particle.
struct Sums {
  std::vector<double> sigma, rate, vgrad, L, A, G, F, galpha, div;
  explicit Sums(int n, int D)
      : sigma(n), rate(n), vgrad(n * D * D), L(n * D * D), A(n * D * D), G(n * D), F(n * D), galpha(n * kCharges * D),
        div(n * kCharges) {}
};

/// The engine's composition: each pair (a < b) once, its function giving both rows' terms.
/// sigma: the particles' sigma* (for q = P/sigma*^2).
template <int D>
Sums pair_sums(const ParticleSet<D>& s, const std::vector<double>& sigma, int& interacting) {
  const int n = s.n;
  Sums out(n, D);
  relsph::KernelEvaluator<D, relsph::Cartesian> kernel(s.h, s.h);
  interacting = 0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      double dx[D], grad[D], W;
      for (int k = 0; k < D; ++k) dx[k] = s.x[a * D + k] - s.x[b * D + k];
      if (!kernel.evaluate(dx, W, grad)) continue;
      ++interacting;
      const double nua = s.nu[a], nub = s.nu[b];
      const pt::DensityPair d = pt::density_pair<D>(W, grad, nua, nub, s.va(a), s.va(b));
      out.sigma[a] += d.sigma_a, out.sigma[b] += d.sigma_b;
      out.rate[a] += d.rate_a, out.rate[b] += d.rate_b;
      double rb[D];
      for (int i = 0; i < D; ++i) {
        pt::difference_gradient_pair<D>(s.v[b * D + i] - s.v[a * D + i], grad, nua, nub, &out.vgrad[(a * D + i) * D], rb);
        for (int j = 0; j < D; ++j) out.vgrad[(b * D + i) * D + j] += rb[j];
        pt::difference_gradient_pair<D>(-dx[i], grad, nua, nub, &out.L[(a * D + i) * D], rb);
        for (int j = 0; j < D; ++j) out.L[(b * D + i) * D + j] += rb[j];
        pt::difference_gradient_pair<D>(s.u[b * D + i] - s.u[a * D + i], grad, nua, nub, &out.A[(a * D + i) * D], rb);
        for (int j = 0; j < D; ++j) out.A[(b * D + i) * D + j] += rb[j];
      }
      const double qa = s.P[a] / (sigma[a] * sigma[a]), qb = s.P[b] / (sigma[b] * sigma[b]);
      pt::pressure_gradient_pair<D>(qa + qb, grad, nua, nub, &out.G[a * D], rb);
      for (int k = 0; k < D; ++k) out.G[b * D + k] += rb[k];
      double f[D];
      pt::stress_pair_flux<D>(&s.Z[a * D * D], &s.Z[b * D * D], grad, f);
      pt::stress_divergence_pair<D>(f, nua, nub, &out.F[a * D], rb);
      for (int k = 0; k < D; ++k) out.F[b * D + k] += rb[k];
      for (int X = 0; X < kCharges; ++X) {
        pt::difference_gradient_pair<D>(s.alpha[b * kCharges + X] - s.alpha[a * kCharges + X], grad, nua, nub,
                                        &out.galpha[(a * kCharges + X) * D], rb);
        for (int k = 0; k < D; ++k) out.galpha[(b * kCharges + X) * D + k] += rb[k];
        const pt::DiffusionPair c = pt::diffusion_flux_pair<D>(&s.w[(a * kCharges + X) * D], &s.w[(b * kCharges + X) * D],
                                                               grad, nua, nub);
        out.div[a * kCharges + X] += c.to_a, out.div[b * kCharges + X] += c.to_b;
      }
    }
  return out;
}

/// The formulas written out, row by row over every other particle; `scale` receives the sum of
/// the terms' magnitudes of each value (the round-off scale of a sum with cancellations).
template <int D>
Sums direct_sums(const ParticleSet<D>& s, const std::vector<double>& sigma, Sums& scale) {
  const int n = s.n;
  Sums out(n, D);
  auto add = [](double& sum, double& mag, double term) { sum += term, mag += std::abs(term); };
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      if (b == a) continue;
      double dx[D], g[D];
      for (int k = 0; k < D; ++k) dx[k] = s.x[a * D + k] - s.x[b * D + k];
      const double W = direct_kernel<D>(dx, s.h, g), nub = s.nu[b];
      add(out.sigma[a], scale.sigma[a], nub * W);
      double vdotg = 0.0;
      for (int k = 0; k < D; ++k) vdotg += (s.v[a * D + k] - s.v[b * D + k]) * g[k];
      add(out.rate[a], scale.rate[a], nub * vdotg);
      for (int i = 0; i < D; ++i)
        for (int j = 0; j < D; ++j) {
          const int m = (a * D + i) * D + j;
          add(out.vgrad[m], scale.vgrad[m], nub * (s.v[b * D + i] - s.v[a * D + i]) * g[j]);
          add(out.L[m], scale.L[m], nub * (s.x[b * D + i] - s.x[a * D + i]) * g[j]);
          add(out.A[m], scale.A[m], nub * (s.u[b * D + i] - s.u[a * D + i]) * g[j]);
        }
      const double q = s.P[a] / (sigma[a] * sigma[a]) + s.P[b] / (sigma[b] * sigma[b]);
      for (int i = 0; i < D; ++i) {
        add(out.G[a * D + i], scale.G[a * D + i], nub * q * g[i]);
        double fi = 0.0;
        for (int j = 0; j < D; ++j) fi += (s.Z[(a * D + j) * D + i] + s.Z[(b * D + j) * D + i]) * g[j];
        add(out.F[a * D + i], scale.F[a * D + i], nub * fi);
      }
      for (int X = 0; X < kCharges; ++X) {
        for (int k = 0; k < D; ++k)
          add(out.galpha[(a * kCharges + X) * D + k], scale.galpha[(a * kCharges + X) * D + k],
              nub * (s.alpha[b * kCharges + X] - s.alpha[a * kCharges + X]) * g[k]);
        double fx = 0.0;
        for (int k = 0; k < D; ++k) fx += (s.w[(a * kCharges + X) * D + k] + s.w[(b * kCharges + X) * D + k]) * g[k];
        add(out.div[a * kCharges + X], scale.div[a * kCharges + X], nub * fx);
      }
    }
  return out;
}

/// The largest |got - want| / scale over a field, and the largest |want| (the check must see
/// non-trivial values).
struct Comparison {
  double worst = 0.0, largest = 0.0;
};
Comparison compare(const std::vector<double>& got, const std::vector<double>& want, const std::vector<double>& scale) {
  Comparison c;
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (scale[i] > 0.0) c.worst = std::max(c.worst, std::abs(got[i] - want[i]) / scale[i]);
    else if (got[i] != 0.0) c.worst = 1.0;  // a term where the formula has none
    c.largest = std::max(c.largest, std::abs(want[i]));
  }
  return c;
}

/// sigma*_a = nu_a W(0) + the pair sum (the self term is the engine's, outside the pair function).
template <int D>
std::vector<double> reference_density(const ParticleSet<D>& s) {
  relsph::KernelEvaluator<D, relsph::Cartesian> kernel(s.h, s.h);
  std::vector<double> sigma(s.n);
  for (int a = 0; a < s.n; ++a) {
    sigma[a] = s.nu[a] * kernel.self_value();
    for (int b = 0; b < s.n; ++b) {
      if (b == a) continue;
      double dx[D], g[D];
      for (int k = 0; k < D; ++k) dx[k] = s.x[a * D + k] - s.x[b * D + k];
      sigma[a] += s.nu[b] * direct_kernel<D>(dx, s.h, g);
    }
  }
  return sigma;
}

template <int D>
void run(int n, double h, unsigned seed) {
  const std::string tag = std::to_string(D) + "D, " + std::to_string(n) + " particles: ";
  const ParticleSet<D> s = make_set<D>(n, h, seed);
  const std::vector<double> sigma = reference_density(s);
  int pairs = 0;
  const Sums got = pair_sums(s, sigma, pairs);
  Sums scale(n, D);
  const Sums want = direct_sums(s, sigma, scale);
  check(pairs >= 5 * n, tag + std::to_string(pairs) + " interacting pairs (>= 5 per particle)");

  struct Field {
    const char* name;
    const std::vector<double> Sums::*member;
  };
  const Field fields[] = {{"sigma* = sum nu_b W_ab", &Sums::sigma},
                          {"d sigma*/dtau = sum nu_b (v_a - v_b).grad W_ab", &Sums::rate},
                          {"velocity gradient sum nu_b (v_b - v_a)^i grad_j W_ab", &Sums::vgrad},
                          {"correction L = sum nu_b (x_b - x_a)^i grad_j W_ab", &Sums::L},
                          {"correction A = sum nu_b (u_b - u_a)^i grad_j W_ab", &Sums::A},
                          {"pressure force sum nu_b (P_a/sigma_a^2 + P_b/sigma_b^2) grad W_ab", &Sums::G},
                          {"stress divergence sum nu_b (Z_a + Z_b)^{ji} grad_j W_ab", &Sums::F},
                          {"grad(mu/T) sum nu_b (alpha_b - alpha_a) grad W_ab", &Sums::galpha},
                          {"current divergence sum nu_b (w_a + w_b).grad W_ab", &Sums::div}};
  for (const Field& f : fields) {
    const Comparison c = compare(got.*(f.member), want.*(f.member), scale.*(f.member));
    check(c.worst <= kTolerance && c.largest > 1e-3,
          tag + f.name + " = the direct sum (" + num(c.worst) + " of the terms, largest " + num(c.largest) + ")");
  }

  // Momentum and charge: the force terms' pair sums cancel, sum_a nu_a F_a = 0 to round-off.
  auto weighted_total = [&](const std::vector<double>& field, int width, int component, double& magnitude) {
    double total = 0.0;
    magnitude = 0.0;
    for (int a = 0; a < n; ++a) {
      total += s.nu[a] * field[a * width + component];
      magnitude += std::abs(s.nu[a] * field[a * width + component]);
    }
    return total;
  };
  double worst_momentum = 0.0, worst_charge = 0.0, magnitude = 0.0;
  for (int k = 0; k < D; ++k) {
    worst_momentum = std::max(worst_momentum, std::abs(weighted_total(got.G, D, k, magnitude)) / magnitude);
    worst_momentum = std::max(worst_momentum, std::abs(weighted_total(got.F, D, k, magnitude)) / magnitude);
  }
  for (int X = 0; X < kCharges; ++X)
    worst_charge = std::max(worst_charge, std::abs(weighted_total(got.div, kCharges, X, magnitude)) / magnitude);
  check(worst_momentum < 1e-14, tag + "pressure and stress pair sums conserve momentum (" + num(worst_momentum) + ")");
  check(worst_charge < 1e-14, tag + "the current divergence conserves each charge (" + num(worst_charge) + ")");

  // Ideal energy: sum_a nu_a v_a.G_a = sum_a nu_a (P_a/sigma_a^2) d sigma*_a/dtau.
  double work = 0.0, compression = 0.0, work_mag = 0.0;
  for (int a = 0; a < n; ++a) {
    for (int k = 0; k < D; ++k) {
      work += s.nu[a] * s.v[a * D + k] * got.G[a * D + k];
      work_mag += std::abs(s.nu[a] * s.v[a * D + k] * got.G[a * D + k]);
    }
    compression += s.nu[a] * s.P[a] / (sigma[a] * sigma[a]) * got.rate[a];
  }
  check(std::abs(work - compression) <= kTolerance * work_mag && std::abs(work) > 1e-3 * work_mag,
        tag + "pressure work = P/sigma*^2-weighted d sigma*/dtau (" + num(std::abs(work - compression) / work_mag) + ")");

  // Viscous energy: sum_a nu_a v_a.F_a = -sum_a nu_a Z_a^{ji} (sum_b nu_b (v_b - v_a)^i grad_j W_ab).
  double stress_work = 0.0, production = 0.0, stress_mag = 0.0;
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < D; ++i) {
      stress_work += s.nu[a] * s.v[a * D + i] * got.F[a * D + i];
      stress_mag += std::abs(s.nu[a] * s.v[a * D + i] * got.F[a * D + i]);
      for (int j = 0; j < D; ++j) production += s.nu[a] * s.Z[(a * D + j) * D + i] * got.vgrad[(a * D + i) * D + j];
    }
  }
  check(std::abs(stress_work + production) <= kTolerance * stress_mag && std::abs(stress_work) > 1e-3 * stress_mag,
        tag + "stress work = -Z-weighted velocity gradient (" + num(std::abs(stress_work + production) / stress_mag) + ")");

  // Diffusion: sum_a nu_a alpha_a (div w)_a = -sum_a nu_a w_a.grad(alpha)_a, per charge.
  double worst_adjoint = 0.0;
  for (int X = 0; X < kCharges; ++X) {
    double lhs = 0.0, rhs = 0.0, mag = 0.0;
    for (int a = 0; a < n; ++a) {
      lhs += s.nu[a] * s.alpha[a * kCharges + X] * got.div[a * kCharges + X];
      mag += std::abs(s.nu[a] * s.alpha[a * kCharges + X] * got.div[a * kCharges + X]);
      for (int k = 0; k < D; ++k) rhs += s.nu[a] * s.w[(a * kCharges + X) * D + k] * got.galpha[(a * kCharges + X) * D + k];
    }
    worst_adjoint = std::max(worst_adjoint, std::abs(lhs + rhs) / mag);
  }
  check(worst_adjoint <= kTolerance, tag + "current divergence = -adjoint of grad(mu/T) (" + num(worst_adjoint) + ")");

  // d sigma*/dtau is the rate of sigma* as the particles move with v: a central difference.
  {
    const double eps = 1e-5;
    ParticleSet<D> plus = s, minus = s;
    for (int m = 0; m < n * D; ++m) plus.x[m] += eps * s.v[m], minus.x[m] -= eps * s.v[m];
    const std::vector<double> sp = reference_density(plus), sm = reference_density(minus);
    double worst = 0.0, largest = 0.0;
    for (int a = 0; a < n; ++a) {
      worst = std::max(worst, std::abs((sp[a] - sm[a]) / (2.0 * eps) - got.rate[a]) / scale.rate[a]);
      largest = std::max(largest, std::abs(got.rate[a]));
    }
    check(worst < 1e-7 && largest > 1e-2, tag + "d sigma*/dtau = the finite-difference rate of sigma* (" + num(worst) + ")");
  }

  // A uniform flow: d sigma*/dtau and the velocity gradient vanish exactly.
  {
    ParticleSet<D> uniform = s;
    for (int a = 0; a < n; ++a)
      for (int k = 0; k < D; ++k) uniform.v[a * D + k] = s.v[k];
    int p = 0;
    const Sums u = pair_sums(uniform, sigma, p);
    double largest = 0.0;
    for (double r : u.rate) largest = std::max(largest, std::abs(r));
    for (double g : u.vgrad) largest = std::max(largest, std::abs(g));
    check(largest == 0.0, tag + "uniform velocity: d sigma*/dtau = grad v = 0 exactly");
  }

  // A linear field u = c + M x: the corrected gradient A L^{-1} is M (§5.6) wherever L is well
  // conditioned, while the plain difference form A/sigma* is not.
  {
    ParticleSet<D> linear = s;
    Eigen::Matrix<double, D, D> M;
    std::mt19937_64 rng(seed + 1);
    std::uniform_real_distribution<double> sym(-1.0, 1.0);
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) M(i, j) = sym(rng);
    for (int a = 0; a < n; ++a)
      for (int i = 0; i < D; ++i) {
        linear.u[a * D + i] = 0.3 * (i + 1);
        for (int j = 0; j < D; ++j) linear.u[a * D + i] += M(i, j) * s.x[a * D + j];
      }
    int p = 0;
    const Sums lin = pair_sums(linear, sigma, p);
    int used = 0;
    double worst = 0.0, plain = 0.0;
    for (int a = 0; a < n; ++a) {
      Eigen::Matrix<double, D, D> A, L;
      for (int i = 0; i < D; ++i)
        for (int j = 0; j < D; ++j) {
          A(i, j) = lin.A[(a * D + i) * D + j];
          L(i, j) = lin.L[(a * D + i) * D + j] / sigma[a];
        }
      if (L.determinant() < 0.5) continue;  // an edge particle: the engine keeps the plain form there
      ++used;
      const Eigen::Matrix<double, D, D> G = A * L.inverse() / sigma[a];
      worst = std::max(worst, (G - M).cwiseAbs().maxCoeff() / M.cwiseAbs().maxCoeff());
      plain = std::max(plain, (A / sigma[a] - M).cwiseAbs().maxCoeff() / M.cwiseAbs().maxCoeff());
    }
    check(used >= 10 && worst < 1e-12 && plain > 1e-3,
          tag + "corrected gradient exact for a linear field on " + std::to_string(used) + " particles (" + num(worst) +
              "; plain form " + num(plain) + ")");
  }
}


/// sph.adaptive_h and sph.gradient_deconvolution pair terms (kernel_scale_derivative.hpp,
/// smoothing_residual.hpp) on the same kind of set.
template <int D>
void run_smoothing(int n, double h, unsigned seed) {
  const std::string tag = std::to_string(D) + "D, " + std::to_string(n) + " particles: ";
  const ParticleSet<D> s = make_set<D>(n, h, seed);
  const std::vector<double> sigma = reference_density(s);
  relsph::KernelEvaluator<D, relsph::Cartesian> kernel(h, h);
  // W' summed with both rows (each pair once, a common factor s = 1) = d/ds of sum_b nu_b W(x_ab; s h)
  std::vector<double> dsig(n, 0.0), direct_ds(n, 0.0), mag(n, 0.0);
  constexpr int F = D * D;
  std::vector<double> G(n * F), R(n * F, 0.0), m1(n * D, 0.0), Rd(n * F, 0.0), m1d(n * D, 0.0), Rmag(n * F, 0.0),
      mmag(n * D, 0.0);
  Eigen::Matrix<double, D, D> M;
  std::mt19937_64 rng(seed + 7);
  std::uniform_real_distribution<double> sym(-1.0, 1.0);
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) M(i, j) = sym(rng);
  for (int a = 0; a < n; ++a)  // a linear field G = c + M x, per component m = i * D + j: M(i, j) * x_j + c
    for (int m = 0; m < F; ++m) G[a * F + m] = 0.1 * m + M(m / D, m % D) * s.x[a * D + m % D];
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      double dx[D], grad[D], W;
      for (int k = 0; k < D; ++k) dx[k] = s.x[a * D + k] - s.x[b * D + k];
      if (!kernel.evaluate(dx, W, grad)) continue;
      const double dW = pt::kernel_scale_derivative<D>(W, dx, grad, 1.0);
      dsig[a] += s.nu[b] * dW, dsig[b] += s.nu[a] * dW;
      const double Va = s.nu[a] / sigma[a], Vb = s.nu[b] / sigma[b];
      double diff[F], row_b[F], mb[D];
      for (int m = 0; m < F; ++m) diff[m] = G[b * F + m] - G[a * F + m];
      pt::smoothing_residual_pair<F>(W, Va, Vb, diff, &R[a * F], row_b);
      for (int m = 0; m < F; ++m) R[b * F + m] += row_b[m];
      pt::first_moment_pair<D>(W, Va, Vb, dx, &m1[a * D], mb);
      for (int k = 0; k < D; ++k) m1[b * D + k] += mb[k];
    }
  const double eps = 1e-5;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      if (b == a) continue;
      double dx[D], g[D];
      for (int k = 0; k < D; ++k) dx[k] = s.x[a * D + k] - s.x[b * D + k];
      const double Wp = direct_kernel<D>(dx, h * (1.0 + eps), g), Wm = direct_kernel<D>(dx, h * (1.0 - eps), g);
      direct_ds[a] += s.nu[b] * (Wp - Wm) / (2.0 * eps);
      mag[a] += std::abs(s.nu[b] * (Wp + Wm) / 2.0);
      const double W = direct_kernel<D>(dx, h, g), Vb = s.nu[b] / sigma[b];
      for (int m = 0; m < F; ++m) {
        Rd[a * F + m] += Vb * W * (G[b * F + m] - G[a * F + m]);
        Rmag[a * F + m] += std::abs(Vb * W * (G[b * F + m] - G[a * F + m]));
      }
      for (int k = 0; k < D; ++k) {
        m1d[a * D + k] += Vb * W * (s.x[b * D + k] - s.x[a * D + k]);
        mmag[a * D + k] += std::abs(Vb * W * (s.x[b * D + k] - s.x[a * D + k]));
      }
    }
  double worst = 0.0, largest = 0.0;
  for (int a = 0; a < n; ++a) {
    worst = std::max(worst, std::abs(dsig[a] - direct_ds[a]) / (D * mag[a]));
    largest = std::max(largest, std::abs(dsig[a]));
  }
  check(worst < 1e-7 && largest > 1.0, tag + "kernel scale derivative W' = d sigma*/ds, a finite difference (" + num(worst) + ")");
  const Comparison cr = compare(R, Rd, Rmag), cm = compare(m1, m1d, mmag);
  check(cr.worst <= kTolerance && cr.largest > 1e-3, tag + "smoothing residual = the direct sum sum V_b W_ab (G_b - G_a) (" + num(cr.worst) + ")");
  check(cm.worst <= kTolerance && cm.largest > 1e-3, tag + "first moment = the direct sum sum V_b W_ab (x_b - x_a) (" + num(cm.worst) + ")");
  // sum_a V_a R_a = 0 and sum_a V_a m1_a = 0 (each pair's two terms cancel); R = M m1 for the linear G
  double total = 0.0, total_mag = 0.0, linear = 0.0;
  for (int a = 0; a < n; ++a) {
    const double Va = s.nu[a] / sigma[a];
    for (int m = 0; m < F; ++m) total += Va * R[a * F + m], total_mag += std::abs(Va * R[a * F + m]);
    for (int m = 0; m < F; ++m) {
      const double want = M(m / D, m % D) * m1[a * D + m % D];
      linear = std::max(linear, std::abs(R[a * F + m] - want) / Rmag[a * F + m]);
    }
  }
  check(std::abs(total) < 1e-14 * total_mag, tag + "smoothing residual pair terms cancel, sum V_a R_a = 0 (" + num(std::abs(total) / total_mag) + ")");
  check(linear <= kTolerance, tag + "linear field: residual = M . first moment (" + num(linear) + ")");
}

/// The shock pair viscosity (shock_viscosity.hpp) on random pairs: the formula of docs/physics.md
/// §5.9 written out with the unit separation e_ab, symmetry, zero for receding pairs, heating >= 0.
template <int D>
void run_shock(int eta_axis, unsigned seed) {
  const std::string tag = std::to_string(D) + "D" + (eta_axis >= 0 ? " (eta axis)" : "") + ": ";
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  const double tau = 1.7, J = 1.7;
  const pt::ShockCoefficients sc{1.0, 2.0, 0.3};
  auto particle = [&]() {
    pt::ShockParticle p{0.2 + unit(rng), 0.3 + 0.2 * unit(rng), 0.5 + unit(rng), 0.5 + unit(rng), 0.2 + unit(rng),
                        0.6 + unit(rng), 0.5 + unit(rng), {}, {}};
    for (int k = 0; k < D; ++k) p.v[k] = 0.5 / std::sqrt(double(D)) * sym(rng), p.u[k] = 1.5 * sym(rng);
    return p;
  };
  int approaching = 0, receding = 0;
  double worst = 0.0, asym = 0.0, least_heat = 1.0, largest = 0.0;
  bool zero_when_receding = true, symmetric = true;
  for (int t = 0; t < 2000; ++t) {
    const pt::ShockParticle pa = particle(), pb = particle();
    double dx[D], gt[D], mdx[D], mgt[D], e[D], r2 = 0.0;
    const double slope = -(0.5 + unit(rng));  // grad_a W = slope e_ab (tetrad), slope < 0: W falls with r
    for (int k = 0; k < D; ++k) dx[k] = 0.3 * sym(rng);
    for (int k = 0; k < D; ++k) {
      const double d = dx[k] * (k == eta_axis ? tau : 1.0);
      e[k] = d, r2 += d * d;
    }
    for (int k = 0; k < D; ++k) e[k] /= std::sqrt(r2), gt[k] = slope * e[k], mdx[k] = -dx[k], mgt[k] = -gt[k];
    const pt::ShockPair ab = pt::shock_pair_dissipation<D>(pa, pb, dx, gt, eta_axis, tau, J, sc);
    const pt::ShockPair ba = pt::shock_pair_dissipation<D>(pb, pa, mdx, mgt, eta_axis, tau, J, sc);
    // the formula, with tetrad velocities dv = (v_a - v_b) (eta: tau d eta/dtau)
    // (and the magnitudes of the sums' terms: the round-off scale where they cancel)
    double w = 0.0, dve = 0.0, vg = 0.0, g2 = 0.0, w_mag = 0.0, dve_mag = 0.0, vg_mag = 0.0;
    for (int k = 0; k < D; ++k) {
      const double scale = k == eta_axis ? tau : 1.0;
      w += (pa.u[k] - pb.u[k]) * e[k], w_mag += std::abs((pa.u[k] - pb.u[k]) * e[k]);
      dve += (pa.v[k] - pb.v[k]) * scale * e[k], dve_mag += std::abs((pa.v[k] - pb.v[k]) * scale * e[k]);
      vg += (pa.v[k] - pb.v[k]) * scale * gt[k], vg_mag += std::abs((pa.v[k] - pb.v[k]) * scale * gt[k]);
      g2 += gt[k] * gt[k];
    }
    const double Pi_scale = (pa.alpha + pb.alpha) / 4.0 * (pa.cs + pb.cs + sc.beta * dve_mag) * w_mag * (pa.ws + pb.ws) / 2.0;
    double Pi = 0.0;
    if (w < 0.0 && vg > 0.0) {
      ++approaching;
      const double vsig = pa.cs + pb.cs + sc.beta * std::abs(dve);
      Pi = (pa.alpha + pb.alpha) / 4.0 * vsig * std::abs(w) * (pa.ws + pb.ws) / 2.0;
    } else {
      ++receding;
      zero_when_receding = zero_when_receding && ab.Pi == 0.0 && ab.signal == 0.0;
    }
    const double epsa = pa.spec, epsb = pb.spec;
    const double vc = std::sqrt(std::abs(pa.pressure - pb.pressure) / ((pa.energy + pa.pressure + pb.energy + pb.pressure) / 2.0));
    const double conduct = 2.0 * sc.conductivity * (pa.alpha + pb.alpha) / (2.0 * sc.alpha) * vc * 4.0 * epsa * epsb /
                           ((epsa + epsb) * (epsa + epsb)) * (epsb - epsa) * std::sqrt(g2) / (J * (pa.sigma + pb.sigma) / 2.0);
    worst = std::max(worst, std::abs(ab.Pi - Pi) / Pi_scale);
    worst = std::max(worst, std::abs(ab.vg - vg) / vg_mag);
    const double conduct_scale = std::abs(conduct) * (epsa + epsb) / std::abs(epsb - epsa) * (pa.pressure + pb.pressure) /
                                 std::abs(pa.pressure - pb.pressure);
    worst = std::max(worst, std::abs(ab.conduct - conduct) / conduct_scale);
    largest = std::max(largest, ab.Pi);
    symmetric = symmetric && ab.Pi == ba.Pi && ab.vg == ba.vg && ab.signal == ba.signal;
    asym = std::max(asym, std::abs(ab.conduct + ba.conduct) / std::abs(ab.conduct));
    least_heat = std::min(least_heat, ab.Pi * ab.vg);
  }
  check(approaching > 100 && receding > 100 && worst <= kTolerance && largest > 0.1,
        tag + std::to_string(approaching) + " approaching pairs: Pi_ab, vg and the conducted heat = the formulas (" + num(worst) + ")");
  check(zero_when_receding, tag + "receding pairs: Pi_ab = 0, no signal");
  check(symmetric, tag + "Pi_ab, vg and the signal are the same for (b, a), bit for bit");
  check(asym < 1e-15 && least_heat >= 0.0, tag + "conducted heat antisymmetric (" + num(asym) + "), heating Pi vg >= 0");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SCRATCH_DIR\n", argv[0]);
    return 2;
  }
  // about 20-30 neighbours within 2h in the unit box
  run<1>(60, 0.09, 11u);
  run<2>(120, 0.13, 12u);
  run<3>(200, 0.17, 13u);
  run_smoothing<1>(60, 0.09, 21u);
  run_smoothing<2>(120, 0.13, 22u);
  run_smoothing<3>(200, 0.17, 23u);
  run_shock<1>(-1, 31u);
  run_shock<1>(0, 32u);
  run_shock<2>(-1, 33u);
  run_shock<3>(-1, 34u);
  run_shock<3>(2, 35u);
  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "OK", failures);
  return failures;
}
