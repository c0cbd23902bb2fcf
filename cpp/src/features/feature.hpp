#pragma once
/// Features of a run that are not the evolution itself, as components the simulation owns by
/// value (so that clone() and checkpoints copy them with it): freeze-out tracking, dead particles
/// (freezeout.skip_dead), the stress regulator (hydro.regulator), the coupling to source terms
/// and the per-step conservation table. Each is a class template on the simulation's layout parameters with the same hooks,
/// called by Simulation at fixed points of a step (advance only advances):
///
///   on_initialise(sim, y)    the initial state y at tau0 has been evaluated
///   on_step_start(sim, y)    the state y at tau has just been evaluated by the step's first stage
///                            (its derived fields and neighbour list are at hand)
///   on_step_end(sim)         the step is complete and checked
///   serialize(archive)       every member that changes during a run (checkpoints)
///   memory(add)              add(name, vector) for each buffer (Simulation::memory)
///
/// The hooks take the simulation as an argument rather than keeping a pointer to it, so that a
/// copied simulation never reaches into the one it was copied from. A feature reads the state
/// through the simulation's members (it is a friend); what it owns is its own.
///
/// Private to cpp/src, like simulation_impl.hpp.

namespace relsph {
namespace detail {

template <int D, class Coords, bool Viscous, bool Charged>
class Simulation;

}  // namespace detail
}  // namespace relsph
