#pragma once
/// The fallback ladder lattice -> tanh_conformal -> conformal -> conformal_diagonal (docs/physics.md §6.8).
///
/// Per call: an inversion tries rung `start` (default 0, the lattice) first and goes down only
/// while a rung fails (status != Ok). The result says which rung served it (InversionResult::rung:
/// 0 lattice, 1 tanh_conformal, 2 conformal, 3 conformal_diagonal; if every rung fails, the last
/// rung's result with its status; Invalid input returns at once with rung `start`).
/// The engine keeps the rung per particle (eos_engine.cpp): a particle starts on the first rung
/// that serves it and afterwards moves down only when its rung fails, never back up; at such a
/// switch it keeps its energy and charge densities (docs/eos.md "Rung changes").
///
/// Matching (at construction; docs/eos.md). With T_m = matching temperature (default 0.2 GeV),
/// mu_m = (mu/T)_m T_m ((mu/T)_m defaults to the lattice's mu_over_T_max, i.e. the edge of its
/// table domain) and the conformal families written as p = c (T^2 + sum_X a_X mu_X^2)^2,
/// a_X = (T0/mu_X0)^2, T0 = T_m:
///  1. tanh_conformal (given Tc, Ts) takes c and a_X such that its pressure equals the lattice
///     pressure at (T_m, mu = 0) and at (T_m, mu_X = mu_m) for X = B, S, Q separately:
///        c = p_lat(T_m, 0)/(f(T_m) T_m^4),
///        a_X = [sqrt(p_lat(T_m, mu_m e_X)/(f(T_m) c)) - T_m^2]/mu_m^2;
///  2. conformal takes c f(T_m) and the same a_X: its pressure equals the tanh_conformal one on
///     the whole line T = T_m (for every mu);
///  3. conformal_diagonal takes the same c and mu_X0 such that its pressure equals the conformal
///     one at (T_m, 0) and at (T_m, mu_m e_X):
///        mu_X0 = T0 mu_m / [(T_m^2 + a_X mu_m^2)^2 - T_m^4]^(1/4).
#include <algorithm>
#include <variant>

#include "relsph/eos_charged.hpp"
#include "relsph/eos_conformal.hpp"
#include "relsph/eos_conformal_diagonal.hpp"
#include "relsph/eos_lattice.hpp"
#include "relsph/eos_tanh_conformal.hpp"
#include "relsph/error.hpp"
#include "relsph/units.hpp"

namespace relsph {

struct LadderMatching {
  double T_match = 0.200 / units::hbarc;  ///< [1/fm]
  double mu_over_T_match = -1.0;          ///< <= 0: the lattice's mu_over_T_max
  double Tc = 0.220 / units::hbarc;       ///< tanh_conformal shape [1/fm]
  double Ts = 0.120 / units::hbarc;       ///< [1/fm]
};

class EoSLadder {
 public:
  static constexpr int n_rungs = 4;

  explicit EoSLadder(const LatticeEoS& lattice, const LadderMatching& m = {}) : lattice_(lattice), matching_(m) {
    const double Tm = m.T_match;
    const double r = m.mu_over_T_match > 0.0 ? m.mu_over_T_match : lattice.parameters().mu_over_T_max;
    const double mum = r * Tm;
    if (!(Tm > lattice.T_min() && Tm < lattice.T_max()))
      throw Error("eos: ladder: T_match outside the lattice table");
    tanh_.Tc = m.Tc;
    tanh_.Ts = m.Ts;
    tanh_.options = lattice.parameters().options;  // the same tolerance and solver order
    double f, f1, f2;
    tanh_.modulation(Tm, f, f1, f2);
    const double zero[3] = {0.0, 0.0, 0.0};
    const double p0 = lattice.derivatives(Tm, zero).p;
    const double Tm2 = Tm * Tm;
    const double c_tanh = p0 / (f * Tm2 * Tm2);
    double a[3];
    for (int X = 0; X < 3; ++X) {
      double mu[3] = {0.0, 0.0, 0.0};
      mu[X] = mum;
      if (!lattice.in_domain(Tm, mu)) throw Error("eos: ladder: matching point outside the lattice domain");
      const double pX = lattice.derivatives(Tm, mu).p;
      a[X] = (std::sqrt(pX / (f * c_tanh)) - Tm2) / (mum * mum);
      if (!(a[X] > 0.0)) throw Error("eos: ladder: lattice pressure does not grow with mu at the matching point");
    }
    const double mu0[3] = {Tm / std::sqrt(a[0]), Tm / std::sqrt(a[1]), Tm / std::sqrt(a[2])};
    tanh_.conformal = ChargedConformalEoS(c_tanh, Tm, mu0);
    conformal_ = ChargedConformalEoS(c_tanh * f, Tm, mu0);
    double mu0d[3];
    for (int X = 0; X < 3; ++X) {
      const double Y = Tm2 + a[X] * mum * mum;
      mu0d[X] = Tm * mum / std::sqrt(std::sqrt(Y * Y - Tm2 * Tm2));
    }
    diagonal_ = ConformalDiagonalEoS(c_tanh * f, Tm, mu0d);
  }

  const LatticeEoS& lattice() const { return lattice_; }
  const TanhConformalEoS& tanh_conformal() const { return tanh_; }
  const ChargedConformalEoS& conformal() const { return conformal_; }
  const ConformalDiagonalEoS& conformal_diagonal() const { return diagonal_; }
  const LadderMatching& matching() const { return matching_; }

  InversionResult from_densities(double e, const double (&n)[3], const double* guess = nullptr, int start = 0) const {
    return climb(start, [&](const auto& eos) { return eos.from_densities(e, n, guess); });
  }
  InversionResult from_entropy_densities(double s, const double (&n)[3], const double* guess = nullptr,
                                         int start = 0) const {
    return climb(start, [&](const auto& eos) { return eos.from_entropy_densities(s, n, guess); });
  }
  /// One rung alone (0 .. n_rungs - 1), from (e, n); r.rung = rung.
  InversionResult rung_from_densities(int rung, double e, const double (&n)[3], const double* guess = nullptr) const {
    InversionResult r = on_rung(rung, [&](const auto& eos) { return eos.from_densities(e, n, guess); });
    r.rung = rung;
    return r;
  }

  /// First rung whose domain contains (T, mu).
  int rung_at(double T, const double (&mu)[3]) const {
    if (lattice_.in_domain(T, mu)) return 0;
    if (tanh_.in_domain(T, mu)) return 1;
    if (conformal_.in_domain(T, mu)) return 2;
    return 3;
  }
  ChargedThermo from_temperature_mu(double T, const double (&mu)[3]) const {
    switch (rung_at(T, mu)) {
      case 0: return lattice_.from_temperature_mu(T, mu);
      case 1: return tanh_.from_temperature_mu(T, mu);
      case 2: return conformal_.from_temperature_mu(T, mu);
      default: return diagonal_.from_temperature_mu(T, mu);
    }
  }
  PressureDerivatives derivatives(double T, const double (&mu)[3]) const {
    switch (rung_at(T, mu)) {
      case 0: return lattice_.derivatives(T, mu);
      case 1: return tanh_.derivatives(T, mu);
      case 2: return conformal_.derivatives(T, mu);
      default: return diagonal_.derivatives(T, mu);
    }
  }
  bool in_domain(double T, const double (&mu)[3]) const { return diagonal_.in_domain(T, mu); }

 private:
  template <class F>
  InversionResult on_rung(int rung, F&& invert) const {
    switch (rung) {
      case 0: return invert(lattice_);
      case 1: return invert(tanh_);
      case 2: return invert(conformal_);
      default: return invert(diagonal_);
    }
  }
  template <class F>
  InversionResult climb(int start, F&& invert) const {
    start = std::min(std::max(start, 0), n_rungs - 1);
    InversionResult r = on_rung(start, invert);
    r.rung = start;
    if (r.status == InversionStatus::Ok || r.status == InversionStatus::Invalid) return r;
    int evals = r.iterations;
    for (int rung = start + 1; rung < n_rungs; ++rung) {
      r = on_rung(rung, invert);
      r.rung = rung;
      evals += r.iterations;
      if (r.status == InversionStatus::Ok) break;
    }
    r.iterations = evals;
    return r;
  }

  LatticeEoS lattice_;
  LadderMatching matching_;
  TanhConformalEoS tanh_;
  ChargedConformalEoS conformal_;
  ConformalDiagonalEoS diagonal_;
};

/// The charged EoS families (for the engine's integration of charges: visit once per pass).
using ChargedEquationOfState =
    std::variant<ChargedConformalEoS, ConformalDiagonalEoS, TanhConformalEoS, LatticeEoS, EoSLadder>;

}  // namespace relsph
