#pragma once
/// SPH smoothing kernels: stateless definitions plus a coordinate-aware evaluator.
#include <algorithm>
#include <cmath>

#include "relsph/coordinates.hpp"
#include "relsph/units.hpp"

namespace relsph {

/// Cubic spline (M4) kernel with compact support 2h, q = r/h (docs/physics.md §5.1, Monaghan 1992):
///   W = C_D [(2-q)^3 - 4(1-q)^3] for q < 1,  C_D (2-q)^3 for 1 <= q < 2,  0 beyond;
///   C_1 = 1/(6h), C_2 = 5/(14 pi h^2), C_3 = 1/(4 pi h^3), so that the integral of W is 1.
struct CubicSpline {
  static constexpr double support = 2.0;  ///< support radius in units of h

  /// C_D h^D (the dimensionless part of the normalisation).
  template <int D>
  static constexpr double norm() {
    static_assert(D >= 1 && D <= 3, "kernel dimension must be 1, 2 or 3");
    if constexpr (D == 1) return 1.0 / 6.0;
    if constexpr (D == 2) return 5.0 / (14.0 * units::pi);
    return 1.0 / (4.0 * units::pi);
  }

  static double f(double q) {
    if (q >= 2.0) return 0.0;
    const double a = 2.0 - q;
    double value = a * a * a;
    if (q < 1.0) {
      const double b = 1.0 - q;
      value -= 4.0 * b * b * b;
    }
    return value;
  }

  /// f(q) and df/dq together (the pair loops need both). Branch-free: with a = max(2 - q, 0)
  /// and b = max(1 - q, 0) both pieces are one formula, f = a^3 - 4 b^3, f' = 12 b^2 - 3 a^2
  /// (q < 1 holds for a fifth of the pairs, at random: a branch on it is mispredicted often).
  static void f_df(double q, double& value, double& slope) {
    const double a = q < 2.0 ? 2.0 - q : 0.0, b = q < 1.0 ? 1.0 - q : 0.0;  // selects, not branches
    const double a2 = a * a, b2 = b * b;
    value = a2 * a - 4.0 * (b2 * b);
    slope = 12.0 * b2 - 3.0 * a2;
  }

  /// df/dq.
  static double df(double q) {
    if (q >= 2.0) return 0.0;
    if (q < 1.0) return q * (9.0 * q - 12.0);
    const double a = 2.0 - q;
    return -3.0 * a * a;
  }
};

/// W and grad_a W for a pair separated by the coordinate vector dx = x_a - x_b, for the
/// coordinates' geometry: isotropic D-dimensional kernel with h in Cartesian and in Milne
/// (2+1)D (x, y); 1D kernel in eta_s with h_eta in Milne (1+1)D; in Milne (3+1)D the
/// factorised form W_2D(|dx_perp|; h) W_1D(|d eta|; h_eta), normalised in dx dy d eta.
template <int D, class Coords, class Def = CubicSpline>
class KernelEvaluator {
 public:
  KernelEvaluator(double h, double h_eta) : inv_h_(1.0 / h), inv_h_eta_(1.0 / h_eta) {
    if constexpr (factorised) {
      norm_perp_ = Def::template norm<2>() * inv_h_ * inv_h_;
      norm_eta_ = Def::template norm<1>() * inv_h_eta_;
    } else {
      const double inv = eta_only ? inv_h_eta_ : inv_h_;
      norm_ = Def::template norm<D>() * std::pow(inv, D);
    }
  }

  static constexpr bool factorised = Geometry<D, Coords>::eta_axis == 2;
  static constexpr bool eta_only = Geometry<D, Coords>::eta_axis == 0;

  /// Number of gradient factors per pair (see factors()).
  static constexpr int gradient_factors = factorised ? 2 : 1;

  /// W and the pair's gradient factors, from which grad_a W_ab = gradient(dx, factors):
  ///   isotropic:   grad = g dx,                 g = C f'(q) / (h^2 q)
  ///   factorised:  grad_perp = g_perp dx_perp,  grad_eta = sign(d eta) g_eta.
  /// The factors are symmetric under a <-> b (they depend on |dx| only), so a later pair pass
  /// may rebuild the gradient from stored factors and keep exact pair antisymmetry.
  /// Returns false (W = factors = 0) outside the support.
  /// Branch-free (the pair loops evaluate it for blocks of pairs in vectorised loops, see
  /// factors_block): outside the support f = f' = 0 by themselves, and at q = 0 f' = 0.
  bool factors(const double* dx, double& W, double* g) const {
    constexpr double R = Def::support;
    if constexpr (factorised) {
      const double rp2 = dx[0] * dx[0] + dx[1] * dx[1];
      factorised_terms(rp2, dx[2], inv_h_, inv_h_eta_, norm_perp_, norm_eta_, W, g[0], g[1]);
      return rp2 * inv_h_ * inv_h_ < R * R && std::abs(dx[2]) * inv_h_eta_ < R;
    } else {
      const double inv = eta_only ? inv_h_eta_ : inv_h_;
      double r2 = 0.0;
      for (int k = 0; k < D; ++k) r2 += dx[k] * dx[k];
      isotropic_terms(r2, inv, norm_, W, g[0]);
      return r2 * inv * inv < R * R;
    }
  }

  /// factors() for m pairs at once, separations dx[k][t] (t < m <= Block): the same operations
  /// (so the same values, bit for bit) in one loop the compiler vectorises.
  template <int Block>
  void factors_block(int m, const double (&dx)[D][Block], double (&W)[Block],
                     double (&g)[gradient_factors][Block]) const {
    if constexpr (factorised) {
      const double inv = inv_h_, inv_eta = inv_h_eta_, norm_perp = norm_perp_, norm_eta = norm_eta_;
#pragma omp simd
      for (int t = 0; t < m; ++t)
        factorised_terms(dx[0][t] * dx[0][t] + dx[1][t] * dx[1][t], dx[2][t], inv, inv_eta, norm_perp, norm_eta, W[t],
                         g[0][t], g[1][t]);
    } else {
      const double inv = eta_only ? inv_h_eta_ : inv_h_, norm = norm_;
#pragma omp simd
      for (int t = 0; t < m; ++t) {
        double r2 = 0.0;
        for (int k = 0; k < D; ++k) r2 += dx[k][t] * dx[k][t];
        isotropic_terms(r2, inv, norm, W[t], g[0][t]);
      }
    }
  }

  /// factors_block() with every smoothing length of pair t multiplied by s[t] (sph.adaptive_h,
  /// s = (s_a + s_b)/2, symmetric in a, b): W(dx; s h) = W(dx/s; h)/s^D, the same shape on every
  /// axis. s = 1 gives the bits of factors_block() (1/1 = 1 and x * 1 = x exactly).
  template <int Block>
  void factors_block_scaled(int m, const double (&dx)[D][Block], const double* s, double (&W)[Block],
                            double (&g)[gradient_factors][Block]) const {
    if constexpr (factorised) {
      const double inv = inv_h_, inv_eta = inv_h_eta_, norm_perp = norm_perp_, norm_eta = norm_eta_;
#pragma omp simd
      for (int t = 0; t < m; ++t) {
        const double r = 1.0 / s[t];
        factorised_terms(dx[0][t] * dx[0][t] + dx[1][t] * dx[1][t], dx[2][t], inv * r, inv_eta * r,
                         norm_perp * (r * r), norm_eta * r, W[t], g[0][t], g[1][t]);
      }
    } else {
      const double inv = eta_only ? inv_h_eta_ : inv_h_, norm = norm_;
#pragma omp simd
      for (int t = 0; t < m; ++t) {
        const double r = 1.0 / s[t];
        double r2 = 0.0;
        for (int k = 0; k < D; ++k) r2 += dx[k][t] * dx[k][t];
        isotropic_terms(r2, inv * r, norm * power_of(r), W[t], g[0][t]);
      }
    }
  }

  /// gradient_at() with the pair's smoothing lengths multiplied by s (factors_block_scaled,
  /// bit for bit).
  void gradient_at_scaled(const double* dx, double s, double* grad) const {
    double dxb[D][1], W[1], g[gradient_factors][1];
    for (int k = 0; k < D; ++k) dxb[k][0] = dx[k];
    factors_block_scaled<1>(1, dxb, &s, W, g);
    double gt[gradient_factors];
    for (int f = 0; f < gradient_factors; ++f) gt[f] = g[f][0];
    gradient(dx, gt, grad);
  }

  /// W(0) of a particle whose smoothing lengths are s times the configured ones.
  double self_value_scaled(double s) const {
    const double r = 1.0 / s;
    if constexpr (factorised) return norm_perp_ * (r * r) * Def::f(0.0) * (norm_eta_ * r) * Def::f(0.0);
    return norm_ * power_of(r) * Def::f(0.0);
  }

  /// grad_a W_ab from the separation and the pair's gradient factors.
  template <class Real>
  static void gradient(const double* dx, const Real* g, double* grad) {
    if constexpr (factorised) {
      const double gp = g[0], ge = g[1];
      grad[0] = gp * dx[0];
      grad[1] = gp * dx[1];
      grad[2] = dx[2] > 0.0 ? ge : (dx[2] < 0.0 ? -ge : 0.0);
    } else {
      const double gg = g[0];
      for (int k = 0; k < D; ++k) grad[k] = gg * dx[k];
    }
  }

  /// grad_a W_ab recomputed from the separation: bit for bit what factors() and gradient()
  /// give in the density pass for the same dx (the same operations), so the later pair passes
  /// need no stored factors and keep the pair antisymmetry and the adjointness of the density
  /// and force passes exactly.
  void gradient_at(const double* dx, double* grad) const {
    double W, g[gradient_factors];
    factors(dx, W, g);
    gradient(dx, g, grad);
  }

  /// W and grad_a W_ab; returns false (W = grad = 0) outside the support.
  bool evaluate(const double* dx, double& W, double* grad) const {
    double g[gradient_factors];
    const bool inside = factors(dx, W, g);
    gradient(dx, g, grad);
    return inside;
  }

  /// W and g of an isotropic kernel at squared distance r2 (g = C f'(q) / (h^2 q)).
  static void isotropic_terms(double r2, double inv, double norm, double& W, double& g) {
    const double q = std::sqrt(r2 * inv * inv);
    double f, df;
    Def::f_df(q, f, df);
    W = norm * f;
    g = norm * df * inv * inv / (q > 0.0 ? q : 1.0);
  }
  /// W and the two factors of the factorised (3+1)D Milne kernel.
  static void factorised_terms(double rp2, double deta, double inv, double inv_eta, double norm_perp,
                               double norm_eta, double& W, double& g_perp, double& g_eta) {
    const double qp = std::sqrt(rp2 * inv * inv);
    const double qe = std::abs(deta) * inv_eta;
    double fp, dfp, fe, dfe;
    Def::f_df(qp, fp, dfp);
    Def::f_df(qe, fe, dfe);
    const double wp = norm_perp * fp, we = norm_eta * fe;
    W = wp * we;
    // d W_2D/dx = C_2 f'(q) (1/h) dx/r = C_2 f'(q) dx / (h^2 q)
    g_perp = norm_perp * dfp * inv * inv / (qp > 0.0 ? qp : 1.0) * we;
    g_eta = norm_eta * dfe * inv_eta * wp;
  }

  /// W(0): the self contribution to density sums.
  double self_value() const {
    if constexpr (factorised) return norm_perp_ * Def::f(0.0) * norm_eta_ * Def::f(0.0);
    return norm_ * Def::f(0.0);
  }

 private:
  /// r^D (the kernel's dimension: (1+1)D Milne 1, factorised (3+1)D 3).
  static double power_of(double r) {
    if constexpr (D == 1) return r;
    if constexpr (D == 2) return r * r;
    return r * r * r;
  }
  double inv_h_, inv_h_eta_;
  double norm_ = 0.0, norm_perp_ = 0.0, norm_eta_ = 0.0;
};

}  // namespace relsph
