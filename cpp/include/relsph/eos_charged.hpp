#pragma once
/// Equations of state with three conserved charges (B, S, Q): the common interface.
///
/// Every family (eos_conformal.hpp, eos_conformal_diagonal.hpp, eos_tanh_conformal.hpp,
/// eos_lattice.hpp, and the fallback chain eos_ladder.hpp) is a const, thread-safe value type with
///   PressureDerivatives derivatives(T, mu)        p and its first and second derivatives
///   ChargedThermo from_temperature_mu(T, mu)      forward
///   InversionResult from_densities(e, n, guess)   (e, n_B, n_S, n_Q) -> (T, mu_B, mu_S, mu_Q)
///   InversionResult from_entropy_densities(s, n, guess)
///   bool in_domain(T, mu)                         where the EoS is trusted
/// Internal units (units.hpp): T, mu in 1/fm; e, p in 1/fm^4; s, n in 1/fm^3. Charge order
/// B, S, Q everywhere. The variables of the pressure are v = (T, mu_B, mu_S, mu_Q).
///
/// Everything follows from p(T, mu) (thermodynamic consistency by construction):
///   s = dp/dT, n_X = dp/dmu_X, e = T s + sum_X mu_X n_X - p,
///   c_s^2 = (dp/de)_{s/n} = (dp/de)_n + sum_X n_X/(e + p) (dp/dn_X)_e,
/// where (dp/de)_n and (dp/dn_X)_e follow from the 4x4 Jacobian J = d(e, n)/d(T, mu):
///   (dp/de, dp/dn_X) = (s, n_X) J^{-1}.
#include <cmath>

namespace relsph {

/// Thermodynamic state with charges (internal units).
struct ChargedThermo {
  double T = 0.0;               ///< temperature [1/fm]
  double mu[3] = {0, 0, 0};     ///< chemical potentials mu_B, mu_S, mu_Q [1/fm]
  double p = 0.0;               ///< pressure [1/fm^4]
  double e = 0.0;               ///< energy density [1/fm^4]
  double s = 0.0;               ///< entropy density [1/fm^3]
  double n[3] = {0, 0, 0};      ///< charge densities n_B, n_S, n_Q [1/fm^3]
  double cs2 = 0.0;             ///< speed of sound squared at fixed s/n_X
  double dp_de = 0.0;           ///< (dp/de) at fixed n_B, n_S, n_Q (dimensionless)
  double dp_dn[3] = {0, 0, 0};  ///< (dp/dn_X) at fixed e and the other n [1/fm]
};

/// Outcome of one inversion.
///  Ok            converged, and the solution lies in the EoS's domain;
///  NotConverged  the solvers did not reach the tolerance (thermo: best finite iterate);
///  OutsideDomain a solution exists but lies outside the domain (thermo: that solution), or the
///                densities need a state outside the tabulated/allowed range (thermo: best iterate);
///  Invalid       non-finite input, e <= 0 or s <= 0 (thermo: all zero).
enum class InversionStatus { Ok = 0, NotConverged = 1, OutsideDomain = 2, Invalid = 3 };

inline const char* to_string(InversionStatus s) {
  switch (s) {
    case InversionStatus::Ok: return "ok";
    case InversionStatus::NotConverged: return "not_converged";
    case InversionStatus::OutsideDomain: return "outside_domain";
    case InversionStatus::Invalid: return "invalid";
  }
  return "unknown";
}

struct InversionResult {
  ChargedThermo thermo;
  InversionStatus status = InversionStatus::Invalid;
  int iterations = 0;  ///< pressure evaluations used (0 for closed forms)
  int rung = 0;        ///< which rung of an EoSLadder served the point (0 for a single EoS)
  /// false: thermo is not a state of the family at the target (no bracket in the family's T
  /// range, or a forward evaluation beyond its table): such a result is never used by the fluid.
  bool in_range = true;
};

/// p(T, mu) with its gradient and Hessian in v = (T, mu_B, mu_S, mu_Q).
/// g = (s, n_B, n_S, n_Q); h[a][b] = d^2 p/dv_a dv_b (symmetric; units 1/fm^2).
struct PressureDerivatives {
  double p = 0.0;
  double g[4] = {0, 0, 0, 0};
  double h[4][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
};

namespace eos_detail {

/// Solve A x = b (4x4, partial pivoting). A and b are overwritten. False if singular.
inline bool solve4(double A[4][4], double b[4], double x[4]) {
  int perm[4] = {0, 1, 2, 3};
  double scale = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) scale = std::fmax(scale, std::fabs(A[i][j]));
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  for (int k = 0; k < 4; ++k) {
    int piv = k;
    for (int i = k + 1; i < 4; ++i)
      if (std::fabs(A[perm[i]][k]) > std::fabs(A[perm[piv]][k])) piv = i;
    const int tmp = perm[k];
    perm[k] = perm[piv];
    perm[piv] = tmp;
    const double pivot = A[perm[k]][k];
    if (!(std::fabs(pivot) > 1e-300 * scale)) return false;
    for (int i = k + 1; i < 4; ++i) {
      const double f = A[perm[i]][k] / pivot;
      if (f == 0.0) continue;
      for (int j = k; j < 4; ++j) A[perm[i]][j] -= f * A[perm[k]][j];
      b[perm[i]] -= f * b[perm[k]];
    }
  }
  for (int k = 3; k >= 0; --k) {
    double sum = b[perm[k]];
    for (int j = k + 1; j < 4; ++j) sum -= A[perm[k]][j] * x[j];
    x[k] = sum / A[perm[k]][k];
  }
  for (int k = 0; k < 4; ++k)
    if (!std::isfinite(x[k])) return false;
  return true;
}

/// J = d(e, n_B, n_S, n_Q)/d(T, mu_B, mu_S, mu_Q) from the Hessian:
/// de/dv_b = T h[0][b] + sum_X mu_X h[1+X][b];  dn_X/dv_b = h[1+X][b].
inline void energy_jacobian(double T, const double (&mu)[3], const PressureDerivatives& d, double J[4][4]) {
  for (int b = 0; b < 4; ++b) {
    J[0][b] = T * d.h[0][b] + mu[0] * d.h[1][b] + mu[1] * d.h[2][b] + mu[2] * d.h[3][b];
    for (int X = 0; X < 3; ++X) J[1 + X][b] = d.h[1 + X][b];
  }
}

}  // namespace eos_detail

/// Assemble the thermodynamic state from p and its derivatives (generic; any family).
inline ChargedThermo thermo_from_derivatives(double T, const double (&mu)[3], const PressureDerivatives& d) {
  ChargedThermo th;
  th.T = T;
  for (int X = 0; X < 3; ++X) {
    th.mu[X] = mu[X];
    th.n[X] = d.g[1 + X];
  }
  th.p = d.p;
  th.s = d.g[0];
  th.e = T * th.s + mu[0] * th.n[0] + mu[1] * th.n[1] + mu[2] * th.n[2] - th.p;
  // (dp/de, dp/dn) = (s, n) J^{-1}  <=>  J^T x = (s, n)
  double J[4][4], JT[4][4];
  eos_detail::energy_jacobian(T, mu, d, J);
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) JT[a][b] = J[b][a];
  double rhs[4] = {th.s, th.n[0], th.n[1], th.n[2]};
  double x[4];
  if (eos_detail::solve4(JT, rhs, x)) {
    th.dp_de = x[0];
    for (int X = 0; X < 3; ++X) th.dp_dn[X] = x[1 + X];
  } else {
    // Degenerate charge block (e.g. vanishing susceptibility): keep the T direction only.
    th.dp_de = (J[0][0] != 0.0) ? th.s / J[0][0] : 0.0;
    for (int X = 0; X < 3; ++X) th.dp_dn[X] = 0.0;
  }
  const double w = th.e + th.p;
  th.cs2 = th.dp_de;
  if (w > 0.0)
    for (int X = 0; X < 3; ++X) th.cs2 += th.n[X] * th.dp_dn[X] / w;
  return th;
}

/// Thermodynamic state with every field zero (what Invalid inversions return).
inline ChargedThermo zero_thermo() { return ChargedThermo{}; }

/// True if every field is finite.
inline bool is_finite(const ChargedThermo& th) {
  bool ok = std::isfinite(th.T) && std::isfinite(th.p) && std::isfinite(th.e) && std::isfinite(th.s) &&
            std::isfinite(th.cs2) && std::isfinite(th.dp_de);
  for (int X = 0; X < 3; ++X)
    ok = ok && std::isfinite(th.mu[X]) && std::isfinite(th.n[X]) && std::isfinite(th.dp_dn[X]);
  return ok;
}

/// Physical sanity used by the numerical families' domains: p, s, e + p > 0, 0 <= c_s^2 <= 1.
inline bool is_physical(const ChargedThermo& th) {
  return is_finite(th) && th.T > 0.0 && th.s > 0.0 && th.e + th.p > 0.0 && th.e > 0.0 && th.p > 0.0 &&
         th.cs2 >= 0.0 && th.cs2 <= 1.0;
}

/// Thermodynamic stability: the Hessian of p in (T, mu_B, mu_S, mu_Q) is positive definite
/// (Cholesky). Then s(e, n) is concave and (T, mu) -> (e, n) and -> (s, n) are one-to-one.
inline bool is_stable(const PressureDerivatives& d) {
  double L[4][4] = {{0}};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j <= i; ++j) {
      double sum = d.h[i][j];
      for (int k = 0; k < j; ++k) sum -= L[i][k] * L[j][k];
      if (i == j) {
        if (!(sum > 0.0)) return false;
        L[i][i] = std::sqrt(sum);
      } else {
        L[i][j] = sum / L[j][j];
      }
    }
  }
  return true;
}

}  // namespace relsph
