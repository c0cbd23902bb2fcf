#pragma once
/// The ideal-fluid state with given energy and momentum densities (docs/physics.md §4.7): the
/// velocity v of T^{00} = (e + P) gamma^2 - P = E and |T^{0i}| = (e + P) gamma^2 v = M, with
/// P = P(e, gamma) (gamma enters through the charge densities n = N/gamma at fixed lab density).
/// Eliminating e = E - M v leaves one equation in v,
///   f(v) = (E + P(E - M v, gamma(v))) v - M = 0,
/// bracketed on [0, M/E] for any P >= 0: f(0) = -M <= 0 and f(M/E) = P M/E >= 0. It is solved
/// by GSL's Brent method (the root finder of the EoS inversions, eos_inversion.hpp).
#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include <cmath>

namespace relsph {

/// v of the ideal state with T^{00} = E > 0 and |T^{0i}| = M, 0 <= M < E; pressure(e, gamma)
/// [1/fm^4] at energy density e. False when (E, M) has no such state (E <= 0, M >= E, a
/// non-finite or negative pressure) or the root finder does not converge; v is then untouched.
template <class Pressure>
bool ideal_velocity_from_conserved(double E, double M, Pressure&& pressure, double& v) {
  if (!(E > 0.0) || !(M >= 0.0) || !(M < E) || !std::isfinite(E) || !std::isfinite(M)) return false;
  if (M == 0.0) {
    v = 0.0;
    return true;
  }
  struct Problem {
    double E, M;
    Pressure* pressure;
    bool bad = false;
  } problem{E, M, &pressure};
  gsl_function f;
  f.function = [](double x, void* params) {
    auto* p = static_cast<Problem*>(params);
    const double gamma = 1.0 / std::sqrt((1.0 - x) * (1.0 + x));
    const double P = (*p->pressure)(p->E - p->M * x, gamma);
    if (!std::isfinite(P) || P < 0.0) p->bad = true;
    return (p->E + P) * x - p->M;
  };
  f.params = &problem;
  gsl_error_handler_t* previous = gsl_set_error_handler_off();
  gsl_root_fsolver* solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  bool converged = false;
  double root = 0.0;
  if (solver && gsl_root_fsolver_set(solver, &f, 0.0, M / E) == GSL_SUCCESS) {
    for (int iteration = 0; iteration < 200 && !problem.bad; ++iteration) {
      if (gsl_root_fsolver_iterate(solver) != GSL_SUCCESS) break;
      root = gsl_root_fsolver_root(solver);
      const double lo = gsl_root_fsolver_x_lower(solver), hi = gsl_root_fsolver_x_upper(solver);
      if (gsl_root_test_interval(lo, hi, 0.0, 1e-15) == GSL_SUCCESS) {
        converged = true;
        break;
      }
    }
  }
  if (solver) gsl_root_fsolver_free(solver);
  gsl_set_error_handler(previous);
  if (!converged || problem.bad) return false;
  v = root;
  return true;
}

}  // namespace relsph
