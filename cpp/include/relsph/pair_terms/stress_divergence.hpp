#pragma once
/// The viscous momentum equation's pair term (docs/physics.md §5.7): the divergence of the
/// momentum flux Sigma^{ji} = (P + Pi) delta^{ji} + pi^{ji} - pi^{0i} v^j in the pair-symmetric
/// form, (grad_j Sigma^{ji})_a/sigma*_a = sum_b nu_b sum_j (Z_a^{ji} + Z_b^{ji}) grad_j W_ab with
/// Z = Sigma/sigma*^2. Pure functions of one pair, no state, no allocation. The pair term is
/// antisymmetric (momentum is conserved by the pair sums), and its work on v is the adjoint of the
/// difference-form velocity gradient (difference_gradient.hpp): sum_a nu_a v_a.F_a =
/// -sum_a nu_a Z_a^{ji} (sigma* grad_j v^i)_a, the pairing of the entropy production that keeps
/// the viscous equations' energy exact (§5.3).

namespace relsph::pair_terms {

/// The pair's flux f^i = sum_j (Z_a + Z_b)^{ji} grad_j: Za, Zb row-major (Z[j * D + i]),
/// grad = grad_hat_a W_ab (tetrad components: in Milne the eta component over tau).
template <int D>
inline void stress_pair_flux(const double* Za, const double* Zb, const double* grad, double* f) {
  for (int i = 0; i < D; ++i) f[i] = 0.0;
  for (int j = 0; j < D; ++j)
    for (int i = 0; i < D; ++i) f[i] += grad[j] * (Za[j * D + i] + Zb[j * D + i]);
}

/// An isotropic pair pressure p_ab joins the flux, f^i += p_ab grad_i (the shock-capturing pair
/// viscosity, §5.9).
template <int D>
inline void add_pair_pressure(double p_ab, const double* grad, double* f) {
  for (int i = 0; i < D; ++i) f[i] += p_ab * grad[i];
}

/// The pair's flux to both rows: row_a[i] += nu_b f^i, row_b[i] = -nu_a f^i (written).
template <int D>
inline void stress_divergence_pair(const double* f, double nua, double nub, double* row_a, double* row_b) {
  for (int i = 0; i < D; ++i) {
    row_a[i] += nub * f[i];
    row_b[i] = -(nua * f[i]);
  }
}

}  // namespace relsph::pair_terms
