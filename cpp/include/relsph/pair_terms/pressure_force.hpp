#pragma once
/// The ideal pressure force of one pair (docs/physics.md §5.7, the pair-symmetric form n = +1 of
/// §5.3): (grad P)_a/sigma*_a = sum_b nu_b (P_a/sigma*_a^2 + P_b/sigma*_b^2) grad_a W_ab. A pure
/// function of one pair, no state, no allocation. The pair's term is antisymmetric (grad_b W_ba =
/// -grad_a W_ab): nu_a times a's term plus nu_b times b's is zero, so the pair sums conserve
/// momentum; and summed with the velocities it is the adjoint of d sigma*/dtau (density_terms.hpp),
/// sum_a nu_a v_a.(grad P)_a/sigma*_a = sum_a nu_a (P_a/sigma*_a^2) d sigma*_a/dtau, which keeps
/// the ideal equations' energy exact.

namespace relsph::pair_terms {

/// q_ab: the pair's q_a + q_b, q = P/sigma*^2 (with adaptive h plus its grad-h term, §5.1; with
/// shock capturing plus the pair viscosity, §5.9); grad = grad_a W_ab (D components).
/// grad_a[k] += nu_b q_ab grad_k (row a's sum), grad_b[k] = -nu_a q_ab grad_k (b's term, written).
template <int D>
inline void pressure_gradient_pair(double q_ab, const double* grad, double nua, double nub, double* grad_a,
                                   double* grad_b) {
  const double c = nub * q_ab, cb = nua * q_ab;
  for (int k = 0; k < D; ++k) {
    grad_a[k] += c * grad[k];
    grad_b[k] = -(cb * grad[k]);
  }
}

}  // namespace relsph::pair_terms
