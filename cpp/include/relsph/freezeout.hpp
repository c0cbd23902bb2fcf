#pragma once
/// Freeze-out hypersurface: criterion, surface elements (docs/physics.md §9).
///
/// A particle contributes one element when its temperature (or energy density) crosses the
/// threshold between two consecutive time steps. The crossing time is found by linear
/// interpolation of the criterion between the two steps that bracket it (not the nearest
/// snapshot); position, velocity and the thermodynamic and viscous fields are interpolated to
/// that time.
///
/// The normal is n_mu = -d_mu X (outward from the hot region X > X_f), with d_i X the SPH
/// difference-form gradient (coordinate components; the eta component of dsigma is the
/// coordinate-basis dsigma_eta) and d_tau X = dX/dtau|_particle - v^i d_i X the Eulerian time
/// derivative, dX/dtau|_particle the rate over the bracketing step. The magnitude makes each
/// particle carry its own rest-frame volume through the surface exactly once,
///   u^mu dsigma_mu = nu/sigma,  i.e.  dsigma_mu = J (nu/sigma*) n_mu / (-dX/dtau|_particle),
/// (u^mu n_mu = -gamma dX/dtau|_particle), J = tau (Milne) or 1. Where the fluid cools in time
/// dsigma_tau > 0; at the outer edge of an expanding blob, where the hot region recedes into
/// fluid heating at fixed position, dsigma_tau < 0 (a space-like, past-pointing element).
/// For a surface tau = tau_f(x) the direction is that of (1, -d_i tau_f) (docs/physics.md §9).
#include <string>

#include "relsph/error.hpp"
#include "relsph/units.hpp"

namespace relsph {

struct FreezeoutCriterion {
  enum class Kind { Off, Temperature, EnergyDensity } kind = Kind::Off;
  double value = 0.0;  ///< internal units: 1/fm (temperature) or 1/fm^4 (energy density)

  static FreezeoutCriterion parse(const std::string& name, double value_gev) {
    FreezeoutCriterion c;
    if (name == "off") return c;
    if (!(value_gev > 0.0)) throw Error("freezeout." + name + " must be > 0, got " + std::to_string(value_gev));
    if (name == "temperature") {
      c.kind = Kind::Temperature;
      c.value = units::gev_to_inverse_fm(value_gev);
    } else if (name == "energy_density") {
      c.kind = Kind::EnergyDensity;
      c.value = units::gev_per_fm3_to_internal(value_gev);
    } else {
      throw Error("freezeout criterion must be off, temperature or energy_density, got '" + name + "'");
    }
    return c;
  }
  bool enabled() const { return kind != Kind::Off; }
  /// The quantity compared with the threshold.
  double of(double temperature, double energy_density) const {
    return kind == Kind::Temperature ? temperature : energy_density;
  }
};

/// One element, in internal units; four-vectors in (tau, x, y, eta) / (t, x, y, z) order with
/// tetrad components for u (tau u^eta) and pi (tau pi^{i eta}, tau^2 pi^{eta eta}).
/// Runs with charge diffusion keep the element's currents V_X^mu (tetrad, tau V^eta; 1/fm^3)
/// beside it (Simulation::element_diffusion_, 12 per element), so that other runs pay nothing.
struct SurfaceElement {
  double x[4];       ///< tau, x, y, eta_s
  double dsigma[4];  ///< covariant dsigma_mu [fm^3], J included
  double u[4];       ///< u^tau, u^x, u^y, tau u^eta
  double T, e, P, Pi;
  double mu[3];      ///< mu_B, mu_S, mu_Q (zero without charges)
  double pi[10];     ///< upper triangle 00 01 02 03 11 12 13 22 23 33
};

}  // namespace relsph
