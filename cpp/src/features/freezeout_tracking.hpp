#pragma once
/// Freeze-out tracking: the particles whose criterion (T or e) crosses the threshold, and the
/// surface elements they leave (docs/physics.md §8); a feature component (features/feature.hpp).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "relsph/coordinates.hpp"
#include "relsph/freezeout.hpp"
#include "relsph/pair_terms/difference_gradient.hpp"
#include "relsph/particles.hpp"
#include "relsph/simulation.hpp"
#include "relsph/units.hpp"
#include "relsph/viscous.hpp"
#include "feature.hpp"

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class FreezeoutTracking {
  using Sim = Simulation<D, Coords, Viscous, Charged>;
  using Geo = Geometry<D, Coords>;
  static constexpr int kShear = StateLayout::kShearComponents;

 public:
  void configure(bool isolation_all) { isolation_all_ = isolation_all; }

  void on_initialise(Sim& sim, const double* y) {
    frozen_count_ = 0;
    isolated_count_ = 0;
    elements_.clear();
    element_diffusion_.clear();
    if (sim.criterion_.enabled()) start_freezeout(sim, y);
  }
  void on_step_start(Sim& sim, const double* y) {
    if (sim.criterion_.enabled()) detect_crossings(sim, y);
  }
  /// Every particle has frozen out (a run with a criterion).
  bool all_frozen(Index n) const { return frozen_count_ == n; }
  /// Particles frozen out so far, and of those the ones frozen out isolated above the threshold.
  Index frozen_count() const { return frozen_count_; }
  long isolated_count() const { return isolated_count_; }
  /// Crossings are being tracked (the initial state has been recorded).
  bool tracking() const { return detected_step_ >= 0; }
  /// 1 per particle (n of them) once it has frozen out, or null in a run without a criterion.
  const unsigned char* frozen_flags(Index n) const {
    return frozen_.size() == static_cast<std::size_t>(n) ? frozen_.data() : nullptr;
  }
  /// The buffer the density pass fills with each particle's weight of the other unfrozen
  /// particles in its kernel (the isolated rule of detect_crossings).
  double* live_weight_buffer(Index n) {
    live_weight_.resize(static_cast<std::size_t>(n));
    return live_weight_.data();
  }

  template <class Archive>
  void serialize(Archive& a) {
    a.io(previous_criterion_), a.io(previous_), a.io(frozen_), a.io(frozen_count_), a.io(isolated_count_);
    a.io(live_weight_), a.io(elements_), a.io(previous_diffusion_), a.io(element_diffusion_);
    a.io(previous_tau_), a.io(detected_step_);
  }

  template <class Add>
  void memory(const Add& add) const {
    add("freezeout.previous_criterion", previous_criterion_);
    add("freezeout.previous", previous_);
    add("freezeout.previous_diffusion", previous_diffusion_);
    add("freezeout.element_diffusion", element_diffusion_);
    add("freezeout.frozen", frozen_);
    add("freezeout.crossing_wanted", crossing_wanted_);
    add("freezeout.crossing_value", crossing_value_);
    add("freezeout.crossing_gradient", crossing_gradient_);
    add("freezeout.crossing", crossing_);
  }

  /// Per-particle values at the current state that elements are interpolated from.
  void current_record(const Sim& sim, const double* y, Index a, double* rec) const {
    // rec: X, tau-independent fields: pos[D], u[4], T, e, P, Pi, pi[10]
    const auto& P = sim.particles_;
    const StateLayout& L = P.layout;
    rec[0] = sim.criterion_.of(P.temperature[a], P.energy_density[a]);
    double x4[4] = {0, 0, 0, 0};
    for (int k = 0; k < D; ++k) x4[sim.axes_[k]] = L.position(y, k)[a];
    double u[4];
    sim.tetrad_velocity(y, a, u);
    for (int m = 1; m < 4; ++m) rec[m] = x4[m];
    for (int m = 0; m < 4; ++m) rec[4 + m] = u[m];
    rec[8] = P.temperature[a];
    rec[9] = P.energy_density[a];
    rec[10] = P.pressure[a];
    rec[11] = 0.0;
    for (int c = 0; c < 10; ++c) rec[12 + c] = 0.0;
    for (int X = 0; X < 3; ++X) rec[22 + X] = sim.ceos_ ? P.chemical_potential[X * P.size() + a] : 0.0;
    if constexpr (Viscous) {
      rec[11] = L.bulk(y)[a];
      if (sim.shear_on_) {
        double p5[kShear], pi[4][4] = {};
        for (int q = 0; q < kShear; ++q) p5[q] = L.shear(y, q)[a];
        viscous::reconstruct_shear<double>(u, p5, pi);
        static constexpr int ra[10] = {0, 0, 0, 0, 1, 1, 1, 2, 2, 3}, rb[10] = {0, 1, 2, 3, 1, 2, 3, 2, 3, 3};
        for (int c = 0; c < 10; ++c) rec[12 + c] = pi[ra[c]][rb[c]];
      }
    }
    // Diffusion runs: the spatial tetrad components V_X^k (particle axis order), after the rest.
    if (sim.diffusion_)
      for (int X = 0; X < 3; ++X)
        for (int k = 0; k < D; ++k) rec[kRecord + X * D + k] = L.diffusion_current(y, X, k)[a];
  }
  static constexpr int kRecord = 25;
  /// Record slots including the diffusion currents (3 D, kept in previous_diffusion_).
  static constexpr int kRecordAll = kRecord + 3 * D;

  /// The record of particle a at this check, kept for the next: the criterion in double (the
  /// crossing fraction divides by its change over a step), the interpolated values in float
  /// (their rounding, 1e-7, is far below the interpolation error across a step).
  void store_record(Sim& sim, Index a, const double* rec) {
    previous_criterion_[a] = rec[0];
    for (int m = 1; m < kRecord; ++m) previous_[static_cast<std::size_t>(a) * (kRecord - 1) + m - 1] = static_cast<float>(rec[m]);
    if (sim.diffusion_)
      for (int m = kRecord; m < kRecordAll; ++m)
        previous_diffusion_[static_cast<std::size_t>(a) * (3 * D) + m - kRecord] = static_cast<float>(rec[m]);
  }

  /// The element's diffusion currents V_X^mu (tetrad, 4 per charge, B S Q) from the record's
  /// spatial components, V^0 from u_mu V^mu = 0 with the element's u (as u^0 from u.u = 1).
  void push_element_diffusion(Sim& sim, const SurfaceElement& el, const double* rec) {
    for (int X = 0; X < 3; ++X) {
      double V[4] = {0, 0, 0, 0};
      for (int k = 0; k < D; ++k) V[sim.axes_[k]] = rec[kRecord + X * D + k];
      V[0] = (el.u[1] * V[1] + el.u[2] * V[2] + el.u[3] * V[3]) / el.u[0];
      for (int m = 0; m < 4; ++m) element_diffusion_.push_back(V[m]);
    }
  }

  void start_freezeout(Sim& sim, const double* y) {
    const Index n = sim.particles_.size();
    previous_criterion_.assign(n, 0.0);
    previous_.assign(static_cast<std::size_t>(kRecord - 1) * n, 0.0f);
    previous_diffusion_.assign(sim.diffusion_ ? static_cast<std::size_t>(3 * D) * n : 0, 0.0f);
    double rec[kRecordAll];
    frozen_.assign(n, 0);
    frozen_count_ = 0;
    for (Index a = 0; a < n; ++a) {
      current_record(sim, y, a, rec);
      store_record(sim, a, rec);
      // Already below the threshold at the start: never crosses, contributes no element.
      if (rec[0] <= sim.criterion_.value) frozen_[a] = 1;
      frozen_count_ += frozen_[a];
    }
    previous_tau_ = sim.tau_;
    detected_step_ = sim.steps_;
  }

  /// Elements of every particle whose criterion crossed the threshold since the last check
  /// (derived fields, neighbour list and kernel factors must be those of the state y at tau_).
  void detect_crossings(Sim& sim, const double* y) {
    if (detected_step_ == sim.steps_ || !(sim.tau_ > previous_tau_)) return;
    const Index n = sim.particles_.size();
    const auto& P = sim.particles_;
    const auto& off = sim.neighbours_.offsets();
    const auto& idx = sim.neighbours_.indices();
    const double* pos[3];
    sim.positions_of(y, pos);
    const double Xf = sim.criterion_.value, dtau = sim.tau_ - previous_tau_;
    double now[kRecordAll];
    // 1. Which particles cross in this step (the others record their current values).
    std::vector<Index>& crossing = crossing_;
    crossing.clear();
    const double w0 = sim.kernel_.self_value();
    const bool have_live = live_weight_.size() == static_cast<std::size_t>(n);
    for (Index a = 0; a < n; ++a) {
      if (frozen_[a]) continue;
      current_record(sim, y, a, now);
      // Isolated from the live fluid: the other unfrozen particles weigh less in its kernel
      // than the particle itself (no neighbour at all, or only frozen ones, or one live
      // partner). The region above the threshold around it is then smaller than one particle:
      // not resolved fluid (a lone particle feels no pressure gradient and keeps its own
      // kernel's density, cooling only as tau^(-1/3)). It is frozen out where it is; v-USPhydro
      // and CCAKE do the same with particles that have no neighbour left.
      const double w0a = sim.adaptive_ ? sim.self_weight(a) : w0;  // the particle's own W(0; h_a)
      // freezeout.isolation: the other unfrozen particles (live) or all others weigh less than a
      const bool isolated = isolation_all_      ? P.sigma_star[a] - P.weight[a] * w0a < P.weight[a] * w0a
                            : have_live ? live_weight_[a] < P.weight[a] * w0a
                                        : P.sigma_star[a] <= P.weight[a] * w0a;
      if (now[0] > Xf && !isolated) {
        store_record(sim, a, now);
        continue;
      }
      crossing.push_back(a);
    }
    if (crossing.empty()) {
      previous_tau_ = sim.tau_;
      detected_step_ = sim.steps_;
      return;
    }
    // 2. Spatial gradient of X (difference form, coordinate components, pair_terms/
    // difference_gradient.hpp) at the current state for the crossing particles: one pass over
    // the half list, each pair giving both rows.
    // (scratch arrays kept between calls: no allocation inside the time loop)
    std::vector<unsigned char>& wanted = crossing_wanted_;
    std::vector<double>& Xc = crossing_value_;
    std::vector<double>& gradX = crossing_gradient_;
    wanted.assign(n, 0);
    for (const Index a : crossing) wanted[a] = 1;
    Xc.resize(n);
    gradX.assign(static_cast<std::size_t>(D) * n, 0.0);
    for (Index a = 0; a < n; ++a) Xc[a] = sim.criterion_.of(P.temperature[a], P.energy_density[a]);
    for (Index a = 0; a < n; ++a) {
      double xa[D];
      for (int k = 0; k < D; ++k) xa[k] = pos[k][a];
      for (Index p = off[a]; p < off[a + 1]; ++p) {
        const Index b = idx[p];
        if (!wanted[a] && !wanted[b]) continue;
        double dx[D], g[D];
        for (int k = 0; k < D; ++k) dx[k] = xa[k] - pos[k][b];
        sim.pair_gradient(a, b, dx, g);
        double row_a[D] = {}, row_b[D];
        pair_terms::difference_gradient_pair<D>(Xc[b] - Xc[a], g, P.weight[a], P.weight[b], row_a, row_b);
        if (wanted[a])
          for (int k = 0; k < D; ++k) gradX[k * n + a] += row_a[k];
        if (wanted[b])
          for (int k = 0; k < D; ++k) gradX[k * n + b] += row_b[k];
      }
    }
    // 3. One element per crossing particle, in the user's particle order.
    if (!sim.particle_id_.empty())
      std::sort(crossing.begin(), crossing.end(), [&](Index p, Index q) { return sim.particle_id_[p] < sim.particle_id_[q]; });
    for (const Index a : crossing) {
      current_record(sim, y, a, now);
      double before[kRecordAll];
      before[0] = previous_criterion_[a];
      for (int m = 1; m < kRecord; ++m) before[m] = previous_[static_cast<std::size_t>(a) * (kRecord - 1) + m - 1];
      if (sim.diffusion_)
        for (int m = kRecord; m < kRecordAll; ++m) before[m] = previous_diffusion_[static_cast<std::size_t>(a) * (3 * D) + m - kRecord];
      const double X0 = before[0], X1 = now[0];
      frozen_[a] = 1;
      ++frozen_count_;
      if (X1 > Xf) {
        // Isolated above the threshold: the element is the particle's rest-frame volume at tau_,
        // dsigma_mu = (J gamma nu/sigma*) u_mu (covariant, eta component tau^2 u^eta), so that
        // u.dsigma = nu/sigma as for every element.
        ++isolated_count_;
        SurfaceElement el;
        el.x[0] = sim.tau_;
        for (int m = 1; m < 4; ++m) el.x[m] = now[m];
        for (int m = 0; m < 4; ++m) el.u[m] = now[4 + m];
        el.T = now[8];
        el.e = now[9];
        el.P = now[10];
        el.Pi = now[11];
        for (int c = 0; c < 10; ++c) el.pi[c] = now[12 + c];
        for (int X = 0; X < 3; ++X) el.mu[X] = now[22 + X];
        const double c = Geo::jacobian(sim.tau_) * el.u[0] * P.weight[a] / P.sigma_star[a];
        el.dsigma[0] = c * el.u[0];
        for (int m = 1; m < 4; ++m) el.dsigma[m] = -c * el.u[m] * (Coords::is_milne && m == 3 ? sim.tau_ : 1.0);
        elements_.push_back(el);
        if (sim.diffusion_) push_element_diffusion(sim, el, now);
        continue;
      }
      const double f = X0 > X1 ? (X0 - Xf) / (X0 - X1) : 1.0;  // fraction of the step
      SurfaceElement el;
      el.x[0] = previous_tau_ + f * dtau;
      for (int m = 1; m < 4; ++m) el.x[m] = before[m] + f * (now[m] - before[m]);
      for (int m = 1; m < 4; ++m) el.u[m] = before[4 + m] + f * (now[4 + m] - before[4 + m]);
      el.u[0] = std::sqrt(1.0 + el.u[1] * el.u[1] + el.u[2] * el.u[2] + el.u[3] * el.u[3]);  // u.u = 1
      el.T = before[8] + f * (now[8] - before[8]);
      el.e = before[9] + f * (now[9] - before[9]);
      el.P = before[10] + f * (now[10] - before[10]);
      el.Pi = before[11] + f * (now[11] - before[11]);
      for (int c = 0; c < 10; ++c) el.pi[c] = before[12 + c] + f * (now[12 + c] - before[12 + c]);
      for (int X = 0; X < 3; ++X) el.mu[X] = before[22 + X] + f * (now[22 + X] - before[22 + X]);
      double grad[D];
      for (int k = 0; k < D; ++k) grad[k] = gradX[k * n + a];
      double advection = 0.0;
      for (int k = 0; k < D; ++k) {
        grad[k] /= P.sigma_star[a];
        advection += sim.coordinate_velocity_[k * n + a] * grad[k];
      }
      // Lagrangian rate over the step (< 0: the particle cooled through X_f) and the Eulerian
      // time derivative d_tau X = rate - v^i d_i X.
      const double rate = (X1 - X0) / dtau;
      const double dXdtau = rate - advection;
      // dsigma_mu = J dV n_mu / (-rate), n_mu = -d_mu X: then u^mu dsigma_mu = nu/sigma, the
      // particle's rest-frame volume, i.e. each particle carries its share through once.
      const double scale = Geo::jacobian(el.x[0]) * P.weight[a] / P.sigma_star[a] / (-rate);
      el.dsigma[0] = -dXdtau * scale;
      el.dsigma[1] = el.dsigma[2] = el.dsigma[3] = 0.0;
      for (int k = 0; k < D; ++k) el.dsigma[sim.axes_[k]] = -grad[k] * scale;
      elements_.push_back(el);
      if (sim.diffusion_) {
        for (int m = kRecord; m < kRecordAll; ++m) now[m] = before[m] + f * (now[m] - before[m]);
        push_element_diffusion(sim, el, now);
      }
    }
    previous_tau_ = sim.tau_;
    detected_step_ = sim.steps_;
  }

  std::vector<NamedField> freezeout_surface(const Sim& sim) const {
    const std::size_t m = elements_.size();
    auto field = [&](const char* name, int columns, bool vector) {
      return NamedField{name, columns, std::vector<double>(m * columns), vector};
    };
    NamedField x = field("position", 4, true), ds = field("dsigma", 4, true), u = field("u", 4, true);
    NamedField T = field("temperature", 1, false), mu = field("chemical_potential", 3, true);
    NamedField e = field("energy_density", 1, false), P = field("pressure", 1, false);
    NamedField pi = field("shear_stress", 10, false), Pi = field("bulk_pressure", 1, false);
    const double hb = units::hbarc;
    for (std::size_t i = 0; i < m; ++i) {
      const SurfaceElement& el = elements_[i];
      for (int c = 0; c < 4; ++c) {
        x.data[i * 4 + c] = el.x[c];
        ds.data[i * 4 + c] = el.dsigma[c];
        u.data[i * 4 + c] = el.u[c];
      }
      T.data[i] = el.T * hb;
      e.data[i] = el.e * hb;
      P.data[i] = el.P * hb;
      Pi.data[i] = el.Pi * hb;
      for (int X = 0; X < 3; ++X) mu.data[i * 3 + X] = el.mu[X] * hb;
      for (int c = 0; c < 10; ++c) pi.data[i * 10 + c] = el.pi[c] * hb;
    }
    std::vector<NamedField> out{x, ds, u, T, mu, e, P, pi, Pi};
    // Diffusion runs: V_B^mu, V_S^mu, V_Q^mu (tetrad, as u) [1/fm^3], 12 columns per element.
    if (sim.diffusion_) out.push_back(NamedField{"diffusion_current", 12, element_diffusion_, true});
    return out;
  }

 private:
  bool isolation_all_ = false;        ///< freezeout.isolation all
  std::vector<double> previous_criterion_;  ///< the criterion per particle at the previous check
  std::vector<float> previous_;         ///< the other kRecord - 1 values per particle (store_record)
  std::vector<unsigned char> frozen_;   ///< 1 once a particle has crossed (or started below)
  Index frozen_count_ = 0;              ///< number of 1s in frozen_
  long isolated_count_ = 0;             ///< of those, frozen out because isolated above the threshold
  std::vector<double> live_weight_;     ///< freeze-out runs: sum over other unfrozen b of nu_b W_ab
  std::vector<SurfaceElement> elements_;
  std::vector<float> previous_diffusion_;   ///< diffusion runs: V_X^k of the previous check, 3 D per particle
  std::vector<double> element_diffusion_;   ///< diffusion runs: V_X^mu of each element, 12 per element (tetrad)
  std::vector<Index> crossing_;                 ///< scratch of detect_crossings
  std::vector<unsigned char> crossing_wanted_;  ///< scratch of detect_crossings
  std::vector<double> crossing_value_, crossing_gradient_;  ///< scratch of detect_crossings
  double previous_tau_ = 0.0;
  long detected_step_ = -1;
};

}  // namespace detail
}  // namespace relsph
