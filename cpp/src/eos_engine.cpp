/// Charged EoS passes for the simulation (see eos_engine.hpp).
#include "relsph/eos_engine.hpp"

#include <type_traits>
#include <variant>

namespace relsph {
namespace {

template <class Eos>
int rung_of(const Eos&, const InversionResult& r) {
  if constexpr (std::is_same_v<Eos, EoSLadder>) return r.rung;
  return 0;
}

template <class Eos>
Index block_pass(const Eos& eos, const ThermoBlock& b, Index lo, Index hi) {
  Index first_bad = -1;
  for (Index a = lo; a < hi; ++a) {
    if (b.skip && b.skip[a]) continue;
    const double n[3] = {b.n[0] ? b.n[0][a] : 0.0, b.n[1] ? b.n[1][a] : 0.0, b.n[2] ? b.n[2][a] : 0.0};
    double guess[4];
    const double* g = nullptr;
    if (b.T[a] > 0.0) {
      guess[0] = b.T[a];
      for (int X = 0; X < 3; ++X) guess[1 + X] = b.mu[X] ? b.mu[X][a] : 0.0;
      g = guess;
    }
    const InversionResult r = eos.from_entropy_densities(b.s[a], n, g);
    const ChargedThermo& th = r.thermo;
    if (b.status) b.status[a] = static_cast<std::uint8_t>(r.status);
    if (b.rung) b.rung[a] = static_cast<std::uint8_t>(rung_of(eos, r));
    if (!usable(r)) {
      if (first_bad < 0) first_bad = a;
      continue;  // keep the previous solution as the next warm start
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

InversionResult forward(const ChargedThermo& th) {
  InversionResult r;
  r.thermo = th;
  r.status = is_finite(th) && th.T > 0.0 ? InversionStatus::Ok : InversionStatus::Invalid;
  return r;
}

}  // namespace

Index evaluate_thermo_block(const ChargedEquationOfState& eos, const ThermoBlock& block, Index lo, Index hi) {
  return std::visit([&](const auto& e) { return block_pass(e, block, lo, hi); }, eos);
}

InversionResult thermo_from_temperature_mu(const ChargedEquationOfState& eos, double T, const double (&mu)[3]) {
  return std::visit(
      [&](const auto& e) {
        InversionResult r = forward(e.from_temperature_mu(T, mu));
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
