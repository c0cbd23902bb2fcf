#pragma once
/// The charged equations of state as the simulation uses them: one pass over a block of
/// particles, compiled once (src/eos_engine.cpp) rather than in every Simulation<...>
/// instantiation. The variant is visited once per block, never per particle.
///
/// The uncharged closed forms of eos.hpp (ConformalEoS, ConstantSoundSpeedEoS) keep their own
/// inline loop in the simulation; this path serves every run with charges and every run on a
/// family that needs root finding (tanh_conformal, lattice, ladder).
#include <cstdint>

#include "relsph/eos_ladder.hpp"
#include "relsph/particles.hpp"

namespace relsph {

/// Per-particle arrays of one thermodynamic pass (internal units, n entries each).
/// Inputs: s and the charge densities n[X] (nullptr: zero). T and mu hold the previous solution
/// on entry (the warm start; T <= 0 means none) and the new one on return. mu, dp_de, dp_dn may
/// be nullptr when the caller does not store them.
struct ThermoBlock {
  const double* s = nullptr;
  const double* n[3] = {nullptr, nullptr, nullptr};
  double* T = nullptr;
  double* mu[3] = {nullptr, nullptr, nullptr};
  double* e = nullptr;
  double* p = nullptr;
  double* cs2 = nullptr;
  double* dp_de = nullptr;
  double* dp_dn[3] = {nullptr, nullptr, nullptr};
  std::uint8_t* rung = nullptr;    ///< ladder rung that served the particle (0 for a single EoS)
  std::uint8_t* status = nullptr;  ///< InversionStatus
  const std::uint8_t* skip = nullptr;  ///< particles to leave as they are (nonzero), or nullptr
};

/// Whether an inversion result may be used by the fluid: converged in the domain, or (single
/// EoS families) a converged solution just outside the trusted domain that is still physical.
inline bool usable(const InversionResult& r) {
  if (r.status == InversionStatus::Ok) return true;
  if (r.status != InversionStatus::OutsideDomain) return false;
  const ChargedThermo& th = r.thermo;
  return is_finite(th) && th.T > 0.0 && th.s > 0.0 && th.e + th.p > 0.0 && th.cs2 >= 0.0 && th.cs2 <= 1.0;
}

/// Inverts (s, n) -> (T, mu) for the particles [lo, hi) of the block. Returns the first
/// particle whose result is not usable, or -1 when all are (their status is stored either way).
Index evaluate_thermo_block(const ChargedEquationOfState& eos, const ThermoBlock& block, Index lo, Index hi);

/// One state from (T, mu) [1/fm]; (e, n) [1/fm^4, 1/fm^3]; or (s, n) [1/fm^3] (initialisation).
InversionResult thermo_from_temperature_mu(const ChargedEquationOfState& eos, double T, const double (&mu)[3]);
InversionResult thermo_from_energy_density(const ChargedEquationOfState& eos, double e, const double (&n)[3]);
InversionResult thermo_from_entropy_density(const ChargedEquationOfState& eos, double s, const double (&n)[3]);

/// p and its first and second derivatives in (T, mu) [1/fm]; the ladder answers with the rung
/// whose domain holds the point. The Hessian is d(s, n_X)/d(T, mu_Y).
PressureDerivatives pressure_derivatives(const ChargedEquationOfState& eos, double T, const double (&mu)[3]);

/// Name of the family held ("conformal", "conformal_diagonal", "tanh_conformal", "lattice", "ladder").
const char* family_name(const ChargedEquationOfState& eos);
/// Whether the family inverts (s, n) iteratively, from a guess (tanh_conformal, lattice, the
/// ladder), rather than in closed form (conformal, conformal_diagonal).
bool solved_iteratively(const ChargedEquationOfState& eos);

}  // namespace relsph
