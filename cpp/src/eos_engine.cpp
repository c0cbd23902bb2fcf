/// Charged EoS passes for the simulation (see eos_engine.hpp).
#include "relsph/eos_engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>
#include <variant>

#include "relsph/units.hpp"

namespace relsph {
namespace {

/// Warm start of particle a: its previous solution, moved along its isentrope when asked
/// (ThermoBlock). False if it has none.
inline bool warm_start(const ThermoBlock& b, Index a, double (&guess)[4]) {
  if (!(b.T[a] > 0.0)) return false;
  double scale = 1.0;
  if (b.predict && b.s_previous) {
    const double s_old = b.s_previous[a], s = b.s[a];
    if (s_old > 0.0 && s > 0.0) {
      const double f = std::exp(b.cs2[a] * std::log(s / s_old));
      if (std::isfinite(f) && f > 0.5 && f < 2.0) scale = f;
    }
  }
  guess[0] = b.T[a] * scale;
  for (int X = 0; X < 3; ++X) guess[1 + X] = (b.mu[X] ? b.mu[X][a] : 0.0) * scale;
  return true;
}

/// The ladder at particle a: its own rung first, lower rungs at its energy density on a failure.
InversionResult ladder_step(const EoSLadder& eos, const ThermoBlock& b, Index a, const double (&n)[3],
                            const double* guess) {
  const bool has_previous = b.s_previous && b.s_previous[a] > 0.0 && b.T[a] > 0.0 && b.rung;
  if (!has_previous) return eos.from_entropy_densities(b.s[a], n, guess);  // first pass: the first rung that serves
  const int start = b.rung[a];
  const bool forced = b.move_down && b.move_down[a] && start + 1 < EoSLadder::n_rungs;
  InversionResult r = eos.from_entropy_densities(b.s[a], n, guess, start);
  if ((r.rung == start && !forced) || r.status == InversionStatus::Invalid) return r;
  // The particle leaves its rung: keep its energy and charges (ThermoBlock).
  double e_star, p_star;
  if (r.rung == start) {  // forced, and its rung holds the state: its exact e and p
    e_star = r.thermo.e;
    p_star = r.thermo.p;
  } else {
    e_star = b.T[a] * b.s[a] - b.p[a];
    for (int X = 0; X < 3; ++X) e_star += (b.mu[X] ? b.mu[X][a] : 0.0) * n[X];
    p_star = b.p[a] + b.cs2[a] * (e_star - b.e[a]);
    // The tangent e + T ds + mu dn turns negative where s fell by more than about p/(e + p) of
    // itself in one evaluation (a near-vacuum particle leaving the lattice's 10 MeV edge):
    // then the power law of the same slope, d ln e/d ln s = (e + p)/e, with p/e kept.
    if (!(e_star > 0.0) && b.e[a] > 0.0 && b.p[a] >= 0.0 && b.s_previous[a] > 0.0 && b.s[a] > 0.0) {
      e_star = b.e[a] * std::pow(b.s[a] / b.s_previous[a], 1.0 + b.p[a] / b.e[a]);
      p_star = b.p[a] * (e_star / b.e[a]);
    }
  }
  const double u2 = b.gamma ? b.gamma[a] * b.gamma[a] - 1.0 : 0.0;
  const double energy = e_star + (e_star + p_star) * u2;
  int evals = r.iterations;
  InversionResult best = r;
  for (int rung = start + 1; rung < EoSLadder::n_rungs; ++rung) {
    double e = e_star;
    InversionResult q = eos.rung_from_densities(rung, e, n, guess);
    evals += q.iterations;
    // e + (e + p(e)) u^2 = energy: contraction with factor (dp/de) u^2/(1 + u^2) < 1.
    for (int it = 0; it < 60 && q.status == InversionStatus::Ok && u2 > 0.0; ++it) {
      const double e_next = (energy - q.thermo.p * u2) / (1.0 + u2);
      if (!(e_next > 0.0)) break;
      const bool done = std::fabs(e_next - e) <= 1e-14 * e;
      e = e_next;
      const double warm[4] = {q.thermo.T, q.thermo.mu[0], q.thermo.mu[1], q.thermo.mu[2]};
      q = eos.rung_from_densities(rung, e, n, warm);
      evals += q.iterations;
      if (done) break;
    }
    if (q.status == InversionStatus::Ok) {
      q.iterations = evals;
      return q;
    }
    best = q;
  }
  best.iterations = evals;
  return best;
}

template <class Eos>
Index block_pass(const Eos& eos, const ThermoBlock& b, Index lo, Index hi) {
  Index first_bad = -1;
  for (Index a = lo; a < hi; ++a) {
    if (b.skip && b.skip[a]) continue;
    const double n[3] = {b.n[0] ? b.n[0][a] : 0.0, b.n[1] ? b.n[1][a] : 0.0, b.n[2] ? b.n[2][a] : 0.0};
    double guess[4];
    const double* g = warm_start(b, a, guess) ? guess : nullptr;
    InversionResult r;
    int previous_rung = 0;
    if constexpr (std::is_same_v<Eos, EoSLadder>) {
      previous_rung = b.rung ? b.rung[a] : 0;
      r = ladder_step(eos, b, a, n, g);
    } else {
      r = eos.from_entropy_densities(b.s[a], n, g);
    }
    const ChargedThermo& th = r.thermo;
    if (b.status) b.status[a] = static_cast<std::uint8_t>(r.status);
    if (!usable(r)) {
      if (first_bad < 0) first_bad = a;
      continue;  // keep the previous solution (and rung) as the next warm start
    }
    if constexpr (std::is_same_v<Eos, EoSLadder>) {
      if (b.rung) {
        const bool had = b.s_previous && b.s_previous[a] > 0.0 && b.T[a] > 0.0;
        if (had && r.rung != previous_rung) {
          b.s[a] = th.s;  // the new rung's s at the particle's e and n
          if (b.rung_changes) b.rung_changes[a] += 1.0;
        }
        b.rung[a] = static_cast<std::uint8_t>(r.rung);
      }
    }
    b.T[a] = th.T;
    for (int X = 0; X < 3; ++X) {
      if (b.mu[X]) b.mu[X][a] = th.mu[X];
      if (b.dp_dn[X]) b.dp_dn[X][a] = th.dp_dn[X];
    }
    b.e[a] = th.e;
    b.p[a] = th.p;
    b.cs2[a] = th.cs2;
    if (b.dp_de) b.dp_de[a] = th.dp_de;
  }
  return first_bad;
}

/// Whether the family is defined at T at all (its table / search range; the closed forms everywhere).
template <class Eos>
bool defined_at(const Eos& eos, double T, const double (&mu)[3]) {
  if constexpr (std::is_same_v<Eos, LatticeEoS> || std::is_same_v<Eos, TanhConformalEoS>)
    return eos.in_search_box(T, mu);
  (void)eos;
  (void)T;
  (void)mu;
  return true;
}

template <class Eos>
InversionResult forward(const Eos& eos, double T, const double (&mu)[3]) {
  InversionResult r;
  if (!(T > 0.0) || !std::isfinite(T) || !std::isfinite(mu[0]) || !std::isfinite(mu[1]) || !std::isfinite(mu[2]))
    return r;  // Invalid
  if (!defined_at(eos, T, mu)) {
    r.status = InversionStatus::OutsideDomain;
    r.in_range = false;  // beyond the table: no state (an extrapolated one is never used)
    return r;
  }
  r.thermo = eos.from_temperature_mu(T, mu);
  r.status = is_finite(r.thermo) ? InversionStatus::Ok : InversionStatus::Invalid;
  return r;
}

std::string gev(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v * units::hbarc);
  return buf;
}

template <class Eos>
std::string why(const Eos& eos, const InversionResult& r) {
  std::string out = to_string(r.status);
  if constexpr (std::is_same_v<Eos, LatticeEoS>) {
    if (!r.in_range) {
      const bool below = r.thermo.T <= eos.T_min() * (1.0 + 1e-9);
      out += below ? ": needs T below the table's T_min = " + gev(eos.T_min()) + " GeV"
                   : ": needs a state beyond the table's T range [" + gev(eos.T_min()) + ", " + gev(eos.T_max()) + "] GeV";
    }
  } else if constexpr (std::is_same_v<Eos, TanhConformalEoS>) {
    if (!r.in_range) out += ": needs T outside [" + gev(eos.T_min) + ", " + gev(eos.T_max) + "] GeV";
  }
  return out;
}

}  // namespace

Index evaluate_thermo_block(const ChargedEquationOfState& eos, const ThermoBlock& block, Index lo, Index hi) {
  return std::visit([&](const auto& e) { return block_pass(e, block, lo, hi); }, eos);
}

InversionResult thermo_from_temperature_mu(const ChargedEquationOfState& eos, double T, const double (&mu)[3]) {
  return std::visit(
      [&](const auto& e) {
        InversionResult r = forward(e, T, mu);
        if constexpr (std::is_same_v<std::decay_t<decltype(e)>, EoSLadder>) r.rung = e.rung_at(T, mu);
        return r;
      },
      eos);
}

InversionResult thermo_from_energy_density(const ChargedEquationOfState& eos, double e, const double (&n)[3]) {
  return std::visit([&](const auto& f) { return f.from_densities(e, n); }, eos);
}

InversionResult thermo_from_entropy_density(const ChargedEquationOfState& eos, double s, const double (&n)[3]) {
  return std::visit([&](const auto& f) { return f.from_entropy_densities(s, n); }, eos);
}

std::string describe_failure(const ChargedEquationOfState& eos, const ThermoBlock& b, Index a) {
  const double n[3] = {b.n[0] ? b.n[0][a] : 0.0, b.n[1] ? b.n[1][a] : 0.0, b.n[2] ? b.n[2][a] : 0.0};
  static const char* const rungs[4] = {"lattice", "tanh_conformal", "conformal", "conformal_diagonal"};
  std::string out = std::visit(
      [&](const auto& e) {
        using F = std::decay_t<decltype(e)>;
        double guess[4];
        const double* g = warm_start(b, a, guess) ? guess : nullptr;
        if constexpr (std::is_same_v<F, EoSLadder>) {
          // The last rung tried is the one reported; a lattice-range reason comes from rung 0.
          const InversionResult r = ladder_step(e, b, a, n, g);
          std::string s = to_string(r.status);
          if (r.rung == 0) s = why(e.lattice(), r);
          return s + " on rung " + rungs[std::min(std::max(r.rung, 0), 3)];
        } else {
          return why(e, e.from_entropy_densities(b.s[a], n, g));
        }
      },
      eos);
  std::string state = "last state T = " + gev(b.T[a]) + " GeV";
  for (int X = 0; X < 3; ++X)
    if (b.mu[X]) state += std::string(", mu_") + "BSQ"[X] + " = " + gev(b.mu[X][a]) + " GeV";
  if (b.rung && eos.index() == 4) state += std::string(", rung ") + rungs[std::min<int>(b.rung[a], 3)];
  return std::string(family_name(eos)) + " EoS: " + out + "; " + state;
}

PressureDerivatives pressure_derivatives(const ChargedEquationOfState& eos, double T, const double (&mu)[3]) {
  return std::visit([&](const auto& f) { return f.derivatives(T, mu); }, eos);
}

bool solved_iteratively(const ChargedEquationOfState& eos) {
  return std::visit(
      [](const auto& e) {
        using F = std::decay_t<decltype(e)>;
        return !(std::is_same_v<F, ChargedConformalEoS> || std::is_same_v<F, ConformalDiagonalEoS>);
      },
      eos);
}

const char* family_name(const ChargedEquationOfState& eos) {
  switch (eos.index()) {
    case 0: return "conformal";
    case 1: return "conformal_diagonal";
    case 2: return "tanh_conformal";
    case 3: return "lattice";
    default: return "ladder";
  }
}

}  // namespace relsph
