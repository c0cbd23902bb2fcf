#pragma once
/// The difference-form gradient estimator of one pair (docs/physics.md §5.3, n = -1):
/// sigma*_a (grad A)_a = sum_b nu_b (A_b - A_a) grad_a W_ab, exact for a constant A. The density
/// pass sums it for the velocity gradient of v = u_hat/gamma (§5.3) and, with
/// sph.gradient_correction, for the two matrices of the corrected gradient G = A L^{-1} (§5.6):
/// A^i_k with u_hat itself and L^j_k with the positions, A_b - A_a = x_b - x_a; the diffusion
/// pass for grad(mu/T) (§4.4); the freeze-out tracking for the gradient of the criterion, the
/// normal of a crossing element. A pure function of one pair, no state, no allocation.

namespace relsph::pair_terms {

/// One component of A: diff = A_b - A_a, grad = grad_a W_ab (D components). Row a receives
/// row_a[j] += nu_b diff grad_j; row b's term, (A_a - A_b) grad_b W_ba with grad_b W_ba =
/// -grad_a W_ab, is the same product with nu_a: row_b[j] = nu_a diff grad_j (written, not added).
template <int D>
inline void difference_gradient_pair(double diff, const double* grad, double nua, double nub, double* row_a,
                                     double* row_b) {
  const double d = nub * diff, e = nua * diff;
  for (int j = 0; j < D; ++j) {
    row_a[j] += d * grad[j];
    row_b[j] = e * grad[j];
  }
}

}  // namespace relsph::pair_terms
