#pragma once
/// The shock-capturing dissipation of one pair (docs/physics.md §5.9): the pair viscosity, in
/// units of P/sigma*^2 (it joins the pair's pressure term of the force: pressure_force.hpp,
/// stress_divergence.hpp),
///   Pi_ab = (alpha_a + alpha_b)/4 v_sig (-w_ab) (ws_a + ws_b)/2,  v_sig = c_a + c_b + beta |dv.e|,
/// w_ab = (u_hat_a - u_hat_b).e_ab < 0 (tetrad, e_ab the unit separation), 0 unless the pair
/// approaches, vg = (v_a - v_b).grad_a W_ab > 0 (v the coordinate velocity, gt the tetrad kernel
/// gradient): the pair's heating Pi_ab vg >= 0 is the kinetic energy its force removes. With the
/// conductivity kappa, the heat particle a receives from b at fixed sigma,
///   2 kappa (alpha_a + alpha_b)/(2 alpha) v_c g (eps_b - eps_a) |gt| / (J sigma*_ab),
/// eps = e/sigma (the rest-frame energy per weight: T dS = d eps at fixed sigma and charges),
/// v_c = sqrt(|P_a - P_b|/w_ab) (w = e + P and sigma* the means of the pair), so that
/// d eps_a/dt = sum_b (nu_b/sigma*_ab) kappa alpha_ab v_c g (eps_b - eps_a) |grad W|: a diffusion of
/// eps with diffusivity ~ kappa v_c h, stable and positive in a step dt < h/v_c, that evens out the
/// jump of eps the particles' own S leaves where sigma* is smooth (SPH's contact error); b receives
/// the opposite. A pure function of one pair (its separation, kernel gradient and both particles'
/// values), no state, no allocation.
#include <cmath>

namespace relsph::pair_terms {

/// What the dissipation reads of one particle (after the density, thermo and switch passes).
struct ShockParticle {
  double alpha;     ///< the switch alpha_a
  double cs;        ///< sound speed
  double ws;        ///< (e + P)/sigma*^2
  double spec;      ///< e/sigma, the rest-frame energy per weight
  double pressure;  ///< P
  double energy;    ///< e
  double sigma;     ///< sigma*
  double v[3];      ///< coordinate velocity dx/dtau (D components)
  double u[3];      ///< u_hat (D components, tetrad)
};

/// The coefficients of sph.shock_capturing (docs/config.md).
struct ShockCoefficients {
  double alpha, beta, conductivity;
};

/// One pair's dissipation: Pi_ab (returned), vg, the conducted heat and the pair's signal speed
/// (alpha_a + alpha_b)/2 v_sig for the time step (0 unless the pair approaches).
struct ShockPair {
  double Pi = 0.0, vg = 0.0, conduct = 0.0, signal = 0.0;
};

/// dx = x_a - x_b (coordinates), gt = the tetrad kernel gradient; the eta axis (eta_axis >= 0)
/// has the tetrad length tau d eta. J: the Jacobian sqrt(-g).
template <int D>
inline ShockPair shock_pair_dissipation(const ShockParticle& pa, const ShockParticle& pb, const double* dx,
                                        const double* gt, int eta_axis, double tau, double J,
                                        const ShockCoefficients& sc) {
  ShockPair out;
  double r2 = 0.0, wv = 0.0, wu = 0.0, g2 = 0.0;
  for (int k = 0; k < D; ++k) {
    const double scale = k == eta_axis ? tau : 1.0;  // coordinate -> tetrad (eta: tau d eta)
    const double d = dx[k] * scale, dv = (pa.v[k] - pb.v[k]) * scale;
    r2 += d * d;
    wv += dv * d;
    wu += (pa.u[k] - pb.u[k]) * d;
    out.vg += dv * gt[k];
    g2 += gt[k] * gt[k];
  }
  if (sc.conductivity > 0.0) {
    const double dp = std::fabs(pa.pressure - pb.pressure);
    const double wab = pa.energy + pa.pressure + pb.energy + pb.pressure;
    const double vc = std::sqrt(2.0 * dp / wab);
    // g = 4 eps_a eps_b/(eps_a + eps_b)^2 (1 for equal eps): a cold particle next to a hot one takes at
    // most ~4 eps of its own per kernel crossing time, so its relative heating rate, which the explicit
    // step of its velocity (heating at fixed momentum slows it) must resolve, stays ~ v_c/h
    const double sum = pa.spec + pb.spec;
    const double g = 4.0 * pa.spec * pb.spec / (sum * sum);
    out.conduct = 2.0 * sc.conductivity * (pa.alpha + pb.alpha) / sc.alpha * vc * g * (pb.spec - pa.spec) *
                  std::sqrt(g2) / (J * (pa.sigma + pb.sigma));
  }
  if (!(out.vg > 0.0) || !(wu < 0.0) || !(r2 > 0.0)) return out;
  const double inv_r = 1.0 / std::sqrt(r2);
  const double vsig = pa.cs + pb.cs + sc.beta * std::fabs(wv) * inv_r;
  out.signal = 0.5 * (pa.alpha + pb.alpha) * vsig;
  out.Pi = 0.125 * (pa.alpha + pb.alpha) * vsig * (-wu * inv_r) * (pa.ws + pb.ws);
  return out;
}

}  // namespace relsph::pair_terms
