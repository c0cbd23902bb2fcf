#pragma once
/// The charged equations of state as the simulation uses them: one pass over a block of
/// particles, compiled once (src/eos_engine.cpp) rather than in every Simulation<...>
/// instantiation. The variant is visited once per block, never per particle.
///
/// The uncharged closed forms of eos.hpp (ConformalEoS, ConstantSoundSpeedEoS) keep their own
/// inline loop in the simulation; this path serves every run with charges and every run on a
/// family that needs root finding (tanh_conformal, lattice, ladder).
#include <cstdint>
#include <string>

#include "relsph/eos_ladder.hpp"
#include "relsph/particles.hpp"

namespace relsph {

/// Per-particle arrays of one thermodynamic pass (internal units, n entries each).
/// Inputs: s and the charge densities n[X] (nullptr: zero). T, mu, p, cs2 hold the previous
/// solution on entry (the warm start; T <= 0 means none) and the new one on return. mu, dp_de,
/// dp_dn may be nullptr when the caller does not store them.
///
/// With s_previous (the s of each particle's previous solution; <= 0: none yet), a particle with
/// a previous solution
///  - is warm-started from it moved along its isentrope (predict): with s/n fixed and mu/T nearly
///    so, d ln T = c_s^2 d ln s, so T -> T (s/s_prev)^{c_s^2}, mu -> mu T_new/T_old;
///  - (the ladder) starts on its rung (rung on entry) and moves down only when that rung fails,
///    never back up. At a move it keeps its energy and charges: with the old rung's state at the
///    new densities from the previous solution's tangent plane (first law, exact to first order),
///      e* = T_prev s + sum_X mu_X,prev n_X - p_prev,  p* = p_prev + c_s,prev^2 (e* - e_prev)
///    (s/n is constant along the ideal flow, so dp = c_s^2 de), the lower rungs are solved from
///    (e, n) with e such that the particle's energy T^{tau tau} = e + (e + p) u^2, u^2 = gamma^2 - 1,
///    equals e* + (e* + p*) u^2 (fixed point in e; at rest e = e*). s is overwritten with the new
///    rung's s -- the caller adds the difference to the particle's entropy -- and
///    rung_changes[a] (if given) is incremented.
struct ThermoBlock {
  double* s = nullptr;                     ///< in: s; out: s of the solution (differs only at a rung change)
  const double* s_previous = nullptr;      ///< s of the previous solution, or nullptr
  bool predict = false;                    ///< isentrope-moved warm start (with s_previous)
  double* rung_changes = nullptr;          ///< per particle, cumulative (ladder), or nullptr
  const double* gamma = nullptr;           ///< u^0 of each particle (nullptr: at rest)
  /// Particles to move one rung down now (ladder; nullptr: none): their rung is solved at (s, n)
  /// and its exact e, p are the energy kept (the engine redoes a step from its start state when a
  /// rung failed in a later stage, so that the whole step runs on one rung per particle).
  const std::uint8_t* move_down = nullptr;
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
/// EoS families) a converged solution just outside the trusted domain that is still physical --
/// never a state beyond the family's T range (r.in_range false: e.g. below the lattice table).
inline bool usable(const InversionResult& r) {
  if (r.status == InversionStatus::Ok) return true;
  if (r.status != InversionStatus::OutsideDomain || !r.in_range) return false;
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

/// Why particle a of a block has no usable state, in words and GeV, for the engine's error:
/// "s = ..., n_B = ... (lattice EoS: outside_domain: needs T below the table's 0.01 GeV; last
/// state T = ... GeV, mu_B = ... GeV, rung tanh_conformal)". Call after evaluate_thermo_block.
std::string describe_failure(const ChargedEquationOfState& eos, const ThermoBlock& block, Index a);

/// p and its first and second derivatives in (T, mu) [1/fm]; the ladder answers with the rung
/// whose domain holds the point. The Hessian is d(s, n_X)/d(T, mu_Y).
PressureDerivatives pressure_derivatives(const ChargedEquationOfState& eos, double T, const double (&mu)[3]);

/// Name of the family held ("conformal", "conformal_diagonal", "tanh_conformal", "lattice", "ladder").
const char* family_name(const ChargedEquationOfState& eos);
/// Whether the family inverts (s, n) iteratively, from a guess (tanh_conformal, lattice, the
/// ladder), rather than in closed form (conformal, conformal_diagonal).
bool solved_iteratively(const ChargedEquationOfState& eos);

}  // namespace relsph
