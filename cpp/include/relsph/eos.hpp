#pragma once
/// Equations of state: pure, const, thread-safe functions in internal units (units.hpp).
#include <cmath>
#include <variant>

#include "relsph/units.hpp"

namespace relsph {

/// Thermodynamic state of a fluid element at zero chemical potential (internal units).
struct Thermo {
  double energy_density;  ///< e [1/fm^4]
  double pressure;        ///< P [1/fm^4]
  double entropy_density; ///< s [1/fm^3]
  double temperature;     ///< T [1/fm]
  double sound_speed_squared;  ///< c_s^2 = dP/de at fixed s/n
};

/// Conformal EoS P = c T^4, e = 3P, s = 4 c T^3, c_s^2 = 1/3 (docs/physics.md §6.1 at mu = 0).
/// c = (pi^2/90)(2(Nc^2-1) + 7/2 Nc Nf) = 4.6332309550 for Nc = 3, Nf = 2.5.
/// Closed-form inversion from s or e: no root finding.
struct ConformalEoS {
  double c = 4.6332309550;

  Thermo from_temperature(double T) const {
    const double T2 = T * T;
    const double p = c * T2 * T2;
    return {3.0 * p, p, 4.0 * c * T2 * T, T, 1.0 / 3.0};
  }
  Thermo from_entropy_density(double s) const { return from_temperature(std::cbrt(s / (4.0 * c))); }
  Thermo from_energy_density(double e) const {
    return from_temperature(std::sqrt(std::sqrt(e / (3.0 * c))));
  }
  /// Largest c_s^2 anywhere: bounds the signal speed for the CFL condition.
  double max_sound_speed_squared() const { return 1.0 / 3.0; }
};

/// P = c_s^2 e with constant c_s^2 <= 1/3 at mu = 0: P = c T_ref^4 (T/T_ref)^(1 + 1/c_s^2),
/// s = dP/dT = (1 + 1/c_s^2) P/T, e = T s - P = P/c_s^2. Reduces to ConformalEoS for
/// c_s^2 = 1/3. A simple non-conformal fluid (bulk viscosity tests). Closed-form inversion.
struct ConstantSoundSpeedEoS {
  double cs2 = 1.0 / 3.0;
  double c = 4.6332309550;
  double T_ref = units::gev_to_inverse_fm(0.15);  ///< [1/fm]

  Thermo from_temperature(double T) const {
    const double p = c * std::pow(T_ref, 4) * std::pow(T / T_ref, 1.0 + 1.0 / cs2);
    return {p / cs2, p, (1.0 + 1.0 / cs2) * p / T, T, cs2};
  }
  Thermo from_entropy_density(double s) const {
    const double x = s / ((1.0 + 1.0 / cs2) * c * T_ref * T_ref * T_ref);  // = (T/T_ref)^(1/cs2)
    return from_temperature(T_ref * std::pow(x, cs2));
  }
  Thermo from_energy_density(double e) const {
    const double x = cs2 * e / (c * std::pow(T_ref, 4));  // = (T/T_ref)^(1 + 1/cs2)
    return from_temperature(T_ref * std::pow(x, 1.0 / (1.0 + 1.0 / cs2)));
  }
  double max_sound_speed_squared() const { return cs2; }
};

/// The EoS families the engine knows; the simulation visits it once per pass, never per pair.
using EquationOfState = std::variant<ConformalEoS, ConstantSoundSpeedEoS>;

}  // namespace relsph
