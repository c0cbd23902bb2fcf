#pragma once
/// Numerical inversion (e, n_B, n_S, n_Q) -> (T, mu_B, mu_S, mu_Q) and (s, n) -> (T, mu) for the
/// families without a closed form (tanh_conformal, lattice). Header-only, stateless, thread-safe.
///
/// Solvers, in order (each starts only if the previous one failed; InversionOptions::method):
///  1. damped Newton-Raphson in v = (T, mu_B, mu_S, mu_Q) with the analytic Jacobian (from the
///     Hessian of p), step limits (T never falls below half its value in one step) and a
///     backtracking line search on |F|^2, started from the caller's guess (warm start);
///  2. the same from the family's own seed (cold start), if a guess was given;
///  3. GSL's multidimensional root finder gsl_multiroot_fdfsolver_hybridsj (Powell's hybrid
///     dogleg method with internal scaling, MINPACK's HYBRJ) with the same analytic Jacobian,
///     from the warm start and then from the seed;
///  4. a bracketed solver: regula falsi (Illinois) with bisection safeguard in T on
///     E(T, mu(T)) = target, where mu(T) solves n(T, mu) = n at fixed T by a damped 3D Newton
///     (continued from the previous T). The bracket is searched inside the family's T range.
/// method = Gsl runs 3 before 1-2; NewtonOnly / GslOnly run only 1-2 / only 3 (benchmarks and
/// tests: benchmarks/eos_inversion.py measures both, A/B interleaved).
/// Residuals are scaled: F_0 = (e - e*)/e* (or (s - s*)/s*), F_X = (n_X - n_X*)/N with
/// N = e*^{3/4} (or s*); converged when max|F| < tolerance (default 1e-12).
///
/// The family type Eos must provide:
///   PressureDerivatives derivatives(double T, const double (&mu)[3]) const;
///   bool in_domain(const ChargedThermo&, const PressureDerivatives&) const;  // at a solution
///   bool in_search_box(double T, const double (&mu)[3]) const;  // where p may be evaluated
///   double search_T_min() const; double search_T_max() const;
///   void seed(InversionTarget, double value, const double (&n)[3], double (&v)[4]) const;
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multiroots.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "relsph/eos_charged.hpp"

namespace relsph {

enum class InversionTarget { Energy, Entropy };

/// Order of the iterative solvers (see the top of this file).
enum class InversionMethod { Newton = 0, Gsl = 1, NewtonOnly = 2, GslOnly = 3 };

struct InversionOptions {
  double tolerance = 1e-12;  ///< on the scaled residual
  int max_newton = 60;       ///< Newton (and GSL hybridsj) iterations per start
  int max_bracket = 200;     ///< outer iterations of the bracketed solver
  InversionMethod method = InversionMethod::Newton;
};

namespace eos_detail {

template <class Eos>
struct InversionProblem {
  const Eos& eos;
  InversionTarget target;
  double value;      // e* or s*
  double n[3];       // target densities
  double nscale;     // scale of the charge residuals
  int evaluations = 0;

  InversionProblem(const Eos& e, InversionTarget t, double v, const double (&nn)[3])
      : eos(e), target(t), value(v), n{nn[0], nn[1], nn[2]} {
    nscale = (t == InversionTarget::Energy) ? std::pow(v, 0.75) : v;
  }

  /// Scaled residual and Jacobian at v. False outside the search box or if non-finite.
  bool eval(const double v[4], double F[4], double J[4][4]) {
    const double mu[3] = {v[1], v[2], v[3]};
    if (!(v[0] > 0.0) || !eos.in_search_box(v[0], mu)) return false;
    ++evaluations;
    const PressureDerivatives d = eos.derivatives(v[0], mu);
    if (target == InversionTarget::Energy) {
      const double e = v[0] * d.g[0] + mu[0] * d.g[1] + mu[1] * d.g[2] + mu[2] * d.g[3] - d.p;
      F[0] = (e - value) / value;
      energy_jacobian(v[0], mu, d, J);
      for (int b = 0; b < 4; ++b) J[0][b] /= value;
    } else {
      F[0] = (d.g[0] - value) / value;
      for (int b = 0; b < 4; ++b) J[0][b] = d.h[0][b] / value;
    }
    for (int X = 0; X < 3; ++X) {
      F[1 + X] = (d.g[1 + X] - n[X]) / nscale;
      for (int b = 0; b < 4; ++b) J[1 + X][b] = d.h[1 + X][b] / nscale;
    }
    for (int a = 0; a < 4; ++a) {
      if (!std::isfinite(F[a])) return false;
      for (int b = 0; b < 4; ++b)
        if (!std::isfinite(J[a][b])) return false;
    }
    return true;
  }
};

inline double max_abs(const double F[4]) {
  return std::max(std::max(std::fabs(F[0]), std::fabs(F[1])), std::max(std::fabs(F[2]), std::fabs(F[3])));
}
inline double norm2(const double F[4]) { return F[0] * F[0] + F[1] * F[1] + F[2] * F[2] + F[3] * F[3]; }

/// Damped Newton from v (updated in place). True if converged.
template <class Eos>
bool newton(InversionProblem<Eos>& P, double v[4], const InversionOptions& opt) {
  double F[4], J[4][4];
  if (!P.eval(v, F, J)) return false;
  for (int it = 0; it < opt.max_newton; ++it) {
    if (max_abs(F) < opt.tolerance) return true;
    double A[4][4], b[4], dv[4];
    for (int a = 0; a < 4; ++a) {
      b[a] = -F[a];
      for (int c = 0; c < 4; ++c) A[a][c] = J[a][c];
    }
    if (!solve4(A, b, dv)) return false;
    // Step limits: T stays above half its value and below twice; mu moves by at most
    // 2 max(T, |mu|) per step.
    double lambda = 1.0;
    if (dv[0] < 0.0) lambda = std::min(lambda, 0.5 * v[0] / -dv[0]);
    if (dv[0] > 0.0) lambda = std::min(lambda, v[0] / dv[0]);
    for (int X = 1; X < 4; ++X) {
      const double lim = 2.0 * std::max(v[0], std::fabs(v[X]));
      if (std::fabs(dv[X]) > lim) lambda = std::min(lambda, lim / std::fabs(dv[X]));
    }
    const double f0 = norm2(F);
    bool accepted = false;
    double vt[4], Ft[4], Jt[4][4];
    for (int ls = 0; ls < 40; ++ls) {
      for (int a = 0; a < 4; ++a) vt[a] = v[a] + lambda * dv[a];
      if (P.eval(vt, Ft, Jt) && norm2(Ft) <= (1.0 - 1e-4 * lambda) * f0) {
        accepted = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!accepted) {
      // Stalled: accept if we are at the round-off floor.
      return max_abs(F) < 1e3 * opt.tolerance;
    }
    double step = std::fabs(vt[0] - v[0]) / v[0];
    for (int X = 1; X < 4; ++X) step = std::max(step, std::fabs(vt[X] - v[X]) / std::max(v[0], std::fabs(v[X])));
    for (int a = 0; a < 4; ++a) {
      v[a] = vt[a];
      F[a] = Ft[a];
      for (int c = 0; c < 4; ++c) J[a][c] = Jt[a][c];
    }
    if (step < 1e-15 && max_abs(F) < 1e3 * opt.tolerance) return true;
  }
  return max_abs(F) < opt.tolerance;
}

/// At fixed T: solve n(T, mu) = n* for mu (damped 3D Newton, mu updated in place).
/// On success returns the scaled outer residual (E - value)/value in g.
template <class Eos>
bool solve_mu_at_T(InversionProblem<Eos>& P, double T, double mu[3], double& g, const InversionOptions& opt) {
  double v[4] = {T, mu[0], mu[1], mu[2]};
  double F[4], J[4][4];
  if (!P.eval(v, F, J)) return false;
  for (int it = 0; it < 2 * opt.max_newton; ++it) {
    const double r = std::max(std::fabs(F[1]), std::max(std::fabs(F[2]), std::fabs(F[3])));
    if (r < 0.1 * opt.tolerance) break;
    // 3x3 block: embed in a 4x4 with the T row/column set to identity.
    double A[4][4] = {{1, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
    double b[4] = {0, -F[1], -F[2], -F[3]}, dv[4];
    for (int a = 1; a < 4; ++a)
      for (int c = 1; c < 4; ++c) A[a][c] = J[a][c];
    if (!solve4(A, b, dv)) return false;
    double lambda = 1.0;
    for (int X = 1; X < 4; ++X) {
      const double lim = 2.0 * std::max(T, std::fabs(v[X]));
      if (std::fabs(dv[X]) > lim) lambda = std::min(lambda, lim / std::fabs(dv[X]));
    }
    const double f0 = F[1] * F[1] + F[2] * F[2] + F[3] * F[3];
    bool accepted = false;
    double vt[4], Ft[4], Jt[4][4];
    for (int ls = 0; ls < 40; ++ls) {
      vt[0] = T;
      for (int a = 1; a < 4; ++a) vt[a] = v[a] + lambda * dv[a];
      if (P.eval(vt, Ft, Jt) && Ft[1] * Ft[1] + Ft[2] * Ft[2] + Ft[3] * Ft[3] <= (1.0 - 1e-4 * lambda) * f0) {
        accepted = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!accepted) {
      if (r < 1e3 * opt.tolerance) break;
      return false;
    }
    for (int a = 0; a < 4; ++a) {
      v[a] = vt[a];
      F[a] = Ft[a];
      for (int c = 0; c < 4; ++c) J[a][c] = Jt[a][c];
    }
  }
  const double r = std::max(std::fabs(F[1]), std::max(std::fabs(F[2]), std::fabs(F[3])));
  if (!(r < 1e3 * opt.tolerance)) return false;
  for (int X = 0; X < 3; ++X) mu[X] = v[1 + X];
  g = F[0];
  return true;
}

/// GSL callbacks for an InversionProblem: F and J from one pressure evaluation; J at the point
/// of the last F is reused (hybridsj asks for the Jacobian where it has just evaluated F).
template <class Eos>
struct GslProblem {
  InversionProblem<Eos>* P;
  double x[4] = {0, 0, 0, 0}, F[4] = {0, 0, 0, 0}, J[4][4] = {{0}};
  bool have = false;

  bool at(const gsl_vector* v) {
    const double y[4] = {gsl_vector_get(v, 0), gsl_vector_get(v, 1), gsl_vector_get(v, 2), gsl_vector_get(v, 3)};
    if (have && y[0] == x[0] && y[1] == x[1] && y[2] == x[2] && y[3] == x[3]) return true;
    have = false;
    if (!P->eval(y, F, J)) return false;
    for (int a = 0; a < 4; ++a) x[a] = y[a];
    have = true;
    return true;
  }
  static int f(const gsl_vector* v, void* self, gsl_vector* out) {
    GslProblem& G = *static_cast<GslProblem*>(self);
    if (!G.at(v)) return GSL_EDOM;  // outside the search box: hybridsj stops (GSL_EBADFUNC)
    for (int a = 0; a < 4; ++a) gsl_vector_set(out, a, G.F[a]);
    return GSL_SUCCESS;
  }
  static int df(const gsl_vector* v, void* self, gsl_matrix* out) {
    GslProblem& G = *static_cast<GslProblem*>(self);
    if (!G.at(v)) return GSL_EDOM;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) gsl_matrix_set(out, a, b, G.J[a][b]);
    return GSL_SUCCESS;
  }
  static int fdf(const gsl_vector* v, void* self, gsl_vector* out, gsl_matrix* jac) {
    const int st = f(v, self, out);
    return st == GSL_SUCCESS ? df(v, self, jac) : st;
  }
};

struct GslSolverFree {
  void operator()(gsl_multiroot_fdfsolver* s) const { gsl_multiroot_fdfsolver_free(s); }
};

/// hybridsj from v (updated in place). True if converged (max|F| < tolerance, or the solver
/// stopped making progress at the round-off floor, as Newton).
template <class Eos>
bool gsl_hybridsj(InversionProblem<Eos>& P, double v[4], const InversionOptions& opt) {
  // GSL's default error handler aborts the process; every status is checked here instead.
  static const bool handler_off = [] {
    gsl_set_error_handler_off();
    return true;
  }();
  (void)handler_off;
  // One solver per thread, allocated once (the 4x4 workspace is reused by every inversion).
  thread_local std::unique_ptr<gsl_multiroot_fdfsolver, GslSolverFree> solver(
      gsl_multiroot_fdfsolver_alloc(gsl_multiroot_fdfsolver_hybridsj, 4));
  if (!solver) return false;
  GslProblem<Eos> G;
  G.P = &P;
  gsl_multiroot_function_fdf fn{&GslProblem<Eos>::f, &GslProblem<Eos>::df, &GslProblem<Eos>::fdf, 4, &G};
  double x0[4] = {v[0], v[1], v[2], v[3]};
  gsl_vector_view xv = gsl_vector_view_array(x0, 4);
  if (gsl_multiroot_fdfsolver_set(solver.get(), &fn, &xv.vector) != GSL_SUCCESS) return false;
  auto residual = [&] {
    const gsl_vector* F = solver->f;
    const double r[4] = {gsl_vector_get(F, 0), gsl_vector_get(F, 1), gsl_vector_get(F, 2), gsl_vector_get(F, 3)};
    return max_abs(r);
  };
  bool converged = residual() < opt.tolerance;
  for (int it = 0; it < opt.max_newton && !converged; ++it) {
    const int st = gsl_multiroot_fdfsolver_iterate(solver.get());
    converged = residual() < opt.tolerance;
    if (st != GSL_SUCCESS) {
      if (!converged && !((st == GSL_ENOPROG || st == GSL_ENOPROGJ) && residual() < 1e3 * opt.tolerance)) return false;
      converged = true;
    }
  }
  if (!converged) return false;
  for (int a = 0; a < 4; ++a) v[a] = gsl_vector_get(solver->x, a);
  return true;
}

enum class BracketOutcome { Converged, NoBracket, Failed };

/// Bracketed fallback: Illinois regula falsi in T with the inner mu solve.
template <class Eos>
BracketOutcome bracketed(InversionProblem<Eos>& P, double v[4], const InversionOptions& opt) {
  const double Tmin = P.eos.search_T_min(), Tmax = P.eos.search_T_max();
  double mu[3] = {v[1], v[2], v[3]};
  double T0 = std::min(std::max(v[0], Tmin), Tmax);
  double g0;
  // A starting point where the inner problem is solvable: try the seed, then scan upward.
  bool ok = solve_mu_at_T(P, T0, mu, g0, opt);
  if (!ok) {
    mu[0] = mu[1] = mu[2] = 0.0;
    ok = solve_mu_at_T(P, T0, mu, g0, opt);
  }
  for (double T = T0; !ok && T < Tmax;) {
    T = std::min(Tmax, 1.5 * T);
    mu[0] = mu[1] = mu[2] = 0.0;
    ok = solve_mu_at_T(P, T, mu, g0, opt);
    T0 = T;
  }
  if (!ok) return BracketOutcome::Failed;
  if (std::fabs(g0) < opt.tolerance) {
    v[0] = T0;
    for (int X = 0; X < 3; ++X) v[1 + X] = mu[X];
    return BracketOutcome::Converged;
  }
  // Walk geometrically (E increases with T at fixed n) until the sign changes.
  double Ta = T0, ga = g0, mua[3] = {mu[0], mu[1], mu[2]};
  double Tb = T0, gb = g0, mub[3] = {mu[0], mu[1], mu[2]};
  const double factor = (g0 < 0.0) ? 1.3 : 1.0 / 1.3;
  bool found = false;
  for (int k = 0; k < 200; ++k) {
    double Tn = Tb * factor;
    if (Tn > Tmax) Tn = Tmax;
    if (Tn < Tmin) Tn = Tmin;
    if (Tn == Tb) break;  // at the edge of the range
    double mun[3] = {mub[0], mub[1], mub[2]}, gn;
    if (!solve_mu_at_T(P, Tn, mun, gn, opt)) break;  // the inner problem left the box
    Ta = Tb; ga = gb;
    for (int X = 0; X < 3; ++X) mua[X] = mub[X];
    Tb = Tn; gb = gn;
    for (int X = 0; X < 3; ++X) mub[X] = mun[X];
    if ((ga < 0.0) != (gb < 0.0)) {
      found = true;
      break;
    }
  }
  if (!found) {
    v[0] = Tb;
    for (int X = 0; X < 3; ++X) v[1 + X] = mub[X];
    return BracketOutcome::NoBracket;
  }
  // Illinois iteration on [Ta, Tb] (ga, gb of opposite signs).
  int side = 0;
  for (int it = 0; it < opt.max_bracket; ++it) {
    double Tn = (Ta * gb - Tb * ga) / (gb - ga);
    if (!(Tn > std::min(Ta, Tb) && Tn < std::max(Ta, Tb))) Tn = 0.5 * (Ta + Tb);
    double mun[3];
    for (int X = 0; X < 3; ++X) mun[X] = (std::fabs(Tn - Ta) < std::fabs(Tn - Tb)) ? mua[X] : mub[X];
    double gn;
    if (!solve_mu_at_T(P, Tn, mun, gn, opt)) {
      // Should not happen inside a bracket whose ends were solvable; bisect instead.
      Tn = 0.5 * (Ta + Tb);
      for (int X = 0; X < 3; ++X) mun[X] = mua[X];
      if (!solve_mu_at_T(P, Tn, mun, gn, opt)) return BracketOutcome::Failed;
    }
    if (std::fabs(gn) < opt.tolerance || std::fabs(Tb - Ta) < 1e-15 * Tn) {
      v[0] = Tn;
      for (int X = 0; X < 3; ++X) v[1 + X] = mun[X];
      return std::fabs(gn) < 1e3 * opt.tolerance ? BracketOutcome::Converged : BracketOutcome::Failed;
    }
    if ((gn < 0.0) == (ga < 0.0)) {
      Ta = Tn; ga = gn;
      for (int X = 0; X < 3; ++X) mua[X] = mun[X];
      if (side == -1) gb *= 0.5;
      side = -1;
    } else {
      Tb = Tn; gb = gn;
      for (int X = 0; X < 3; ++X) mub[X] = mun[X];
      if (side == +1) ga *= 0.5;
      side = +1;
    }
  }
  return BracketOutcome::Failed;
}

template <class Eos>
InversionResult finish(const Eos& eos, const double v[4], InversionStatus converged_status, int evals) {
  InversionResult r;
  const double mu[3] = {v[1], v[2], v[3]};
  const PressureDerivatives d = eos.derivatives(v[0], mu);
  r.thermo = thermo_from_derivatives(v[0], mu, d);
  r.iterations = evals;
  if (!is_finite(r.thermo)) {
    r.thermo = zero_thermo();
    r.status = InversionStatus::NotConverged;
    return r;
  }
  if (converged_status == InversionStatus::Ok)
    r.status = eos.in_domain(r.thermo, d) ? InversionStatus::Ok : InversionStatus::OutsideDomain;
  else
    r.status = converged_status;
  return r;
}

}  // namespace eos_detail

/// Invert a family numerically (see the top of this file). guess: (T, mu_B, mu_S, mu_Q) or null.
template <class Eos>
InversionResult invert_numerically(const Eos& eos, InversionTarget target, double value, const double (&n)[3],
                                   const double* guess, const InversionOptions& opt = {}) {
  InversionResult bad;
  bad.status = InversionStatus::Invalid;
  if (!std::isfinite(value) || !(value > 0.0) || !std::isfinite(n[0]) || !std::isfinite(n[1]) || !std::isfinite(n[2]))
    return bad;
  eos_detail::InversionProblem<Eos> P(eos, target, value, n);
  double v[4] = {0, 0, 0, 0};
  bool have_guess = false;
  if (guess != nullptr && std::isfinite(guess[0]) && guess[0] > 0.0 && std::isfinite(guess[1]) &&
      std::isfinite(guess[2]) && std::isfinite(guess[3])) {
    const double mu[3] = {guess[1], guess[2], guess[3]};
    have_guess = eos.in_search_box(guess[0], mu);
  }
  double seed[4];
  bool seeded = false;
  auto need_seed = [&] {
    if (!seeded) eos.seed(target, value, n, seed);
    seeded = true;
  };
  const InversionMethod m = opt.method;
  // One solver from the warm start (if any) and then from the seed (computed only if needed).
  auto attempt = [&](bool use_gsl) {
    if (have_guess) {
      for (int a = 0; a < 4; ++a) v[a] = guess[a];
      if (use_gsl ? eos_detail::gsl_hybridsj(P, v, opt) : eos_detail::newton(P, v, opt)) return true;
    }
    need_seed();
    for (int a = 0; a < 4; ++a) v[a] = seed[a];
    return use_gsl ? eos_detail::gsl_hybridsj(P, v, opt) : eos_detail::newton(P, v, opt);
  };
  const bool newton_first = (m == InversionMethod::Newton || m == InversionMethod::NewtonOnly);
  if (attempt(!newton_first)) return eos_detail::finish(eos, v, InversionStatus::Ok, P.evaluations);
  if (m == InversionMethod::Newton || m == InversionMethod::Gsl) {
    if (attempt(newton_first)) return eos_detail::finish(eos, v, InversionStatus::Ok, P.evaluations);
    for (int a = 0; a < 4; ++a) v[a] = seed[a];
    const eos_detail::BracketOutcome b = eos_detail::bracketed(P, v, opt);
    if (b == eos_detail::BracketOutcome::Converged)
      return eos_detail::finish(eos, v, InversionStatus::Ok, P.evaluations);
    if (b == eos_detail::BracketOutcome::NoBracket) {
      // The target needs a state beyond the family's T range: report the edge, never usable.
      InversionResult r = eos_detail::finish(eos, v, InversionStatus::OutsideDomain, P.evaluations);
      r.in_range = false;
      return r;
    }
  }
  // Failed: report the seed (finite) as the best guess.
  need_seed();
  for (int a = 0; a < 4; ++a) v[a] = seed[a];
  const double mu[3] = {v[1], v[2], v[3]};
  if (!(v[0] > 0.0) || !eos.in_search_box(v[0], mu)) {
    InversionResult r;
    r.thermo = zero_thermo();
    r.status = InversionStatus::NotConverged;
    r.iterations = P.evaluations;
    return r;
  }
  return eos_detail::finish(eos, v, InversionStatus::NotConverged, P.evaluations);
}

}  // namespace relsph
