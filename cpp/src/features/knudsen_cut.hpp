#pragma once
/// Ideal fluid where the gradient expansion has broken down (hydro.max_knudsen, docs/physics.md
/// §4.7); a feature component (features/feature.hpp).
///
/// A particle whose relaxation time is more than max_knudsen times its deformation time,
/// Kn = max(tau_pi, tau_Pi) * rate with the deformation rate of the step limit
/// (max(|theta|, sqrt(sigma:sigma), sqrt(f |du/dtau|/l))), is evolved as ideal fluid: at the
/// first stage of a step its pi and Pi are set to zero keeping its T^{tau mu} (energy and
/// momentum) and charges -- the ideal state of the same conserved densities, so the totals are
/// kept -- and for that step its relaxation equations, entropy production and step limits
/// (relaxation, deformation) are left out. It is viscous again, from pi = Pi = 0, once Kn has
/// fallen below max_knudsen / 2. Where Kn >> 1 (a light particle in near-vacuum accelerated by
/// heavy neighbours: Kn ~ 1e7) the relaxation equations cannot follow the flow at any step the
/// run could afford, and the first-order stresses they aim for are meaningless.
/// With charge diffusion the relaxation time includes tau_V and an ideal particle's currents are
/// zero (its charge per weight C, the conserved one, is kept: its rest-frame n is C sigma*/(J gamma)
/// at the new gamma); it still exchanges charge with its neighbours' currents. A particle a source
/// deposits into stays viscous (made ideal under the deposit of a spent jet, a particle's velocity
/// became non-finite; likely cause: a light-like deposit into ideal fluid drives |T^{tau i}| to
/// T^{tau tau}); on the EoS ladder the ideal state is solved on the particle's own rung.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <variant>
#include <vector>

#include "relsph/coordinates.hpp"
#include "relsph/eos_engine.hpp"
#include "relsph/ideal_inversion.hpp"
#include "relsph/particles.hpp"
#include "relsph/viscous.hpp"
#include "feature.hpp"

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class KnudsenCut {
  using Sim = Simulation<D, Coords, Viscous, Charged>;
  using Geo = Geometry<D, Coords>;
  static constexpr int kShear = StateLayout::kShearComponents;

 public:
  void on_initialise() {
    ideal_.clear();
    cuts_ = 0;
  }
  /// Whether particle a is evolved as ideal fluid in this step.
  bool is_ideal(Index a) const { return !ideal_.empty() && ideal_[static_cast<std::size_t>(a)] != 0; }
  /// Particles evolved as ideal fluid now.
  long ideal_count() const {
    long c = 0;
    for (const std::uint8_t f : ideal_) c += f;
    return c;
  }
  /// Times a particle became ideal over the run.
  long cuts() const { return cuts_; }
  /// Per particle, 1 where evolved as ideal fluid (snapshots).
  std::vector<double> flags(Index n) const {
    std::vector<double> out(static_cast<std::size_t>(n), 0.0);
    for (std::size_t a = 0; a < ideal_.size() && a < out.size(); ++a) out[a] = ideal_[a];
    return out;
  }

  /// At the first stage of a step, the state y at tau just evaluated: decides which particles
  /// are ideal this step and takes pi and Pi out of those that still carry them, at their
  /// T^{tau mu}. Returns whether the state changed (the stage is then evaluated again).
  bool on_first_stage(Sim& sim, double* y, double tau) {
    if constexpr (!Viscous) {
      return false;
    } else {
      const double K = sim.settings_.hydro.max_knudsen;
      if (!(K > 0.0)) return false;
      const Index n = sim.particles_.size();
      ideal_.resize(static_cast<std::size_t>(n), 0);
      const StateLayout& L = sim.particles_.layout;
      // A particle a source deposits into stays viscous (its pi takes up what the deposit brings).
      const double* deposit = sim.source_coupling_.active() ? sim.source_coupling_.dP() : nullptr;
      // Each particle's decision and ideal state are its own (the EoS calls are thread-safe):
      // the same bits for any thread count.
      bool changed = false;
      long cuts = 0;
#pragma omp parallel for schedule(static) reduction(|| : changed) reduction(+ : cuts) if (n > kParallelMin)
      for (Index a = 0; a < n; ++a) {
        if (sim.dead_particles_.is_dead(a)) continue;
        if (deposit) {
          bool fed = false;
          for (int k = 0; k <= D; ++k) fed = fed || deposit[static_cast<std::size_t>(k) * n + a] != 0.0;
          if (fed) {
            ideal_[static_cast<std::size_t>(a)] = 0;
            continue;
          }
        }
        double relax = 0.0;
        if (sim.shear_on_) relax = std::max(relax, sim.particles_.tau_pi[a]);
        if (sim.bulk_on_) relax = std::max(relax, sim.particles_.tau_Pi[a]);
        if constexpr (Charged)
          if (sim.diffusion_) relax = std::max(relax, sim.diffusion_relaxation_time_of(a));
        const double kn = relax * sim.deformation_rate_of(a, true);
        std::uint8_t& flag = ideal_[static_cast<std::size_t>(a)];
        if (!flag && kn > K) {
          flag = 1;
          ++cuts;
        } else if (flag && kn < 0.5 * K) {
          flag = 0;
        }
        if (!flag) continue;
        bool stressed = L.bulk(y)[a] != 0.0;
        for (int q = 0; q < kShear; ++q) stressed = stressed || L.shear(y, q)[a] != 0.0;
        if constexpr (Charged)
          if (sim.diffusion_)
            for (int X = 0; X < 3; ++X)
              for (int k = 0; k < D; ++k) stressed = stressed || L.diffusion_current(y, X, k)[a] != 0.0;
        if (stressed) {
          if (make_ideal(sim, y, tau, a)) changed = true;
          else flag = 0;  // no ideal state of its T^{tau mu}: it stays viscous
        }
      }
      cuts_ += cuts;
      return changed;
    }
  }

  template <class Archive>
  void serialize(Archive& a) {
    a.io(ideal_), a.io(cuts_);
  }
  template <class Add>
  void memory(const Add& add) const {
    add("knudsen_cut", ideal_);
  }

 private:
  /// Replaces particle a's state by the ideal one of the same T^{00}, T^{0i} (tetrad) and lab
  /// charge densities: pi = Pi = 0 (and V = 0: the state's charge per weight C includes J V^0/sigma*,
  /// so the lab density C sigma*/J is kept), new u and specific entropy. sigma* (positions) is unchanged,
  /// so the particle's energy nu T^{00}/(sigma* ...) and momentum are kept exactly up to the
  /// root finder's tolerance.
  bool make_ideal(Sim& sim, double* y, double tau, Index a) {
    const StateLayout& L = sim.particles_.layout;
    const auto& P = sim.particles_;
    const double J = Geo::jacobian(tau);
    double u[4], p5[kShear], pi[4][4] = {};
    sim.tetrad_velocity(y, a, u);
    for (int q = 0; q < kShear; ++q) p5[q] = L.shear(y, q)[a];
    if (sim.shear_on_) viscous::reconstruct_shear<double>(u, p5, pi);
    const double Pi = L.bulk(y)[a];
    const double w = P.energy_density[a] + P.pressure[a] + Pi;
    const double E = w * u[0] * u[0] - P.pressure[a] - Pi + pi[0][0];
    double Mvec[3] = {0.0, 0.0, 0.0}, M2 = 0.0;
    for (int k = 0; k < D; ++k) {
      const int t = sim.axes_[k];
      Mvec[k] = w * u[0] * u[t] + pi[0][t];
      M2 += Mvec[k] * Mvec[k];
    }
    const double M = std::sqrt(M2);
    // The lab charge densities n gamma = N sigma*/J stay: n = N sigma*/(J gamma) at the new gamma.
    double N[3] = {0.0, 0.0, 0.0};
    if constexpr (Charged)
      for (int X = 0; X < 3; ++X) N[X] = L.specific_charge(y, X)[a];
    const double lab = P.sigma_star[a] / J;  // sigma gamma
    double s_new = 0.0;
    bool ok = true;
    auto state_at = [&](double e, double gamma, double& pressure, double& entropy) {
      if (sim.ceos_) {  // a charged family (also without evolved charges: n = 0)
        double n[3];
        for (int X = 0; X < 3; ++X) n[X] = N[X] * lab / gamma;
        // The ladder: on the particle's own rung (it changes rung only where that one fails).
        const InversionResult r = sim.ceos_->index() == 4
                                      ? std::get<4>(*sim.ceos_).rung_from_densities(sim.particles_.eos_rung[a], e, n)
                                      : thermo_from_energy_density(*sim.ceos_, e, n);
        if (!usable(r)) return false;
        pressure = r.thermo.p, entropy = r.thermo.s;
        return true;
      }
      const Thermo th = std::visit([&](const auto& eos) { return eos.from_energy_density(e); }, sim.eos_);
      pressure = th.pressure, entropy = th.entropy_density;
      return std::isfinite(pressure) && std::isfinite(entropy) && entropy > 0.0;
    };
    double v = 0.0;
    const bool solved = ideal_velocity_from_conserved(E, M, [&](double e, double gamma) {
      double p = 0.0, s = 0.0;
      if (!state_at(e, gamma, p, s)) ok = false;
      return ok ? p : -1.0;
    }, v);
    if (!solved || !ok) return false;
    const double gamma = 1.0 / std::sqrt((1.0 - v) * (1.0 + v));
    double pressure = 0.0;
    if (!state_at(E - M * v, gamma, pressure, s_new)) return false;
    for (int k = 0; k < D; ++k) L.u(y, k)[a] = M > 0.0 ? gamma * v * Mvec[k] / M : 0.0;
    for (int q = 0; q < kShear; ++q) L.shear(y, q)[a] = 0.0;
    L.bulk(y)[a] = 0.0;
    if constexpr (Charged)
      if (sim.diffusion_)
        for (int X = 0; X < 3; ++X)
          for (int k = 0; k < D; ++k) L.diffusion_current(y, X, k)[a] = 0.0;
    L.specific_entropy(y)[a] = s_new * gamma / lab;  // S = s / sigma, sigma = sigma*/(J gamma)
    return true;
  }

  std::vector<std::uint8_t> ideal_;  ///< per particle: evolved as ideal fluid this step
  long cuts_ = 0;
};

}  // namespace detail
}  // namespace relsph
