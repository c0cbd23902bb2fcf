#pragma once
/// The pair terms of the gradient deconvolution (docs/physics.md §5.6): the smoothing residual
/// R_a = sum_b V_b W_ab (G_b - G_a), V = nu/sigma*, the O(h^2) smoothing error of an SPH
/// gradient G that one van Cittert step removes, and the kernel's first moment
/// m1_a = sum_b V_b W_ab (x_b - x_a), which tells where R is that second-order estimate (near a
/// free edge it has a first-order part). Pure functions of one pair, no state, no allocation.

namespace relsph::pair_terms {

/// F components: diff[m] = G_b - G_a; row_a[m] += V_b W diff, row_b[m] = -V_a W diff (written:
/// b's term is V_a W (G_a - G_b)).
template <int F>
inline void smoothing_residual_pair(double W, double Va, double Vb, const double* diff, double* row_a, double* row_b) {
  const double wb = Vb * W, wa = Va * W;
  for (int m = 0; m < F; ++m) {
    row_a[m] += wb * diff[m];
    row_b[m] = -(wa * diff[m]);
  }
}

/// dx = x_a - x_b (D components): row_a[k] += -V_b W dx_k, row_b[k] = V_a W dx_k (written).
template <int D>
inline void first_moment_pair(double W, double Va, double Vb, const double* dx, double* row_a, double* row_b) {
  const double wb = Vb * W, wa = Va * W;
  for (int k = 0; k < D; ++k) {
    row_a[k] += -(wb * dx[k]);
    row_b[k] = wa * dx[k];
  }
}

}  // namespace relsph::pair_terms
