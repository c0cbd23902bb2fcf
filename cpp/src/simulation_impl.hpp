#pragma once
/// Simulation<D, Coords, Viscous, Charged>: the loops of one event. Formulas live in eom.hpp,
/// viscous.hpp, kernel.hpp, transport.hpp and eos*.hpp; this file applies them over the
/// particles and the neighbour list. Viscous = false compiles the ideal equations only: no
/// viscous field is stored and no viscous term is evaluated. Charged = false stores no specific
/// charge and does no charge work (a charged EoS family may still serve an uncharged run at
/// n = 0).
///
/// Private to cpp/src: included only by the instantiate_*.cpp files, each of which compiles a
/// few combinations (factory.cpp lists them and dispatches to make_instance).
#include "relsph/simulation.hpp"
#include "instance.hpp"

#include "relsph/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <tuple>
#include <type_traits>

#include "relsph/causality.hpp"
#include "relsph/coordinates.hpp"
#include "relsph/eom.hpp"
#include "relsph/eos.hpp"
#include "relsph/eos_engine.hpp"
#include "relsph/freezeout.hpp"
#include "relsph/error.hpp"
#include "relsph/integrator.hpp"
#include "relsph/kernel.hpp"
#include "relsph/neighbours.hpp"
#include "relsph/pair_loop.hpp"
#include "relsph/particle_update.hpp"
#include "relsph/pair_terms/density_terms.hpp"
#include "relsph/pair_terms/difference_gradient.hpp"
#include "relsph/pair_terms/diffusion_flux.hpp"
#include "relsph/pair_terms/kernel_scale_derivative.hpp"
#include "relsph/pair_terms/pressure_force.hpp"
#include "relsph/pair_terms/shock_viscosity.hpp"
#include "relsph/pair_terms/smoothing_residual.hpp"
#include "relsph/pair_terms/stress_divergence.hpp"
#include "relsph/transport.hpp"
#include "relsph/state_archive.hpp"
#include "relsph/units.hpp"
#include "relsph/viscous.hpp"

#include "features/conservation_table.hpp"
#include "features/dead_particles.hpp"
#include "features/freezeout_tracking.hpp"
#include "features/knudsen_cut.hpp"
#include "features/regulator.hpp"
#include "features/source_coupling.hpp"

namespace relsph {
namespace detail {

/// Tetrad axis (1..3) of spatial coordinate k: Milne (1+1)D evolves eta alone (axis 3).
template <int D, class Coords>
constexpr int tetrad_axis(int k) {
  return (Coords::is_milne && D == 1) ? 3 : k + 1;
}

inline constexpr const char* kChargeNames[3] = {"B", "S", "Q"};

template <int D, class Coords, bool Viscous, bool Charged>
class Simulation final : public SimulationBase {
  using Geo = Geometry<D, Coords>;
  using Kernel = KernelEvaluator<D, Coords>;
  static constexpr int kEta = Geo::eta_axis;
  static constexpr int kShear = StateLayout::kShearComponents;
  // The feature components (features/feature.hpp) read the state through these members.
  friend class Regulator<D, Coords, Viscous, Charged>;
  friend class DeadParticles<D, Coords, Viscous, Charged>;
  friend class FreezeoutTracking<D, Coords, Viscous, Charged>;
  friend class ConservationTable<D, Coords, Viscous, Charged>;
  friend class SourceCoupling<D, Coords, Viscous, Charged>;
  friend class KnudsenCut<D, Coords, Viscous, Charged>;

 public:
  Simulation(const Settings& settings, EquationOfState eos, std::optional<ChargedEquationOfState> charged_eos,
             TransportSettings transport)
      : settings_(settings),
        shear_on_(settings.hydro.shear.on()),
        bulk_on_(settings.hydro.bulk.on()),
        shock_on_(settings.sph.shock_capturing.enabled),
        eos_(eos),
        ceos_(std::move(charged_eos)),
        transport_(transport),
        kernel_(settings.sph.h, Geo::has_eta ? settings.sph.h_eta : settings.sph.h),
        integrator_(parse_rk_method(settings.time.integrator)),
        criterion_(FreezeoutCriterion::parse(settings.freezeout.criterion, settings.freezeout.value)),
        tau_(settings.tau0) {
    for (int k = 0; k < D; ++k) scale_[k] = (k == kEta) ? settings.sph.h_eta : settings.sph.h;
    for (int k = 0; k < D; ++k) axes_[k] = tetrad_axis<D, Coords>(k);
    for (const std::string& c : settings.hydro.charges)
      for (int X = 0; X < 3; ++X)
        if (c == kChargeNames[X]) charge_on_[X] = true;
    diffusion_ = Charged && settings.hydro.diffusion.on();
    dead_particles_.configure(settings.freezeout.skip_dead && criterion_.enabled());
    adaptive_ = settings.sph.adaptive_h.enabled;
    s_lo_ = settings.sph.adaptive_h.h_min;
    s_hi_ = settings.sph.adaptive_h.h_max;
    s_start_ = std::pow(settings.sph.adaptive_h.growth_start, 1.0 / D);
    freezeout_.configure(settings.freezeout.isolation == "all");
    for (int X = 0; X < 3; ++X)
      for (int Y = 0; Y < 3; ++Y) diffusion_transport_.kappa_over_T2[X][Y] = settings.hydro.diffusion.kappa_over_T2[3 * X + Y];
    diffusion_transport_.tau_coefficient = settings.hydro.diffusion.tau_coefficient;
    diffusion_transport_.kinetic = settings.hydro.diffusion.model == "kinetic";
    diffusion_transport_.kinetic_coefficient = settings.hydro.diffusion.kinetic_coefficient;
  }

  void initialise(Index n, const double* position, const double* u, const double* cell_volume,
                  const std::string& field, const double* values, const double* shear_stress,
                  const double* bulk_pressure, bool navier_stokes, const std::string& charge_field,
                  const double* charges) override {
    if (n <= 0) throw Error("initial state has no particles");
    if (field != "temperature" && field != "energy_density" && field != "entropy_density")
      throw Error("initial field must be temperature, energy_density or entropy_density, got '" + field + "'");
    if (!Viscous && (shear_stress || bulk_pressure || navier_stokes))
      throw Error("initial shear stress or bulk pressure given for an ideal run (hydro.shear and hydro.bulk are off)");
    if (charges && charge_field != "chemical_potential" && charge_field != "charge_density")
      throw Error("initial charge field must be chemical_potential or charge_density, got '" + charge_field + "'");
    if (charges && charge_field == "chemical_potential" && field != "temperature")
      throw Error("initial chemical potentials go with field temperature; with " + field +
                  " give charge_density instead");
    if (charges && charge_field == "charge_density" && field == "temperature")
      throw Error("initial charge densities go with field energy_density or entropy_density; with "
                  "temperature give chemical_potential instead");
    if (charges)
      for (Index a = 0; a < n; ++a)
        for (int X = 0; X < 3; ++X) {
          const double c = charges[a * 3 + X];
          if (!std::isfinite(c))
            throw Error("initial state: particle " + std::to_string(a) + " has a non-finite " + charge_field);
          if (c != 0.0 && !charge_on_[X])
            throw Error("initial state: particle " + std::to_string(a) + " has " + charge_field + " " +
                        kChargeNames[X] + " = " + format_number(c) + " but charge " + kChargeNames[X] +
                        " is not evolved (hydro.charges)");
        }
    particles_.resize(D, n, Viscous, Charged, ceos_.has_value(), source_coupling_.active() ? source_coupling_.set().global_count() : 0, diffusion_,
                      adaptive_);
    if constexpr (Viscous) {  // relaxation times only of the stresses evolved (cfl_step, snapshots)
      if (!shear_on_) std::vector<double>().swap(particles_.tau_pi);
      if (!bulk_on_) std::vector<double>().swap(particles_.tau_Pi);
    }
    const StateLayout& L = particles_.layout;
    double* y = particles_.state.data();
    for (Index a = 0; a < n; ++a) {
      double u2 = 0.0;
      for (int k = 0; k < D; ++k) {
        const double x = position[a * D + k], uk = u[a * D + k];
        if (!std::isfinite(x) || !std::isfinite(uk))
          throw Error("initial state: particle " + std::to_string(a) + " has a non-finite position or velocity");
        L.position(y, k)[a] = x;
        L.u(y, k)[a] = uk;
        u2 += uk * uk;
      }
      if (!(cell_volume[a] > 0.0) || !std::isfinite(cell_volume[a]))
        throw Error("initial state: particle " + std::to_string(a) + " has cell volume " +
                    format_number(cell_volume[a]) + " (must be > 0)");
      if (!(values[a] > 0.0) || !std::isfinite(values[a]))
        throw Error("initial state: particle " + std::to_string(a) + " has " + field + " " +
                    format_number(values[a]) + " (must be finite and > 0)");
      // nu_a = J gamma dV: the reference density sigma is then ~1 in the rest frame.
      particles_.weight[a] = Geo::jacobian(tau_) * std::sqrt(1.0 + u2) * cell_volume[a];
    }
    // sph.adaptive_h: every particle starts with the configured smoothing lengths (s_a = 1).
    if (adaptive_) std::fill(L.smoothing(y), L.smoothing(y) + n, 1.0);
    particle_id_.clear();
    if (settings_.sph.sort_particles) sort_along_curve(y);
    if (adaptive_) update_smoothing(y);
    rebuild_neighbours(y);
    density_pass(y, tau_, integrator_.scratch(particles_.state.size()));
    double* S = L.specific_entropy(y);
    // From here on a is the engine's index, src the user's (the same without sorting).
    if (ceos_) {
      auto& P = particles_;
      for (auto* v : {&eos_s_previous_, &eos_entropy_shift_, &eos_rung_changes_, &eos_rung_entropy_}) v->assign(n, 0.0);
      eos_move_down_.assign(n, 0);
      for (Index a = 0; a < n; ++a) {
        const Index src = user_index(a);
        double c[3] = {0.0, 0.0, 0.0};
        if (charges)
          for (int X = 0; X < 3; ++X) c[X] = charges[src * 3 + X];
        InversionResult r;
        if (field == "temperature") {
          const double mu[3] = {units::gev_to_inverse_fm(c[0]), units::gev_to_inverse_fm(c[1]), units::gev_to_inverse_fm(c[2])};
          r = thermo_from_temperature_mu(*ceos_, units::gev_to_inverse_fm(values[src]), mu);
        } else if (field == "energy_density") {
          r = thermo_from_energy_density(*ceos_, units::gev_per_fm3_to_internal(values[src]), c);
        } else {
          r = thermo_from_entropy_density(*ceos_, values[src], c);
        }
        if (!usable(r))
          throw Error("initial state: particle " + std::to_string(src) + ": the " + family_name(*ceos_) +
                      " EoS has no state for " + field + " " + format_number(values[src]) +
                      (charges ? " with the given " + charge_field : std::string()) + " (" + to_string(r.status) + ")");
        const double sigma = P.sigma_star[a] / (Geo::jacobian(tau_) * P.gamma[a]);
        S[a] = r.thermo.s / sigma;
        P.temperature[a] = r.thermo.T;  // warm start of the first inversion
        for (int X = 0; X < 3; ++X) {
          P.chemical_potential[X * n + a] = r.thermo.mu[X];
          // Charges not evolved have zero density (the inversion then finds their mu).
          if constexpr (Charged) L.specific_charge(y, X)[a] = charge_on_[X] ? r.thermo.n[X] / sigma : 0.0;
        }
      }
    } else {
      if (charges)
        for (Index a = 0; a < n; ++a)
          for (int X = 0; X < 3; ++X)
            if (charges[a * 3 + X] != 0.0)
              throw Error("initial state has charges, but eos.type " + settings_.eos.type + " has none");
      std::visit(
          [&](const auto& eos) {
            for (Index a = 0; a < n; ++a) {
              const double v = values[user_index(a)];
              Thermo th;
              if (field == "temperature") th = eos.from_temperature(units::gev_to_inverse_fm(v));
              else if (field == "energy_density") th = eos.from_energy_density(units::gev_per_fm3_to_internal(v));
              else th = eos.from_entropy_density(v);
              const double sigma = particles_.sigma_star[a] / (Geo::jacobian(tau_) * particles_.gamma[a]);
              S[a] = th.entropy_density / sigma;
            }
          },
          eos_);
    }
    L.globals(y)[kLongitudinalWork] = 0.0;
    source_coupling_.on_initialise(*this, y);
    step_start_ = tau_;
    if constexpr (Viscous) initialise_viscous(shear_stress, bulk_pressure, navier_stokes);
    steps_ = 0;
    refreshed_steps_ = -1;
    initialised_ = true;
    finished_ = false;
    conservation_table_.on_initialise();
    regulator_.on_initialise();
    knudsen_cut_.on_initialise();
    dead_particles_.on_initialise();
    refresh(y);
    freezeout_.on_initialise(*this, y);
  }

  long advance(double tau_target, long max_steps) override {
    require_initialised();
    if (!std::isfinite(tau_target) || tau_target < tau_)
      throw Error("advance: target time " + format_number(tau_target) + " fm/c is before the current time " +
                  format_number(tau_));
    long taken = 0;
    // The first stage: the particles beyond hydro.max_knudsen are made ideal at the state
    // just evaluated, which is then evaluated again (features/knudsen_cut.hpp).
    bool first_stage = true;
    auto rhs = [this, &first_stage](double t, double* y, double* dydt) {
      evaluate(t, y, dydt);
      if (first_stage) {
        first_stage = false;
        if (knudsen_cut_.on_first_stage(*this, y, t)) evaluate(t, y, dydt);
      }
    };
    while (tau_ < tau_target && taken < max_steps && !finished_) {
      const double remaining = tau_target - tau_;
      bool lands = false;
      double event = std::numeric_limits<double>::infinity();
      auto choose_dt = [&](double) {
        // The first stage has just evaluated the state at tau_: look for crossings since the
        // previous step while its derived fields are at hand.
        on_step_start(particles_.state.data());
        if (settings_.freezeout.stop_when_frozen && criterion_.enabled() && freezeout_.all_frozen(particles_.size())) {
          finished_ = true;  // the whole fluid has frozen out: no step (0 cancels it)
          return 0.0;
        }
        if (settings_.time.dt > 0.0) check_fixed_step(settings_.time.dt);
        double dt = settings_.time.dt > 0.0 ? settings_.time.dt : cfl_step();
        // No jet may lose more in the first stage than it has (sources.hpp, JET EXHAUSTION).
        const double jet_limit = source_coupling_.active() ? source_coupling_.set().jet_step_limit() : std::numeric_limits<double>::infinity();
        dt = std::min(dt, jet_limit);
        // Land on the next switch-on/off of a source, so piecewise-constant rates integrate exactly.
        if (source_coupling_.active()) {
          const double next = source_coupling_.set().next_event_time(tau_);
          if (next < tau_target && next < tau_ + dt * (1.0 + 1e-12)) {
            dt = next - tau_;
            event = next;
            return dt;
          }
        }
        // Hit output times exactly; a last step within 1e-9 of dt is merged into this one.
        if (dt >= remaining * (1.0 - 1e-9) && remaining <= jet_limit) {
          dt = remaining;
          lands = true;
        } else if (settings_.time.dt <= 0.0 && dt > 0.5 * remaining) {
          dt = 0.5 * remaining;  // two equal adaptive steps rather than a long one and a sliver
        }
        return dt;
      };
      step_start_ = tau_;
      const bool ladder = ceos_ && ceos_->index() == 4;
      if (ladder) {
        eos_step_start_ = particles_.state;
        eos_pass_ = 0;
        eos_late_ = false;
      }
      // The jets' energies at the step's start and the length the first stage assumes (the
      // fixed dt, else the last step's): the cap of sources.hpp, JET EXHAUSTION.
      struct StepGuard {
        SourceSet* set;
        ~StepGuard() {
          if (set) set->end_step();
        }
      } guard{source_coupling_.active() ? &source_coupling_.set() : nullptr};
      if (source_coupling_.active())
        source_coupling_.set().begin_step(particles_.layout.globals(particles_.state.data()) + kNumGlobals,
                             settings_.time.dt > 0.0 ? settings_.time.dt : last_dt_);
      auto chosen_dt = [&](double t) {
        const double dt = choose_dt(t);
        if (source_coupling_.active()) source_coupling_.set().set_step_length(dt);
        return dt;
      };
      first_stage = true;
      const double dt = integrator_.step(tau_, particles_.state, rhs, chosen_dt);
      // A ladder rung that failed after the first stage: redo the step from its start with
      // those particles moved down there, so that each particle's step runs on one rung (a
      // step that mixes rungs does not conserve energy to the step's order).
      for (int redo = 0; ladder && eos_late_ && dt > 0.0 && redo < 16; ++redo) {
        particles_.state = eos_step_start_;
        const Index n = particles_.size();
        for (Index a = 0; a < n; ++a) eos_move_down_[a] = particles_.eos_rung[a] != eos_first_rung_[a];
        particles_.eos_rung = eos_first_rung_;
        copy_eos_thermo(false);  // the warm starts of the first pass: its own solution
        eos_entropy_shift_ = eos_first_shift_;
        eos_rung_changes_ = eos_first_changes_;
        eos_rung_entropy_ = eos_first_entropy_;
        eos_pass_ = 0;
        eos_late_ = false;
        first_stage = true;
        integrator_.step(tau_, particles_.state, rhs, [&](double) {
          if (source_coupling_.active()) source_coupling_.set().set_step_length(dt);
          return dt;
        });
      }
      fold_entropy_shift();
      if (finished_) break;
      tau_ = lands ? tau_target : (std::isfinite(event) ? event : tau_ + dt);
      last_dt_ = dt;
      ++steps_;
      ++taken;
      on_step_end();
    }
    return taken;
  }

 private:
  /// The features at a step's start (features/feature.hpp): the first stage has just evaluated
  /// the state y at tau_, so its derived fields are at hand. In this order: the regulator's
  /// energy of the last step (needs sigma* of the regulated state), the freeze-out crossings
  /// since the last step, the dead particles (need this step's frozen set), the jets' records
  /// and the per-step totals (need the revived particles' refreshed state).
  void on_step_start(const double* y) {
    regulator_.flush(*this);
    freezeout_.on_step_start(*this, y);
    dead_particles_.on_step_start(*this, y);
    source_coupling_.on_step_start(*this, y);
    conservation_table_.on_step_start(*this, y);
  }
  /// After a complete step: the state is checked (a failure names the particle), then regulated.
  void on_step_end() {
    check_state();
    regulator_.on_step_end(*this);
  }

 public:
  double tau() const override { return tau_; }
  long steps() const override { return steps_; }
  Index size() const override { return particles_.size(); }
  double last_dt() const override { return last_dt_; }
  long neighbour_builds() const override { return static_cast<long>(neighbours_.builds()); }
  int dimension() const override { return D; }
  int threads() const override { return omp_get_max_threads(); }
  long regulated() const override { return regulator_.count(); }
  long knudsen_cuts() const override { return knudsen_cut_.cuts(); }
  long dead() const override { return static_cast<long>(dead_particles_.count()); }
  long revivals() const override { return dead_particles_.revivals(); }
  long frozen() const override { return static_cast<long>(freezeout_.frozen_count()); }
  long isolated() const override { return freezeout_.isolated_count(); }
  bool finished() const override { return finished_; }
  std::vector<Conservation> conservation_steps() const override { return conservation_table_.rows(); }
  std::string coordinates() const override { return Coords::name; }
  const Settings& settings() const override { return settings_; }

  std::vector<NamedField> snapshot() override {
    require_initialised();
    const double* y = particles_.state.data();
    refresh(y);
    if (source_coupling_.active() && source_coupling_.set().jet_count() > 0) source_coupling_.record_sources(*this, y);  // the jets at the snapshot time
    const Index n = particles_.size();
    const StateLayout& L = particles_.layout;
    std::vector<NamedField> out;
    NamedField pos{"position", D, std::vector<double>(D * n), true}, vel{"u", D, std::vector<double>(D * n), true};
    for (Index a = 0; a < n; ++a)
      for (int k = 0; k < D; ++k) {
        pos.data[a * D + k] = L.position(y, k)[a];
        vel.data[a * D + k] = L.u(y, k)[a];
      }
    out.push_back(std::move(pos));
    out.push_back(std::move(vel));
    auto scalar = [&](const char* name, const std::vector<double>& v, double factor) {
      NamedField f{name, 1, std::vector<double>(n), false};
      for (Index a = 0; a < n; ++a) f.data[a] = v[a] * factor;
      out.push_back(std::move(f));
    };
    scalar("energy_density", particles_.energy_density, units::hbarc);
    scalar("pressure", particles_.pressure, units::hbarc);
    scalar("entropy_density", particles_.entropy_density, 1.0);
    scalar("temperature", particles_.temperature, units::hbarc);
    {
      // nu/sigma*: the coordinate volume each particle represents (SPH sums: sum_a V_a f_a)
      NamedField f{"volume", 1, std::vector<double>(n), false};
      for (Index a = 0; a < n; ++a) f.data[a] = particles_.weight[a] / particles_.sigma_star[a];
      out.push_back(std::move(f));
    }
    {
      // Charges: mu [GeV] and rest-frame n [1/fm^3], order B, S, Q (zero without charges);
      // the EoS rung and inversion status per particle where a charged family is used.
      NamedField mu{"chemical_potential", 3, std::vector<double>(3 * n, 0.0), false};
      NamedField dens{"charge_density", 3, std::vector<double>(3 * n, 0.0), false};
      if (ceos_)
        for (Index a = 0; a < n; ++a)
          for (int X = 0; X < 3; ++X) {
            mu.data[a * 3 + X] = particles_.chemical_potential[X * n + a] * units::hbarc;
            if constexpr (Charged) dens.data[a * 3 + X] = particles_.charge_density[X * n + a];
          }
      out.push_back(std::move(mu));
      out.push_back(std::move(dens));
      if (diffusion_) {
        NamedField V{"diffusion_current", 3 * D, std::vector<double>(3 * D * n, 0.0), false};
        for (Index a = 0; a < n; ++a)
          for (int X = 0; X < 3; ++X)
            for (int k = 0; k < D; ++k) V.data[(a * 3 + X) * D + k] = L.diffusion_current(y, X, k)[a];
        out.push_back(std::move(V));
      }
      NamedField rung{"eos_rung", 1, std::vector<double>(n, 0.0), false};
      NamedField status{"eos_status", 1, std::vector<double>(n, 0.0), false};
      if (ceos_)
        for (Index a = 0; a < n; ++a) {
          rung.data[a] = particles_.eos_rung[a];
          status.data[a] = particles_.eos_status[a];
        }
      out.push_back(std::move(rung));
      out.push_back(std::move(status));
      // The ladder's rung changes and the entropy they added (zero for every other EoS).
      const bool ladder = ceos_ && ceos_->index() == 4 && eos_rung_changes_.size() == static_cast<std::size_t>(n);
      out.push_back(NamedField{"eos_rung_changes", 1, ladder ? eos_rung_changes_ : std::vector<double>(n, 0.0), false});
      out.push_back(NamedField{"eos_rung_entropy", 1, ladder ? eos_rung_entropy_ : std::vector<double>(n, 0.0), false});
    }
    if (const unsigned char* frozen = freezeout_.frozen_flags(n)) {
      NamedField f{"frozen", 1, std::vector<double>(n), false};
      for (Index a = 0; a < n; ++a) f.data[a] = frozen[a];
      out.push_back(std::move(f));
    }
    if constexpr (Viscous) viscous_snapshot(y, out);
    if (!particle_id_.empty())
      for (NamedField& f : out) to_user_order(f);
    return out;
  }

  Conservation conservation() override {
    require_initialised();
    const double* y = particles_.state.data();
    refresh(y);
    Conservation c = totals(y);
    // the per-step table gets this row too, so that its rows at snapshot times are these
    if (source_coupling_.active()) conservation_table_.append(c);
    return c;
  }

 private:
  /// Conserved totals of the state y at tau_ from the derived fields of its last evaluation
  /// (no refresh). Per-particle terms in parallel, then summed in particle order: the same
  /// numbers for any thread count.
  /// Particle a's energy and D momentum components (internal units) from the derived fields of
  /// the last evaluation, into term[0], term[n], ..., term[D n] (stride n).
  void particle_totals(Index a, const double* y, double* term) const { particle_totals(a, y, term, particles_.size()); }
  /// The same with the D + 1 values `n` apart.
  void particle_totals(Index a, const double* y, double* term, Index n) const {
    const StateLayout& L = particles_.layout;
    const double J = Geo::jacobian(tau_);
    const double nu = particles_.weight[a];
    if constexpr (Viscous) {
      // nu J T^{00}/sigma*, T^{00} = (e+P+Pi) gamma^2 - (P+Pi) + pi^{00}; momentum nu Q^i
      const viscous::ParticleState p = particle_state(a, y, tau_);
      double pi[4][4] = {};
      if (p.shear) viscous::reconstruct_shear<double>(p.u, p.p5, pi);
      const double t00 = (p.e + p.P + p.Pi) * p.u[0] * p.u[0] - (p.P + p.Pi) + pi[0][0];
      term[0] = nu * J * t00 / p.sigma_star;
      double Q[3];
      viscous::momentum(p, Q);
      for (int k = 0; k < D; ++k) term[(1 + k) * n] = nu * Q[axes_[k] - 1] * (k == kEta ? tau_ : 1.0);
    } else {
      const double w = particles_.enthalpy_per_sigma[a];
      // nu T^{tau tau} J / sigma* = nu [(w/sigma) gamma - J P/sigma*]
      term[0] = nu * (w * particles_.gamma[a] - J * particles_.pressure[a] / particles_.sigma_star[a]);
      for (int k = 0; k < D; ++k) term[(1 + k) * n] = nu * w * L.u(y, k)[a] * (k == kEta ? tau_ : 1.0);
    }
  }

  Conservation totals(const double* y) {
    regulator_.flush(*this);
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double* S = L.specific_entropy(y);
    std::vector<double>& term = totals_scratch_;  // energy, then D momentum components
    term.resize(static_cast<std::size_t>(1 + D) * n);
    // A dead particle (skip_dead) counts with the energy and momentum it had when it died: it
    // no longer exchanges any, and does no longitudinal work (dead_totals_, set by mark_dead).
    const std::uint8_t* dead = dead_particles_.dead_flags(n);
    const double* at_death = dead_particles_.totals_at_death(term.size());
    const bool frozen_dead = dead && at_death;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      if (frozen_dead && dead[a]) {
        for (int m = 0; m <= D; ++m) term[m * n + a] = at_death[m * n + a];
        continue;
      }
      particle_totals(a, y, term.data() + a);
    }
    double energy = 0.0, entropy = 0.0, mom[3] = {0, 0, 0};
    const bool shifted = !eos_entropy_shift_.empty();
    for (Index a = 0; a < n; ++a) {
      entropy += particles_.weight[a] * (shifted ? S[a] + eos_entropy_shift_[a] : S[a]);
      energy += term[a];
      for (int k = 0; k < D; ++k) mom[k] += term[(1 + k) * n + a];
    }
    Conservation c;
    c.tau = tau_;
    c.energy = energy * units::hbarc;
    c.regulator_energy = regulator_.energy() * units::hbarc;
    c.revival_energy = dead_particles_.revival_energy() * units::hbarc;
    c.longitudinal_work = L.globals(y)[kLongitudinalWork] * units::hbarc;
    for (int k = 0; k < D; ++k) c.momentum.push_back(mom[k] * units::hbarc);
    c.entropy = entropy;
    if constexpr (Charged)
      for (int X = 0; X < 3; ++X) {
        const double* N = L.specific_charge(y, X);
        double total = 0.0;
        for (Index a = 0; a < n; ++a) total += particles_.weight[a] * N[a];
        c.charges[X] = total;
      }
    if (source_coupling_.active()) {
      const double* gl = L.globals(y) + kNumGlobals;
      c.sources = true;
      c.deposited_energy = gl[source_coupling_.set().deposited_energy_slot()] * units::hbarc;
      for (int k = 0; k < D; ++k) {
        // the eta component is the tetrad one (tau T^{0 eta}); times tau, like momentum[eta]
        const double scale = (k == kEta) ? tau_ : 1.0;
        c.deposited_momentum.push_back(gl[source_coupling_.set().deposited_momentum_slot(k)] * units::hbarc * scale);
      }
      for (int X = 0; X < 3; ++X) c.deposited_charges[X] = gl[source_coupling_.set().deposited_charge_slot(X)];
      for (int j = 0; j < source_coupling_.set().jet_count(); ++j) c.jet_energy.push_back(gl[source_coupling_.set().jet_energy_slot(j)] * units::hbarc);
    }
    return c;
  }

 public:

  std::vector<std::pair<std::string, double>> timings() const override {
    return {{"neighbours", timings_[0]}, {"density", timings_[1]}, {"eos", timings_[2]},
            {"gradients", timings_[3]}, {"update", timings_[4]}};
  }

  std::vector<std::pair<std::string, double>> memory() const override {
    std::vector<std::pair<std::string, double>> m;
    auto add = [&](const char* name, const auto& v) {
      if (v.capacity() > 0) m.emplace_back(name, static_cast<double>(v.capacity() * sizeof(v[0])));
    };
    const auto& P = particles_;
    add("state.state", P.state);
    m.emplace_back("rk.registers", static_cast<double>(integrator_.bytes()));
    add("particles.weight", P.weight);
    add("particles.sigma_star", P.sigma_star);
    add("particles.dsigma_star", P.dsigma_star);
    add("particles.gamma", P.gamma);
    add("particles.energy_density", P.energy_density);
    add("particles.pressure", P.pressure);
    add("particles.entropy_density", P.entropy_density);
    add("particles.temperature", P.temperature);
    add("particles.sound_speed_squared", P.sound_speed_squared);
    add("particles.enthalpy_per_sigma", P.enthalpy_per_sigma);
    add("particles.pressure_over_sigma_star2", P.pressure_over_sigma_star2);
    add("particles.chemical_potential", P.chemical_potential);
    add("particles.charge_density", P.charge_density);
    add("particles.pressure_derivative_e", P.pressure_derivative_e);
    add("particles.pressure_derivative_n", P.pressure_derivative_n);
    add("particles.eos_rung", P.eos_rung);
    add("particles.eos_status", P.eos_status);
    add("particles.alpha_gradient", P.alpha_gradient);
    add("particles.current_divergence", P.current_divergence);
    add("particles.relative_current", P.relative_current);
    add("particles.diffusion_rate", P.diffusion_rate);
    add("particles.velocity_gradient", P.velocity_gradient);
    add("particles.momentum_flux", P.momentum_flux);
    add("particles.gradient_correction", P.gradient_correction);
    add("gradient_deconvolution.residual", deconvolution_);
    add("gradient_deconvolution.usable", correction_usable_);
    add("particles.gradient_correction_u", correction_ugrad_);
    add("particles.tau_pi", P.tau_pi);
    add("particles.tau_Pi", P.tau_Pi);
    add("particles.expansion_rate", P.expansion_rate);
    add("particles.shear_rate_squared", P.shear_rate_squared);
    add("particles.acceleration", P.acceleration);
    add("particles.shock_capturing", shock_);
    m.emplace_back("neighbours.list", static_cast<double>(neighbours_.list_bytes()));
    m.emplace_back("neighbours.build_scratch", static_cast<double>(neighbours_.bytes() - neighbours_.list_bytes()));
    add("pair_buffers.pair_buffers", pair_loop_.buffer());
    add("pair_buffers.work_terms", work_terms_);
    freezeout_.memory(add);
    dead_particles_.memory(add);
    add("particles.particle_id", particle_id_);
    add("pair_factors.pair_factors", pair_factors_);
    source_coupling_.memory(add);
    add("particles.smoothing", smoothing_);
    return m;
  }
  std::vector<Index> particle_id() const override {
    std::vector<Index> id(particles_.size());
    for (Index a = 0; a < particles_.size(); ++a) id[a] = user_index(a);
    return id;
  }
  long pairs() const override { return static_cast<long>(neighbours_.indices().size()); }

  std::vector<std::string> view_names() const override {
    std::vector<std::string> names{"position", "u", "specific_entropy", "weight", "sigma_star", "gamma",
                                   "energy_density", "pressure", "entropy_density", "temperature",
                                   "sound_speed_squared"};
    if (Charged) names.insert(names.end(), {"specific_charge", "charge_density"});
    if (ceos_) names.push_back("chemical_potential");
    if (Viscous) names.insert(names.end(), {"bulk_pressure", "shear_evolved", "velocity_gradient"});
    if (Viscous && settings_.sph.gradient_correction) names.push_back("relaxation_velocity_gradient");
    if (shock_on_) names.push_back("shock_switch");
    if (adaptive_) names.push_back("smoothing_factor");
    return names;
  }

  FieldView view(const std::string& name) override {
    require_initialised();
    const Index n = particles_.size();
    double* y = particles_.state.data();
    const StateLayout& L = particles_.layout;
    if (name == "position") return {L.position(y, 0), n, D, n};
    if (name == "u") return {L.u(y, 0), n, D, n};
    if (name == "specific_entropy") return {L.specific_entropy(y), n, 1, n};
    if (Charged && name == "specific_charge") return {L.specific_charge(y, 0), n, 3, n};
    if (Charged && name == "charge_density") return {particles_.charge_density.data(), n, 3, n};
    if (ceos_ && name == "chemical_potential") return {particles_.chemical_potential.data(), n, 3, n};
    if (Viscous && name == "bulk_pressure") return {L.bulk(y), n, 1, n};
    if (Viscous && name == "shear_evolved") return {L.shear(y, 0), n, kShear, n};
    // sph.adaptive_h: s_a = h_a/h (and h_eta,a/h_eta) of the state, before the [h_min, h_max] bounds
    if (adaptive_ && name == "smoothing_factor") return {L.smoothing(y), n, 1, n};
    // Velocity gradients of the last evaluation, component i D + j = d_j of component i (spatial
    // coordinate axes, the eta column divided by tau, the eta component as tau u^eta): the
    // difference form of v = u_hat/gamma (entropy production; particle_state turns it into
    // grad u) and the gradient of u_hat the relaxation equations use (gradient_correction, with
    // gradient_deconvolution).
    if (Viscous && name == "velocity_gradient") return {particles_.velocity_gradient.data(), n, D * D, n};
    if (Viscous && settings_.sph.gradient_correction && name == "relaxation_velocity_gradient")
      return {particles_.gradient_correction.data(), n, D * D, n};
    // sph.shock_capturing: the switch alpha_a of the last evaluation (0 before the first step)
    if (shock_on_ && name == "shock_switch") {
      if (shock_.size() != static_cast<std::size_t>(kShockFields * n)) shock_.assign(static_cast<std::size_t>(kShockFields * n), 0.0);
      return {shock_.data(), n, 1, n};
    }
    auto one = [&](std::vector<double>& v) { return FieldView{v.data(), n, 1, n}; };
    if (name == "weight") return one(particles_.weight);
    if (name == "sigma_star") return one(particles_.sigma_star);
    if (name == "gamma") return one(particles_.gamma);
    if (name == "energy_density") return one(particles_.energy_density);
    if (name == "pressure") return one(particles_.pressure);
    if (name == "entropy_density") return one(particles_.entropy_density);
    if (name == "temperature") return one(particles_.temperature);
    if (name == "sound_speed_squared") return one(particles_.sound_speed_squared);
    throw Error("no particle field named '" + name + "'");
  }

 private:
  void require_initialised() const {
    if (!initialised_) throw Error("simulation used before initialise()");
  }

  /// The user's index (input and output order) of engine particle a.
  Index user_index(Index a) const { return particle_id_.empty() ? a : particle_id_[a]; }

  /// sph.sort_particles: reorder the particles just filled in (positions, u, weights) along a
  /// Morton curve through the neighbour-list cells, so that neighbours are near in memory;
  /// particle_id_ keeps each one's input index for the inputs still to read and the outputs.
  void sort_along_curve(double* y) {
    const Index n = particles_.size();
    const StateLayout& L = particles_.layout;
    const double* pos[3];
    positions_of(y, pos);
    // cells of the neighbour list's size: a cell's particles end up contiguous, so the pairs of
    // a particle lie in 3^D short runs of memory
    double cell[3];
    for (int k = 0; k < D; ++k) cell[k] = scale_[k] * CubicSpline::support * (1.0 + settings_.sph.skin);
    particle_id_ = morton_order(D, pos, n, cell);
    std::vector<double> moved(n);
    auto permute = [&](double* f) {
      for (Index e = 0; e < n; ++e) moved[e] = f[particle_id_[e]];
      std::copy(moved.begin(), moved.end(), f);
    };
    for (int k = 0; k < D; ++k) {
      permute(L.position(y, k));
      permute(L.u(y, k));
    }
    permute(particles_.weight.data());
  }

  /// Rows of an output field from engine order back to the user's order.
  void to_user_order(NamedField& f) const {
    const Index n = particles_.size();
    const int c = f.columns;
    std::vector<double> data(f.data.size());
    for (Index e = 0; e < n; ++e)
      for (int j = 0; j < c; ++j) data[static_cast<std::size_t>(particle_id_[e]) * c + j] = f.data[static_cast<std::size_t>(e) * c + j];
    f.data.swap(data);
  }

  void positions_of(const double* y, const double* (&pos)[3]) const {
    for (int k = 0; k < D; ++k) pos[k] = particles_.layout.position(y, k);
  }

  void rebuild_neighbours(const double* y) {
    const double* pos[3];
    positions_of(y, pos);
    const SupportShape shape = kEta == 2 ? SupportShape::Cylinder : SupportShape::Sphere;
    neighbours_.build(D, pos, particles_.size(), scale_, shape, CubicSpline::support, settings_.sph.skin, /*half=*/true,
                      adaptive_ ? smoothing_.data() : nullptr);
    dead_particles_.update_skip_rows(*this);
  }

  /// sph.adaptive_h: the smoothing factors of the state y, s_a held in [h_min, h_max] (the
  /// integrator's stages may step a little past a bound; the rate stops at it, smoothing_rates).
  void update_smoothing(const double* y) {
    const Index n = particles_.size();
    const double* sy = particles_.layout.smoothing(y);
    smoothing_.resize(n);
    for (Index a = 0; a < n; ++a) smoothing_[a] = smoothing_of(sy[a]);
  }
  /// The factor s used from the evolved, volume-following one r (r^D = the particle's volume over
  /// its initial one): r below 1 (compression) shrinks h at once, down to h_min; expansion grows h
  /// only beyond r = growth_start^(1/D), as r/growth_start^(1/D), up to h_max, so that h/spacing
  /// never falls below its initial value over growth_start^(1/D).
  double smoothing_of(double r) const {
    if (r < 1.0) return std::max(r, s_lo_);
    return std::min(std::max(r / s_start_, 1.0), s_hi_);
  }
  /// ds/dr of smoothing_of (0 where a bound or the threshold holds s).
  double smoothing_slope(double r) const {
    if (r < 1.0) return r > s_lo_ ? 1.0 : 0.0;
    return (r > s_start_ && r < s_hi_ * s_start_) ? 1.0 / s_start_ : 0.0;
  }

  /// sph.adaptive_h: d s_a/dtau = -(s_a/D) (d sigma*_a/dtau)|_h/sigma*_a (smoothing_change, from
  /// this evaluation's density pass), so that h_a^D follows the coordinate volume nu_a/sigma*_a and
  /// the number of neighbours inside the support stays as at tau0 (Springel & Hernquist 2002,
  /// eq. 5, with the continuity equation for its derivative); zero for dead particles. A uniform
  /// state has d sigma* = 0, so s stays exactly 1 there.
  void smoothing_rates(double* dydt) const {
    double* rate = particles_.layout.smoothing(dydt);
    std::copy(smoothing_rate_.begin(), smoothing_rate_.end(), rate);
  }

  /// grad_a W_ab of the pair (a, b) at separation dx: with sph.adaptive_h at the pair's
  /// s_ab = (s_a + s_b)/2 (the same bits as kernel_block).
  void pair_gradient(Index a, Index b, const double* dx, double* grad) const {
    if (adaptive_) kernel_.gradient_at_scaled(dx, 0.5 * (smoothing_[a] + smoothing_[b]), grad);
    else kernel_.gradient_at(dx, grad);
  }
  /// W(0) of particle a.
  double self_weight(Index a) const {
    return adaptive_ ? kernel_.self_value_scaled(smoothing_[a]) : kernel_.self_value();
  }

  /// A symmetric pair pass over the half list: body(lo, hi, acc) visits the rows a in [lo, hi)
  /// and adds each pair's contributions to acc[f][a] and acc[f][b] (b > a) for the `fields`
  /// output arrays out[f] (n values each), which hold the sums afterwards. The rows run in
  /// chunks fixed by the particle set, each into its own buffer, summed in chunk order
  /// (cpp/include/relsph/pair_loop.hpp): the same bits for any thread count, no atomics.
  static constexpr int kMaxPairFields = PairLoop::kMaxFields;

  /// Pairs are evaluated in blocks of a row: the separations are gathered, then the kernel of
  /// the whole block is computed in one branch-free, vectorised loop (two pairs per sqrt and
  /// division), then the contributions are added pair by pair.
  static constexpr int kPairBlock = 32;
  struct PairBlock {
    double dx[D][kPairBlock];
    double W[kPairBlock];
    double g[Kernel::gradient_factors][kPairBlock];
    /// dx and grad_a W_ab of pair t of the block.
    void gradient(int t, double* dx_t, double* grad) const {
      double gt[Kernel::gradient_factors];
      for (int k = 0; k < D; ++k) dx_t[k] = dx[k][t];
      for (int f = 0; f < Kernel::gradient_factors; ++f) gt[f] = g[f][t];
      Kernel::gradient(dx_t, gt, grad);
    }
  };
  /// The kernel of the pairs (a, neighbours[0..m)) into block; every pass computes the same
  /// values for a pair, bit for bit (the same operations on the same dx).
  /// sa: the row particle's smoothing factor (sph.adaptive_h; the pair's is (s_a + s_b)/2).
  void kernel_block(const double* const* pos, const double* xa, const NeighbourList::Neighbour* neighbours, int m,
                    PairBlock& block, double sa = 1.0) const {
    for (int t = 0; t < m; ++t) {
      const Index b = neighbours[t];
      for (int k = 0; k < D; ++k) block.dx[k][t] = xa[k] - pos[k][b];
    }
    if (adaptive_) {
      double sab[kPairBlock];
      for (int t = 0; t < m; ++t) sab[t] = 0.5 * (sa + smoothing_[neighbours[t]]);
      kernel_.factors_block_scaled(m, block.dx, sab, block.W, block.g);
      return;
    }
    kernel_.factors_block(m, block.dx, block.W, block.g);
  }
  template <class Body>
  void symmetric_pass(int fields, double* const* out, Body&& body) {
    const Index n = particles_.size();
    pair_loop_.plan(n, neighbours_.offsets(), neighbours_.indices(), neighbours_.builds());
    pair_loop_.run(n, fields, out, std::forward<Body>(body));
  }

  /// Derived quantities of the state in the state vector at the current time. Viscous runs
  /// evaluate the full right-hand side, since theta and sigma (diagnostics) need the
  /// acceleration.
  void refresh(const double* y) {
    if (refreshed_steps_ == steps_ && refreshed_tau_ == tau_) return;
    // Snapshots and totals see every particle's current thermodynamics, dead ones included.
    struct Resume {
      decltype(dead_particles_)& dead;
      bool saved;
      ~Resume() { dead.configure(saved); }
    } resume{dead_particles_, dead_particles_.enabled()};
    dead_particles_.configure(false);
    if constexpr (Viscous) {
      // rates into a register of the integrator: it is free between steps
      evaluate(tau_, y, integrator_.scratch(particles_.state.size()));
    } else {
      const double* pos[3];
      positions_of(y, pos);
      if (adaptive_) update_smoothing(y);
      if (neighbours_.needs_rebuild(pos, adaptive_ ? smoothing_.data() : nullptr)) rebuild_neighbours(y);
      density_pass(y, tau_, integrator_.scratch(particles_.state.size()));
      thermo_pass(y, tau_);
    }
    refreshed_steps_ = steps_;
    refreshed_tau_ = tau_;
    if (criterion_.enabled() && initialised_ && freezeout_.tracking()) freezeout_.detect_crossings(*this, y);
  }

  /// gamma, sigma*_a = sum_b nu_b W_ab and its exact time derivative (pair pass 1); viscous
  /// runs also the velocity gradients grad_hat_j v^i = (1/sigma*_a) sum_b nu_b (v_b - v_a)^i
  /// grad_hat_j W_ab of v = u_hat/gamma (docs/physics.md §5.3, n = -1: exact for uniform flow; particle_state
  /// turns them into grad_hat_j u^b).
  /// rates: a state-sized buffer whose position block receives the coordinate velocities
  /// (the update pass of an evaluation then writes the same values there as dx/dtau).
  void density_pass(const double* y, double tau, double* rates) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double* pos[3];
    const double* uh[3];
    for (int k = 0; k < D; ++k) {
      pos[k] = L.position(y, k);
      uh[k] = L.u(y, k);
    }
    double* gamma = particles_.gamma.data();
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      double u2 = 0.0;
      for (int k = 0; k < D; ++k) u2 += uh[k][a] * uh[k][a];
      gamma[a] = std::sqrt(1.0 + u2);
    }
    const auto& off = neighbours_.offsets();
    const auto& idx = neighbours_.indices();
    const double* nu = particles_.weight.data();
    const double w0 = kernel_.self_value();
    double* sig = particles_.sigma_star.data();
    double* dsig = particles_.dsigma_star.data();
    // Coordinate velocity dx^k/dtau: u_hat^k/gamma, and u_hat^eta/(tau gamma) along eta.
    double* vel = particles_.layout.position(rates, 0);
    coordinate_velocity_ = vel;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a)
      for (int k = 0; k < D; ++k) vel[k * n + a] = (k == kEta ? uh[k][a] / tau : uh[k][a]) / gamma[a];
    double* vgrad = Viscous ? particles_.velocity_gradient.data() : nullptr;
    const double inv_tau = 1.0 / tau;
    // Outputs: sigma*, dsigma*, and (viscous) the D x D sums nu (v_b - v_a)^i grad_j W, kept
    // in velocity_gradient, and (gradient correction) L^i_j = sum nu (x_b - x_a)^i grad_j W
    // and A^i_j = sum nu (u_b - u_a)^i grad_j W of u_hat itself (the relaxation equations keep
    // the linear-exact gradient of u); all are finished per particle below.
    const bool correct = Viscous && settings_.sph.gradient_correction;
    if (correct && particles_.gradient_correction.size() != static_cast<std::size_t>(D * D) * n)
      particles_.gradient_correction.assign(static_cast<std::size_t>(D * D) * n, 0.0);  // only when used
    double* lgrad = correct ? particles_.gradient_correction.data() : nullptr;
    const bool deconvolve = correct && settings_.sph.gradient_deconvolution;
    if (deconvolve) correction_usable_.resize(n);
    if (correct) correction_ugrad_.resize(static_cast<std::size_t>(D * D) * n);
    double* agrad = correct ? correction_ugrad_.data() : nullptr;
    if constexpr (!Viscous) pair_factors_.resize(idx.size() * Kernel::gradient_factors);
    double* out[kMaxPairFields];
    out[0] = sig;
    out[1] = dsig;
    const int base_fields = Viscous ? (correct ? 2 + 3 * D * D : 2 + D * D) : 2;
    if constexpr (Viscous) {
      for (int m = 0; m < D * D; ++m) out[2 + m] = vgrad + static_cast<std::size_t>(m) * n;
      if (correct)
        for (int m = 0; m < D * D; ++m) {
          out[2 + D * D + m] = lgrad + static_cast<std::size_t>(m) * n;
          out[2 + 2 * D * D + m] = agrad + static_cast<std::size_t>(m) * n;
        }
    }
    const std::uint8_t* skip = dead_particles_.rows_to_skip(*this);
    // Freeze-out runs: the kernel weight of the OTHER unfrozen particles, sum_{b != a, live}
    // nu_b W_ab (detect_crossings: is the live fluid around a resolved?).
    const unsigned char* frz = freezeout_.frozen_flags(n);
    const bool live = frz != nullptr;
    if (live) {
      out[base_fields] = freezeout_.live_weight_buffer(n);
    }
    const int fields = base_fields + (live ? 1 : 0);
    const int lf = base_fields;
    symmetric_pass(fields, out, [&](Index lo, Index hi, const PairSums* acc) {
      const PairSums& as = acc[0];
      const PairSums& ads = acc[1];
      for (Index a = lo; a < hi; ++a) {
        const double w0a = adaptive_ ? kernel_.self_value_scaled(smoothing_[a]) : w0;
        if (skip && skip[a]) {
          as[a] += nu[a] * w0a;  // a dead particle's sums are not read; this keeps sigma* > 0
          continue;
        }
        double xa[D], va[D], ua[D];
        for (int k = 0; k < D; ++k) {
          xa[k] = pos[k][a];
          va[k] = vel[k * n + a];
          ua[k] = uh[k][a];
        }
        const double nua = nu[a];
        double va_hat[D];  // tetrad velocity u_hat/gamma (viscous gradients)
        for (int k = 0; k < D; ++k) va_hat[k] = ua[k] / gamma[a];
        double sum = nua * w0a, dsum = 0.0, lsum = 0.0;
        double du[D][D] = {};  // sum nu_b (v_b - v_a)^i grad_j W, row a (v = u_hat/gamma)
        double dl[D][D] = {};  // sum nu_b (x_b - x_a)^i grad_j W, row a (gradient correction)
        double da[D][D] = {};  // sum nu_b (u_b - u_a)^i grad_j W, row a (gradient correction)
        PairBlock block;
        for (Index p0 = off[a]; p0 < off[a + 1]; p0 += kPairBlock) {
          const int m = static_cast<int>(std::min<Index>(kPairBlock, off[a + 1] - p0));
          kernel_block(pos, xa, idx.data() + p0, m, block, adaptive_ ? smoothing_[a] : 1.0);
          if constexpr (!Viscous)
            for (int t = 0; t < m; ++t)
              for (int f = 0; f < Kernel::gradient_factors; ++f)
                pair_factors_[(p0 + t) * Kernel::gradient_factors + f] = block.g[f][t];
          for (int t = 0; t < m; ++t) {
            const Index b = idx[p0 + t];
            const double W = block.W[t];
            // Viscous runs do not store the gradient factors: their later pair passes recompute
            // them from the same dx, bit for bit (kernel_block), which keeps the pair
            // antisymmetry that exact conservation rests on, at no memory cost. Ideal runs keep
            // them (pair_factors_): their force pass is then a third cheaper. (Stored as float
            // they would turn round-off motions of the particles into 1e-8 jumps of the forces,
            // which break the symmetries of symmetric flows.)
            if (W == 0.0) continue;
            double dx[D], grad[D], vb[D];
            block.gradient(t, dx, grad);
            for (int k = 0; k < D; ++k) vb[k] = vel[k * n + b];
            const double nub = nu[b];
            const pair_terms::DensityPair dp = pair_terms::density_pair<D>(W, grad, nua, nub, va, vb);
            sum += dp.sigma_a;
            as[b] += dp.sigma_b;
            if (live) {
              if (!frz[b]) lsum += dp.sigma_a;
              if (!frz[a]) acc[lf][b] += dp.sigma_b;
            }
            dsum += dp.rate_a;
            ads[b] += dp.rate_b;
            if constexpr (Viscous) {
              double row_b[D];  // b's term of each pair function, added to its sums
              for (int i = 0; i < D; ++i) {
                pair_terms::difference_gradient_pair<D>(uh[i][b] / gamma[b] - va_hat[i], grad, nua, nub, du[i], row_b);
                for (int j = 0; j < D; ++j) acc[2 + i * D + j][b] += row_b[j];
              }
              if (correct)
                for (int i = 0; i < D; ++i) {
                  pair_terms::difference_gradient_pair<D>(-dx[i], grad, nua, nub, dl[i], row_b);  // x_b - x_a
                  for (int j = 0; j < D; ++j) acc[2 + D * D + i * D + j][b] += row_b[j];
                  pair_terms::difference_gradient_pair<D>(uh[i][b] - ua[i], grad, nua, nub, da[i], row_b);
                  for (int j = 0; j < D; ++j) acc[2 + 2 * D * D + i * D + j][b] += row_b[j];
                }
            }
          }
        }
        as[a] += sum;
        ads[a] += dsum;
        if (live) acc[lf][a] += lsum;
        if constexpr (Viscous) {
          for (int i = 0; i < D; ++i)
            for (int j = 0; j < D; ++j) acc[2 + i * D + j][a] += du[i][j];
          if (correct)
            for (int i = 0; i < D; ++i)
              for (int j = 0; j < D; ++j) {
                acc[2 + D * D + i * D + j][a] += dl[i][j];
                acc[2 + 2 * D * D + i * D + j][a] += da[i][j];
              }
        }
      }
    });
    if (adaptive_) smoothing_change(y, pos, skip);
    if constexpr (Viscous) {
#pragma omp parallel for schedule(static) if (n > kParallelMin)
      for (Index a = 0; a < n; ++a) {
        const double inv_sum = 1.0 / sig[a];
        if (correct) {
          // Linear-exact gradient: G = A L^{-1} with A^i_k = sum nu (u_b - u_a)^i grad_k W and
          // L^j_k = sum nu (x_b - x_a)^j grad_k W (L = 1 on an undistorted lattice, and the
          // 1/sigma* of both cancels). Where L is far from invertible (a particle with
          // neighbours on one side only) the plain difference form is kept.
          Eigen::Matrix<double, D, D> A, L;
          for (int i = 0; i < D; ++i)
            for (int j = 0; j < D; ++j) {
              A(i, j) = agrad[(i * D + j) * n + a];
              L(i, j) = lgrad[(i * D + j) * n + a] * inv_sum;
            }
          // The corrected gradient of u replaces L in its array and drives only the relaxation
          // equations; the difference form of v stays in velocity_gradient for the entropy
          // production, whose pairing with the stress divergence keeps energy conserved.
          const double det = L.determinant();
          const bool usable = std::isfinite(det) && det > kMinCorrectionDeterminant;
          if (deconvolve) correction_usable_[a] = usable;
          const Eigen::Matrix<double, D, D> G = usable ? Eigen::Matrix<double, D, D>(A * L.inverse()) : A;
          for (int i = 0; i < D; ++i)
            for (int j = 0; j < D; ++j) lgrad[(i * D + j) * n + a] = G(i, j) * inv_sum * (j == kEta ? inv_tau : 1.0);
        }
        for (int i = 0; i < D; ++i)
          for (int j = 0; j < D; ++j) vgrad[(i * D + j) * n + a] *= inv_sum * (j == kEta ? inv_tau : 1.0);
      }
      if (deconvolve) deconvolve_gradient(pos, lgrad, skip);
    }
  }

  /// sph.adaptive_h: out_a = sum_b nu_b f_ab dW_ab/ds_ab over the half list (b receives
  /// nu_a f_ab dW_ab/ds_ab), with dW/ds = -(D W + dx . grad_a W)/s at the pair's s_ab = (s_a + s_b)/2
  /// (W(dx; s) = W(dx/s; 1)/s^D) and f_ab = pair_factor(a, b) symmetric: the change of the kernel
  /// sums with the smoothing factors (smoothing_change, grad_h_pass).
  template <class PairFactor>
  void scale_derivative_pass(const double* const* pos, const std::uint8_t* skip, double* out_sum, PairFactor pair_factor) {
    const auto& off = neighbours_.offsets();
    const auto& idx = neighbours_.indices();
    const double* nu = particles_.weight.data();
    double* out[1] = {out_sum};
    symmetric_pass(1, out, [&](Index lo, Index hi, const PairSums* acc) {
      for (Index a = lo; a < hi; ++a) {
        if (skip && skip[a]) continue;
        double xa[D];
        for (int k = 0; k < D; ++k) xa[k] = pos[k][a];
        const double sa = smoothing_[a], nua = nu[a];
        double sum = 0.0;
        PairBlock block;
        for (Index p0 = off[a]; p0 < off[a + 1]; p0 += kPairBlock) {
          const int m = static_cast<int>(std::min<Index>(kPairBlock, off[a + 1] - p0));
          kernel_block(pos, xa, idx.data() + p0, m, block, sa);
          for (int t = 0; t < m; ++t) {
            const double W = block.W[t];
            if (W == 0.0) continue;
            const Index b = idx[p0 + t];
            double dx[D], grad[D];
            block.gradient(t, dx, grad);
            const double dW =
                pair_terms::kernel_scale_derivative<D>(W, dx, grad, 0.5 * (sa + smoothing_[b])) * pair_factor(a, b);
            sum += nu[b] * dW;
            acc[0][b] += nua * dW;
          }
        }
        acc[0][a] += sum;
      }
    });
  }

  /// sph.adaptive_h, after the density pass's sums: the rates of the smoothing factors,
  /// d s_a/dtau = -(s_a/D) (d sigma*_a/dtau)|_h / sigma*_a from the pair sum at fixed h (the flow's
  /// volume change), and the change of h added to d sigma*/dtau, which then is the total
  /// derivative of sigma*_a = sum_b nu_b W(x_ab; s_ab): + sum_b nu_b (dW_ab/ds_ab) (s'_a + s'_b)/2 with
  /// dW/ds = -(D W + dx . grad_a W)/s (W(dx; s) = W(dx/s; 1)/s^D). The thermodynamics (from the
  /// summed sigma*) and the rates of the equations of motion (from d sigma*/dtau) then describe the
  /// same sigma*; an extra symmetric pass over the half list, only with adaptive h.
  void smoothing_change(const double* y, const double* const* pos, const std::uint8_t* skip) {
    const Index n = particles_.size();
    const double* sy = particles_.layout.smoothing(y);
    const double* sig = particles_.sigma_star.data();
    double* dsig = particles_.dsigma_star.data();
    const double* nu = particles_.weight.data();
    smoothing_rate_.resize(n);
    double* rate = smoothing_rate_.data();
    for (Index a = 0; a < n; ++a) {
      double r = -sy[a] * dsig[a] / (D * sig[a]);
      if ((sy[a] >= s_hi_ * s_start_ && r > 0.0) || (sy[a] <= s_lo_ && r < 0.0)) r = 0.0;
      rate[a] = dead_particles_.is_dead(a) ? 0.0 : r;
    }
    smoothing_sum_.resize(n);
    // unclamped factors move the kernel only inside the bounds
    scale_derivative_pass(pos, skip, smoothing_sum_.data(), [&](Index a, Index b) {
      return 0.5 * (smoothing_slope(sy[a]) * rate[a] + smoothing_slope(sy[b]) * rate[b]);
    });
    // the self term W(0; s_a h) changes too: d/ds [s^-D W(0)] = -D W(0; s)/s
    for (Index a = 0; a < n; ++a) {
      if (skip && skip[a]) continue;
      const double self = -D * nu[a] * kernel_.self_value_scaled(smoothing_[a]) / smoothing_[a] *
                          smoothing_slope(sy[a]) * rate[a];
      dsig[a] += smoothing_sum_[a] + self;
    }
  }

  /// sph.gradient_deconvolution: one van Cittert step on the corrected velocity gradient G.
  /// An SPH gradient is the gradient of the kernel-smoothed field, G = grad u + (1/2) M : grad
  /// grad (grad u) + O(h^4) with M the kernel's second-moment tensor, and the smoothing residual
  /// R_a = sum_b V_b W_ab (G_b - G_a) (V = nu/sigma*) estimates that same error, so G - R is the
  /// gradient to O(h^4) where the particle set is smooth (one iteration of approximate
  /// deconvolution, Stolz & Adams, Phys. Fluids 11 (1999) 1699). Only W enters, so every kernel
  /// shape works (also the factorised Milne (3+1)D one). The step is taken only where R is that
  /// second-order estimate (deconvolution_applies).
  void deconvolve_gradient(const double* const* pos, double* G, const std::uint8_t* skip) {
    const Index n = particles_.size();
    const auto& off = neighbours_.offsets();
    const auto& idx = neighbours_.indices();
    const double* nu = particles_.weight.data();
    const double* sig = particles_.sigma_star.data();
    constexpr int F = D * D;
    // Fields: the F residual components; the number of neighbours without the linear
    // correction; the kernel's first moment m1 = sum_b V_b W_ab (x_b - x_a) (D components).
    constexpr int fields = F + 1 + D;
    deconvolution_.resize(static_cast<std::size_t>(fields) * n);
    double* out[kMaxPairFields];
    for (int m = 0; m < fields; ++m) out[m] = deconvolution_.data() + static_cast<std::size_t>(m) * n;
    const std::uint8_t* usable = correction_usable_.data();
    symmetric_pass(fields, out, [&](Index lo, Index hi, const PairSums* acc) {
      for (Index a = lo; a < hi; ++a) {
        if (skip && skip[a]) continue;  // a dead row: its pairs feed dead particles only
        double xa[D], Ga[F], row[F] = {}, unusable = 0.0, m1[D] = {};
        for (int k = 0; k < D; ++k) xa[k] = pos[k][a];
        for (int m = 0; m < F; ++m) Ga[m] = G[static_cast<std::size_t>(m) * n + a];
        const double Va = nu[a] / sig[a];
        PairBlock block;
        for (Index p0 = off[a]; p0 < off[a + 1]; p0 += kPairBlock) {
          const int count = static_cast<int>(std::min<Index>(kPairBlock, off[a + 1] - p0));
          kernel_block(pos, xa, idx.data() + p0, count, block, adaptive_ ? smoothing_[a] : 1.0);
          for (int t = 0; t < count; ++t) {
            const double W = block.W[t];
            if (W == 0.0) continue;
            const Index b = idx[p0 + t];
            const double Vb = nu[b] / sig[b];
            double diff[F], row_b[F], dx[D], moment_b[D];
            for (int m = 0; m < F; ++m) diff[m] = G[static_cast<std::size_t>(m) * n + b] - Ga[m];
            pair_terms::smoothing_residual_pair<F>(W, Va, Vb, diff, row, row_b);
            for (int m = 0; m < F; ++m) acc[m][b] += row_b[m];
            unusable += usable[b] ? 0.0 : 1.0;
            acc[F][b] += usable[a] ? 0.0 : 1.0;
            for (int k = 0; k < D; ++k) dx[k] = block.dx[k][t];  // x_a - x_b
            pair_terms::first_moment_pair<D>(W, Va, Vb, dx, m1, moment_b);
            for (int k = 0; k < D; ++k) acc[F + 1 + k][b] += moment_b[k];
          }
        }
        for (int m = 0; m < F; ++m) acc[m][a] += row[m];
        acc[F][a] += unusable;
        for (int k = 0; k < D; ++k) acc[F + 1 + k][a] += m1[k];
      }
    });
    double inv_h[D];
    for (int k = 0; k < D; ++k) inv_h[k] = 1.0 / (k == kEta ? settings_.sph.h_eta : settings_.sph.h);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      if (skip && skip[a]) continue;
      double m1 = 0.0;
      const double inv_s = adaptive_ ? 1.0 / smoothing_[a] : 1.0;  // the first moment over the particle's h
      for (int k = 0; k < D; ++k) m1 = std::max(m1, std::fabs(out[F + 1 + k][a]) * inv_h[k] * inv_s);
      double r2 = 0.0, g2 = 0.0;
      for (int m = 0; m < F; ++m) {
        const double r = out[m][a], g = G[static_cast<std::size_t>(m) * n + a];
        r2 += r * r;
        g2 += g * g;
      }
      if (deconvolution_applies(usable[a] != 0, out[F][a], m1, r2, g2))
        for (int m = 0; m < F; ++m) G[static_cast<std::size_t>(m) * n + a] -= out[m][a];
    }
  }

  /// Where the smoothing residual R is the second-order error estimate the deconvolution step
  /// needs: the particle and every neighbour in its kernel have the linear-corrected gradient;
  /// the kernel's first moment is negligible, |m1_k| <= 0.01 h_k (it is 0 in the bulk and O(h) near
  /// a free edge, where R has a first-order part m1.grad G: 0.22 / 0.03 / 0.04 / 0.015 h on the first
  /// four layers of a lattice with h = 2 spacings, 0.002 h on the fifth); and R is a small correction,
  /// |R| <= |G|/4 (a few per cent at k h ~ 0.6; where it is larger the kernel does not resolve the
  /// flow, e.g. in the dilute, disordered corners of a square grid, and the step would amplify
  /// noise).
  static bool deconvolution_applies(bool usable, double unusable_neighbours, double first_moment_over_h,
                                    double residual2, double gradient2) {
    return usable && unusable_neighbours == 0.0 && first_moment_over_h <= kMaxDeconvolutionFirstMoment &&
           residual2 <= kMaxDeconvolutionResidual * kMaxDeconvolutionResidual * gradient2;
  }

  /// Rest-frame densities and the EoS per particle (visited once, never per pair); viscous
  /// runs also the transport coefficients and the momentum flux
  /// Sigma^{ji} = (P + Pi) delta^{ji} + pi^{ji} - pi^{0i} v^j  (tetrad), stored over sigma*^2.
  void thermo_pass(const double* y, double tau) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double* S = L.specific_entropy(y);
    const double J = Geo::jacobian(tau);
    auto& P = particles_;
    if (ceos_) charged_thermo_pass(y, tau);
    else
    std::visit(
        [&](const auto& eos) {
#pragma omp parallel for schedule(static) if (n > kParallelMin)
          for (Index a = 0; a < n; ++a) {
            if (dead_particles_.is_dead(a)) continue;  // keeps its last thermodynamics
            update_thermo<Viscous>(eos, P, S, J, a);
          }
        },
        eos_);
    if constexpr (Viscous) {
#pragma omp parallel for schedule(static) if (n > kParallelMin)
      for (Index a = 0; a < n; ++a) {
        if (dead_particles_.is_dead(a)) continue;
        const TransportCoefficients tc = coefficients(a);
        if (shear_on_) P.tau_pi[a] = tc.tau_pi;
        if (bulk_on_) P.tau_Pi[a] = tc.tau_Pi;
        update_momentum_flux<D>(P, y, axes_, shear_on_, a);
      }
    }
  }

  /// The thermodynamics through a charged EoS family (eos_engine.hpp): rest-frame densities
  /// s = S sigma, n_X = N_X sigma, then (s, n) -> (T, mu) warm-started from each particle's
  /// previous solution; the ladder rung and status are kept per particle. A particle no rung
  /// can serve stops the run with an error naming it.
  void charged_thermo_pass(const double* y, double tau) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double* S = L.specific_entropy(y);
    const double J = Geo::jacobian(tau);
    auto& P = particles_;
    ThermoBlock b;
    b.s = P.entropy_density.data();
    b.T = P.temperature.data();
    b.e = P.energy_density.data();
    b.p = P.pressure.data();
    b.cs2 = P.sound_speed_squared.data();
    b.dp_de = P.pressure_derivative_e.data();
    for (int X = 0; X < 3; ++X) {
      b.mu[X] = P.chemical_potential.data() + static_cast<std::size_t>(X) * n;
      b.dp_dn[X] = P.pressure_derivative_n.data() + static_cast<std::size_t>(X) * n;
      if constexpr (Charged) b.n[X] = P.charge_density.data() + static_cast<std::size_t>(X) * n;
    }
    b.rung = P.eos_rung.data();
    b.status = P.eos_status.data();
    b.skip = dead_particles_.dead_flags(n);
    // Each particle's previous solution: the warm start of the families solved iteratively,
    // moved along its isentrope (eos_engine.hpp), and the ladder's rung and energy at a rung change.
    b.s_previous = eos_s_previous_.data();
    b.predict = solved_iteratively(*ceos_);
    b.rung_changes = eos_rung_changes_.data();
    b.gamma = P.gamma.data();
    b.move_down = eos_move_down_.data();
    bool changed = false;
    double* shift = eos_entropy_shift_.data();
    Index bad = n;
#pragma omp parallel reduction(min : bad) reduction(|| : changed) if (n > kParallelMin)
    {
      const int nt = omp_get_num_threads(), t = omp_get_thread_num();
      const Index lo = n * t / nt, hi = n * (t + 1) / nt;
      for (Index a = lo; a < hi; ++a) {
        const double sigma = P.sigma_star[a] / (J * P.gamma[a]);
        eos_s_previous_[a] = P.entropy_density[a];
        P.entropy_density[a] = (S[a] + shift[a]) * sigma;
        if constexpr (Charged)
          for (int X = 0; X < 3; ++X) P.charge_density[X * n + a] = rest_specific_charge(y, a, X, J) * sigma;
      }
      const Index first = evaluate_thermo_block(*ceos_, b, lo, hi);
      if (first >= 0) bad = std::min(bad, first);
      for (Index a = lo; a < hi; ++a) {
        const double sigma = P.sigma_star[a] / (J * P.gamma[a]);
        const double s_in = (S[a] + shift[a]) * sigma;
        if (P.entropy_density[a] != s_in) {  // a rung change: the new rung's s at the particle's e, n
          const double dS = P.entropy_density[a] / sigma - (S[a] + shift[a]);
          shift[a] += dS;
          eos_rung_entropy_[a] += P.weight[a] * dS;
          changed = true;
        }
        if constexpr (!Viscous) update_pressure_force_inputs(P, sigma, a);
      }
    }
    std::fill(eos_move_down_.begin(), eos_move_down_.end(), std::uint8_t{0});
    if (eos_pass_ == 0) {  // the step's start state: what a redone step starts from
      eos_first_thermo_.resize(8 * static_cast<std::size_t>(n));
      copy_eos_thermo(true);
      eos_first_rung_ = P.eos_rung;
      eos_first_shift_ = eos_entropy_shift_;
      eos_first_changes_ = eos_rung_changes_;
      eos_first_entropy_ = eos_rung_entropy_;
    } else if (changed) {
      eos_late_ = true;
    }
    ++eos_pass_;
    if (bad < n) {
      std::string densities = "s = " + format_number(P.entropy_density[bad]) + " 1/fm^3";
      if constexpr (Charged)
        for (int X = 0; X < 3; ++X)
          densities += std::string(", n_") + kChargeNames[X] + " = " + format_number(P.charge_density[X * n + bad]);
      throw Error("EoS inversion failed for particle " + std::to_string(user_index(bad)) + " at tau = " + format_number(tau) +
                  " fm/c after step " + std::to_string(steps_) + " (" + densities + "; " + describe_failure(*ceos_, b, bad) +
                  ")");
    }
  }

  /// Saves (to true) or restores the charged pass's per-particle solution (T, mu, e, p, c_s^2, s).
  void copy_eos_thermo(bool save) {
    auto& P = particles_;
    const std::size_t n = static_cast<std::size_t>(P.size());
    double* keep = eos_first_thermo_.data();
    std::vector<double>* fields[5] = {&P.temperature, &P.energy_density, &P.pressure, &P.sound_speed_squared,
                                      &P.entropy_density};
    for (int k = 0; k < 5; ++k) {
      double* f = fields[k]->data();
      if (save) std::copy(f, f + n, keep + k * n);
      else std::copy(keep + k * n, keep + (k + 1) * n, f);
    }
    if (save) std::copy(P.chemical_potential.begin(), P.chemical_potential.end(), keep + 5 * n);
    else std::copy(keep + 5 * n, keep + 8 * n, P.chemical_potential.begin());
  }

  /// A ladder rung change (charged_thermo_pass) changes the particle's entropy so that its
  /// energy and charges stay: within a step the change rides on eos_entropy_shift_, after the
  /// step it goes into the state (the integrator's registers never see it).
  void fold_entropy_shift() {
    if (eos_entropy_shift_.empty()) return;
    double* S = particles_.layout.specific_entropy(particles_.state.data());
    for (Index a = 0; a < particles_.size(); ++a)
      if (eos_entropy_shift_[a] != 0.0) {
        S[a] += eos_entropy_shift_[a];
        eos_entropy_shift_[a] = 0.0;
      }
  }

  /// dy/dtau of the full primary state (the integrator's callback).
  void evaluate(double tau, const double* y, double* dydt) {
    const double t0 = omp_get_wtime();
    {
      const double* pos[3];
      positions_of(y, pos);
      if (adaptive_) update_smoothing(y);
      if (neighbours_.needs_rebuild(pos, adaptive_ ? smoothing_.data() : nullptr)) rebuild_neighbours(y);
    }
    const double t1 = omp_get_wtime();
    density_pass(y, tau, dydt);
    const double t2 = omp_get_wtime();
    thermo_pass(y, tau);
    if (shock_on_) shock_switch_pass(tau);
    if (adaptive_) grad_h_pass(y);
    const double t3 = omp_get_wtime();
    // The force pass writes (div of the momentum flux)/sigma* into the velocity rates of dydt,
    // which the update pass then reads and overwrites particle by particle (no extra array).
    if constexpr (Viscous) stress_divergence_pass(y, tau, dydt);
    else pressure_gradient_pass(y, tau, dydt);
    if (source_coupling_.active()) source_coupling_.source_pass(*this, tau, y, dydt);
    if constexpr (Charged)
      if (diffusion_) diffusion_pass(tau, y);
    const double t4 = omp_get_wtime();
    if constexpr (Viscous) viscous_update(tau, y, dydt);
    else ideal_update(tau, y, dydt);
    if constexpr (Charged)
      if (diffusion_) diffusion_relaxation(tau, y, dydt);  // needs this stage's D u, D s, D n
    if (adaptive_) smoothing_rates(dydt);
    timings_[0] += t1 - t0;
    timings_[1] += t2 - t1;
    timings_[2] += t3 - t2;
    timings_[3] += t4 - t3;
    timings_[4] += omp_get_wtime() - t4;
  }

  /// Smallest det L for which the gradient correction is applied (L = 1 in the bulk, about 1/2
  /// per missing half-space at a free edge).
  static constexpr double kMinCorrectionDeterminant = 0.7;
  /// Largest |R|/|G| (Frobenius norms) for which the deconvolution step is taken.
  static constexpr double kMaxDeconvolutionResidual = 0.25;
  /// Largest |m1_k|/h_k (kernel first moment) for which the deconvolution step is taken.
  static constexpr double kMaxDeconvolutionFirstMoment = 0.01;

  // ---------------------------------------------------------------- sources

  /// Specific rates from the sources for particle a: dS/dtau and dN_X/dtau (sources.hpp):
  /// dS = (u_mu dP^mu - sum mu_X dN_X)/(nu T), dN_X = dN_X/nu.
  /// Diffusion adds dN_X (from the current divergence) with dS = -sum (mu_X/T) dN_X: in the
  /// Landau frame no energy flows with the charge (T nabla(s u) = sum mu_X nabla.V_X).
  void source_specific_rates(Index a, const double* y, double& dS, double (&dN)[3]) const {
    const Index n = particles_.size();
    const StateLayout& L = particles_.layout;
    const double nu = particles_.weight[a];
    double udP = 0.0;
    if (source_coupling_.active()) {
      udP = particles_.gamma[a] * source_coupling_.dP()[a];
      for (int k = 0; k < D; ++k) udP -= L.u(y, k)[a] * source_coupling_.dP()[static_cast<std::size_t>(k + 1) * n + a];
    }
    double mudN = 0.0;
    for (int X = 0; X < 3; ++X) {
      dN[X] = 0.0;
      if constexpr (Charged) {
        if (charge_on_[X]) {
          const double mu = particles_.chemical_potential[static_cast<std::size_t>(X) * n + a];
          if (source_coupling_.active()) {
            dN[X] = source_coupling_.dN()[static_cast<std::size_t>(X) * n + a] / nu;
            mudN += mu * source_coupling_.dN()[static_cast<std::size_t>(X) * n + a];
          }
          if (diffusion_) {
            const double d = particles_.diffusion_rate[static_cast<std::size_t>(X) * n + a];
            dN[X] += d;
            mudN += mu * d * nu;
          }
        }
      }
    }
    dS = (udP - mudN) / (nu * particles_.temperature[a]);
  }

  /// Time component of a diffusion current from u_mu V^mu = 0 (tetrad): V^0 = u^k V^k / gamma.
  double current_time_component(const double* y, Index a, int X) const {
    const StateLayout& L = particles_.layout;
    double uV = 0.0;
    for (int k = 0; k < D; ++k) uV += L.u(y, k)[a] * L.diffusion_current(y, X, k)[a];
    return uV / particles_.gamma[a];
  }

  /// The rest-frame specific charge N_X = n_X/sigma of particle a. The state carries the
  /// particle's charge per weight, C_X = J N_X^tau/sigma* = N_X + J V_X^0/sigma* (the
  /// conserved one: sum nu C is the total charge); without diffusion C = N.
  double rest_specific_charge(const double* y, Index a, int X, double J) const {
    const double C = particles_.layout.specific_charge(y, X)[a];
    if (!diffusion_) return C;
    return C - J * current_time_component(y, a, X) / particles_.sigma_star[a];
  }

  /// Charge diffusion (charged runs with hydro.diffusion on), part 1: grad(mu/T) by the
  /// difference form, and the change of each particle's charge, dC_X/dtau = -J (div W_X)/sigma*
  /// by the pair-antisymmetric form (the totals stay exact to round-off), where
  /// W^k = V^k - V^0 u^k/gamma is the current relative to the particle (tetrad components).
  /// Part 2, diffusion_relaxation(), evolves the currents once the stage's rates are known.
  void diffusion_pass(double tau, const double* y) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    auto& P = particles_;
    const double* pos[3];
    for (int k = 0; k < D; ++k) pos[k] = L.position(y, k);
    const auto& off = neighbours_.offsets();
    const auto& idx = neighbours_.indices();
    const double* nu = P.weight.data();
    const double inv_tau = 1.0 / tau;
    const double* mu = P.chemical_potential.data();
    const double* T = P.temperature.data();
    // 1. grad alpha_X (3 D fields): acc_a += nu_b (alpha_b - alpha_a) g, acc_b += nu_a (alpha_b - alpha_a) g
    {
      double* out[kMaxPairFields];
      for (int m = 0; m < 3 * D; ++m) out[m] = P.alpha_gradient.data() + static_cast<std::size_t>(m) * n;
      symmetric_pass(3 * D, out, [&](Index lo, Index hi, const PairSums* acc) {
        for (Index a = lo; a < hi; ++a) {
          double xa[D], sum[3][D] = {}, alpha_a[3];
          for (int k = 0; k < D; ++k) xa[k] = pos[k][a];
          for (int X = 0; X < 3; ++X) alpha_a[X] = mu[X * n + a] / T[a];
          for (Index p = off[a]; p < off[a + 1]; ++p) {
            const Index b = idx[p];
            double dx[D], grad[D];
            for (int k = 0; k < D; ++k) dx[k] = xa[k] - pos[k][b];
            pair_gradient(a, b, dx, grad);
            for (int X = 0; X < 3; ++X) {
              if (!charge_on_[X]) continue;
              double row_b[D];
              pair_terms::difference_gradient_pair<D>(mu[X * n + b] / T[b] - alpha_a[X], grad, nu[a], nu[b], sum[X], row_b);
              for (int k = 0; k < D; ++k) acc[X * D + k][b] += row_b[k];
            }
          }
          for (int X = 0; X < 3; ++X)
            for (int k = 0; k < D; ++k) acc[X * D + k][a] += sum[X][k];
        }
      });
    }
    // 2. (div W_X)_a / sigma*_a = sum_b nu_b sum_k (W_a/sigma*_a^2 + W_b/sigma*_b^2)^k grad_hat_k W_ab,
    //    with W/sigma*^2 per particle first (kept in relative_current)
    double* rel = P.relative_current.data();
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      const double ia = 1.0 / (P.sigma_star[a] * P.sigma_star[a]);
      for (int X = 0; X < 3; ++X) {
        const double V0 = current_time_component(y, a, X);
        for (int k = 0; k < D; ++k)
          rel[static_cast<std::size_t>(X * D + k) * n + a] =
              (L.diffusion_current(y, X, k)[a] - V0 * L.u(y, k)[a] / P.gamma[a]) * ia;
      }
    }
    {
      double* out[kMaxPairFields];
      for (int X = 0; X < 3; ++X) out[X] = P.current_divergence.data() + static_cast<std::size_t>(X) * n;
      symmetric_pass(3, out, [&](Index lo, Index hi, const PairSums* acc) {
        for (Index a = lo; a < hi; ++a) {
          double xa[D], sum[3] = {0, 0, 0}, qa[3][D];
          for (int k = 0; k < D; ++k) xa[k] = pos[k][a];
          for (int X = 0; X < 3; ++X)
            for (int k = 0; k < D; ++k) qa[X][k] = rel[static_cast<std::size_t>(X * D + k) * n + a];
          for (Index p = off[a]; p < off[a + 1]; ++p) {
            const Index b = idx[p];
            double dx[D], grad[D];
            for (int k = 0; k < D; ++k) dx[k] = xa[k] - pos[k][b];
            pair_gradient(a, b, dx, grad);
            if constexpr (kEta >= 0) grad[kEta] *= inv_tau;
            for (int X = 0; X < 3; ++X) {
              if (!charge_on_[X]) continue;
              double qb[D];
              for (int k = 0; k < D; ++k) qb[k] = rel[static_cast<std::size_t>(X * D + k) * n + b];
              const pair_terms::DiffusionPair fp = pair_terms::diffusion_flux_pair<D>(qa[X], qb, grad, nu[a], nu[b]);
              sum[X] += fp.to_a;
              acc[X][b] += fp.to_b;
            }
          }
          for (int X = 0; X < 3; ++X) acc[X][a] += sum[X];
        }
      });
    }
    const double J = Geo::jacobian(tau);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a)
      for (int X = 0; X < 3; ++X)
        P.diffusion_rate[static_cast<std::size_t>(X) * n + a] = -J * P.current_divergence[static_cast<std::size_t>(X) * n + a];
  }

  /// Charge diffusion, part 2: the currents relax as
  ///   tau_V (D V^mu + u^mu V_nu D u^nu) + V^mu = sum_Y kappa_XY nabla^mu alpha_Y,  alpha = mu/T,
  /// (the u^mu term keeps u_mu V^mu = 0), with nabla^k alpha = -grad_hat_k alpha - u^k D alpha.
  /// D alpha comes from this stage's rates: D s and D n_X from dS/dtau, dC_X/dtau and
  /// dsigma/dtau (the rate of the small J V^0/sigma* part of C is left out: second order in
  /// gradients), mapped to (D T, D mu) by the EoS Hessian d(s, n)/d(T, mu). D u from the
  /// acceleration; in Milne D V^eta_hat = gamma dV^eta_hat/dtau + (u^eta_hat/tau) V^0, and
  /// D u^0, D u^eta_hat carry the same connection terms.
  void diffusion_relaxation(double tau, const double* y, double* dydt) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    auto& P = particles_;
    const double J = Geo::jacobian(tau);
    const double inv_tau = 1.0 / tau;
    const double dlogJ = Coords::is_milne ? inv_tau : 0.0;
    Index bad = n;
#pragma omp parallel for schedule(static) reduction(min : bad) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      if (dead_particles_.is_dead(a)) continue;  // zero_rates() cleared its currents' rates
      if (knudsen_cut_.is_ideal(a)) {  // ideal fluid (hydro.max_knudsen): its currents stay zero
        for (int X = 0; X < 3; ++X)
          for (int k = 0; k < D; ++k) L.diffusion_current(dydt, X, k)[a] = 0.0;
        continue;
      }
      const double T = P.temperature[a];
      const double tau_V = diffusion_relaxation_time(diffusion_transport_, T);
      const double g = P.gamma[a];
      double u[4] = {g, 0, 0, 0}, acc[4] = {0, 0, 0, 0};  // tetrad
      for (int k = 0; k < D; ++k) {
        u[axes_[k]] = L.u(y, k)[a];
        acc[axes_[k]] = L.u(dydt, k)[a];
      }
      double g_rate = 0.0;  // d gamma/dtau
      for (int i = 1; i < 4; ++i) g_rate += u[i] * acc[i];
      g_rate /= g;
      double Du[4];
      for (int i = 0; i < 4; ++i) Du[i] = g * (i == 0 ? g_rate : acc[i]);
      if constexpr (Coords::is_milne) {
        Du[0] += u[3] * u[3] * inv_tau;
        Du[3] += u[3] * u[0] * inv_tau;
      }
      // D alpha from D s, D n and the EoS Hessian
      const double sig_star = P.sigma_star[a];
      const double sigma = sig_star / (J * g);
      const double dsigma = sigma * (P.dsigma_star[a] / sig_star - dlogJ - g_rate / g);  // dsigma/dtau
      const double S = L.specific_entropy(y)[a];
      double rhs[4], mu[3], alpha[3], dv[4];
      rhs[0] = g * (sigma * L.specific_entropy(dydt)[a] + S * dsigma);
      for (int X = 0; X < 3; ++X) {
        mu[X] = P.chemical_potential[static_cast<std::size_t>(X) * n + a];
        alpha[X] = mu[X] / T;
        rhs[1 + X] = g * (sigma * L.specific_charge(dydt, X)[a] + rest_specific_charge(y, a, X, J) * dsigma);
      }
      const PressureDerivatives d = pressure_derivatives(*ceos_, T, mu);
      DiffusionState local;
      local.w = P.energy_density[a] + P.pressure[a];
      for (int X = 0; X < 3; ++X)
        local.n[X] = P.charge_density[static_cast<std::size_t>(X) * n + a], local.alpha[X] = alpha[X], local.chi[X] = d.h[1 + X][1 + X];
      double kappa[3][3];
      diffusion_coefficients(diffusion_transport_, T, local, kappa);
      double H[4][4];
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) H[i][j] = d.h[i][j];
      if (!eos_detail::solve4(H, rhs, dv)) {
        bad = std::min(bad, a);
        continue;
      }
      for (int X = 0; X < 3; ++X) {
        double V[4] = {current_time_component(y, a, X), 0, 0, 0};
        for (int k = 0; k < D; ++k) V[axes_[k]] = L.diffusion_current(y, X, k)[a];
        double VDu = V[0] * Du[0];  // V_nu D u^nu
        for (int i = 1; i < 4; ++i) VDu -= V[i] * Du[i];
        for (int k = 0; k < D; ++k) {
          const int t = axes_[k];
          double target = 0.0;  // sum_Y kappa_XY nabla^k alpha_Y
          for (int Y = 0; Y < 3; ++Y) {
            if (!charge_on_[Y]) continue;
            const double grad = P.alpha_gradient[static_cast<std::size_t>(Y * D + k) * n + a] / sig_star *
                                (k == kEta ? inv_tau : 1.0);
            const double Dalpha = (dv[1 + Y] - alpha[Y] * dv[0]) / T;
            target -= kappa[X][Y] * (grad + u[t] * Dalpha);
          }
          double DV = (target - V[t]) / tau_V - u[t] * VDu;
          if (Coords::is_milne && t == 3) DV -= u[3] * inv_tau * V[0];
          L.diffusion_current(dydt, X, k)[a] = charge_on_[X] ? DV / g : 0.0;
        }
      }
    }
    if (bad < n)
      throw Error("charge diffusion: singular EoS Hessian d(s, n)/d(T, mu) for particle " + std::to_string(bad) +
                  " at tau = " + format_number(tau) + " fm/c (T = " + format_number(units::inverse_fm_to_gev(P.temperature[bad])) +
                  " GeV)");
  }

  /// Ideal per-particle update: eom.hpp's closed-form solution of M du/dtau = r.
  void ideal_update(double tau, const double* y, double* dydt) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double J = Geo::jacobian(tau);
    const double inv_tau = Coords::is_milne ? 1.0 / tau : 0.0;
    const double* uh[3];
    double* du[3];
    double* dx[3];
    for (int k = 0; k < D; ++k) {
      uh[k] = L.u(y, k);
      du[k] = L.u(dydt, k);
      dx[k] = L.position(dydt, k);
    }
    double* dS = L.specific_entropy(dydt);
    const auto& P = particles_;
    const bool src = source_coupling_.active() || diffusion_;
    // The longitudinal work rate: per-particle terms summed in particle order (the same bits for
    // any thread count; dead particles do no work).
    work_terms_.assign(static_cast<std::size_t>(n), 0.0);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      if (dead_particles_.is_dead(a)) {
        dead_particles_.free_streaming_rates(*this, a, y, tau, dydt);
        continue;
      }
      const double g = P.gamma[a], cs2 = P.sound_speed_squared[a], w = P.enthalpy_per_sigma[a];
      const double expansion = P.dsigma_star[a] / P.sigma_star[a] - inv_tau;
      // Sources (sources.hpp): momentum dP^k/nu, and the change of w/sigma they cause through
      // dS and dN_X: d(w/sigma) = (w/sigma) c_s^2 dsigma/sigma + X_src with
      // X_src = (1 + dP/de)(T dS + sum mu_X dN_X) + sum (dP/dn_X) dN_X.
      double src_dS = 0.0, src_dN[3] = {0.0, 0.0, 0.0}, src_X = 0.0;
      if (src) {
        source_specific_rates(a, y, src_dS, src_dN);
        const double dp_de = ceos_ ? P.pressure_derivative_e[a] : cs2;
        double heat = P.temperature[a] * src_dS, dpn = 0.0;
        if constexpr (Charged)
          for (int X = 0; X < 3; ++X) {
            heat += P.chemical_potential[X * n + a] * src_dN[X];
            dpn += P.pressure_derivative_n[X * n + a] * src_dN[X];
          }
        src_X = (1.0 + dp_de) * heat + dpn;
      }
      if (shock_on_) {  // the pair viscosity's heat (at fixed charges)
        const double dS_shock = shock_entropy_rate(a, J);
        src_dS += dS_shock;
        src_X += (1.0 + (ceos_ ? P.pressure_derivative_e[a] : cs2)) * P.temperature[a] * dS_shock;
      }
      double u[D], r[D];
      for (int k = 0; k < D; ++k) {
        u[k] = uh[k][a];
        // F_k = -J grad_hat_k P / sigma*; along eta grad_hat = (1/tau) d_eta.
        const double G = du[k][a];  // the force pass's result, overwritten below
        double force = k == kEta ? -G : -J * G;
        if (source_coupling_.active()) force += source_coupling_.dP()[static_cast<std::size_t>(k + 1) * n + a] / P.weight[a];
        r[k] = force / w - cs2 * u[k] * expansion;
        if (src || shock_on_) r[k] -= u[k] * src_X / w;
        if (k == kEta) r[k] -= u[k] * inv_tau;
      }
      eom::solve_velocity_system<D>(u, g * g, cs2, r);
      for (int k = 0; k < D; ++k) {
        du[k][a] = r[k];
        dx[k][a] = k == kEta ? u[k] / (g * tau) : u[k] / g;
      }
      dS[a] = src_dS;  // 0 without sources: ideal flow conserves S
      if constexpr (Charged)
        for (int X = 0; X < 3; ++X) L.specific_charge(dydt, X)[a] = src_dN[X];  // no diffusion
      if constexpr (Coords::is_milne) {
        // d(energy)/dtau = -sum nu (w u_hat_eta^2 + P)/sigma*  (tau^2 T^{eta eta} per volume)
        double ue2 = 0.0;
        if constexpr (kEta >= 0) ue2 = u[kEta] * u[kEta];
        const double sigma = P.sigma_star[a] / (J * g);
        work_terms_[a] = P.weight[a] * (w * sigma * ue2 + P.pressure[a]) / P.sigma_star[a];
      }
    }
    double work_rate = 0.0;
    for (const double term : work_terms_) work_rate += term;
    L.globals(dydt)[kLongitudinalWork] = work_rate;
  }

  // ---------------------------------------------------------------- shock capturing

  /// sph.shock_capturing, per particle after the density and thermo passes (docs/physics.md §5.9):
  /// the switch alpha_a = alpha D_a^2/(D_a^2 + (eps c_s/l)^2) with D_a = max(0, (dsigma*_a/dtau)/sigma*_a) the
  /// compression rate (-div v of the pair sums: exactly 0 in Bjorken flow, where no particle moves
  /// in eta, and < 0 wherever the flow expands), eps = switch_threshold and l the shortest kernel
  /// length; the sound speed, (e+P)/sigma*^2 and the rest-frame energy per weight e/sigma for the
  /// pair terms.
  void shock_switch_pass(double tau) {
    const Index n = particles_.size();
    if (shock_.size() != static_cast<std::size_t>(kShockFields * n))
      shock_.assign(static_cast<std::size_t>(kShockFields * n), 0.0);
    const ShockCapturingSettings& sc = settings_.sph.shock_capturing;
    double length = std::numeric_limits<double>::infinity();
    for (int k = 0; k < D; ++k) length = std::min(length, k == kEta ? tau * scale_[k] : scale_[k]);
    const double eps = sc.switch_threshold / length;
    const double J = Geo::jacobian(tau);
    const auto& P = particles_;
    double* alpha = shock_.data();
    double* cs = alpha + n;
    double* ws = alpha + 2 * n;
    double* spec = alpha + 3 * n;
    double* signal = alpha + kShockSignal * n;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      const double c = std::sqrt(std::max(0.0, P.sound_speed_squared[a]));
      const double rate = P.dsigma_star[a] / P.sigma_star[a];
      cs[a] = c;
      // quadratic in D: a resolved smooth compression (D l/c_s << eps) is left nearly untouched
      const double r2 = rate * rate, t = eps * c;
      alpha[a] = (rate > 0.0 && !dead_particles_.is_dead(a)) ? sc.alpha * r2 / (r2 + t * t) : 0.0;
      signal[a] = 0.0;
      ws[a] = (P.energy_density[a] + P.pressure[a]) / (P.sigma_star[a] * P.sigma_star[a]);
      spec[a] = P.energy_density[a] * J * P.gamma[a] / P.sigma_star[a];  // e/sigma, sigma = sigma*/(J gamma)
    }
  }

  /// The dissipation between particles a and b (docs/physics.md §5.9, pair_terms/shock_viscosity.hpp):
  /// returns the pair viscosity Pi_ab in units of P/sigma*^2, with vg = (v_a - v_b).grad_a W_ab, the heat
  /// a receives from b by the conductivity and the pair's signal speed for the time step. dx = x_a - x_b
  /// (coordinates), gt the tetrad kernel gradient, vel the coordinate velocities (D n).
  double pair_dissipation(Index a, Index b, const double* dx, const double* gt, double tau, const double* vel,
                          const double* const* uh, double& vg, double& conduct, double& signal) const {
    const Index n = particles_.size();
    const auto& P = particles_;
    const ShockCapturingSettings& sc = settings_.sph.shock_capturing;
    const double* alpha = shock_.data();
    auto particle = [&](Index c) {
      pair_terms::ShockParticle p{alpha[c], alpha[n + c], alpha[2 * n + c], alpha[3 * n + c], P.pressure[c],
                                  P.energy_density[c], P.sigma_star[c], {}, {}};
      for (int k = 0; k < D; ++k) p.v[k] = vel[k * n + c], p.u[k] = uh[k][c];
      return p;
    };
    const pair_terms::ShockPair d = pair_terms::shock_pair_dissipation<D>(
        particle(a), particle(b), dx, gt, kEta, tau, Geo::jacobian(tau), {sc.alpha, sc.beta, sc.conductivity});
    vg = d.vg, conduct = d.conduct, signal = d.signal;
    return d.Pi;
  }

  /// The specific-entropy rate of particle a from the pair dissipation: the heating sum
  /// H_a = sum_b nu_b (2 f_a Pi_ab vg_ab + conduct_ab) of the force pass, f_a = ws_a/(ws_a + ws_b) the
  /// particle's share (by enthalpy: a cold particle hit by a hot one is not heated beyond what it
  /// holds), (T_a/gamma_a) dS_a/dtau = (J/2) H_a, so that the work of the pair forces,
  /// -J sum_pairs nu_a nu_b Pi_ab vg_ab, reappears as heat and the conducted heat leaves one
  /// particle of the pair for the other.
  double shock_entropy_rate(Index a, double J) const {
    return 0.5 * J * particles_.gamma[a] * shock_[kShockHeat * particles_.size() + a] / particles_.temperature[a];
  }

  /// What the pair viscosity (sph.shock_capturing) of a force pass reads; with it on, the pass's
  /// field D (out[D]) receives the heating sums. Null pointers when off.
  struct ShockPass {
    bool on = false;
    const double* alpha = nullptr;
    const double* ws = nullptr;   ///< (e+P)/sigma*^2
    const double* vel = nullptr;  ///< dx/dtau, from the density pass of this state
    const double* uh[3] = {nullptr, nullptr, nullptr};
  };
  ShockPass shock_pass(const double* y, const double* dydt, double** out) {
    ShockPass sp;
    sp.on = shock_on_;
    if (!sp.on) return sp;
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    sp.alpha = shock_.data();
    sp.ws = shock_.data() + 2 * n;
    sp.vel = L.position(dydt, 0);
    for (int k = 0; k < D; ++k) sp.uh[k] = L.u(y, k);
    out[D] = shock_.data() + kShockHeat * n;
    return sp;
  }
  /// The pair viscosity Pi_ab of the pair (a, b) (gt: the tetrad kernel gradient), its heat shared
  /// by enthalpy (a takes ws_a/(ws_a + ws_b): into heat, b the rest: into acc[D][b]) and the pair's
  /// signal speed into row_signal.
  double shock_pair(const ShockPass& sp, Index a, Index b, const double* dx, const double* gt, double tau, double nua,
                    double nub, const PairSums* acc, double& heat, double& row_signal) const {
    double vg, conduct, signal;
    const double Pi = pair_dissipation(a, b, dx, gt, tau, sp.vel, sp.uh, vg, conduct, signal);
    row_signal = std::max(row_signal, signal);
    const double share = 2.0 * Pi * vg / (sp.ws[a] + sp.ws[b]);
    heat += nub * (share * sp.ws[a] + conduct);
    acc[D][b] += nua * (share * sp.ws[b] - conduct);
    return Pi;
  }

  /// sph.adaptive_h, ideal runs: the grad-h term of the pressure force (docs/physics.md §5.1). The
  /// energy of a particle depends on sigma*_a at fixed S and momentum as nu_a J q_a (q = P/sigma*^2),
  /// and h_a changes sigma*_a by (dsigma*_a/dtau)_h = sum_c nu_c W'_ac (s'_a + s'_c)/2 + W0'_a s'_a
  /// (W' = dW/ds at the pair's s_ac, W0'_a = -D nu_a W(0; s_a)/s_a: smoothing_change), with
  /// s'_a = kappa_a (dsigma*_a/dtau)|_h linear in the velocities, kappa_a = -(ds/dr)_a r_a/(D sigma*_a).
  /// That energy change, sum_a X_a s'_a with X_a = nu_a J [q_a W0'_a + (1/2) sum_c nu_c (q_a + q_c)
  /// W'_ac], is a pair sum of (v_a - v_b).grad_a W_ab like the pressure work, so adding
  /// dq_a = X_a kappa_a/(nu_a J) to q_a in the pressure force cancels it pair by pair: energy is then
  /// conserved by the semi-discrete equations as with a fixed h, and momentum still (the pair
  /// force stays antisymmetric); in the spirit of the grad-h terms of Springel & Hernquist (2002),
  /// eqs. 7-8, for an h evolved with the flow. dq = 0 wherever s does not change (bounds, threshold).
  /// Viscous runs do not take it yet: the same isotropic term with q = (P + Pi)/sigma*^2 in the
  /// stress divergence conserves their energy semi-discretely too (an expanding viscous blob:
  /// 1.3e-4 -> 1e-9), but at the dilute edge of input/trento_event.yaml, where kappa ~ 1/sigma* is
  /// large, it drives sqrt(pi:pi)/P to 80 and the run fails at tau = 6.7 fm/c.
  void grad_h_pass(const double* y) {
    const Index n = particles_.size();
    const StateLayout& L = particles_.layout;
    const double* sy = L.smoothing(y);
    const double* pos[3];
    positions_of(y, pos);
    const double* nu = particles_.weight.data();
    const double* q = particles_.pressure_over_sigma_star2.data();
    if constexpr (Viscous) {  // the isotropic part of the momentum flux: (P + Pi)/sigma*^2
      grad_h_base_.resize(n);
      const double* Pi = L.bulk(y);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
      for (Index a = 0; a < n; ++a)
        grad_h_base_[a] = (particles_.pressure[a] + Pi[a]) / (particles_.sigma_star[a] * particles_.sigma_star[a]);
      q = grad_h_base_.data();
    }
    const double* rate = smoothing_rate_.data();
    const std::uint8_t* skip = dead_particles_.rows_to_skip(*this);
    grad_h_q_.resize(n);
    // the pair part of X_a / (nu_a J): (1/2) sum_c nu_c (q_a + q_c) W'_ac
    scale_derivative_pass(pos, skip, grad_h_q_.data(), [&](Index a, Index b) { return 0.5 * (q[a] + q[b]); });
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      const double self = -D * nu[a] * kernel_.self_value_scaled(smoothing_[a]) / smoothing_[a];
      const double kappa = rate[a] == 0.0 ? 0.0 : -smoothing_slope(sy[a]) * sy[a] / (D * particles_.sigma_star[a]);
      const double dq = (skip && skip[a]) ? 0.0 : kappa * (q[a] * self + grad_h_q_[a]);
      grad_h_q_[a] = q[a] + dq;  // what the pressure force reads
      if constexpr (Viscous)  // the stress divergence reads it on the diagonal of its flux
        for (int j = 0; j < D; ++j) particles_.momentum_flux[(j * D + j) * n + a] += dq;
    }
  }

  /// (grad P)_a / sigma*_a = sum_b nu_b (P_a/sigma*_a^2 + P_b/sigma*_b^2) grad_a W_ab (pair pass 2,
  /// with the kernel gradients stored by the density pass of the same state); with shock capturing
  /// the pair viscosity Pi_ab joins the pair's pressure term and its heating sum is accumulated.
  void pressure_gradient_pass(const double* y, double tau, double* dydt) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double* pos[3];
    for (int k = 0; k < D; ++k) pos[k] = L.position(y, k);
    const auto& off = neighbours_.offsets();
    const auto& idx = neighbours_.indices();
    const double* nu = particles_.weight.data();
    // with adaptive h: P/sigma*^2 plus its grad-h term (grad_h_pass)
    const double* q = adaptive_ ? grad_h_q_.data() : particles_.pressure_over_sigma_star2.data();
    const double* factors = pair_factors_.data();
    double* G = L.u(dydt, 0);
    double* out[kMaxPairFields];
    for (int k = 0; k < D; ++k) out[k] = G + static_cast<std::size_t>(k) * n;
    // G_a += nu_b (q_a + q_b) grad, G_b -= nu_a (q_a + q_b) grad (grad_b W_ba = -grad)
    const std::uint8_t* skip = dead_particles_.rows_to_skip(*this);
    const ShockPass sp = shock_pass(y, dydt, out);
    const bool shock = sp.on;
    const double inv_tau = 1.0 / tau;
    symmetric_pass(shock ? D + 1 : D, out, [&](Index lo, Index hi, const PairSums* acc) {
      for (Index a = lo; a < hi; ++a) {
        if (skip && skip[a]) continue;
        double xa[D], sum[D], heat = 0.0, row_signal = 0.0;
        for (int k = 0; k < D; ++k) {
          xa[k] = pos[k][a];
          sum[k] = 0.0;
        }
        const double qa = q[a], nua = nu[a];
        for (Index p = off[a]; p < off[a + 1]; ++p) {
          const Index b = idx[p];
          double dx[D], grad[D];
          for (int k = 0; k < D; ++k) dx[k] = xa[k] - pos[k][b];
          Kernel::gradient(dx, factors + p * Kernel::gradient_factors, grad);  // stored by the density pass
          double qq = qa + q[b];
          if (shock && sp.alpha[a] + sp.alpha[b] > 0.0) {
            double gt[D];
            for (int k = 0; k < D; ++k) gt[k] = k == kEta ? grad[k] * inv_tau : grad[k];
            qq += shock_pair(sp, a, b, dx, gt, tau, nua, nu[b], acc, heat, row_signal);
          }
          double grad_b[D];
          pair_terms::pressure_gradient_pair<D>(qq, grad, nua, nu[b], sum, grad_b);
          for (int k = 0; k < D; ++k) acc[k][b] += grad_b[k];
        }
        for (int k = 0; k < D; ++k) acc[k][a] += sum[k];
        if (shock) {
          acc[D][a] += heat;
          shock_[kShockSignal * n + a] = row_signal;  // row a only: this thread's (max over its half list)
        }
      }
    });
  }

  /// (grad_hat_j Sigma^{ji})_a / sigma*_a = sum_b nu_b sum_j (Z_a^{ji} + Z_b^{ji}) grad_hat_j W_ab
  /// (pair antisymmetric: momentum conserved by the pair sums), stored in pressure_gradient.
  void stress_divergence_pass(const double* y, double tau, double* dydt) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double* pos[3];
    for (int k = 0; k < D; ++k) pos[k] = L.position(y, k);
    const auto& off = neighbours_.offsets();
    const auto& idx = neighbours_.indices();
    const double* nu = particles_.weight.data();
    const double* Z = particles_.momentum_flux.data();
    double* G = L.u(dydt, 0);
    const double inv_tau = 1.0 / tau;
    double* out[kMaxPairFields];
    for (int k = 0; k < D; ++k) out[k] = G + static_cast<std::size_t>(k) * n;
    // acc_a^i += nu_b (Z_a + Z_b)^{ji} grad_j, acc_b^i -= nu_a (Z_a + Z_b)^{ji} grad_j
    const std::uint8_t* skip = dead_particles_.rows_to_skip(*this);
    const ShockPass sp = shock_pass(y, dydt, out);
    const bool shock = sp.on;
    symmetric_pass(shock ? D + 1 : D, out, [&](Index lo, Index hi, const PairSums* acc) {
      for (Index a = lo; a < hi; ++a) {
        if (skip && skip[a]) continue;
        double xa[D], sum[D], Za[D * D], heat = 0.0, row_signal = 0.0;
        for (int k = 0; k < D; ++k) {
          xa[k] = pos[k][a];
          sum[k] = 0.0;
        }
        for (int m = 0; m < D * D; ++m) Za[m] = Z[m * n + a];
        const double nua = nu[a];
        PairBlock block;
        for (Index p0 = off[a]; p0 < off[a + 1]; p0 += kPairBlock) {
          const int m = static_cast<int>(std::min<Index>(kPairBlock, off[a + 1] - p0));
          kernel_block(pos, xa, idx.data() + p0, m, block, adaptive_ ? smoothing_[a] : 1.0);
          for (int t = 0; t < m; ++t) {
            const Index b = idx[p0 + t];
            double dx[D], grad[D];
            block.gradient(t, dx, grad);
            if constexpr (kEta >= 0) grad[kEta] *= inv_tau;
            double Zb[D * D], f[D], row_b[D];
            for (int m = 0; m < D * D; ++m) Zb[m] = Z[m * n + b];
            pair_terms::stress_pair_flux<D>(Za, Zb, grad, f);  // sum_j (Z_a + Z_b)^{ji} grad_j
            const double nub = nu[b];
            if (shock && sp.alpha[a] + sp.alpha[b] > 0.0)  // the pair viscosity: an isotropic pair pressure
              pair_terms::add_pair_pressure<D>(shock_pair(sp, a, b, dx, grad, tau, nua, nub, acc, heat, row_signal), grad, f);
            pair_terms::stress_divergence_pair<D>(f, nua, nub, sum, row_b);
            for (int i = 0; i < D; ++i) acc[i][b] += row_b[i];
          }
        }
        for (int k = 0; k < D; ++k) acc[k][a] += sum[k];
        if (shock) {
          acc[D][a] += heat;
          shock_[kShockSignal * n + a] = row_signal;  // row a only: this thread's (max over its half list)
        }
      }
    });
  }

  // ---------------------------------------------------------------- viscous part

  /// (gamma, u^1, u^2, u^3) in the tetrad.
  void tetrad_velocity(const double* y, Index a, double (&u)[4]) const {
    relsph::tetrad_velocity(particles_.layout, y, axes_, a, u);
  }

  TransportCoefficients coefficients(Index a) const { return particle_coefficients(transport_, particles_, a); }

  /// Everything viscous::rates needs for particle a (after density and thermo passes):
  /// particle_update.hpp with this run's switches, the particle's rest-frame charges and
  /// whether the Knudsen cut keeps it ideal.
  viscous::ParticleState particle_state(Index a, const double* y, double tau) const {
    ViscousSwitches sw;
    sw.shear = shear_on_;
    sw.bulk = bulk_on_;
    sw.vorticity = shear_on_ && transport_.vorticity;
    sw.corrected = settings_.sph.gradient_correction;
    sw.milne = Coords::is_milne;
    sw.charged_eos = ceos_.has_value();
    const double J = Geo::jacobian(tau);
    double N[3] = {0.0, 0.0, 0.0};
    if constexpr (Charged)
      for (int X = 0; X < 3; ++X) N[X] = rest_specific_charge(y, a, X, J);
    return viscous_particle_state<D, Charged>(particles_, y, axes_, transport_, sw, tau, J, N,
                                              !knudsen_cut_.is_ideal(a), a);
  }

  /// Viscous per-particle update: the D x D system M a = F of viscous.hpp, then all rates.
  void viscous_update(double tau, const double* y, double* dydt) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    const double J = Geo::jacobian(tau);
    auto& P = particles_;
    const bool src = source_coupling_.active() || diffusion_;
    // The longitudinal work rate: per-particle terms summed in particle order (the same bits for
    // any thread count; dead particles do no work).
    work_terms_.assign(static_cast<std::size_t>(n), 0.0);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      if (dead_particles_.is_dead(a)) {
        dead_particles_.free_streaming_rates(*this, a, y, tau, dydt);
        continue;
      }
      viscous::ParticleState p = particle_state(a, y, tau);
      double src_dN[3] = {0.0, 0.0, 0.0};
      if (src) source_specific_rates(a, y, p.source_dS, src_dN);
      if (shock_on_) p.source_dS += shock_entropy_rate(a, J);
      for (int X = 0; X < 3; ++X) p.source_dN[X] = src_dN[X];
      double external[3] = {0.0, 0.0, 0.0};
      if (source_coupling_.active())
        for (int k = 0; k < D; ++k) external[k] = source_coupling_.dP()[static_cast<std::size_t>(k + 1) * n + a] / P.weight[a];
      work_terms_[a] = update_viscous_rates<D, Charged>(P, dydt, axes_, kEta, p,
                                                        source_coupling_.active() ? external : nullptr, src_dN, a);
    }
    double work_rate = 0.0;
    for (const double term : work_terms_) work_rate += term;
    L.globals(dydt)[kLongitudinalWork] = work_rate;
  }

  /// Initial pi and Pi: given (output layout, GeV/fm^3), or Navier-Stokes values
  /// pi = 2 eta sigma, Pi = -zeta theta from the engine's gradients (iterated, since sigma
  /// depends on the acceleration, which depends on pi), bounded where the gradients are not
  /// resolved (hydro.navier_stokes_bound).
  void initialise_viscous(const double* shear_stress, const double* bulk_pressure, bool navier_stokes) {
    const StateLayout& L = particles_.layout;
    const Index n = particles_.size();
    double* y = particles_.state.data();
    if (navier_stokes && (shear_stress || bulk_pressure))
      throw Error("initial viscous state: give shear_stress/bulk_pressure or navier_stokes, not both");
    // Output layout: 00 01 02 03 11 12 13 22 23 33 -> evolved 11 12 13 22 23 = columns 4 5 6 7 8.
    for (Index a = 0; a < n; ++a) {
      for (int q = 0; q < kShear; ++q) {
        const double v = (shear_stress && shear_on_) ? shear_stress[user_index(a) * 10 + 4 + q] : 0.0;
        if (!std::isfinite(v))
          throw Error("initial shear stress of particle " + std::to_string(user_index(a)) + " is not finite");
        L.shear(y, q)[a] = units::gev_per_fm3_to_internal(v);
      }
      const double Pi = (bulk_pressure && bulk_on_) ? bulk_pressure[user_index(a)] : 0.0;
      if (!std::isfinite(Pi))
        throw Error("initial bulk pressure of particle " + std::to_string(user_index(a)) + " is not finite");
      L.bulk(y)[a] = units::gev_per_fm3_to_internal(Pi);
    }
    if (!navier_stokes) return;
    double* rates = integrator_.scratch(particles_.state.size());  // free before the first step
    for (int iteration = 0; iteration < 6; ++iteration) {
      evaluate(tau_, y, rates);
      std::vector<double> next(static_cast<std::size_t>((kShear + 1) * n));
#pragma omp parallel for schedule(static) if (n > kParallelMin)
      for (Index a = 0; a < n; ++a) {
        const viscous::ParticleState p = particle_state(a, y, tau_);
        double acc[3] = {0, 0, 0};
        for (int k = 0; k < D; ++k) acc[axes_[k] - 1] = particles_.acceleration[k * n + a];
        viscous::Kinematics kin;
        viscous::kinematics(p, acc, kin, p.corrected ? p.dudx_corrected : p.dudx);  // as the relaxation sees it
        static constexpr int ia[5] = {1, 1, 1, 2, 2}, ib[5] = {1, 2, 3, 2, 3};
        double p5[kShear];
        for (int q = 0; q < kShear; ++q) p5[q] = shear_on_ ? 2.0 * p.tc.eta * kin.sigma[ia[q]][ib[q]] : 0.0;
        double Pi = bulk_on_ ? -p.tc.zeta * kin.theta : 0.0;
        // The bound (hydro.navier_stokes_bound, docs/physics.md §4.6): where the first-order
        // stresses would take a principal pressure P + Pi + lambda_i below (1 - bound) P, pi and
        // Pi are scaled down together to that point. |lambda_i| <= sqrt(2/3) sqrt(pi:pi) for a
        // traceless pi, so (|Pi| + sqrt(2/3) sqrt(pi:pi)) / P <= bound is the condition.
        const double bound = settings_.hydro.navier_stokes_bound;
        if (bound > 0.0) {
          double pi[4][4] = {};
          if (shear_on_) viscous::reconstruct_shear<double>(p.u, p5, pi);
          const double stress = std::abs(Pi) + std::sqrt(2.0 / 3.0) * std::sqrt(std::max(0.0, viscous::contract(pi, pi)));
          if (stress > bound * p.P) {
            const double f = bound * p.P / stress;
            for (int q = 0; q < kShear; ++q) p5[q] *= f;
            Pi *= f;
          }
        }
        for (int q = 0; q < kShear; ++q) next[q * n + a] = p5[q];
        next[kShear * n + a] = Pi;
      }
      for (Index a = 0; a < n; ++a) {
        for (int q = 0; q < kShear; ++q) L.shear(y, q)[a] = next[q * n + a];
        L.bulk(y)[a] = next[kShear * n + a];
      }
    }
  }


  void viscous_snapshot(const double* y, std::vector<NamedField>& out) {
    const Index n = particles_.size();
    const StateLayout& L = particles_.layout;
    NamedField shear{"shear_stress", 10, std::vector<double>(10 * n), false};
    std::vector<double> bulk(n), re_shear(n), re_bulk(n), kn_shear(n), kn_bulk(n), theta(n), causal(n);
    static constexpr int ra[10] = {0, 0, 0, 0, 1, 1, 1, 2, 2, 3}, rb[10] = {0, 1, 2, 3, 1, 2, 3, 2, 3, 3};
    for (Index a = 0; a < n; ++a) {
      double u[4], p5[kShear], pi[4][4] = {};
      tetrad_velocity(y, a, u);
      for (int q = 0; q < kShear; ++q) p5[q] = L.shear(y, q)[a];
      if (shear_on_) viscous::reconstruct_shear<double>(u, p5, pi);
      for (int c = 0; c < 10; ++c) shear.data[a * 10 + c] = units::internal_to_gev_per_fm3(pi[ra[c]][rb[c]]);
      const double P = particles_.pressure[a], Pi = L.bulk(y)[a];
      bulk[a] = units::internal_to_gev_per_fm3(Pi);
      re_shear[a] = std::sqrt(std::max(0.0, viscous::contract(pi, pi))) / P;
      re_bulk[a] = std::abs(Pi) / P;
      kn_shear[a] = shear_on_ ? particles_.tau_pi[a] * std::sqrt(std::max(0.0, particles_.shear_rate_squared[a])) : 0.0;
      kn_bulk[a] = bulk_on_ ? particles_.tau_Pi[a] * std::abs(particles_.expansion_rate[a]) : 0.0;
      theta[a] = particles_.expansion_rate[a];
      // Nonlinear causality class (causality.hpp, docs/physics.md §7; the conditions are those of
      // the equations without the vorticity term).
      const TransportCoefficients tc = coefficients(a);
      CausalityInput ci;
      ci.e = particles_.energy_density[a];
      ci.P = P;
      ci.cs2 = particles_.sound_speed_squared[a];
      ci.Pi = bulk_on_ ? Pi : 0.0;
      viscous::rest_frame_eigenvalues(u, pi, ci.Lambda);
      if (shear_on_) {
        ci.eta = tc.eta;
        ci.tau_pi = tc.tau_pi;
        ci.delta_pipi = tc.delta_pipi;
        ci.tau_pipi = tc.tau_pipi;
        ci.lambda_piPi = tc.lambda_piPi;
      }
      if (bulk_on_) {
        ci.zeta = tc.zeta;
        ci.tau_Pi = tc.tau_Pi;
        ci.delta_PiPi = tc.delta_PiPi;
        ci.lambda_Pipi = tc.lambda_Pipi;
      }
      causal[a] = static_cast<double>(static_cast<int>(classify_causality(ci)));
    }
    out.push_back(std::move(shear));
    auto add = [&](const char* name, std::vector<double>& v) { out.push_back(NamedField{name, 1, std::move(v), false}); };
    add("bulk_pressure", bulk);
    add("inverse_reynolds_shear", re_shear);
    add("inverse_reynolds_bulk", re_bulk);
    add("knudsen_shear", kn_shear);
    add("knudsen_bulk", kn_bulk);
    add("expansion_rate", theta);
    add("causality", causal);
    std::vector<double> ideal = knudsen_cut_.flags(n);
    add("knudsen_ideal", ideal);
  }

 public:
  void set_sources(const std::vector<JetSource>& jets, const std::vector<FileDeposit>& deposits) override {
    source_coupling_.set_sources(*this, jets, deposits);
  }
  std::vector<JetRecord> source_history() const override { return source_coupling_.source_history(); }
  std::vector<NamedField> freezeout_surface() const override { return freezeout_.freezeout_surface(*this); }

 private:

  // ---------------------------------------------------------------- time step and checks

  /// The quantities that bound the step, reduced over the evolved particles (particle indices
  /// are left at -1: limiting_particles() finds them when a message or a query needs them).
  StepLimits limit_values(bool acceleration = true) const {
    const Index n = particles_.size();
    const double* y = particles_.state.data();
    const StateLayout& L = particles_.layout;
    double smax = 0.0, relax = std::numeric_limits<double>::infinity(), strain = 0.0, smin = 1.0;
    const auto& P = particles_;
    const bool shear = shear_on_, bulk = bulk_on_;
    const bool adaptive = adaptive_ && smoothing_.size() == static_cast<std::size_t>(n);
    if (adaptive) smin = std::numeric_limits<double>::infinity();
#pragma omp parallel for reduction(max : smax, strain) reduction(min : relax, smin) if (n > kParallelMin)
    for (Index a = 0; a < n; ++a) {
      if (dead_particles_.is_dead(a)) continue;  // not evolved as fluid this step: nothing of it to resolve
      smax = std::max(smax, signal_speed_of(y, L, a));
      if (adaptive) smin = std::min(smin, smoothing_[a]);
      // Particles evolved as ideal fluid (hydro.max_knudsen) have no relaxation to resolve.
      if constexpr (Viscous) {
        if (!knudsen_cut_.is_ideal(a)) {
          if (shear) relax = std::min(relax, P.tau_pi[a]);
          if (bulk) relax = std::min(relax, P.tau_Pi[a]);
          strain = std::max(strain, deformation_rate_of(a, acceleration));
        }
      }
    }
    if constexpr (Charged)
      if (diffusion_)
        for (Index a = 0; a < n; ++a)
          if (!dead_particles_.is_dead(a) && !knudsen_cut_.is_ideal(a)) relax = std::min(relax, diffusion_relaxation_time_of(a));
    StepLimits lim;
    lim.length = std::numeric_limits<double>::infinity();
    for (int k = 0; k < D; ++k) lim.length = std::min(lim.length, k == kEta ? tau_ * settings_.sph.h_eta : settings_.sph.h);
    // sph.adaptive_h: the shortest smoothing length of an evolved particle (every one dead: h)
    if (adaptive && std::isfinite(smin)) lim.length *= smin;
    lim.signal_speed = smax;
    lim.relaxation_time = relax;
    lim.deformation_rate = strain;
    return lim;
  }
  /// Signal speed of particle a: (|v| + c_s)/(1 + |v| c_s) [c]; with shock capturing at least the
  /// pair viscosity's (alpha_a + alpha_b)/2 v_sig of its pairs in the last evaluation (the pair
  /// viscosity is a diffusion at the rate ~ alpha v_sig/h: the CFL step resolves it).
  double signal_speed_of(const double* y, const StateLayout& L, Index a) const {
    double u2 = 0.0;
    for (int k = 0; k < D; ++k) u2 += L.u(y, k)[a] * L.u(y, k)[a];
    const double v = std::sqrt(u2) / particles_.gamma[a];
    const double s = eom::signal_speed(v, std::sqrt(particles_.sound_speed_squared[a]));
    return shock_ready() ? std::max(s, shock_[kShockSignal * particles_.size() + a]) : s;
  }
  /// Deformation rate [1/fm]: max(|theta|, sqrt(sigma:sigma), sqrt(f |du/dtau|/l)), f =
  /// time.deformation_factor, l = min(h, tau h_eta). The last term is the deformation the
  /// acceleration builds within the step: velocities that differ by |du/dtau| dt over a kernel
  /// length deform by |du/dtau| dt^2/l in a step, which stays below f for dt <= f/rate (the SPH
  /// force condition dt ~ sqrt(l/|a|), Monaghan 1992). It matters where the fluid starts at rest
  /// but far from equilibrium (lumpy initial states: theta = sigma = 0 at the first step).
  /// (acceleration = false: the first two only, the fixed step's stability bound.)
  double deformation_rate_of(Index a, bool acceleration = true) const {
    const double plain = std::max(std::abs(particles_.expansion_rate[a]), std::sqrt(std::max(0.0, particles_.shear_rate_squared[a])));
    if (!acceleration) return plain;
    const Index n = particles_.size();
    double a2 = 0.0;
    for (int k = 0; k < D; ++k) a2 += particles_.acceleration[k * n + a] * particles_.acceleration[k * n + a];
    double length = std::numeric_limits<double>::infinity();
    for (int k = 0; k < D; ++k) length = std::min(length, k == kEta ? tau_ * settings_.sph.h_eta : settings_.sph.h);
    if (adaptive_ && smoothing_.size() == static_cast<std::size_t>(n)) length *= smoothing_[a];  // the particle's own
    const double built = std::sqrt(settings_.time.deformation_factor * std::sqrt(a2) / length);
    return std::max(plain, built);
  }
  /// The shock-capturing fields hold an evaluation of this particle set.
  bool shock_ready() const {
    return shock_on_ && shock_.size() == static_cast<std::size_t>(kShockFields) * static_cast<std::size_t>(particles_.size());
  }
  double diffusion_relaxation_time_of(Index a) const {
    return diffusion_relaxation_time(diffusion_transport_, particles_.temperature[a]);
  }
  /// The (user-index) particles that set each limit of lim (exact matches of the reduced values).
  void limiting_particles(StepLimits& lim, bool acceleration = true) const {
    const Index n = particles_.size();
    const double* y = particles_.state.data();
    const StateLayout& L = particles_.layout;
    for (Index a = 0; a < n; ++a) {
      if (dead_particles_.is_dead(a)) continue;
      if (lim.signal_particle < 0 && signal_speed_of(y, L, a) == lim.signal_speed) lim.signal_particle = user_index(a);
      if constexpr (Viscous)
        if (knudsen_cut_.is_ideal(a)) continue;  // left out of those limits (limit_values)
      if constexpr (Viscous) {
        if (lim.relaxation_particle < 0 && ((shear_on_ && particles_.tau_pi[a] == lim.relaxation_time) ||
                                            (bulk_on_ && particles_.tau_Pi[a] == lim.relaxation_time)))
          lim.relaxation_particle = user_index(a);
      }
      if constexpr (Viscous)
        if (lim.deformation_particle < 0 && deformation_rate_of(a, acceleration) == lim.deformation_rate)
          lim.deformation_particle = user_index(a);
      if constexpr (Charged)
        if (diffusion_ && lim.relaxation_particle < 0 && diffusion_relaxation_time_of(a) == lim.relaxation_time)
          lim.relaxation_particle = user_index(a);
    }
  }

  /// Adaptive step: cfl times the shortest kernel length over the fastest signal; viscous
  /// runs also resolve the fastest relaxation: dt <= relaxation_factor min(tau_pi, tau_Pi),
  /// and the fastest deformation: dt <= deformation_factor / deformation_rate_of (which includes the acceleration).
  double adaptive_step(const StepLimits& lim, const char** limiter) const {
    const double smax = lim.signal_speed, relax = lim.relaxation_time, strain = lim.deformation_rate;
    double dt = smax > 0.0 ? settings_.time.cfl * lim.length / smax : settings_.time.dt_max;
    *limiter = smax > 0.0 ? "cfl" : "dt_max";
    if ((Viscous || diffusion_) && std::isfinite(relax) && settings_.time.relaxation_factor * relax < dt) {
      dt = settings_.time.relaxation_factor * relax;
      *limiter = "relaxation";
    }
    // Viscous runs: no particle deforms by more than deformation_factor in one step (the
    // entropy production pi:sigma/T and the stresses' growth are then resolved where a
    // source or a shock drives extreme gradients).
    if (Viscous && settings_.time.deformation_factor > 0.0 && strain > 0.0 && settings_.time.deformation_factor / strain < dt) {
      dt = settings_.time.deformation_factor / strain;
      *limiter = "deformation";
    }
    if (settings_.time.dt_max < dt) {
      dt = settings_.time.dt_max;
      *limiter = "dt_max";
    }
    return dt;
  }

  /// Which limit, its value and the particle that sets it, for messages.
  /// acceleration: whether the deformation rate includes the acceleration term (the adaptive
  /// step's; the fixed step's stability bound leaves it out).
  std::string describe_limit(const StepLimits& lim, const std::string& limiter, bool acceleration = true) const {
    auto particle = [](Index p) { return p >= 0 ? "particle " + std::to_string(p) : std::string("no particle"); };
    if (limiter == "cfl")
      return "CFL limit (signal speed " + format_number(lim.signal_speed) + " of " + particle(lim.signal_particle) +
             ", kernel length " + format_number(lim.length) + " fm)";
    if (limiter == "relaxation")
      return "relaxation limit (relaxation time " + format_number(lim.relaxation_time) + " fm/c of " +
             particle(lim.relaxation_particle) + ")";
    if (limiter == "deformation")
      return std::string("deformation limit (deformation rate max(|theta|, sqrt(sigma:sigma)") +
             (acceleration ? ", sqrt(f |du/dtau|/l))" : ")") + " " + format_number(lim.deformation_rate) + " 1/fm of " +
             particle(lim.deformation_particle) + ")";
    return "time.dt_max";
  }

  double cfl_step() const {
    StepLimits lim = limit_values();
    const char* limiter = "";
    const double dt = adaptive_step(lim, &limiter);
    if (!(dt > 1e-9 * std::max(1.0, std::abs(tau_)))) {
      limiting_particles(lim);
      throw Error("adaptive time step collapsed to " + format_number(dt) + " fm/c at tau = " + format_number(tau_) +
                  " fm/c, set by the " + describe_limit(lim, limiter));
    }
    return dt;
  }

  /// A fixed time.dt must lie inside the stability region of the explicit Runge-Kutta step:
  /// dt <= kernel length / signal speed (CFL number 1, four times the default cfl),
  /// dt <= 2 min(tau_pi, tau_Pi, tau_V) (the relaxation rate -1/tau on the negative real axis;
  /// RK2's interval is [-2, 0], RK3's and RK4's reach further) and dt <= 1 / deformation rate
  /// (no particle deforms by order one in a step). Checked before every fixed step.
  void check_fixed_step(double dt) const {
    StepLimits lim = limit_values(false);  // the stability bound: no acceleration term
    const char* limiter = nullptr;
    double bound = std::numeric_limits<double>::infinity();
    if (lim.signal_speed > 0.0 && lim.length / lim.signal_speed < bound) {
      bound = lim.length / lim.signal_speed;
      limiter = "cfl";
    }
    if ((Viscous || diffusion_) && std::isfinite(lim.relaxation_time) && 2.0 * lim.relaxation_time < bound) {
      bound = 2.0 * lim.relaxation_time;
      limiter = "relaxation";
    }
    if (Viscous && lim.deformation_rate > 0.0 && 1.0 / lim.deformation_rate < bound) {
      bound = 1.0 / lim.deformation_rate;
      limiter = "deformation";
    }
    if (!(dt > bound)) return;
    limiting_particles(lim, false);
    throw Error("time.dt = " + format_number(dt) + " fm/c exceeds the stability bound " + format_number(bound) +
                " fm/c of the explicit step at tau = " + format_number(tau_) + " fm/c, set by the " +
                describe_limit(lim, limiter, false) + "; use the adaptive step (leave time.dt out) or a smaller time.dt");
  }

 public:
  std::unique_ptr<SimulationBase> clone() const override { return std::make_unique<Simulation>(*this); }

  void restore(const SimulationBase& saved) override {
    const auto* state = dynamic_cast<const Simulation*>(&saved);
    if (state == nullptr) throw Error("restore: the saved state is of another kind of simulation");
    if (state != this) *this = *state;
    coordinate_velocity_ = nullptr;  // pointed into the other object's rates buffer
    pair_loop_.invalidate();
  }

  std::string save_state() const override {
    StateWriter w;
    auto& self = const_cast<Simulation&>(*this);  // serialize() lists the members once, for both directions
    self.serialize_header(w);
    self.serialize_state(w);
    return w.bytes();
  }

  void load_state(const std::string& bytes) override {
    StateReader r(bytes.data(), bytes.size());
    serialize_header(r);
    serialize_state(r);
    if (!r.done()) throw Error("checkpoint: the saved state has trailing bytes (corrupt, or another build)");
    coordinate_velocity_ = nullptr;
    pair_loop_.invalidate();
  }

  StepLimits step_limits() const override {
    require_initialised();
    StepLimits lim = limit_values();
    const char* limiter = "";
    lim.adaptive_dt = adaptive_step(lim, &limiter);
    lim.limiter = limiter;
    limiting_particles(lim);
    return lim;
  }

 private:
  /// What the state of particle a says about a non-positive entropy: its temperature, inverse
  /// Reynolds and Knudsen numbers at the last evaluation, and the cause they point to.
  std::string entropy_failure_cause(const double* y, Index a) const {
    const auto& P = particles_;
    std::string text = "last evaluated T = " + format_number(units::inverse_fm_to_gev(P.temperature[a])) + " GeV";
    if constexpr (Viscous) {
      const StateLayout& L = P.layout;
      double u[4], p5[kShear], pi[4][4] = {};
      tetrad_velocity(y, a, u);
      for (int q = 0; q < kShear; ++q) p5[q] = L.shear(y, q)[a];
      if (shear_on_) viscous::reconstruct_shear<double>(u, p5, pi);
      const double re = std::sqrt(std::max(0.0, viscous::contract(pi, pi))) / P.pressure[a];
      const double re_bulk = std::abs(L.bulk(y)[a]) / P.pressure[a];
      const double kn = shear_on_ ? P.tau_pi[a] * std::sqrt(std::max(0.0, P.shear_rate_squared[a])) : 0.0;
      text += ", sqrt(pi:pi)/P = " + format_number(re) + ", |Pi|/P = " + format_number(re_bulk) +
              ", Knudsen tau_pi sqrt(sigma:sigma) = " + format_number(kn);
      if (std::max(re, re_bulk) > 1.0)
        return text + ": the viscous stresses exceed the pressure" +
               (kn > 1.0 ? std::string(" where the gradients are not resolved (Knudsen > 1, typically a dilute edge)") : "") +
               "; hydro.regulator.max_inverse_reynolds bounds them";
      return text + ": the stresses are below the pressure, so the entropy production was not resolved in one step; "
                    "a shorter step (time.cfl, time.deformation_factor, time.dt) follows it";
    }
    return text + ": without viscosity the entropy per particle changes only by source terms";
  }

  /// After each step: every primary value finite, or an error naming particle, field and time.
  void check_state() {
    const std::vector<double>& y = particles_.state;
    const long long m = static_cast<long long>(y.size());
    long long bad = m;
#pragma omp parallel for reduction(min : bad) if (m > 8 * kParallelMin)
    for (long long q = 0; q < m; ++q)
      if (!std::isfinite(y[q])) bad = std::min(bad, q);
    const Index n = particles_.size();
    if (bad == m) {
      // Entropy must stay positive: a negative one means the viscous stresses have driven a
      // particle out of the physical domain (typically far from equilibrium at an edge).
      const double* S = particles_.layout.specific_entropy(y.data());
      Index worst = n;
#pragma omp parallel for reduction(min : worst) if (n > kParallelMin)
      for (Index a = 0; a < n; ++a)
        if (!(S[a] > 0.0)) worst = std::min(worst, a);
      if (worst == n) return;
      throw Error("non-positive entropy of particle " + std::to_string(user_index(worst)) + " at tau = " + format_number(tau_) +
                  " fm/c after step " + std::to_string(steps_) + " (" + entropy_failure_cause(y.data(), worst) + ")");
    }
    const Index a = bad % n;
    const long long block = bad / n;
    const long long nc = particles_.layout.charge_fields();
    const char* what = block < D ? "position"
                       : block < 2 * D ? "velocity"
                       : block == 2 * D ? "specific entropy"
                       : block < 2 * D + 1 + nc ? "specific charge or diffusion current"
                       : block == 2 * D + 1 + nc ? "bulk pressure"
                                                 : "shear stress";
    throw Error(std::string("non-finite ") + what + " of particle " + std::to_string(user_index(a)) + " at tau = " +
                format_number(tau_) + " fm/c after step " + std::to_string(steps_) +
                " (dt = " + format_number(last_dt_) + " fm/c)");
  }

  /// The combination and size a saved state belongs to: checked on load (a state of another
  /// run or build is an Error, not a silently wrong event).
  template <class Archive>
  void serialize_header(Archive& a) {
    std::uint64_t magic = 0x7273706853544154ULL;  // "rsphSTAT"
    std::int32_t version = 3, dimension = D, milne = std::is_same_v<Coords, Milne>, viscous = Viscous, charged = Charged;
    std::int64_t n = particles_.size();
    std::int32_t sources = source_coupling_.active() ? source_coupling_.set().jet_count() + 1 : 0;
    const auto expected = std::make_tuple(magic, version, dimension, milne, viscous, charged, sources);
    a.io(magic), a.io(version), a.io(dimension), a.io(milne), a.io(viscous), a.io(charged), a.io(sources);
    if (Archive::reading && std::make_tuple(magic, version, dimension, milne, viscous, charged, sources) != expected)
      throw Error("checkpoint: the saved state is of another kind of run (dimension, coordinates, viscosity, "
                  "charges or sources differ) or not a relsph state");
    a.io(n);
    if (Archive::reading && initialised_ && n != particles_.size())
      throw Error("checkpoint: the saved state has " + std::to_string(n) + " particles, this run " +
                  std::to_string(particles_.size()));
  }

  /// Every member that changes during a run (the rest comes from the settings, the EoS and
  /// set_sources; scratch buffers are rebuilt by the next evaluation). A new state member must be
  /// listed here: tests/io/test_checkpoint.py resumes each feature and compares bit for bit.
  template <class Archive>
  void serialize_state(Archive& a) {
    a.io(particles_), a.io(neighbours_), a.io(particle_id_);
    a.io(tau_), a.io(last_dt_), a.io(steps_), a.io(step_start_), a.io(timings_), a.io(initialised_);
    source_coupling_.serialize(a);
    a.io(correction_ugrad_), a.io(deconvolution_), a.io(correction_usable_);
    a.io(finished_), a.io(refreshed_steps_), a.io(refreshed_tau_);
    regulator_.serialize(a), knudsen_cut_.serialize(a), dead_particles_.serialize(a), freezeout_.serialize(a), conservation_table_.serialize(a);
    a.io(shock_);
    // Charged EoS: the previous s (warm start), the ladder's per-particle rung-change counts and
    // entropy, and its pending moves (the rung itself is particles_.eos_rung). The step-redo
    // copies (eos_step_start_, eos_first_*) are rebuilt at the start of every step.
    a.io(eos_s_previous_), a.io(eos_entropy_shift_), a.io(eos_rung_changes_), a.io(eos_rung_entropy_);
    a.io(eos_move_down_), a.io(eos_pass_), a.io(eos_late_);
    a.io(smoothing_), a.io(smoothing_rate_);
    if (Archive::reading && particles_.layout.adaptive_h != adaptive_)
      throw Error(std::string("checkpoint: the saved state was run with sph.adaptive_h.enabled ") +
                  (particles_.layout.adaptive_h ? "true" : "false") + ", this run has " + (adaptive_ ? "true" : "false"));
  }

  Settings settings_;
  // hydro.shear / hydro.bulk on: read in the particle loops, so kept as flags (on() compares strings).
  bool shear_on_ = false, bulk_on_ = false;
  bool shock_on_ = false;  ///< sph.shock_capturing.enabled
  /// sph.shock_capturing: per particle [alpha_a | c_s | (e+P)/sigma*^2 | e/sigma | heating sum |
  /// largest (alpha_a + alpha_b)/2 v_sig of the pairs of a's half list]
  /// (kShockFields n) of the last evaluation (shock_switch_pass, then the force pass's pair sums).
  static constexpr int kShockFields = 6, kShockHeat = 4, kShockSignal = 5;
  std::vector<double> shock_;
  EquationOfState eos_;                         ///< closed-form uncharged EoS (when ceos_ is empty)
  std::optional<ChargedEquationOfState> ceos_;  ///< charged family, if the run uses one
  double step_start_ = 0.0;                     ///< tau at the start of the current step
  bool charge_on_[3] = {false, false, false};   ///< B, S, Q evolved
  bool diffusion_ = false;                      ///< charge diffusion currents evolved
  DeadParticles<D, Coords, Viscous, Charged> dead_particles_;  ///< freezeout.skip_dead
  FreezeoutTracking<D, Coords, Viscous, Charged> freezeout_;  ///< freeze-out surface (freezeout.*)
  Regulator<D, Coords, Viscous, Charged> regulator_;  ///< hydro.regulator
  KnudsenCut<D, Coords, Viscous, Charged> knudsen_cut_;  ///< hydro.max_knudsen
  ConservationTable<D, Coords, Viscous, Charged> conservation_table_;  ///< runs with sources: the per-step totals
  SourceCoupling<D, Coords, Viscous, Charged> source_coupling_;  ///< source terms (sources.*), if any
  DiffusionTransport diffusion_transport_;
  TransportSettings transport_;
  Kernel kernel_;
  /// dx^k/dtau (D n) of the last density pass: the position block of the rates buffer it was
  /// given, valid until the next evaluation (detect_crossings reads it right after one).
  const double* coordinate_velocity_ = nullptr;
  /// Ideal runs: the kernel-gradient factors of every half-list pair, from the density pass, for
  /// the force pass of the same state (viscous runs recompute them instead, see density_pass).
  std::vector<double> pair_factors_;
  std::vector<std::int32_t> particle_id_;  ///< sph.sort_particles: user index of each engine particle
  PairLoop pair_loop_;  ///< chunks and buffers of the symmetric pair passes
  std::vector<double> work_terms_;  ///< per-particle longitudinal work rates of one evaluation
  RungeKutta integrator_;
  FreezeoutCriterion criterion_;
  NeighbourList neighbours_;
  ParticleSet particles_;
  double scale_[3] = {1, 1, 1};
  bool adaptive_ = false;             ///< sph.adaptive_h.enabled
  double s_lo_ = 0.5, s_hi_ = 4.0;    ///< sph.adaptive_h.h_min, h_max
  double s_start_ = 1.0;              ///< sph.adaptive_h.growth_start^(1/D)
  std::vector<double> smoothing_;     ///< sph.adaptive_h: s_a of the state last evaluated, within the bounds
  std::vector<double> smoothing_rate_;  ///< sph.adaptive_h: d s_a/dtau of the last density pass
  std::vector<double> smoothing_sum_;   ///< sph.adaptive_h: scratch of smoothing_change
  std::vector<double> grad_h_base_;     ///< sph.adaptive_h, viscous: (P + Pi)/sigma*^2 (grad_h_pass)
  std::vector<double> grad_h_q_;        ///< sph.adaptive_h, ideal: P/sigma*^2 + its grad-h term dq_a, the pressure force's q (grad_h_pass)
  int axes_[D];
  double timings_[5] = {0, 0, 0, 0, 0};  ///< wall seconds: neighbours, density, EoS, gradients, update
  double tau_;
  double last_dt_ = 0.0;
  long steps_ = 0;
  // Charged EoS families (charged_thermo_pass), per particle: s of the previous solution; the
  // entropy a ladder rung change added within the current step (specific, folded into the state
  // after it); cumulative rung changes and the entropy they added (nu Delta S; snapshot fields).
  std::vector<double> eos_s_previous_, eos_entropy_shift_, eos_rung_changes_, eos_rung_entropy_;
  // The ladder's step redo (advance): the state at the step's start, the per-particle EoS
  // values after the step's first pass, the particles to move down, the pass count in the step
  // and whether a rung changed after its first pass.
  std::vector<double> eos_step_start_, eos_first_shift_, eos_first_changes_, eos_first_entropy_, eos_first_thermo_;
  std::vector<std::uint8_t> eos_first_rung_, eos_move_down_;
  int eos_pass_ = 0;
  bool eos_late_ = false;
  std::vector<double> correction_ugrad_;   ///< sph.gradient_correction: the difference sums of u_hat (D*D n)
  bool finished_ = false;               ///< stop_when_frozen: every particle has frozen out
  std::vector<double> totals_scratch_;  ///< per-particle terms of totals()
  std::vector<double> deconvolution_;   ///< sph.gradient_deconvolution: smoothing residual, D*D n
  std::vector<std::uint8_t> correction_usable_;  ///< sph.gradient_deconvolution: linear correction applied
  long refreshed_steps_ = -1;
  double refreshed_tau_ = std::numeric_limits<double>::quiet_NaN();
  bool initialised_ = false;
};

template <int D, class Coords, bool Viscous, bool Charged>
std::unique_ptr<SimulationBase> make_instance(const Settings& s, const EquationOfState& eos,
                                              const std::optional<ChargedEquationOfState>& ceos,
                                              const TransportSettings& t) {
  return std::make_unique<Simulation<D, Coords, Viscous, Charged>>(s, eos, ceos, t);
}

}  // namespace detail
}  // namespace relsph
