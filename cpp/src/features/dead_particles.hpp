#pragma once
/// Dead particles (freezeout.skip_dead): frozen-out clusters that exchange nothing with live fluid
/// stop being evolved (docs/physics.md §9.3); a feature component (features/feature.hpp).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "relsph/coordinates.hpp"
#include "relsph/particles.hpp"
#include "feature.hpp"

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class DeadParticles {
  using Sim = Simulation<D, Coords, Viscous, Charged>;
  using Geo = Geometry<D, Coords>;
  static constexpr int kEta = Geo::eta_axis;

 public:
  void configure(bool skip_dead) { skip_dead_ = skip_dead; }
  bool enabled() const { return skip_dead_; }
  /// Dead particles now, revivals and the energy they brought back so far (internal units;
  /// Conservation::revival_energy).
  Index count() const { return dead_count_; }
  long revivals() const { return revivals_; }
  double revival_energy() const { return revival_energy_; }
  /// 1 per dead particle (n of them), or null when none is marked (skip_dead off, or before
  /// the first step).
  const std::uint8_t* dead_flags(Index n) const {
    return skip_dead_ && dead_.size() == static_cast<std::size_t>(n) ? dead_.data() : nullptr;
  }
  /// The energy and momentum each dead particle carries (stride n, `size` values), or null.
  const double* totals_at_death(std::size_t size) const {
    return dead_totals_.size() == size ? dead_totals_.data() : nullptr;
  }

  void on_initialise() {
    revival_energy_ = 0.0;
    revivals_ = 0;
  }
  void on_step_start(Sim& sim, const double* y) {
    if (skip_dead_) mark_dead(sim, y);
  }

  template <class Archive>
  void serialize(Archive& a) {
    a.io(dead_), a.io(was_dead_), a.io(dead_totals_), a.io(dead_guess_), a.io(skip_row_), a.io(skip_row_builds_);
    a.io(dead_count_), a.io(revival_energy_), a.io(revivals_), a.io(revival_rates_);
  }

  template <class Add>
  void memory(const Add& add) const {
    add("freezeout.dead", dead_);
    add("freezeout.dead_scratch", dead_scratch_);
    add("freezeout.dead_cluster", dead_cluster_);
    add("freezeout.dead_guess", dead_guess_);
    add("freezeout.skip_row", skip_row_);
  }

  /// A particle is dead when it has frozen out and its whole cluster -- the particles it is
  /// connected to through neighbour lists (support + skin), directly or through others -- has
  /// frozen out too and receives no source deposit: such a cluster exchanges nothing with live
  /// fluid, so its particles stop being evolved (their rates are zero, their EoS and viscous
  /// algebra are skipped) until a live particle comes within reach again. No pair ever joins a
  /// dead and an evolved particle, so the evolved fluid conserves energy and momentum as without
  /// skip_dead; a dead particle enters the totals with the energy and momentum it died with.
  /// (Killing every frozen particle with no unfrozen neighbour, frozen evolved ones included,
  /// left pairs of a dead and an evolved particle in the sums: the evolved one felt the dead
  /// one's pressure, which felt nothing back, and an expanding viscous blob lost 6 % of its
  /// energy; docs/physics.md §9.3.) Evaluated at the start of every step (freezeout.skip_dead).
  void mark_dead(Sim& sim, const double* y) {
    const Index n = sim.particles_.size();
    const bool rows_were_skipped = rows_to_skip(sim) != nullptr;  // in the evaluation just done
    was_dead_.swap(dead_);
    if (was_dead_.size() != static_cast<std::size_t>(n)) was_dead_.assign(n, 0);
    dead_.assign(n, 0);
    const unsigned char* frozen = sim.freezeout_.frozen_flags(n);
    if (frozen == nullptr) return;
    // Clusters by union-find over the pairs of the list (the root of each is its smallest
    // index, so the result does not depend on the pair order).
    std::vector<Index>& root = dead_cluster_;
    root.resize(static_cast<std::size_t>(n));
    for (Index a = 0; a < n; ++a) root[a] = a;
    auto find = [&root](Index a) {
      while (root[a] != a) {
        root[a] = root[root[a]];
        a = root[a];
      }
      return a;
    };
    const auto& off = sim.neighbours_.offsets();
    const auto& idx = sim.neighbours_.indices();
    for (Index a = 0; a < n; ++a)
      for (Index p = off[a]; p < off[a + 1]; ++p) {
        const Index ra = find(a), rb = find(idx[p]);
        if (ra != rb) root[std::max(ra, rb)] = std::min(ra, rb);
      }
    // A cluster is live if it holds an unfrozen particle or one a source deposits into (what
    // it receives must go into its state).
    std::vector<std::uint8_t>& live = dead_scratch_;
    live.assign(n, 0);
    for (Index a = 0; a < n; ++a)
      if (!frozen[a]) live[find(a)] = 1;
    if (const double* dP = sim.source_coupling_.dP())
      for (Index a = 0; a < n; ++a)
        if (dP[a] != 0.0) live[find(a)] = 1;
    if (const double* dN = sim.source_coupling_.dN())
      for (Index a = 0; a < 3 * n; ++a)
        if (dN[a] != 0.0) live[find(a % n)] = 1;
    Index count = 0;
    for (Index a = 0; a < n; ++a) {
      dead_[a] = frozen[a] && !live[find(a)];
      count += dead_[a];
    }
    dead_count_ = count;
    update_skip_rows(sim);
    // The energy and momentum each newly dead particle carries from now on: those of this
    // step's first stage, in which it was still evolved.
    dead_totals_.resize(static_cast<std::size_t>(1 + D) * n);
    for (Index a = 0; a < n; ++a)
      if (dead_[a] && !was_dead_[a]) sim.particle_totals(a, y, dead_totals_.data() + a);
    // The warm start of an iterative EoS inversion (charged_thermo_pass) that a particle dies
    // with: it restarts from it when it revives, whatever a refresh (snapshot) computed for it in
    // between, so that a snapshot does not change the evolution.
    if (sim.ceos_) {
      dead_guess_.resize(static_cast<std::size_t>(kDeadGuess) * n);
      for (Index a = 0; a < n; ++a)
        if (dead_[a] && !was_dead_[a]) swap_dead_guess(sim, a, true);
    }
    // A particle that revives was skipped in the evaluation just done: its EoS, stresses (and,
    // where its row was skipped, sigma*) are those of its death. Bring them up to date before
    // the totals and the jets read them, and count the jump of its energy from the one it was
    // carried with while dead (Conservation::revival_energy).
    Index revived = 0;
    for (Index a = 0; a < n; ++a) revived += was_dead_[a] && !dead_[a];
    if (revived == 0) return;
    if (rows_were_skipped) {
      const std::int64_t builds = skip_row_builds_;
      skip_row_builds_ = -1;  // no row skipped
      revival_rates_.resize(static_cast<std::size_t>(D) * n);  // takes the coordinate velocities
      sim.density_pass(y, sim.tau_, revival_rates_.data());
      skip_row_builds_ = builds;
    }
    if (sim.ceos_ && dead_guess_.size() == static_cast<std::size_t>(kDeadGuess) * n)
      for (Index a = 0; a < n; ++a)
        if (was_dead_[a] && !dead_[a]) swap_dead_guess(sim, a, false);
    sim.thermo_pass(y, sim.tau_);
    double term[1 + D];
    for (Index a = 0; a < n; ++a)
      if (was_dead_[a] && !dead_[a]) {
        sim.particle_totals(a, y, term, 1);
        revival_energy_ += term[0] - dead_totals_[a];
      }
    revivals_ += revived;
  }

  /// The warm start of particle a's EoS inversion (T, mu_B,S,Q, s, c_s^2: what charged_thermo_pass
  /// starts from) into dead_guess_ (store) or back from it.
  static constexpr int kDeadGuess = 6;
  void swap_dead_guess(Sim& sim, Index a, bool store) {
    const Index n = sim.particles_.size();
    auto& P = sim.particles_;
    double* fields[kDeadGuess] = {&P.temperature[a], &P.chemical_potential[a], &P.chemical_potential[n + a],
                                  &P.chemical_potential[2 * n + a], &P.entropy_density[a], &P.sound_speed_squared[a]};
    for (int f = 0; f < kDeadGuess; ++f) {
      double& saved = dead_guess_[static_cast<std::size_t>(f) * n + a];
      if (store) saved = *fields[f];
      else *fields[f] = saved;
    }
  }

  /// Rows the pair passes may skip: a dead particle whose (half-list) row holds dead particles
  /// only. Its pairs feed only dead particles, whose sums nothing reads while they are dead
  /// (snapshots and totals refresh with every particle); a live particle's pairs are all in
  /// rows that are not skipped (its own, or a dead row that holds it). Computed for the current
  /// list: by mark_dead and again after every rebuild (dead particles stream freely, so the list
  /// is rebuilt within steps too; the dead set itself changes only at step starts).
  void update_skip_rows(Sim& sim) {
    const Index n = sim.particles_.size();
    if (!skip_dead_ || dead_.size() != static_cast<std::size_t>(n)) return;
    const auto& off = sim.neighbours_.offsets();
    const auto& idx = sim.neighbours_.indices();
    skip_row_.assign(n, 0);
    for (Index a = 0; a < n; ++a) {
      if (!dead_[a]) continue;
      bool all_dead = true;
      for (Index p = off[a]; p < off[a + 1] && all_dead; ++p) all_dead = dead_[idx[p]] != 0;
      skip_row_[a] = all_dead;
    }
    skip_row_builds_ = sim.neighbours_.builds();
  }

  /// The rows of dead particles the pair passes skip this evaluation (skip_dead), or null:
  /// none while skip_row_ belongs to another list than the current one (a rebuild inside
  /// refresh(), which evaluates every particle) or with sources (their deposition weights read
  /// sigma* of every particle).
  const std::uint8_t* rows_to_skip(const Sim& sim) const {
    if (!skip_dead_ || sim.source_coupling_.active() || skip_row_.size() != static_cast<std::size_t>(sim.particles_.size()) ||
        skip_row_builds_ != sim.neighbours_.builds())
      return nullptr;
    return skip_row_.data();
  }
  bool is_dead(Index a) const { return skip_dead_ && !dead_.empty() && dead_[a]; }

  /// Rates of a dead particle: it no longer interacts, so it streams freely (a particle held
  /// in place would be a wall the live fluid runs into, compressing and re-heating it): x moves
  /// with u/u^tau, the transverse u is constant and, in Milne, the tetrad tau u^eta decays as
  /// 1/tau (p_eta conserved on the geodesic). S, N_X, Pi and pi stay as they are.
  void free_streaming_rates(Sim& sim, Index a, const double* y, double tau, double* dydt) {
    const StateLayout& L = sim.particles_.layout;
    const Index n = L.n;
    for (int f = 0; f < L.fields(); ++f) dydt[static_cast<std::size_t>(f) * n + a] = 0.0;
    const double g = sim.particles_.gamma[a];  // from this state's density pass
    for (int k = 0; k < D; ++k) {
      const double uk = L.u(y, k)[a];
      L.position(dydt, k)[a] = k == kEta ? uk / (g * tau) : uk / g;
      if (k == kEta) L.u(dydt, k)[a] = -uk / tau;
    }
    if constexpr (Viscous) {
      for (int k = 0; k < D; ++k) sim.particles_.acceleration[k * n + a] = 0.0;
      sim.particles_.expansion_rate[a] = 0.0;  // not a fluid element any more (no stale rates)
      sim.particles_.shear_rate_squared[a] = 0.0;
    }
  }

 private:
  bool skip_dead_ = false;                      ///< freezeout.skip_dead: stop evolving dead particles
  std::vector<std::uint8_t> dead_, dead_scratch_, was_dead_;
  std::vector<Index> dead_cluster_;  ///< mark_dead's union-find roots
  std::vector<double> dead_totals_;  ///< energy and momentum of each dead particle at its death (stride n)
  std::vector<double> dead_guess_;   ///< charged EoS: the warm start each dead particle died with (swap_dead_guess)
  std::vector<std::uint8_t> skip_row_;  ///< rows the pair passes skip (rows_to_skip)
  std::int64_t skip_row_builds_ = -1;   ///< the list build skip_row_ belongs to
  Index dead_count_ = 0;
  double revival_energy_ = 0.0;            ///< cumulative (internal units; Conservation::revival_energy)
  long revivals_ = 0;                      ///< dead particles that came back to life
  std::vector<double> revival_rates_;      ///< coordinate velocities of mark_dead's extra density pass
};

}  // namespace detail
}  // namespace relsph
