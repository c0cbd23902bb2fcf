#pragma once
/// The charge diffusion's pair term (docs/physics.md §4.4, in the pair-symmetric form of §5.7):
/// the divergence of a charge's current relative to the particle, W^k = V^k - V^0 u^k/gamma,
/// (div W)_a/sigma*_a = sum_b nu_b sum_k (W_a^k/sigma*_a^2 + W_b^k/sigma*_b^2) grad_hat_k W_ab.
/// A pure function of one pair, no state, no allocation. Antisymmetric in the pair: nu_a times
/// a's term plus nu_b times b's is zero, so the particles' charges move between them and the
/// totals stay exact. (grad(mu/T), the currents' source: difference_gradient.hpp.)

namespace relsph::pair_terms {

/// What one pair adds to the divergences of its two particles.
struct DiffusionPair {
  double to_a;  ///< nu_b f
  double to_b;  ///< -nu_a f
};

/// wa, wb: W/sigma*^2 of a and b (D components, tetrad); grad = grad_hat_a W_ab. f = sum_k (wa + wb)^k grad_k.
template <int D>
inline DiffusionPair diffusion_flux_pair(const double* wa, const double* wb, const double* grad, double nua,
                                         double nub) {
  double f = 0.0;
  for (int k = 0; k < D; ++k) f += (wa[k] + wb[k]) * grad[k];
  return {nub * f, -(nua * f)};
}

}  // namespace relsph::pair_terms
