#pragma once
/// Transport coefficients: eta/s(T), zeta/s(T), relaxation times and the second-order
/// coefficients of the DNMR/Israel-Stewart relaxation equations (docs/physics.md §4).
/// Internal units (units.hpp): T in 1/fm, eta and zeta in 1/fm^3, relaxation times in fm.
#include <algorithm>
#include <cmath>
#include <string>

#include "relsph/error.hpp"

namespace relsph {

/// Shear viscosity over entropy density as a function of temperature.
///  constant:   eta/s = value
///  piecewise:  (eta/s)(T) = (eta/s)_kink + a_low (T - T_kink) for T < T_kink,
///              (eta/s)_kink + a_high (T - T_kink) above; clipped at 0. This is the form of the
///              JETSCAPE Bayesian analysis (PRC 103, 054904 (2021), eq. 15), with a minimum at
///              T_kink (near T_c) when a_low <= 0 <= a_high. Slopes in 1/GeV, T_kink in GeV.
struct ShearViscosityModel {
  enum class Kind { Constant, Piecewise } kind = Kind::Constant;
  double value = 0.0;       ///< constant eta/s, or (eta/s)_kink
  double T_kink = 0.0;      ///< [1/fm]
  double slope_low = 0.0;   ///< [fm]  (d(eta/s)/dT below T_kink)
  double slope_high = 0.0;  ///< [fm]

  double eta_over_s(double T) const {
    if (kind == Kind::Constant) return value;
    const double slope = T < T_kink ? slope_low : slope_high;
    return std::max(0.0, value + slope * (T - T_kink));
  }
};

/// Bulk viscosity over entropy density.
///  constant:       zeta/s = value
///  cs2_dependent:  zeta/s = A (1/3 - c_s^2)^p   (A = 8 pi/15, p = 2 is CCAKE's default)
///  peaked:         zeta/s = max / (1 + ((T - T_peak)/(w (1 + lambda sign(T - T_peak))))^2),
///                  the skewed Lorentzian of the JETSCAPE analysis (PRC 103, 054904, eq. 16).
struct BulkViscosityModel {
  enum class Kind { Off, Constant, SoundSpeed, Peaked } kind = Kind::Off;
  double value = 0.0;     ///< constant zeta/s, A, or the peak value
  double power = 2.0;     ///< p of cs2_dependent
  double T_peak = 0.0;    ///< [1/fm]
  double width = 1.0;     ///< [1/fm]
  double skew = 0.0;      ///< lambda, |lambda| < 1

  double zeta_over_s(double T, double cs2) const {
    switch (kind) {
      case Kind::Off: return 0.0;
      case Kind::Constant: return value;
      case Kind::SoundSpeed: return value * std::pow(std::max(0.0, 1.0 / 3.0 - cs2), power);
      case Kind::Peaked: {
        const double d = T - T_peak;
        const double w = width * (1.0 + skew * (d > 0.0 ? 1.0 : (d < 0.0 ? -1.0 : 0.0)));
        const double x = d / w;
        return value / (1.0 + x * x);
      }
    }
    return 0.0;
  }
};

/// Everything the viscous equations need from the transport side, chosen at load time.
/// Second-order coefficients are given as ratios: delta_pipi = delta_pipi_ratio * tau_pi etc.;
/// phi7 = phi7_ratio / P (the 14-moment value is 9/70), phi6 = phi6_ratio / P,
/// phi1 = phi1_ratio / P, phi3 = phi3_ratio / P; lambda_Pipi = lambda_Pipi_ratio (1/3 - c_s^2) tau_Pi.
struct TransportSettings {
  ShearViscosityModel shear;
  BulkViscosityModel bulk;
  bool eta_from_enthalpy = false;  ///< eta = (eta/s)(e+P)/T instead of (eta/s) s (same at mu = 0)
  double tau_pi_coefficient = 5.0;  ///< tau_pi = C eta/(e+P)
  double tau_Pi_coefficient = 1.0 / 15.0;  ///< tau_Pi = C zeta/((1/3 - c_s^2)^2 (e+P))  (14-moment: 1/15)
  double tau_Pi_min = 0.0;          ///< lower bound on tau_Pi [fm]
  double delta_pipi_ratio = 4.0 / 3.0;
  double tau_pipi_ratio = 10.0 / 7.0;
  double lambda_piPi_ratio = 6.0 / 5.0;
  double phi6_ratio = 0.0;
  double phi7_ratio = 9.0 / 70.0;
  bool vorticity = true;
  double delta_PiPi_ratio = 2.0 / 3.0;
  double lambda_Pipi_ratio = 8.0 / 5.0;
  double phi1_ratio = 0.0;
  double phi3_ratio = 0.0;
  double tau_pi_min = 1e-6;  ///< keeps tau_pi > 0 where eta -> 0 [fm]
};

/// The coefficients of one fluid element.
struct TransportCoefficients {
  double eta = 0, tau_pi = 1, delta_pipi = 0, tau_pipi = 0, lambda_piPi = 0, phi6 = 0, phi7 = 0;
  double zeta = 0, tau_Pi = 1, delta_PiPi = 0, lambda_Pipi = 0, phi1 = 0, phi3 = 0;
};

/// Evaluates the coefficients from e, P, s, T, c_s^2 (internal units).
inline TransportCoefficients transport_coefficients(const TransportSettings& t, double e, double P, double s,
                                                    double T, double cs2) {
  TransportCoefficients c;
  const double w = e + P;
  const double eta_s = t.shear.eta_over_s(T);
  c.eta = eta_s * (t.eta_from_enthalpy ? w / T : s);
  c.tau_pi = std::max(t.tau_pi_coefficient * c.eta / w, t.tau_pi_min);
  c.delta_pipi = t.delta_pipi_ratio * c.tau_pi;
  c.tau_pipi = t.tau_pipi_ratio * c.tau_pi;
  c.lambda_piPi = t.lambda_piPi_ratio * c.tau_pi;
  c.phi6 = t.phi6_ratio / P;
  c.phi7 = t.phi7_ratio / P;
  if (t.bulk.kind != BulkViscosityModel::Kind::Off) {
    c.zeta = t.bulk.zeta_over_s(T, cs2) * s;
    const double d = std::max(1.0 / 3.0 - cs2, 1e-12);
    c.tau_Pi = std::max(t.tau_Pi_coefficient * c.zeta / (d * d * w), t.tau_Pi_min);
    if (!(c.tau_Pi > 0.0)) c.tau_Pi = 1e-6;
    c.delta_PiPi = t.delta_PiPi_ratio * c.tau_Pi;
    c.lambda_Pipi = t.lambda_Pipi_ratio * (1.0 / 3.0 - cs2) * c.tau_Pi;
    c.phi1 = t.phi1_ratio / P;
    c.phi3 = t.phi3_ratio / P;
  }
  return c;
}

/// Charge diffusion (docs/physics.md §4.4, §5.4): V_X^mu relaxes, tau_V D V_X + V_X = sum_Y kappa_XY nabla alpha_Y
/// with alpha_Y = mu_Y/T. kappa_XY = (kappa/T^2)_XY T^2 [1/fm^2], tau_V = C_V / T [fm].
struct DiffusionTransport {
  double kappa_over_T2[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  double tau_coefficient = 1.0;  ///< C_V
  bool kinetic = false;          ///< hydro.diffusion.model kinetic: kappa_XX from kinetic_kappa
  double kinetic_coefficient = 0.4;  ///< C of kinetic_kappa
};

/// The kinetic-theory ansatz for a charge's diffusion coefficient (Denicol, Gale, Jeon, Monnai,
/// Schenke, Shen, PRC 98, 034916 (2018); docs/physics.md §4.4), one charge, no cross terms:
///   kappa = (C/T) n [coth(alpha)/3 - n T/(e + P)],   alpha = mu/T,
/// [1/fm^2] with T [1/fm], n [1/fm^3], w = e + P [1/fm^4]. kappa ~ n coth(alpha) ~ chi T is
/// proportional to the susceptibility chi = dn/dmu, so D = kappa/chi stays finite where a
/// charge's carriers are Boltzmann-suppressed (baryons in a cold hadron gas), unlike a constant
/// kappa/T^2. At alpha -> 0, n coth(alpha) -> chi T (1 + alpha^2/3). Not negative (the bracket of
/// a massless Boltzmann gas is coth/3 - tanh/4 > 0; an EoS outside that is cut at 0).
inline double kinetic_kappa(double C, double T, double n, double alpha, double chi, double w) {
  const double n_coth = std::abs(alpha) > 1e-6 ? n / std::tanh(alpha) : chi * T * (1.0 + alpha * alpha / 3.0);
  return std::max(0.0, (C / T) * (n_coth / 3.0 - n * n * T / w));
}

/// tau_V = C_V / T [fm].
inline double diffusion_relaxation_time(const DiffusionTransport& d, double T) { return d.tau_coefficient / T; }

/// What the kinetic model's kappa depends on, per charge X: the rest-frame n_X [1/fm^3],
/// alpha_X = mu_X/T, chi_X = dn_X/dmu_X [1/fm^2], and w = e + P [1/fm^4].
struct DiffusionState {
  double n[3], alpha[3], chi[3], w;
};

/// kappa_XY [1/fm^2] at temperature T [1/fm]: (kappa/T^2)_XY T^2 (constant) or the diagonal
/// kinetic_kappa of the particle's state (kinetic).
inline void diffusion_coefficients(const DiffusionTransport& d, double T, const DiffusionState& s, double (&kappa)[3][3]) {
  const double T2 = T * T;
  for (int X = 0; X < 3; ++X)
    for (int Y = 0; Y < 3; ++Y)
      kappa[X][Y] = !d.kinetic ? d.kappa_over_T2[X][Y] * T2
                    : X == Y   ? kinetic_kappa(d.kinetic_coefficient, T, s.n[X], s.alpha[X], s.chi[X], s.w)
                               : 0.0;
}

}  // namespace relsph
