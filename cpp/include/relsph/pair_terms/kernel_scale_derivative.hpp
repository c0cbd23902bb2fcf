#pragma once
/// The change of a pair's kernel with its smoothing factor (docs/physics.md §5.1, adaptive
/// smoothing lengths): W(dx; s) = W(dx/s; 1)/s^D gives W'_ab = dW_ab/ds_ab = -(D W_ab + dx .
/// grad_a W_ab)/s_ab at the pair's s_ab = (s_a + s_b)/2, symmetric in the pair. The engine's pair
/// sums of it: the h part of d sigma*/dtau and the grad-h term of the ideal pressure force. A pure
/// function of one pair, no state, no allocation.

namespace relsph::pair_terms {

/// dx = x_a - x_b, grad = grad_a W_ab (D components, coordinates), s_ab the pair's factor.
template <int D>
inline double kernel_scale_derivative(double W, const double* dx, const double* grad, double s_ab) {
  double r_grad = 0.0;
  for (int k = 0; k < D; ++k) r_grad += dx[k] * grad[k];
  return -(D * W + r_grad) / s_ab;
}

}  // namespace relsph::pair_terms
