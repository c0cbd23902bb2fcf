#pragma once
/// The coupling of the fluid to its source terms (sources: jets and file deposits; sources.hpp,
/// docs/sources.md): what the source set sees of the fluid, its rates in each evaluation, its
/// records at each step start; a feature component (features/feature.hpp).
#include <cstddef>
#include <optional>
#include <vector>

#include "relsph/error.hpp"
#include "relsph/particles.hpp"
#include "relsph/sources.hpp"
#include "relsph/coordinates.hpp"
#include "feature.hpp"

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class SourceCoupling {
  using Sim = Simulation<D, Coords, Viscous, Charged>;

 public:
  /// A run with sources (set_sources gave jets or deposits).
  bool active() const { return sources_.has_value(); }
  SourceSet& set() { return *sources_; }
  const SourceSet& set() const { return *sources_; }
  /// The per-particle source rates of the last evaluation, dP^mu (1 + D arrays of n) and dN_X
  /// (3 arrays of n), or null in a run without sources.
  const double* dP() const { return sources_ && !source_dP_.empty() ? source_dP_.data() : nullptr; }
  const double* dN() const { return sources_ && !source_dN_.empty() ? source_dN_.data() : nullptr; }

  void on_initialise(Sim& sim, double* y) {
    if (!sources_) return;
    const Index n = sim.particles_.size();
    sources_->initial_globals(sim.particles_.layout.globals(y) + kNumGlobals);
    sources_->clear_history();
    source_dP_.assign(static_cast<std::size_t>(D + 1) * n, 0.0);
    source_dN_.assign(static_cast<std::size_t>(3) * n, 0.0);
  }
  /// The jets at the step start (their energy, position and the medium they see).
  void on_step_start(Sim& sim, const double* y) {
    if (sources_ && sources_->jet_count() > 0) record_sources(sim, y);
  }

  template <class Archive>
  void serialize(Archive& a) {
    a.io(source_dP_), a.io(source_dN_);
    if (sources_) sources_->serialize_history(a);
  }
  template <class Add>
  void memory(const Add& add) const {
    add("sources.dP", source_dP_);
    add("sources.dN", source_dN_);
  }

  SourceInput source_input(const Sim& sim, const double* y) const {
    const StateLayout& L = sim.particles_.layout;
    SourceInput in;
    in.n = sim.particles_.size();
    for (int k = 0; k < D; ++k) {
      in.position[k] = L.position(y, k);
      in.u_hat[k] = L.u(y, k);
    }
    in.gamma = sim.particles_.gamma.data();
    in.weight = sim.particles_.weight.data();
    in.sigma_star = sim.particles_.sigma_star.data();
    in.entropy_density = sim.particles_.entropy_density.data();
    in.temperature = sim.particles_.temperature.data();
    // Jets couple to the fluid that has not frozen out (sources.hpp); frozen_ changes only at
    // step starts, so every stage of a step sees the same medium.
    in.frozen = sim.freezeout_.frozen_flags(in.n);
    in.h = sim.settings_.sph.h;
    in.h_eta = sim.settings_.sph.h_eta;
    if (sim.adaptive_ && sim.smoothing_.size() == static_cast<std::size_t>(in.n)) in.smoothing = sim.smoothing_.data();
    return in;
  }

  /// Per-particle source rates of the state y at tau (after the density and thermo passes):
  /// dP (1 + D arrays) and dN (3 arrays) into scratch, the source globals' rates into dydt.
  void source_pass(Sim& sim, double tau, const double* y, double* dydt) {
    const Index n = sim.particles_.size();
    const StateLayout& L = sim.particles_.layout;
    double* dP[4] = {nullptr, nullptr, nullptr, nullptr};
    for (int m = 0; m <= D; ++m) dP[m] = source_dP_.data() + static_cast<std::size_t>(m) * n;
    double* dN[3] = {nullptr, nullptr, nullptr};
    for (int X = 0; X < 3; ++X)
      if (sim.charge_on_[X]) dN[X] = source_dN_.data() + static_cast<std::size_t>(X) * n;
    sources_->rates(tau, sim.step_start_, source_input(sim, y), L.globals(y) + kNumGlobals, L.globals(dydt) + kNumGlobals, dP,
                    dN);
  }

  /// One record per jet at tau_ (once: a snapshot and the next step's start share a time).
  void record_sources(Sim& sim, const double* y) {
    if (!sources_->history().empty() && sources_->history().back().tau == sim.tau_) return;
    sources_->record(sim.tau_, source_input(sim, y), sim.particles_.layout.globals(y) + kNumGlobals);
  }

  void set_sources(Sim& sim, const std::vector<JetSource>& jets, const std::vector<FileDeposit>& deposits) {
    if (sim.initialised_) throw Error("sources must be set before initialise()");
    if (jets.empty() && deposits.empty()) {
      sources_.reset();
      return;
    }
    SourceGeometry g;
    g.dimension = D;
    g.milne = Coords::is_milne;
    for (int X = 0; X < 3; ++X) g.charge_evolved[X] = sim.charge_on_[X];
    sources_.emplace(g, jets, deposits);
  }

  std::vector<JetRecord> source_history() const {
    return sources_ ? sources_->history() : std::vector<JetRecord>{};
  }

 private:
  std::vector<double> source_dP_, source_dN_;   ///< per-particle source rates of the last evaluation
  std::optional<SourceSet> sources_;            ///< source terms, if any (no source work otherwise)
};

}  // namespace detail
}  // namespace relsph
