#pragma once
/// The density pass's own pair terms (docs/physics.md §5.2): the reference density
/// sigma*_a = sum_b nu_b W_ab and its exact time derivative d sigma*_a/dtau = sum_b nu_b
/// (v_a - v_b).grad_a W_ab, v the coordinate velocity dx/dtau. A pure function of one pair (the
/// pair's W and grad_a W_ab, both particles' weights and velocities), no state, no allocation: the
/// symmetric pair pass of the engine sums it over a half list, a full-list or GPU pass may sum
/// the row a part alone. (The velocity gradients of the same pass: difference_gradient.hpp.)

namespace relsph::pair_terms {

/// What one pair adds to the sums of its two particles a (the row) and b.
struct DensityPair {
  double sigma_a;  ///< nu_b W_ab (to sigma*_a)
  double sigma_b;  ///< nu_a W_ab (to sigma*_b; W_ba = W_ab)
  double rate_a;   ///< nu_b (v_a - v_b).grad_a W_ab (to d sigma*_a/dtau)
  double rate_b;   ///< nu_a (v_a - v_b).grad_a W_ab (to d sigma*_b/dtau: (v_b - v_a).grad_b W_ba, the same number)
};

/// grad: grad_a W_ab (D components); va, vb: the coordinate velocities of a and b.
template <int D>
inline DensityPair density_pair(double W, const double* grad, double nua, double nub, const double* va,
                                const double* vb) {
  double vg = 0.0;
  for (int k = 0; k < D; ++k) vg += (va[k] - vb[k]) * grad[k];
  return {nub * W, nua * W, nub * vg, nua * vg};
}

}  // namespace relsph::pair_terms
