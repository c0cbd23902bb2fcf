#pragma once
/// One event: settings, the type-erased simulation interface and its factory.
///
/// Simulation<D, Coords, Viscous, Charged> (src/simulation_impl.hpp) is the templated implementation; the factory (src/factory.cpp)
/// picks one of the explicit instantiations from the run-time settings and rejects unknown
/// combinations. The time loop is resumable: advance() may be called repeatedly, and all the
/// state lives in the ParticleSet and the clock (tau, steps).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "relsph/eos_ladder.hpp"
#include "relsph/particles.hpp"
#include "relsph/settings.hpp"
#include "relsph/sources.hpp"
#include "relsph/transport.hpp"

namespace relsph {

/// A per-particle output field: n rows of `columns` values, row-major, in output units.
struct NamedField {
  std::string name;
  int columns = 1;
  std::vector<double> data;
  bool per_axis = false;  ///< one column per spatial axis: always (n, D), even for D = 1
};

/// Conserved totals in output units (GeV; entropy dimensionless). In (2+1)D Milne they are
/// per unit eta_s. momentum[k] for an eta axis is the boost momentum int tau^3 T^{tau eta}
/// (GeV fm), the conjugate of eta_s.
struct Conservation {
  double tau = 0.0;
  double energy = 0.0;
  double longitudinal_work = 0.0;
  /// Energy the scheme adds outside the equations of motion (cumulative, GeV, same
  /// normalisation as energy; included in energy): the regulator's rescaling of pi and Pi
  /// changes T^{tau tau} at once (counted for evolved particles), and a dead particle
  /// (skip_dead) that revives re-enters the totals with its current energy instead of the one it
  /// had at death.
  double regulator_energy = 0.0;
  double revival_energy = 0.0;
  std::vector<double> momentum;
  double entropy = 0.0;
  double charges[3] = {0.0, 0.0, 0.0};  ///< total B, S, Q (per unit eta_s in (2+1)D Milne)
  // Runs with sources only (sources.hpp): what the fluid has received so far (cumulative, same
  // normalisation as energy/momentum/charges) and the energy each jet has left [GeV].
  bool sources = false;
  double deposited_energy = 0.0;
  std::vector<double> deposited_momentum;  ///< D values, like momentum
  double deposited_charges[3] = {0.0, 0.0, 0.0};
  std::vector<double> jet_energy;

  template <class Archive>
  void serialize(Archive& a) {
    a.io(tau), a.io(energy), a.io(longitudinal_work), a.io(regulator_energy), a.io(revival_energy), a.io(momentum);
    a.io(entropy), a.io(charges), a.io(sources), a.io(deposited_energy), a.io(deposited_momentum);
    a.io(deposited_charges), a.io(jet_energy);
  }
};

/// A zero-copy view of one SoA field: `components` arrays of `n` values, `stride` apart.
struct FieldView {
  double* data = nullptr;
  Index n = 0;
  int components = 1;
  Index stride = 0;
};

/// What bounds the time step now (SimulationBase::step_limits): over the evolved particles,
/// the fastest signal speed [c], the shortest relaxation time (tau_pi, tau_Pi, tau_V) [fm/c] and
/// the largest deformation rate max(|theta|, sqrt(sigma:sigma), sqrt(f |du/dtau|/l)) [1/fm], each with the particle
/// (input index; -1: none) that sets it (relaxation_time is inf in ideal runs without diffusion); the shortest kernel length min(h, tau h_eta) [fm]; the
/// adaptive step these give [fm/c] and the limit that sets it (cfl, relaxation, deformation,
/// dt_max).
struct StepLimits {
  double length = 0.0;
  double signal_speed = 0.0;
  Index signal_particle = -1;
  double relaxation_time = 0.0;
  Index relaxation_particle = -1;
  double deformation_rate = 0.0;
  Index deformation_particle = -1;
  double adaptive_dt = 0.0;
  std::string limiter;
};

class SimulationBase {
 public:
  virtual ~SimulationBase() = default;

  /// position, u: n x D row-major (x, y, eta / x, y, z; u^x, u^y, tau u^eta);
  /// cell_volume: coordinate volume per particle; field: "temperature" [GeV],
  /// "energy_density" [GeV/fm^3] or "entropy_density" [1/fm^3] (rest frame), values > 0.
  /// Viscous runs: shear_stress (n x 10, GeV/fm^3, output layout) and bulk_pressure (n,
  /// GeV/fm^3) may be null; navier_stokes = true sets pi = 2 eta sigma, Pi = -zeta theta
  /// from the engine's own gradients instead.
  /// Charges: charges (n x 3, order B, S, Q) holds charge_field "chemical_potential" [GeV]
  /// (with field temperature) or "charge_density" [1/fm^3, rest frame] (with energy_density or
  /// entropy_density); null means mu = 0.
  virtual void initialise(Index n, const double* position, const double* u, const double* cell_volume,
                          const std::string& field, const double* values, const double* shear_stress,
                          const double* bulk_pressure, bool navier_stokes, const std::string& charge_field,
                          const double* charges) = 0;
  /// Source terms (jets, file deposits; sources.hpp), in config units. Must come before
  /// initialise(); an empty set (no jets, no deposits) means no source work at all.
  virtual void set_sources(const std::vector<JetSource>& jets, const std::vector<FileDeposit>& deposits) = 0;
  /// One record per jet per step (at the start of each step) and per snapshot, internal units.
  virtual std::vector<JetRecord> source_history() const = 0;
  /// The freeze-out surface found so far: elements in output units (see docs/formats.md).
  virtual std::vector<NamedField> freezeout_surface() const = 0;
  /// Regulator actions so far (particles whose pi or Pi was scaled back).
  virtual long regulated() const = 0;
  /// Times a particle was made ideal fluid so far (hydro.max_knudsen, docs/physics.md §4.7).
  virtual long knudsen_cuts() const = 0;
  /// Particles not evolved in the last step (freeze-out with skip_dead).
  virtual long dead() const = 0;
  /// Times so far a dead particle came back to life (a live one came within reach).
  virtual long revivals() const = 0;
  /// Particles that have frozen out so far (crossed the threshold, started below it, or lost
  /// every neighbour while above it); 0 without a freeze-out criterion.
  virtual long frozen() const = 0;
  /// Of those, the ones frozen out above the threshold because they were isolated from the live
  /// fluid: the other unfrozen particles weighed less in their kernel than they do (their
  /// element is taken where they were).
  virtual long isolated() const = 0;
  /// True once the run has ended because every particle froze out (Settings::stop_when_frozen).
  virtual bool finished() const = 0;
  /// Runs with sources: the conserved and deposited totals at the start of every step and at
  /// every conservation() call (one row per time, cumulative; fields as in conservation()).
  virtual std::vector<Conservation> conservation_steps() const = 0;
  /// What bounds the step in the current state (after initialise).
  virtual StepLimits step_limits() const = 0;
  /// A copy of the whole event state (particles, clock, accumulators, freeze-out records, source
  /// state, neighbour list and storage order; about the memory() of this one): restore() of it
  /// continues bit for bit as this simulation would from here.
  virtual std::unique_ptr<SimulationBase> clone() const = 0;
  /// Back to the state of `saved`, a clone() of this simulation (Error for a clone of another
  /// combination of dimension, coordinates, viscosity and charges).
  virtual void restore(const SimulationBase& saved) = 0;
  /// The same state as bytes, for a checkpoint file; load_state() of them, on a simulation made
  /// with the same settings, EoS and sources (set_sources first, no initialise), continues bit
  /// for bit. The bytes are for this build on this machine type (a header checks the combination
  /// and the particle count; Error otherwise).
  virtual std::string save_state() const = 0;
  virtual void load_state(const std::string& bytes) = 0;
  /// Steps until tau == tau_target exactly, or max_steps steps; returns the steps taken.
  virtual long advance(double tau_target, long max_steps) = 0;

  virtual double tau() const = 0;
  virtual long steps() const = 0;
  virtual Index size() const = 0;
  virtual double last_dt() const = 0;
  virtual long neighbour_builds() const = 0;
  virtual int dimension() const = 0;
  virtual int threads() const = 0;  ///< OpenMP threads the loops use
  virtual std::string coordinates() const = 0;
  virtual const Settings& settings() const = 0;

  virtual std::vector<NamedField> snapshot() = 0;
  virtual Conservation conservation() = 0;
  virtual FieldView view(const std::string& name) = 0;
  virtual std::vector<std::string> view_names() const = 0;
  /// Accumulated wall seconds per phase of the right-hand side (profiling aid).
  virtual std::vector<std::pair<std::string, double>> timings() const = 0;
  /// Bytes held per array (capacity; the neighbour indices: the filled part), named
  /// "group.array" with group state, rk, particles, neighbours, pair_factors, pair_buffers,
  /// freezeout, sources, other (benchmarks/memory.py).
  virtual std::vector<std::pair<std::string, double>> memory() const = 0;
  /// Pairs in the (half) neighbour list.
  virtual long pairs() const = 0;
  /// The user's (input) index of each particle in engine storage order (identity unsorted).
  virtual std::vector<Index> particle_id() const = 0;
};

/// The transport coefficients the engine uses for these settings (validated: throws Error
/// naming the key), in internal units (transport.hpp).
TransportSettings make_transport(const Settings& settings);

/// Validates the settings and builds the matching Simulation<D, Coords, Viscous, Charged>;
/// throws Error naming the offending setting otherwise. The first form uses the closed-form
/// uncharged EoS named by settings.eos_type (conformal, constant_cs2); the second any charged
/// family (required when settings.charges is not empty; settings.eos_type is then ignored).
std::unique_ptr<SimulationBase> make_simulation(const Settings& settings);
std::unique_ptr<SimulationBase> make_simulation(const Settings& settings, const ChargedEquationOfState& eos);

}  // namespace relsph
