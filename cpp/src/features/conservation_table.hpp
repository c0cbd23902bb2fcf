#pragma once
/// The per-step conservation table of runs with sources (Simulation::conservation_steps): the
/// totals at every step's start, from its first stage (no extra evaluation); a feature component
/// (features/feature.hpp).
#include <vector>

#include "relsph/simulation.hpp"
#include "feature.hpp"

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class ConservationTable {
  using Sim = Simulation<D, Coords, Viscous, Charged>;

 public:
  void on_initialise() { rows_.clear(); }
  /// An O(N) reduction of the state just evaluated. With skip_dead, dead particles enter with
  /// the thermodynamics of their last evaluation.
  void on_step_start(Sim& sim, const double* y) {
    if (!sim.source_coupling_.active() || (!rows_.empty() && rows_.back().tau == sim.tau_)) return;
    append(sim.totals(y));
  }
  /// One row per time: a snapshot and the next step's start share theirs, and the snapshot's
  /// row, computed after a refresh, is the one kept.
  void append(const Conservation& c) {
    if (!rows_.empty() && rows_.back().tau == c.tau) return;
    rows_.push_back(c);
  }
  const std::vector<Conservation>& rows() const { return rows_; }

  template <class Archive>
  void serialize(Archive& a) {
    a.io(rows_);
  }
  template <class Add>
  void memory(const Add&) const {}

 private:
  std::vector<Conservation> rows_;
};

}  // namespace detail
}  // namespace relsph
