#pragma once
/// The stress regulator (hydro.regulator, off by default): bounds sqrt(pi:pi)/P and |Pi|/P after
/// every step and counts each action and the energy it changed; a feature component
/// (features/feature.hpp).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "relsph/coordinates.hpp"
#include "relsph/particles.hpp"
#include "relsph/viscous.hpp"
#include "feature.hpp"

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class Regulator {
  using Sim = Simulation<D, Coords, Viscous, Charged>;
  using Geo = Geometry<D, Coords>;
  static constexpr int kShear = StateLayout::kShearComponents;

 public:
  void on_initialise() {
    regulator_pending_.clear();
    regulator_energy_ = 0.0;
  }
  void on_step_end(Sim& sim) {
    if constexpr (Viscous) regulate(sim);
  }
  /// Actions so far (a stress scaled back counts once per particle and step).
  long count() const { return regulated_; }
  /// The energy the regulation changed so far (internal units; Conservation::regulator_energy).
  double energy() const { return regulator_energy_; }

  /// The energy the last regulation changed, now that sigma* of the regulated state is known
  /// (call right after an evaluation of the state at tau; summed in particle order).
  void flush(const Sim& sim) {
    if (regulator_pending_.empty()) return;
    const double J = Geo::jacobian(sim.tau_);
    double sum = 0.0;
    for (std::size_t a = 0; a < regulator_pending_.size(); ++a)
      if (regulator_pending_[a] != 0.0) {
        sum += regulator_pending_[a] * J / sim.particles_.sigma_star[a];
        regulator_pending_[a] = 0.0;
      }
    regulator_energy_ += sum;
  }

  template <class Archive>
  void serialize(Archive& a) {
    a.io(regulated_), a.io(regulator_pending_), a.io(regulator_energy_);
  }
  template <class Add>
  void memory(const Add&) const {}

  /// The regulator (off by default): scales pi back where sqrt(pi:pi)/P exceeds its bound
  /// and Pi where |Pi|/P does, using P of the last evaluation; each action is counted.
  void regulate(Sim& sim) {
    const double max_shear = sim.settings_.hydro.regulator.max_inverse_reynolds, max_bulk = sim.settings_.hydro.regulator.max_bulk_inverse_reynolds;
    if (!(max_shear > 0.0) && !(max_bulk > 0.0)) return;
    const StateLayout& L = sim.particles_.layout;
    const Index n = sim.particles_.size();
    double* y = sim.particles_.state.data();
    long actions = 0;
    // The change of nu T^{tau tau} each action causes (pi^{00} scales with pi; Pi enters as
    // Pi (gamma^2 - 1)), over sigma* once the next evaluation has it (flush).
    // Dead particles are left out: the totals carry them at their energy at death.
    regulator_pending_.resize(n, 0.0);
#pragma omp parallel for schedule(static) reduction(+ : actions) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      const double P = sim.particles_.pressure[a];
      double u[4];
      sim.tetrad_velocity(y, a, u);
      double dT00 = 0.0;
      if (sim.shear_on_ && max_shear > 0.0) {
        double p5[kShear], pi[4][4] = {};
        for (int q = 0; q < kShear; ++q) p5[q] = L.shear(y, q)[a];
        viscous::reconstruct_shear<double>(u, p5, pi);
        const double norm = std::sqrt(std::max(0.0, viscous::contract(pi, pi)));
        if (norm > max_shear * P) {
          const double f = max_shear * P / norm;
          for (int q = 0; q < kShear; ++q) L.shear(y, q)[a] *= f;
          dT00 += (f - 1.0) * pi[0][0];
          ++actions;
        }
      }
      if (sim.bulk_on_ && max_bulk > 0.0) {
        const double Pi = L.bulk(y)[a];
        if (std::abs(Pi) > max_bulk * P) {
          const double bounded = std::copysign(max_bulk * P, Pi);
          L.bulk(y)[a] = bounded;
          dT00 += (bounded - Pi) * (u[0] * u[0] - 1.0);
          ++actions;
        }
      }
      if (!sim.dead_particles_.is_dead(a)) regulator_pending_[a] += sim.particles_.weight[a] * dT00;
    }
    regulated_ += actions;
    if (actions > 0) sim.refreshed_steps_ = -1;
  }

 private:
  long regulated_ = 0;
  std::vector<double> regulator_pending_;  ///< nu Delta T^{tau tau} of the last regulation, per particle
  double regulator_energy_ = 0.0;          ///< cumulative (internal units; Conservation::regulator_energy)
};

}  // namespace detail
}  // namespace relsph
